//! Scenes: an actor (a complete MJCF body model) placed in an environment (an
//! MJCF world of static boxes and target sites). The same loader serves the
//! CLI, the tests and the benches.
//!
//! # World frame (all built-in environments)
//! Metres; z up, the floor at z = 0; the table top is centred on the z axis
//! with its surface at z = 0.75. The standing actor starts behind the table's
//! near edge, facing +y; +x is the actor's right.
//!
//! # Target numbering
//! 18 targets in 3 rows × 6 columns on the table: `id = 6·row + column + 1`,
//! row 0 nearest the standing actor (smallest y), column 0 leftmost (smallest
//! x). Sites `target_1` … `target_18` in the environment MJCF.
//!
//! # Reach points
//! A target is an object (a 6 cm sphere on the table); a reach ends with the
//! hand on it and the wrist [`REACH_CLEARANCE`] above its centre. That point,
//! [`Scene::reach_point`], is where the synthetic actor's wrist ends and what
//! the planner steers the nearer wrist to; reach accuracy is measured to it.
//!
//! # Placement
//! The environment's site `actor_start` gives the floor position and heading of
//! the actor's root bodies (its `platform`). If the environment has a site
//! `actor_seat`, the actor sits: its `torso` body is lowered so that the torso's
//! lowest geom (the pelvis) rests 5 mm above the seat.

pub mod passage;
pub mod wall;

use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::dynamics::Data;
use crate::error::Error;
use crate::mjcf;
use crate::model::Model;

/// Number of targets on the table.
pub const TARGET_COUNT: usize = 18;

/// Built-in actors: name and MJCF text (embedded, so the binary needs no files).
pub const ACTORS: [(&str, &str); 2] = [
    ("male", include_str!("../../scenes/actors/male.xml")),
    ("female", include_str!("../../scenes/actors/female.xml")),
];

/// Built-in environments: name and MJCF text.
pub const ENVIRONMENTS: [(&str, &str); 3] = [
    (
        "standing",
        include_str!("../../scenes/environments/standing.xml"),
    ),
    (
        "sitting",
        include_str!("../../scenes/environments/sitting.xml"),
    ),
    (
        "obstacle",
        include_str!("../../scenes/environments/obstacle.xml"),
    ),
];

/// Height of the table's top surface in every built-in environment, m (the
/// head-height term of the planner's cost is measured from it).
pub const TABLE_HEIGHT: f64 = 0.75;

/// Height of a reach's end point above its target's centre, m: with the hand
/// (a 4.45 cm sphere 6.7 cm beyond the wrist) resting on a target, the wrist
/// cannot come much closer to the centre without the forearm lying on the table.
pub const REACH_CLEARANCE: f64 = 0.05;

/// Clearance between the pelvis and the seat when sitting, m.
const SEAT_CLEARANCE: f64 = 0.005;

/// An actor in an environment, compiled to one model.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The environment's name (`standing`, … or the file stem).
    pub environment: String,
    /// The actor's name (`male`, … or the file stem).
    pub actor: String,
    /// Actor and world together.
    pub model: Model,
    /// Target positions (world, m), index `id − 1`.
    pub targets: [DVec3; TARGET_COUNT],
}

impl Scene {
    /// Where the wrist ends a reach to the object at `target` (world, m).
    pub fn reach_point(target: DVec3) -> DVec3 {
        target + DVec3::new(0.0, 0.0, REACH_CLEARANCE)
    }

    /// The reach point of target `id` (1–18).
    pub fn reach_point_of(&self, id: usize) -> DVec3 {
        Self::reach_point(self.targets[id - 1])
    }
}

/// Loads a built-in MJCF by name, or a file by path.
fn load_named(
    kind: &str,
    name_or_path: &str,
    builtins: &[(&str, &str)],
) -> Result<(String, Model), Error> {
    if let Some((name, text)) = builtins.iter().find(|(n, _)| *n == name_or_path) {
        let file = PathBuf::from(format!("scenes/{kind}s/{name}.xml"));
        return Ok((name.to_string(), mjcf::load_str(text, &file)?));
    }
    let path = Path::new(name_or_path);
    if !path.exists() {
        let names: Vec<&str> = builtins.iter().map(|(n, _)| *n).collect();
        return Err(Error::Invalid(format!(
            "no {kind} called \"{name_or_path}\": give one of {} or the path of an MJCF file",
            names.join(", ")
        )));
    }
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok((stem, mjcf::load(path)?))
}

impl Scene {
    /// Loads `actor` (a built-in name or an MJCF path) into `environment` (likewise).
    pub fn load(environment: &str, actor: &str) -> Result<Scene, Error> {
        let (env_name, env) = load_named("environment", environment, &ENVIRONMENTS)?;
        let (actor_name, actor_model) = load_named("actor", actor, &ACTORS)?;
        Self::compose(env_name, &env, actor_name, actor_model)
    }

    /// Places `actor` in `env` (see the module docs for the rules).
    pub fn compose(
        environment: String,
        env: &Model,
        actor: String,
        mut model: Model,
    ) -> Result<Scene, Error> {
        if env.bodies.len() > 1 {
            return Err(Error::Model(format!(
                "environment \"{environment}\" has bodies ({}); an environment holds only static geoms and sites in <worldbody>",
                env.bodies[1].name
            )));
        }
        let site = |name: &str| env.sites.iter().find(|s| s.name == name);
        let start = site("actor_start").ok_or_else(|| {
            Error::Model(format!(
                "environment \"{environment}\" has no site \"actor_start\" for the actor's start"
            ))
        })?;
        let mut targets = [DVec3::ZERO; TARGET_COUNT];
        for (i, t) in targets.iter_mut().enumerate() {
            let name = format!("target_{}", i + 1);
            *t = site(&name)
                .ok_or_else(|| {
                    Error::Model(format!(
                        "environment \"{environment}\" has no site \"{name}\""
                    ))
                })?
                .pos;
        }
        // Static world parts come first, as MuJoCo numbers world geoms and sites first.
        let world_geoms = env.geoms.clone();
        let world_sites: Vec<_> = env.sites.clone();
        model.geoms.splice(0..0, world_geoms);
        model.sites.splice(0..0, world_sites);
        for b in 1..model.bodies.len() {
            if model.bodies[b].parent == 0 {
                let body = &mut model.bodies[b];
                body.pos = start.pos + start.quat * body.pos;
                body.quat = start.quat * body.quat;
            }
        }
        if let Some(seat) = site("actor_seat") {
            let torso = model.body_id("torso").ok_or_else(|| {
                Error::Model(format!("actor \"{actor}\" has no body \"torso\" to seat"))
            })?;
            let data = Data::new(&model);
            let lowest = model
                .geoms
                .iter()
                .enumerate()
                .filter(|(_, g)| g.body == torso)
                .map(|(i, g)| {
                    data.geom_xpos[i].z - g.shape.vertical_half_extent(&data.geom_xmat[i])
                })
                .reduce(f64::min)
                .ok_or_else(|| {
                    Error::Model(format!(
                        "actor \"{actor}\" has no geoms on its torso to seat"
                    ))
                })?;
            let drop = lowest - (seat.pos.z + SEAT_CLEARANCE);
            let body = &mut model.bodies[torso];
            // The torso hangs from the platform, whose frame only yaws: lowering in
            // the world is lowering in the parent frame.
            body.pos.z -= drop;
        }
        model.name = format!("{actor}-{environment}");
        model.options.contact = env.options.contact && model.options.contact;
        model.refresh_contact_pairs();
        Ok(Scene {
            environment,
            actor,
            model,
            targets,
        })
    }
}

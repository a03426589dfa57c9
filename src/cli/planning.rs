//! `bodygen plan` and `bodygen train-value`: planned reaches to the targets,
//! and the value ensemble that lets a short horizon plan them.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;

use crate::dynamics::Data;
use crate::error::Error;
use crate::gpu::context::{AdapterRequest, GpuContext, describe};
use crate::io::write_file;
use crate::planner::{
    Plan, PlanConfig, Planner, ValueChoice, Wrist, best_of_restarts, closest_approach,
};
use crate::report::scene_view::scene_svg_with_paths;
use crate::scene::Scene;
use crate::scene::passage::passages_through_boxes;
use crate::train::{TrainConfig, train};
use crate::value::ValueEnsemble;

/// What `bodygen plan` plans.
pub struct PlanRequest<'a> {
    /// Environment and actor (names or MJCF paths).
    pub scene: &'a str,
    /// See `scene`.
    pub actor: &'a str,
    /// One target, or all.
    pub target: Option<usize>,
    /// A trajectory CSV whose last row is the start state.
    pub from: Option<&'a Path>,
    /// "builtin", "none" or a safetensors file.
    pub value: &'a str,
    /// Runs per target, each with its own noise; the cheapest is kept.
    pub restarts: u32,
}

/// The value ensemble named by `--value` for `scene` (None: plan without
/// one), its notes said on stderr.
pub fn value_for(scene: &Scene, value: &str) -> Result<Option<ValueEnsemble>, Error> {
    let (value, notes) = ValueChoice::parse(value).resolve(scene)?;
    for note in notes {
        eprintln!("{note}");
    }
    Ok(value)
}

fn context(adapter: Option<String>) -> Result<GpuContext, Error> {
    let ctx = GpuContext::new(&AdapterRequest {
        name: adapter,
        backends: None,
    })?;
    eprintln!("adapter: {}", describe(&ctx.info));
    Ok(ctx)
}

/// `bodygen plan`: MPPI reaches from the start state to the targets' reach
/// points (5 cm above their centres; see [`Scene::reach_point`]), each
/// target `restarts` times in one call, the cheapest run kept.
pub fn plan(
    request: &PlanRequest,
    config: &PlanConfig,
    adapter: Option<String>,
    out: &Path,
    svg: Option<&Path>,
) -> Result<(), Error> {
    if request.restarts == 0 {
        return Err(Error::Usage("--restarts must be at least 1".into()));
    }
    let scene = Scene::load(request.scene, request.actor)?;
    let model = &scene.model;
    let ids: Vec<usize> = match request.target {
        Some(t) if (1..=scene.targets.len()).contains(&t) => vec![t],
        Some(t) => {
            return Err(Error::Usage(format!(
                "target {t} does not exist: targets are 1 to {}",
                scene.targets.len()
            )));
        }
        None => (1..=scene.targets.len()).collect(),
    };
    let mut d = Data::new(model);
    if let Some(from) = request.from {
        let state = crate::trajectory::read_state(from, model)?;
        d.qpos = state.qpos;
        d.qvel = state.qvel;
    }
    crate::dynamics::kinematics(model, &mut d);
    let value = value_for(&scene, request.value)?;
    let ctx = context(adapter)?;
    let planner = Planner::for_scene(&ctx, &scene, config, value.as_ref())?;
    let starts: Vec<f32> = d.qpos.iter().chain(&d.qvel).map(|&x| x as f32).collect();
    // Run-major: pair r · targets + g is run r to target g (each its own noise).
    let goals: Vec<[f32; 4]> = (0..request.restarts)
        .flat_map(|_| ids.iter())
        .map(|&i| scene.reach_point_of(i).as_vec3().extend(0.0).to_array())
        .collect();
    let t0 = std::time::Instant::now();
    let plan = planner.plan(&ctx, &starts, &goals, config)?;
    let seconds = t0.elapsed().as_secs_f64();
    let kept = best_of_restarts(&plan, ids.len());
    let dt = model.options.timestep * f64::from(config.control_skip.max(1));
    let mut csv = String::from(
        "target,step,time,wrist_r.x,wrist_r.y,wrist_r.z,wrist_l.x,wrist_l.y,wrist_l.z\n",
    );
    let mut paths = Vec::new();
    let mut summary = Vec::new();
    let mut through = Vec::new();
    for (&pair, &id) in kept.iter().zip(&ids) {
        for passage in wrists_through_boxes(model, &d, &plan, pair, dt) {
            through.push(format!("{id}: {passage}"));
        }
        let goal = scene.reach_point_of(id);
        for step in 0..plan.executed {
            let w = &plan.wrists[(pair * plan.executed + step) * 6..][..6];
            let _ = writeln!(
                csv,
                "{id},{},{:.4},{},{},{},{},{},{}",
                step + 1,
                (step + 1) as f64 * dt,
                w[0],
                w[1],
                w[2],
                w[3],
                w[4],
                w[5]
            );
        }
        let reach = closest_approach(&plan, pair, goal);
        let run = if request.restarts > 1 {
            format!("run {} of {}; ", pair / ids.len() + 1, request.restarts)
        } else {
            String::new()
        };
        summary.push(format!(
            "{id}: {:.1} cm ({run}at {:.2} s; {:.1} cm from the centre)",
            reach.distance * 100.0,
            reach.at as f64 * dt,
            (reach.path[reach.at - 1] - scene.targets[id - 1]).length() * 100.0
        ));
        paths.push(reach.path);
    }
    write_file(out, csv.as_bytes())?;
    if let Some(svg) = svg {
        let note = format!(
            "; lines: the nearer wrist's planned path to each target ({} × {:.0} ms)",
            plan.executed,
            dt * 1000.0
        );
        write_file(
            svg,
            scene_svg_with_paths(&scene, &d, &paths, &note).as_bytes(),
        )?;
    }
    eprintln!(
        "planned {} reach(es){} of {} controls ({} MPPI iteration(s) each) in {seconds:.2} s ({}); the nearer wrist's closest approach to each reach point: {}",
        ids.len(),
        if request.restarts > 1 {
            format!(" {} times each, the cheapest kept,", request.restarts)
        } else {
            String::new()
        },
        plan.executed,
        config.iterations,
        if value.is_some() {
            "with the value ensemble"
        } else {
            "without a value"
        },
        summary.join(", ")
    );
    if through.is_empty() {
        eprintln!("no wrist path passes through a fixed box of the scene");
    } else {
        eprintln!(
            "warning: wrist paths through fixed boxes of the scene: {}",
            through.join(", ")
        );
    }
    Ok(())
}

/// Where each wrist of pair `pair`'s executed reach, from its start `d`,
/// passes through one of the scene's fixed boxes, with the end of the
/// executed control (`dt` s each) in which it does: "the right wrist through
/// \"panel\" by 0.42 s".
fn wrists_through_boxes(
    model: &crate::model::Model,
    d: &Data,
    plan: &Plan,
    pair: usize,
    dt: f64,
) -> Vec<String> {
    [
        ("right", "wrist_r", Wrist::Right),
        ("left", "wrist_l", Wrist::Left),
    ]
    .into_iter()
    .flat_map(|(side, site, wrist)| {
        let start = model.site_id(site).map(|s| d.site_xpos[s]);
        let path: Vec<DVec3> = start
            .into_iter()
            .chain(plan.wrist_path(pair, wrist))
            .collect();
        passages_through_boxes(model, &path)
            .into_iter()
            .map(move |p| {
                format!(
                    "the {side} wrist through \"{}\" by {:.2} s",
                    p.geom,
                    p.at as f64 * dt
                )
            })
    })
    .collect()
}

/// `bodygen train-value`: trains and writes a value ensemble.
pub fn train_value(
    scene: &str,
    actor: &str,
    config: &TrainConfig,
    adapter: Option<String>,
    out: &Path,
) -> Result<(), Error> {
    let scene = Scene::load(scene, actor)?;
    let ctx = context(adapter)?;
    let t0 = std::time::Instant::now();
    let (value, report) = train(&ctx, &scene, config, &mut |line| eprintln!("{line}"))?;
    value.save(out)?;
    eprintln!(
        "wrote {} ({} members, covers {} controls after the horizon) in {:.0} s ({:.0} s planning targets, {:.0} s fitting)",
        out.display(),
        value.members.len(),
        value.meta.covers,
        t0.elapsed().as_secs_f64(),
        report.plan_seconds,
        report.fit_seconds
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-made plan whose right wrist steps through the Obstacle panel
    /// (y = 0.1, top at z = 0.95) at its second control, below its top, while
    /// the left wrist stays in front of it: the right wrist is named, with the
    /// time at the end of that control.
    #[test]
    fn a_wrist_stepping_through_the_panel_is_named() {
        let scene = Scene::load("obstacle", "female").expect("scene");
        let mut d = Data::new(&scene.model);
        crate::dynamics::kinematics(&scene.model, &mut d);
        let right = [[0.2, 0.0, 0.9], [0.2, 0.2, 0.9]];
        let left = [[-0.2, -0.1, 0.9], [-0.2, 0.0, 0.9]];
        let wrists = right
            .iter()
            .zip(&left)
            .flat_map(|(r, l)| r.iter().chain(l))
            .copied()
            .collect();
        let plan = Plan {
            pairs: 1,
            executed: 2,
            planned: vec![2],
            wrists,
            final_states: Vec::new(),
            costs: vec![0.0; 2],
        };
        assert_eq!(
            wrists_through_boxes(&scene.model, &d, &plan, 0, 0.02),
            vec!["the right wrist through \"panel\" by 0.04 s".to_string()]
        );
    }
}

//! `bodygen plan`: MPPI reaches from a start state to the targets' reach
//! points, the cheapest of several runs kept, written as wrist paths (and a
//! picture), with a warning where a wrist passes through a fixed box.

use std::path::PathBuf;

use clap::Args;
use glam::DVec3;
use serde::Serialize;

use super::table::write_csv;
use crate::dynamics::Data;
use crate::error::Error;
use crate::io::write_file;
use crate::planner::{
    Plan, PlanConfig, Planner, Tempo, ValueChoice, Wrist, best_of_restarts, closest_approach,
    goal::goal,
};
use crate::report::scene_view::scene_svg_with_paths;
use crate::scene::Scene;
use crate::scene::passage::passages_through_boxes;
use crate::value::ValueEnsemble;

/// Which wrist `bodygen plan` reaches with ([`crate::planner::goal`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum PlanHand {
    /// Whichever is nearer the goal, step by step.
    Nearer,
    /// The synthetic actor's for the target ([`crate::synth::side_hand`]).
    Side,
    /// The right wrist.
    Right,
    /// The left wrist.
    Left,
}

impl PlanHand {
    /// The wrist a goal for target `id` of `scene` names (`None`: the nearer).
    fn wrist(self, scene: &Scene, id: usize) -> Result<Option<Wrist>, Error> {
        Ok(match self {
            PlanHand::Nearer => None,
            PlanHand::Right => Some(Wrist::Right),
            PlanHand::Left => Some(Wrist::Left),
            PlanHand::Side => Some(match crate::synth::side_hand(scene, id)? {
                crate::synth::Hand::Left => Wrist::Left,
                _ => Wrist::Right,
            }),
        })
    }
}

/// `bodygen plan`'s flags.
#[derive(Args, Debug)]
pub struct PlanArgs {
    /// Environment (name or MJCF path).
    #[arg(long, default_value = "standing")]
    scene: String,
    /// Actor (name or MJCF path).
    #[arg(long, default_value = "male")]
    actor: String,
    /// One target (1–18); all when left out.
    #[arg(long)]
    target: Option<usize>,
    /// Executed controls (each held for --control-skip physics steps).
    #[arg(long, default_value_t = 75)]
    executed: u32,
    /// Noisy rollouts per target and iteration.
    #[arg(long, default_value_t = 256)]
    samples: u32,
    /// Controls per rollout.
    #[arg(long, default_value_t = 15)]
    horizon: u32,
    /// MPPI iterations per executed control (two, with five runs, is the
    /// setting that brought all 108 neutral-start reaches within 5 cm).
    #[arg(long, default_value_t = 2)]
    iterations: u32,
    /// Physics steps per control.
    #[arg(long, default_value_t = 10)]
    control_skip: u32,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    seed: u32,
    /// Control noise σ of the MPPI samples on the torso's and arms' motors (controls are −1…1).
    #[arg(long, default_value_t = PlanConfig::default().noise)]
    noise: f64,
    /// Control noise σ on the platform's motors (the walk).
    #[arg(long, default_value_t = PlanConfig::default().platform_noise)]
    platform_noise: f64,
    /// MPPI temperature λ, in cost units.
    #[arg(long, default_value_t = PlanConfig::default().lambda)]
    lambda: f32,
    /// MPPI temperature relative to each target's spread of rollout costs
    /// (× their mean excess over the least); --lambda is then unused.
    #[arg(long)]
    relative_lambda: Option<f32>,
    /// Draw MPPI's samples in antithetic pairs (each pair one draw, opposite
    /// signs; --samples must then be even).
    #[arg(long)]
    antithetic: bool,
    /// Controls between the knots of MPPI's noise (interpolated linearly
    /// between; 1: a draw per control).
    #[arg(long, default_value_t = 1)]
    noise_knots: u32,
    /// Cost weights p1 (wrist distance, per m), p2 (head height, per m),
    /// p3 (effort, per squared control), p4 (contact, per N), per physics step.
    #[arg(long, value_delimiter = ',', default_values_t = PlanConfig::default().weights)]
    weights: Vec<f32>,
    /// Cost p5 per physics step of each wrist's squared speed, per (m/s)².
    #[arg(long, default_value_t = PlanConfig::default().speed_weight)]
    speed_weight: f32,
    /// Which wrist reaches: "nearer" (the cost pays whichever wrist is nearer
    /// the goal), "side" (the hand the synthetic actor reaches with for
    /// each target, as BodyGen's inference and the positive control plan),
    /// "right" or "left".
    #[arg(long, value_enum, default_value_t = PlanHand::Nearer)]
    hand: PlanHand,
    /// Cost p6 per physics step of the idle wrist's squared speed relative
    /// to the platform, per (m/s)², with a --hand other than "nearer".
    #[arg(long, default_value_t = PlanConfig::default().idle_weight)]
    idle_weight: f32,
    /// Reach at people's pace: each goal moves from the wrist to its target
    /// on a minimum-jerk profile over SCALE × (0.8 s + 0.7 s/m × the
    /// distance) (1.3 brings the neutral-start reaches to the synthetic
    /// actor's pace; measured with `--value none`, `--noise` 0.2 and 0.1).
    /// Without it the goal stands at the target and the planner races there.
    #[arg(long, value_name = "SCALE")]
    tempo: Option<f32>,
    /// With --tempo: how far ahead of each executed control the goal is
    /// taken on its way, s.
    #[arg(long, default_value_t = Tempo::default().lead, requires = "tempo")]
    tempo_lead: f32,
    /// Runs per target, each with its own noise: the one whose executed
    /// reach cost least is kept (MPPI is local; which route it commits to
    /// moves with the noise).
    #[arg(long, default_value_t = 5)]
    restarts: u32,
    /// Start state: a trajectory CSV (as `simulate` writes; its last row),
    /// columns <joint> and optionally <joint>.v. Default: standing still
    /// in the scene's start pose.
    #[arg(long)]
    from: Option<PathBuf>,
    /// Value ensemble at the horizon's end: "builtin" (the shipped one
    /// for this actor and scene, if any), "none", a safetensors file, or a
    /// folder holding <actor>-<environment>.safetensors (as scenes/values).
    #[arg(long, default_value = "builtin")]
    value: String,
    /// GPU adapter (substring of its name).
    #[arg(long)]
    adapter: Option<String>,
    /// Wrist paths CSV to write.
    #[arg(long)]
    out: PathBuf,
    /// Draw the planned paths over the scene.
    #[arg(long)]
    svg: Option<PathBuf>,
}

impl TryFrom<&PlanArgs> for PlanConfig {
    type Error = Error;

    /// The planner's settings from the flags (the rest as
    /// [`PlanConfig::default`]); fails only on a `--weights` that is not
    /// four numbers.
    fn try_from(args: &PlanArgs) -> Result<PlanConfig, Error> {
        let weights: [f32; 4] = args.weights.as_slice().try_into().map_err(|_| {
            Error::Usage(format!(
                "--weights takes four numbers p1,p2,p3,p4, not {}",
                args.weights.len()
            ))
        })?;
        Ok(PlanConfig {
            weights,
            speed_weight: args.speed_weight,
            idle_weight: args.idle_weight,
            noise: args.noise,
            platform_noise: args.platform_noise,
            lambda: args.lambda,
            relative_lambda: args.relative_lambda,
            antithetic: args.antithetic,
            noise_knots: args.noise_knots,
            executed: args.executed,
            samples: args.samples,
            horizon: args.horizon,
            iterations: args.iterations,
            control_skip: args.control_skip,
            seed: args.seed,
            tempo: args.tempo.map(|scale| Tempo {
                scale,
                lead: args.tempo_lead,
            }),
            ..Default::default()
        })
    }
}

/// One line of the wrist paths table: both wrists at the end of an
/// executed control of the reach kept for a target.
#[derive(Serialize)]
struct WristRow {
    target: usize,
    step: usize,
    /// Seconds, to 0.1 ms.
    time: String,
    #[serde(rename = "wrist_r.x")]
    right_x: String,
    #[serde(rename = "wrist_r.y")]
    right_y: String,
    #[serde(rename = "wrist_r.z")]
    right_z: String,
    #[serde(rename = "wrist_l.x")]
    left_x: String,
    #[serde(rename = "wrist_l.y")]
    left_y: String,
    #[serde(rename = "wrist_l.z")]
    left_z: String,
}

impl WristRow {
    /// Target `target`'s row at executed control `step` (1-based) of `dt`
    /// s each, from the plan's six wrist coordinates (right, then left),
    /// written as Rust prints an `f32` (the shortest that reads back).
    fn new(target: usize, step: usize, dt: f64, w: &[f32]) -> WristRow {
        let at = |i: usize| w[i].to_string();
        WristRow {
            target,
            step,
            time: format!("{:.4}", step as f64 * dt),
            right_x: at(0),
            right_y: at(1),
            right_z: at(2),
            left_x: at(3),
            left_y: at(4),
            left_z: at(5),
        }
    }
}

/// The value ensemble named by `--value` for `scene` (None: plan without
/// one), its notes said on stderr.
fn value_for(scene: &Scene, value: &str) -> Result<Option<ValueEnsemble>, Error> {
    let (value, notes) = ValueChoice::parse(value).resolve(scene)?;
    for note in notes {
        eprintln!("{note}");
    }
    Ok(value)
}

impl PlanArgs {
    /// MPPI reaches from the start state to the targets' reach points (5 cm
    /// above their centres; see [`Scene::reach_point`]), each target
    /// `--restarts` times in one call, the cheapest run kept; the wrist
    /// paths to `--out`.
    pub fn run(self) -> Result<(), Error> {
        let config = PlanConfig::try_from(&self)?;
        config.check()?;
        let restarts = self.restarts;
        if restarts == 0 {
            return Err(Error::Usage("--restarts must be at least 1".into()));
        }
        let scene = Scene::load(&self.scene, &self.actor)?;
        let model = &scene.model;
        let ids: Vec<usize> = match self.target {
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
        if let Some(from) = &self.from {
            for (flag, out) in [("--out", Some(&self.out)), ("--svg", self.svg.as_ref())] {
                if let Some(out) = out {
                    crate::io::refuse_inputs(flag, out, [from.as_path()])?;
                }
            }
            let state = crate::trajectory::read_state(from, model)?;
            d.qpos = state.qpos;
            d.qvel = state.qvel;
        }
        crate::dynamics::kinematics(model, &mut d);
        let value = value_for(&scene, &self.value)?;
        let ctx = super::adapters::open(self.adapter)?;
        let planner = Planner::for_scene(&ctx, &scene, &config, value.as_ref())?;
        let starts: Vec<f32> = d.qpos.iter().chain(&d.qvel).map(|&x| x as f32).collect();
        // Run-major: pair r · targets + g is run r to target g (each its own noise).
        let hands = ids
            .iter()
            .map(|&i| self.hand.wrist(&scene, i))
            .collect::<Result<Vec<_>, Error>>()?;
        let goals: Vec<[f32; 4]> = (0..restarts)
            .flat_map(|_| ids.iter().zip(&hands))
            .map(|(&i, &hand)| goal(scene.reach_point_of(i).as_vec3(), hand))
            .collect();
        let t0 = std::time::Instant::now();
        let plan = planner.plan(&ctx, &starts, &goals, &config)?;
        let seconds = t0.elapsed().as_secs_f64();
        let kept = best_of_restarts(&plan, ids.len());
        let dt = model.options.timestep * f64::from(config.control_skip.max(1));
        let mut rows = Vec::new();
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
                rows.push(WristRow::new(id, step + 1, dt, w));
            }
            let reach = closest_approach(&plan, pair, goal);
            let run = if restarts > 1 {
                format!("run {} of {}; ", pair / ids.len() + 1, restarts)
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
        write_csv(&self.out, rows)?;
        if let Some(svg) = &self.svg {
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
            if restarts > 1 {
                format!(" {restarts} times each, the cheapest kept,")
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The wrist table's text is what `writeln!` made before it went
    /// through `csv`: f32s as Rust prints them (no `1.0` for `1`, no
    /// exponent), the time to 0.1 ms, the dotted header.
    #[test]
    fn wrist_rows_read_as_the_old_table() {
        let w = [0.1_f32, -1.0, 1e-5, 123_456.79, f32::NAN, -0.0];
        let text = super::super::table::csv_bytes([WristRow::new(3, 7, 0.02, &w)]).expect("csv");
        let old = format!(
            "target,step,time,wrist_r.x,wrist_r.y,wrist_r.z,wrist_l.x,wrist_l.y,wrist_l.z\n\
             3,7,{:.4},{},{},{},{},{},{}\n",
            7.0 * 0.02,
            w[0],
            w[1],
            w[2],
            w[3],
            w[4],
            w[5]
        );
        assert_eq!(String::from_utf8(text).expect("utf-8"), old);
    }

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
            nominals: Vec::new(),
        };
        assert_eq!(
            wrists_through_boxes(&scene.model, &d, &plan, 0, 0.02),
            vec!["the right wrist through \"panel\" by 0.04 s".to_string()]
        );
    }
}

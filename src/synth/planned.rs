//! The positive control: reaches made by BodyGen's own forward planner
//! instead of the synthetic actor, recorded as the synthetic actor's are.
//! On these stimuli the model that generated them is BodyGen's, so BodyGen
//! should beat every heuristic; where it does not, the fault is in
//! inference, not in how human-like the stimuli are.
//!
//! Each reach is the planner as BodyGen's inference runs it, from the
//! scene's neutral start, standing still ([`PlannerSource::of`] its
//! settings, as `bodygen synth` makes it: K = 64 in antithetic pairs, H =
//! 15, two MPPI iterations per control, σ 0.1, the goal moving at people's
//! pace, no value, one run per target; or as `bodygen plan` runs it,
//! [`PlannerSource::like_plan`]: K = 256, the shipped value, racing, five
//! restarts per target, the cheapest kept), executed noise-free for
//! [`executed_controls`] controls of 20 ms. It reaches with the hand the
//! synthetic actor reaches with for the same target ([`super::side_hand`]):
//! the cost pays that wrist's distance alone ([`crate::planner::goal`]), as
//! inference plans for the wrist it watches. Every target of a scene and
//! actor is planned in one planner call, however few are asked for (so a
//! subset's reaches are the whole set's), and the pose after every executed
//! control comes back from the device ([`Planner::plan_with_states`]).
//!
//! The recording ([`record_planned`]): 0.3 s of the start pose, then the
//! executed poses up to the reach's arrival ([`arrival`]: the first control
//! within 5 cm of the reach point) and 0.2 s more of them (the planner's own
//! hold; the last pose repeated where the executed controls run out), at
//! 29.97 fps. Between controls (50 Hz) the joint
//! positions are interpolated linearly. Keypoints come from the model with
//! 1 cm Gaussian noise per axis, as the synthetic actor's do.

use glam::DVec3;
use rand::SeedableRng;

use super::{Hand, SynthTrial, observe, side_hand};
use crate::dynamics::{Data, kinematics};
use crate::error::Error;
use crate::gpu::context::GpuContext;
use crate::ik::Markers;
use crate::planner::{
    ExecutedStates, Plan, PlanConfig, Planner, ValueChoice, Wrist, best_of_restarts, goal::goal,
};
use crate::recording::{PANOPTIC_FPS, Recording};
use crate::scene::Scene;

/// How the planner's reaches are made.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerSource {
    /// The planner's settings; `executed` is replaced per scene by
    /// [`executed_controls`] unless `executed` below is given.
    pub config: PlanConfig,
    /// Runs per target, each its own noise; the cheapest is kept
    /// ([`best_of_restarts`]).
    pub restarts: u32,
    /// Executed controls per reach; `None`: [`executed_controls`].
    pub executed: Option<u32>,
    /// The value ensemble at the horizon's end: none by default (as the
    /// planner at people's pace, [`PlanConfig::tempo`], was measured); the
    /// scene's shipped one as `bodygen plan` plans.
    pub value: ValueChoice,
}

impl PlannerSource {
    /// One run per target of the planner `config` with `value`: with
    /// BodyGen's inference settings (`inference::BodyGenConfig`'s plan and
    /// value, as `bodygen synth --source planner` makes it), the positive
    /// control is made by the very planner that infers it.
    pub fn of(config: PlanConfig, value: ValueChoice) -> Self {
        PlannerSource {
            config,
            restarts: 1,
            executed: None,
            value,
        }
    }

    /// `bodygen plan`'s defaults, as `benches/reaches.sh` validated them (all
    /// 108 neutral-start reaches within 5 cm): K = 256, H = 15, two MPPI
    /// iterations, the shipped value, racing to a goal standing at the
    /// target, five restarts, seed 1.
    pub fn like_plan() -> Self {
        PlannerSource {
            config: PlanConfig {
                iterations: 2,
                ..PlanConfig::default()
            },
            restarts: 5,
            executed: None,
            value: ValueChoice::Builtin,
        }
    }
}

/// Controls executed per reach in `environment` (20 ms each): long enough for
/// the planner to arrive, as `benches/reaches.sh` runs it: 2.0 s, and 3.2 s
/// seated (walking to the far end of the table).
pub fn executed_controls(environment: &str) -> u32 {
    if environment == "sitting" { 160 } else { 100 }
}

/// How close to its closest approach a wrist that never comes within
/// [`REACHED`] of the reach point must come to have arrived, m.
pub const ARRIVED_WITHIN: f64 = 0.02;
/// A reach whose closest approach is farther from its reach point did not
/// reach its target, m (the measure of `bodygen plan` and benches/reaches.sh).
pub const REACHED: f64 = 0.05;
/// Standing still before the reach starts, s (as the synthetic actor).
pub const HOLD_BEFORE: f64 = 0.3;
/// Recorded after the reach arrives, s (as the synthetic actor).
pub const HOLD_AFTER: f64 = 0.2;

/// One executed reach of the planner: the cheapest of its restarts.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedReach {
    /// Target id (1–18).
    pub target: usize,
    /// The reaching hand, the one the planner was asked to reach with: the
    /// synthetic actor's for the same target ([`super::side_hand`]).
    pub hand: Hand,
    /// Joint positions: the start, then after each executed control.
    pub poses: Vec<Vec<f64>>,
    /// Seconds per control.
    pub control_time: f64,
    /// The reaching wrist's distance to the reach point at each pose of
    /// `poses` (the start first), m.
    pub distances: Vec<f64>,
    /// Controls executed when the reach arrives ([`arrival`]).
    pub arrival: usize,
    /// Which run of the restarts was kept (0-based).
    pub run: usize,
}

impl PlannedReach {
    /// The reaching wrist's closest approach to the reach point, m.
    pub fn closest(&self) -> f64 {
        self.distances.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Whether the closest approach is within [`REACHED`].
    pub fn reached(&self) -> bool {
        self.closest() <= REACHED
    }
}

/// When a reach has arrived, from the reaching wrist's distance to the reach
/// point at the start and after each control (`distances`, m): the first
/// control at which the wrist comes within [`REACHED`] of the reach point,
/// or, where it never does, within [`ARRIVED_WITHIN`] of its closest
/// approach. Not the first from which it stays there: once there, the
/// planner's wrist hovers a few centimetres about the reach point (the
/// Standing male's, 1–8 cm in the keypoints, for up to 2 s), so waiting for
/// it to settle within 2 cm of its closest approach for 0.2 s ended some
/// recordings 1.5 s after the reach had arrived.
pub fn arrival(distances: &[f64]) -> usize {
    let closest = distances.iter().copied().fold(f64::INFINITY, f64::min);
    let near = REACHED.max(closest + ARRIVED_WITHIN);
    distances.iter().position(|&d| d <= near).unwrap_or(0)
}

/// The planner's reaches from `scene`'s neutral start (standing still) to the
/// reach points of `targets` (ids 1–18), in their order, `source`'s value
/// ensemble at the horizon's end; beside them, what choosing it noted (none
/// ships for the scene; it was trained for another).
///
/// Every target of the scene and every restart is planned in one planner
/// call on `ctx`, whichever `targets` asks for: a pair's noise follows its
/// place in the call, so a reach planned beside a subset of the targets
/// would differ from the same reach in the whole set (`bodygen synth
/// --trials` then gave other stimuli than the set it picks from).
pub fn plan_reaches(
    ctx: &GpuContext,
    scene: &Scene,
    targets: &[usize],
    source: &PlannerSource,
) -> Result<(Vec<PlannedReach>, Vec<String>), Error> {
    let model = &scene.model;
    if let Some(&t) = targets
        .iter()
        .find(|&&t| !(1..=scene.targets.len()).contains(&t))
    {
        return Err(Error::Invalid(format!(
            "target {t} does not exist: targets are 1 to {}",
            scene.targets.len()
        )));
    }
    if source.restarts == 0 {
        return Err(Error::Invalid(
            "planned reaches: 0 restarts (at least 1)".into(),
        ));
    }
    let config = PlanConfig {
        executed: source
            .executed
            .unwrap_or_else(|| executed_controls(&scene.environment)),
        ..source.config.clone()
    };
    let (value, notes) = source.value.resolve(scene)?;
    let planner = Planner::for_scene(ctx, scene, &config, value.as_ref())?;
    let mut d = Data::new(model);
    kinematics(model, &mut d);
    let start: Vec<f32> = d.qpos.iter().chain(&d.qvel).map(|&x| x as f32).collect();
    // Run-major: pair r · n + g − 1 is run r to target g of the scene's n,
    // as `bodygen plan`.
    let every: Vec<usize> = (1..=scene.targets.len()).collect();
    let hands = every
        .iter()
        .map(|&i| side_hand(scene, i))
        .collect::<Result<Vec<Hand>, Error>>()?;
    let goals: Vec<[f32; 4]> = (0..source.restarts)
        .flat_map(|_| every.iter().zip(&hands))
        .map(|(&i, &hand)| goal(scene.reach_point_of(i).as_vec3(), Some(planned_wrist(hand))))
        .collect();
    let (plan, states) = planner.plan_with_states(ctx, &start, &goals, &config)?;
    let kept = best_of_restarts(&plan, every.len());
    let control_time = model.options.timestep * f64::from(config.control_skip.max(1));
    let markers = Markers::new(model)?;
    let start_wrists = markers.wrists(&d);
    let reaches = targets
        .iter()
        .map(|&target| {
            let pair = kept[target - 1];
            let hand = hands[target - 1];
            let distances = wrist_distances(
                &plan,
                pair,
                start_wrists,
                planned_wrist(hand),
                scene.reach_point_of(target),
            );
            PlannedReach {
                target,
                hand,
                poses: executed_poses(&d.qpos, &states, pair, plan.planned[pair]),
                control_time,
                arrival: arrival(&distances),
                distances,
                run: pair / every.len(),
            }
        })
        .collect();
    Ok((reaches, notes))
}

/// The planner's wrist of a reaching hand (`Auto` never comes back from
/// [`side_hand`]).
fn planned_wrist(hand: Hand) -> Wrist {
    if hand == Hand::Left {
        Wrist::Left
    } else {
        Wrist::Right
    }
}

/// Pair `pair`'s `wrist` distances to `goal` (m) over its executed reach,
/// from the start on (the start's wrists `start_wrists`: left, right), m.
fn wrist_distances(
    plan: &Plan,
    pair: usize,
    start_wrists: [DVec3; 2],
    wrist: Wrist,
    goal: DVec3,
) -> Vec<f64> {
    let start = match wrist {
        Wrist::Left => start_wrists[0],
        Wrist::Right => start_wrists[1],
    };
    std::iter::once(start)
        .chain(plan.wrist_path(pair, wrist))
        .map(|p| (p - goal).length())
        .collect()
}

/// The start pose, then pair `pair`'s pose after each of its `planned`
/// executed controls.
fn executed_poses(
    start: &[f64],
    states: &ExecutedStates,
    pair: usize,
    planned: usize,
) -> Vec<Vec<f64>> {
    std::iter::once(start.to_vec())
        .chain((0..planned).map(|step| {
            states
                .positions(pair, step)
                .iter()
                .map(|&x| f64::from(x))
                .collect()
        }))
        .collect()
}

/// Joint positions `t` s into `reach` (0: its start), interpolated linearly
/// between the poses after consecutive controls; the last pose after the end.
fn pose_at(reach: &PlannedReach, t: f64) -> Vec<f64> {
    let last = reach.poses.len() - 1;
    let u = (t / reach.control_time).clamp(0.0, last as f64);
    let k = (u.floor() as usize).min(last);
    let next = (k + 1).min(last);
    let f = u - k as f64;
    reach.poses[k]
        .iter()
        .zip(&reach.poses[next])
        .map(|(a, b)| a + (b - a) * f)
        .collect()
}

/// `reach` as a recording: [`HOLD_BEFORE`] s of its start pose, the executed
/// poses until it arrives and [`HOLD_AFTER`] s more, at 29.97 fps, with
/// keypoint noise of `noise` m per axis drawn from `seed` (seeded per target
/// as [`super::synthesize`] seeds its trials).
pub fn record_planned(
    scene: &Scene,
    reach: &PlannedReach,
    seed: u64,
    noise: f64,
) -> Result<SynthTrial, Error> {
    let model = &scene.model;
    let markers = Markers::new(model)?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(
        seed ^ (reach.target as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
    );
    let dt = 1.0 / PANOPTIC_FPS;
    let duration = HOLD_BEFORE + reach.arrival as f64 * reach.control_time + HOLD_AFTER;
    let frames = (duration / dt).ceil() as usize + 1;
    let poses: Vec<Vec<f64>> = (0..frames)
        .map(|i| pose_at(reach, i as f64 * dt - HOLD_BEFORE))
        .collect();
    let mut trial = SynthTrial {
        recording: Recording {
            source: format!(
                "planned {}/{} target {} seed {seed}",
                scene.environment, scene.actor, reach.target
            )
            .into(),
            frames: Vec::with_capacity(frames),
        },
        target: reach.target,
        hand: reach.hand,
        goal: Scene::reach_point(scene.targets[reach.target - 1]),
        qpos: Vec::with_capacity(frames),
        wrists: Vec::with_capacity(frames),
        round_walk: None,
    };
    observe(model, &markers, poses, noise, &mut rng, &mut trial)?;
    Ok(trial)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Arrival: the first control within 5 cm of the reach point, however
    /// the wrist hovers after; a reach that never comes within 5 cm arrives
    /// within 2 cm of its closest approach.
    #[test]
    fn a_reach_arrives_when_it_first_comes_near() {
        // Within 5 cm at control 3, hovers, comes nearest (1 cm) later.
        let hovers = [0.5, 0.3, 0.1, 0.045, 0.07, 0.02, 0.06, 0.01, 0.04];
        assert_eq!(arrival(&hovers), 3);
        // Never within 5 cm: within 2 cm of its closest (0.06) at control 3.
        let misses = [0.5, 0.2, 0.09, 0.075, 0.07, 0.06, 0.09];
        assert_eq!(arrival(&misses), 3);
        // Never moves.
        assert_eq!(arrival(&[0.4, 0.4, 0.4]), 0);
    }

    /// Between two controls the pose is interpolated linearly; before the
    /// start it is the start, after the last control the last pose.
    #[test]
    fn poses_between_controls_are_interpolated() {
        let reach = PlannedReach {
            target: 1,
            hand: Hand::Right,
            poses: vec![vec![0.0, 1.0], vec![1.0, 1.0], vec![3.0, 0.0]],
            control_time: 0.02,
            distances: vec![0.3, 0.2, 0.1],
            arrival: 2,
            run: 0,
        };
        let close = |a: Vec<f64>, b: [f64; 2]| {
            assert!(
                a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12),
                "{a:?} vs {b:?}"
            );
        };
        close(pose_at(&reach, -0.1), [0.0, 1.0]);
        close(pose_at(&reach, 0.005), [0.25, 1.0]);
        close(pose_at(&reach, 0.03), [2.0, 0.5]);
        close(pose_at(&reach, 1.0), [3.0, 0.0]);
        // 0.3 s before, 2 controls (0.04 s), 0.2 s after: 0.54 s, 18 frames
        // at 29.97 fps and one more.
        let scene = Scene::load("standing", "male").expect("scene");
        let mut reach = reach;
        reach.poses = vec![scene.model.qpos0(); 3];
        let trial = record_planned(&scene, &reach, 1, 0.01).expect("recording");
        assert_eq!(trial.recording.frames.len(), 18);
        assert!(trial.recording.duration() >= 0.54);
    }
}

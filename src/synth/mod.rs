//! The synthetic actor: human-like reaches made *independently of the
//! planner*, so that inference can be tested on motion the planner did not
//! produce.
//!
//! A reach is planned in joint space: the end pose puts the chosen wrist at
//! the target's reach point, 5 cm above its centre ([`Scene::reach_point`]),
//! plus a 1.5 cm random end-point error, by inverse kinematics from the start
//! pose, moving as little as it must (so the platform walks only when the arm
//! cannot reach, as for the left targets when sitting). Every joint follows a
//! minimum-jerk profile `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`; the platform's joints walk
//! first (about 0.8 m/s) and the arm starts halfway through the walk.
//! Durations vary by ±15 % from trial to trial.
//!
//! Each frame's pose is then corrected by inverse kinematics of the torso and
//! arms (the walk stays as interpolated), for three things interpolated joints
//! get wrong:
//! - **The idle hand stays put**, carried only by the walk: turning the torso
//!   swung it by up to 40 cm mid-reach (Standing), as far as the reaching hand
//!   had gone, which people do not do and which misled every model's choice
//!   of the reaching hand.
//! - **The reaching hand goes over things, not through them**: wherever its
//!   path enters the footprint of a box of the scene (the table's near edge
//!   from a seated lap, the panel) lower than 5 cm above its top, it is
//!   lifted there, the lift spread smoothly over 0.3 s before and after
//!   ([`lift_over_boxes`]). Interpolated joints took the seated hand through
//!   the table's edge in a quarter of the Sitting reaches.
//! - **No part of the body goes into a box** it does not start on: the end
//!   pose and every frame's keep each sphere and capsule of the model off the
//!   table, the panel and the chair ([`crate::ik::Clearance`]), since the
//!   planner starts from the observed states and its contacts throw a body
//!   that starts inside a box (a hand hanging into the table's edge as the
//!   actor walked up, the legs under it, a forearm in the panel: in every
//!   trial before). Where the model cannot reach a target clear, the reach
//!   goes through (the seated chest into the table for the far left corner,
//!   the female's legs under the table behind the panel; [`pose_reaching`]).
//!   A trial whose frames kept clear would leave a wrist far from where it
//!   should be is posed without clearance: all of Sitting, whose hands start
//!   in the lap under the table top's edge and were pushed out below it.
//!
//! Keypoints come from the model ([`crate::ik::markers`]) at 29.97 fps with
//! 1 cm Gaussian noise per axis, as a multi-camera rig reconstructs them,
//! after 0.3 s of standing still and before 0.2 s of holding at the target.
//!
//! [`planned`] records the planner's own reaches the same way: the positive
//! control.

pub mod planned;

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

use crate::dynamics::{Data, kinematics};
use crate::error::Error;
use crate::ik::{Clearance, IkOptions, Markers, Moving, solve_frame_moving};
use crate::model::Model;
use crate::recording::{Frame, Keypoint, PANOPTIC_FPS, Recording, joint};
use crate::scene::Scene;

/// Which hand reaches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hand {
    /// The left hand.
    Left,
    /// The right hand.
    Right,
    /// The hand on the target's side of the body.
    Auto,
}

/// Options of one synthetic reach.
#[derive(Clone, Copy, Debug)]
pub struct SynthOptions {
    /// Which hand.
    pub hand: Hand,
    /// Seed of the trial's variability and noise.
    pub seed: u64,
    /// Keypoint noise, standard deviation per axis, m.
    pub noise: f64,
}

impl Default for SynthOptions {
    fn default() -> Self {
        SynthOptions {
            hand: Hand::Auto,
            seed: 1,
            noise: 0.01,
        }
    }
}

/// A synthetic trial: the recording and the truth behind it.
#[derive(Clone, Debug)]
pub struct SynthTrial {
    /// The noisy keypoints.
    pub recording: Recording,
    /// Target id (1–18).
    pub target: usize,
    /// The hand that reached (never `Auto`).
    pub hand: Hand,
    /// True joint positions per frame.
    pub qpos: Vec<Vec<f64>>,
    /// True wrists (left, right) per frame, m.
    pub wrists: Vec<[DVec3; 2]>,
}

fn min_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

/// Inverse kinematics for a pose with `wrist` (0 left, 1 right) at `goal`,
/// the other wrist where it is, moving as little as possible from `from`:
/// the pose, how far the wrist misses (m), and whether it keeps
/// `clearance`. The pose kept clear from `from` comes first; where it
/// misses (the legs meet the table's edge before the body has walked
/// along it), one solved freely and then pushed clear; where that fails
/// too (a seated chest meets the table before the wrist reaches a far
/// target), the free pose, through the box.
fn pose_reaching(
    model: &Model,
    markers: &Markers,
    from: &[f64],
    wrist: usize,
    goal: DVec3,
    clearance: &Clearance,
) -> (Vec<f64>, f64, bool) {
    let mut d = Data::new(model);
    d.qpos.copy_from_slice(from);
    kinematics(model, &mut d);
    let other = markers.wrists(&d)[1 - wrist];
    let (jw, jo) = if wrist == 0 {
        (joint::L_WRIST, joint::R_WRIST)
    } else {
        (joint::R_WRIST, joint::L_WRIST)
    };
    let observed = [(jw, goal, 1.0), (jo, other, 0.05)];
    let options = IkOptions {
        max_iterations: 400,
        tolerance: 1e-10,
        smoothness: 2e-4,
    };
    let every = vec![true; model.nv()];
    let mut solve = |passes: &[Option<&Clearance>]| {
        let mut q = from.to_vec();
        for &keep in passes {
            let moving = Moving {
                joints: &every,
                clearance: keep,
            };
            solve_frame_moving(model, markers, &mut d, &mut q, &observed, &options, moving);
        }
        let miss = (markers.wrists(&d)[wrist] - goal).length();
        let clear = clearance.lacking(model, &d) <= CLEAR_ENOUGH;
        (q, miss, clear)
    };
    let kept = solve(&[Some(clearance)]);
    if kept.1 <= REACHED {
        return kept;
    }
    let pushed = solve(&[None, Some(clearance)]);
    if pushed.1 <= REACHED && pushed.2 {
        return pushed;
    }
    solve(&[None])
}

/// Where a wrist rests at a moment of the walk: the start pose translated
/// by the platform's slides in `q` (not turned), m.
fn carried_wrist(
    model: &Model,
    markers: &Markers,
    d: &mut Data,
    q: &[f64],
    q0: &[f64],
    walks: &[bool],
    wrist: usize,
) -> DVec3 {
    let carried: Vec<f64> = (0..q.len())
        .map(|j| if walks[j] { q[j] } else { q0[j] })
        .collect();
    d.qpos.copy_from_slice(&carried);
    kinematics(model, d);
    markers.wrists(d)[wrist]
}

/// The pose nearest `q` that puts the reaching wrist (`wrist`) at `reach`
/// and the idle one at `rest`, moving only the joints `body` marks (torso
/// and arms: the platform's walk and turn stay as interpolated) and keeping
/// its clearance. Leaves `d` at the returned pose.
fn place_wrists(
    model: &Model,
    markers: &Markers,
    d: &mut Data,
    mut q: Vec<f64>,
    wrist: usize,
    [reach, rest]: [DVec3; 2],
    body: Moving,
) -> Vec<f64> {
    let (jw, jo) = if wrist == 0 {
        (joint::L_WRIST, joint::R_WRIST)
    } else {
        (joint::R_WRIST, joint::L_WRIST)
    };
    let options = IkOptions {
        max_iterations: 100,
        tolerance: 1e-10,
        smoothness: 2e-4,
    };
    solve_frame_moving(
        model,
        markers,
        d,
        &mut q,
        &[(jw, reach, 1.0), (jo, rest, 1.0)],
        &options,
        body,
    );
    q
}

/// How close any part of the body comes to a box it does not start on, m
/// (touching, not overlapping): a pose through the table or the panel is
/// one the planner's physics cannot start from (its contacts throw the
/// body off).
const BODY_CLEARANCE: f64 = 0.0;
/// How far an end pose's wrist may miss the reach point, m.
const REACHED: f64 = 0.03;
/// How far a frame kept clear may leave the reaching wrist from where it
/// should be before the trial is posed without clearance, m: the hand
/// rising a few centimetres more over the table's edge is what clearance is
/// for; a hand pushed out under the table top is not.
const KEPT_CLEAR_REACHING: f64 = 0.08;
/// The same for the idle wrist, m.
const KEPT_CLEAR_IDLE: f64 = 0.04;
/// Overlap with a box still counted as clear, m.
const CLEAR_ENOUGH: f64 = 0.002;
/// How far the wrist passes over a box it would otherwise go through or
/// graze, m (the hand's thickness and a little air).
const BOX_CLEARANCE: f64 = 0.05;
/// How far beyond a box's edges the hand, not a point, still meets it, m.
const HAND_MARGIN: f64 = 0.03;
/// How long the hand takes to rise to a lift and to come down from it, s.
const LIFT_TIME: f64 = 0.3;

/// How far (m) the wrist on `path` (world, one point per frame `dt` s
/// apart) is lifted at each frame to pass at least [`BOX_CLEARANCE`] over
/// every box of the world (the table, the panel) whose footprint it enters:
/// per frame the height it lacks, spread smoothly over [`LIFT_TIME`] on
/// either side (the upper envelope of `(1 − (Δt/T)²)²` kernels), so the hand
/// rises before it reaches an edge and comes down after. Boxes the wrist
/// starts over (a chair's seat under the lap) are not obstacles. Boxes are
/// taken as upright (turned about z at most), as in the built-in scenes.
fn lift_over_boxes(model: &Model, d: &Data, start: DVec3, path: &[DVec3], dt: f64) -> Vec<f64> {
    let mut lacking = vec![0.0_f64; path.len()];
    for (g, geom) in model.geoms.iter().enumerate() {
        let crate::model::GeomShape::Box { half_size } = geom.shape else {
            continue;
        };
        if geom.body != 0 {
            continue;
        }
        let local = |p: DVec3| d.geom_xmat[g].transpose() * (p - d.geom_xpos[g]);
        let over = |l: DVec3| {
            l.x.abs() < half_size.x + HAND_MARGIN && l.y.abs() < half_size.y + HAND_MARGIN
        };
        if over(local(start)) {
            continue;
        }
        for (lack, p) in lacking.iter_mut().zip(path) {
            let l = local(*p);
            if over(l) {
                *lack = lack.max(half_size.z + BOX_CLEARANCE - l.z);
            }
        }
    }
    let reach = (LIFT_TIME / dt).ceil() as usize;
    (0..path.len())
        .map(|i| {
            let near = i.saturating_sub(reach)..(i + reach + 1).min(path.len());
            near.map(|j| {
                let x = (i.abs_diff(j) as f64 * dt / LIFT_TIME).min(1.0);
                lacking[j] * (1.0 - x * x).powi(2)
            })
            .fold(0.0, f64::max)
        })
        .collect()
}

/// Makes one reach of `scene`'s actor to target `target` (1–18).
pub fn synthesize(
    scene: &Scene,
    target: usize,
    options: &SynthOptions,
) -> Result<SynthTrial, Error> {
    let model = &scene.model;
    if !(1..=scene.targets.len()).contains(&target) {
        return Err(Error::Invalid(format!(
            "target {target} does not exist: targets are 1 to {}",
            scene.targets.len()
        )));
    }
    let markers = Markers::new(model)?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(
        options.seed ^ (target as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
    );
    let normal = |what: &str, sd: f64| {
        Normal::new(0.0, sd.max(1e-300)).map_err(|e| Error::Invalid(format!("{what} {sd} m: {e}")))
    };
    let q0 = model.qpos0();
    let mut d = Data::new(model);
    let torso = model
        .body_id("torso")
        .ok_or_else(|| Error::Model("the actor has no torso".into()))?;
    let goal_object = scene.targets[target - 1];
    let lateral = (goal_object - d.xpos[torso]).dot(d.xmat[torso].x_axis);
    let hand = match options.hand {
        Hand::Auto if lateral >= 0.0 => Hand::Right,
        Hand::Auto => Hand::Left,
        h => h,
    };
    let wrist = usize::from(hand == Hand::Right);
    let end_error = normal("the end point's scatter", 0.015)?;
    let goal = Scene::reach_point(goal_object)
        + DVec3::new(end_error.sample(&mut rng), end_error.sample(&mut rng), 0.0);
    kinematics(model, &mut d);
    let clearance = Clearance::from_start(model, &d, BODY_CLEARANCE);
    let (q1, miss, clear) = pose_reaching(model, &markers, &q0, wrist, goal, &clearance);
    if miss > REACHED {
        return Err(Error::Model(format!(
            "target {target} is out of reach for {} in {}: the {} wrist gets no closer than {:.0} cm",
            scene.actor,
            scene.environment,
            if wrist == 1 { "right" } else { "left" },
            miss * 100.0
        )));
    }
    let start_wrist = markers.wrists(&d)[wrist];
    let is_platform: Vec<bool> = model
        .joints
        .iter()
        .map(|j| j.name.starts_with("platform_"))
        .collect();
    let walks: Vec<bool> = model
        .joints
        .iter()
        .zip(&is_platform)
        .map(|(j, &p)| p && j.kind == crate::model::JointKind::Slide)
        .collect();
    let body: Vec<bool> = is_platform.iter().map(|p| !p).collect();
    let walk: f64 = (0..model.nv())
        .filter(|&j| walks[j])
        .map(|j| (q1[j] - q0[j]).powi(2))
        .sum::<f64>()
        .sqrt();
    let scale = rng.random_range(0.85..1.15);
    let reach = (goal - start_wrist).length();
    let walk_time = if walk > 0.02 {
        (0.6 + walk / 0.8) * scale
    } else {
        0.0
    };
    let arm_start = walk_time * 0.5;
    let arm_time = (0.8 + 0.7 * reach) * scale;
    let total = arm_start + arm_time;
    let (hold_start, hold_end) = (0.3, 0.2);
    let dt = 1.0 / PANOPTIC_FPS;
    let frames = ((hold_start + total + hold_end) / dt).ceil() as usize + 1;
    // Joint-space minimum jerk, the prior of each frame's pose: the platform
    // walks first, the arm starts halfway.
    let interpolate = |t: f64| -> Vec<f64> {
        (0..model.nv())
            .map(|j| {
                let (t0, span) = if is_platform[j] && walk_time > 0.0 {
                    (0.0, walk_time)
                } else {
                    (arm_start, arm_time)
                };
                q0[j] + (q1[j] - q0[j]) * min_jerk((t - t0) / span)
            })
            .collect()
    };
    // The reaching wrist where the interpolated joints put it, lifted where
    // it would pass through, or too close above, a box of the scene.
    let swept: Vec<DVec3> = (0..frames)
        .map(|i| {
            d.qpos
                .copy_from_slice(&interpolate(i as f64 * dt - hold_start));
            kinematics(model, &mut d);
            markers.wrists(&d)[wrist]
        })
        .collect();
    let lift = lift_over_boxes(model, &d, start_wrist, &swept, dt);
    let mut trial = SynthTrial {
        recording: Recording {
            source: format!(
                "synthetic {}/{} target {target} seed {}",
                scene.environment, scene.actor, options.seed
            )
            .into(),
            frames: Vec::with_capacity(frames),
        },
        target,
        hand,
        qpos: Vec::with_capacity(frames),
        wrists: Vec::with_capacity(frames),
    };
    // Every frame's pose, kept clear of the boxes where the end pose is; a
    // trial where that takes a wrist more than a few centimetres from where
    // it should be (the seated arms rising from under the table's edge,
    // pushed out below it) is posed again without clearance.
    let pose_frames = |keep: Option<&Clearance>, d: &mut Data| -> (Vec<Vec<f64>>, bool) {
        let mut kept = true;
        let poses = (0..frames)
            .map(|i| {
                let t = i as f64 * dt - hold_start;
                let reaching = swept[i] + DVec3::Z * lift[i];
                let rest =
                    carried_wrist(model, &markers, d, &interpolate(t), &q0, &walks, 1 - wrist);
                let q = place_wrists(
                    model,
                    &markers,
                    d,
                    interpolate(t),
                    wrist,
                    [reaching, rest],
                    Moving {
                        joints: &body,
                        clearance: keep,
                    },
                );
                let w = markers.wrists(d);
                kept &= (w[wrist] - reaching).length() <= KEPT_CLEAR_REACHING
                    && (w[1 - wrist] - rest).length() <= KEPT_CLEAR_IDLE;
                q
            })
            .collect();
        (poses, kept)
    };
    let poses = match pose_frames(clear.then_some(&clearance), &mut d) {
        (poses, true) => poses,
        _ => pose_frames(None, &mut d).0,
    };
    observe(model, &markers, poses, options.noise, &mut rng, &mut trial)?;
    Ok(trial)
}

/// Appends to `trial` what a camera rig would record of `poses` (joint
/// positions, one per frame, 1/[`PANOPTIC_FPS`] s apart): per frame the 19
/// keypoints from the model ([`Markers`]) with Gaussian noise of `noise` m
/// per axis and confidences between 0.85 and 1, drawn from `rng`, and the
/// true wrists and poses.
fn observe(
    model: &Model,
    markers: &Markers,
    poses: Vec<Vec<f64>>,
    noise: f64,
    rng: &mut rand::rngs::StdRng,
    trial: &mut SynthTrial,
) -> Result<(), Error> {
    let noise = Normal::new(0.0, noise.max(1e-300))
        .map_err(|e| Error::Invalid(format!("keypoint noise {noise} m: {e}")))?;
    let conf = rand_distr::Uniform::new(0.85, 1.0)
        .map_err(|e| Error::Invalid(format!("keypoint confidences, 0.85 to 1: {e}")))?;
    let mut d = Data::new(model);
    let dt = 1.0 / PANOPTIC_FPS;
    let first = trial.recording.frames.len();
    for (i, q) in poses.into_iter().enumerate() {
        let i = first + i;
        let time = i as f64 * dt;
        d.qpos.copy_from_slice(&q);
        kinematics(model, &mut d);
        let kp = markers.keypoints(&d);
        let mut joints = [None; 19];
        for (slot, p) in joints.iter_mut().zip(kp) {
            *slot = p.map(|p| Keypoint {
                position: p + DVec3::new(noise.sample(rng), noise.sample(rng), noise.sample(rng)),
                confidence: conf.sample(rng),
            });
        }
        trial.recording.frames.push(Frame {
            index: i as u64,
            time,
            joints,
        });
        trial.wrists.push(markers.wrists(&d));
        trial.qpos.push(q);
    }
    Ok(())
}

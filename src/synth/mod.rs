//! The synthetic actor: human-like reaches made *independently of the
//! planner*, so that inference can be tested on motion the planner did not
//! produce.
//!
//! A reach is planned in joint space: the end pose puts the chosen wrist at
//! the target's reach point, 5 cm above its centre ([`Scene::reach_point`]),
//! plus a 1.5 cm random end-point error, by inverse kinematics from the start pose, moving as little as it must (so the
//! platform walks only when the arm cannot reach, as for the left targets when
//! sitting). Every joint follows a minimum-jerk profile
//! `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`; the platform's joints walk first (about
//! 0.8 m/s) and the arm starts halfway through the walk. When a panel stands
//! between the wrist and the target, a smooth bump `16τ²(1−τ)²` through a
//! via pose (wrist 12 cm above the panel's top, over the panel) lifts the
//! hand over it. Durations vary by ±15 % from trial to trial. Keypoints come
//! from the model ([`crate::ik::markers`]) at 29.97 fps with 1 cm Gaussian
//! noise per axis, as a multi-camera rig reconstructs them, after 0.3 s of
//! standing still and before 0.2 s of holding at the target.

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

use crate::dynamics::{Data, kinematics};
use crate::error::Error;
use crate::ik::{IkOptions, Markers, solve_frame};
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

fn bump(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    16.0 * t * t * (1.0 - t) * (1.0 - t)
}

/// Inverse kinematics for a pose with `wrist` (0 left, 1 right) at `goal`,
/// the other wrist where it is, moving as little as possible from `from`.
fn pose_reaching(
    model: &Model,
    markers: &Markers,
    from: &[f64],
    wrist: usize,
    goal: DVec3,
) -> (Vec<f64>, f64) {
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
    let mut q = from.to_vec();
    let options = IkOptions {
        max_iterations: 400,
        tolerance: 1e-10,
        smoothness: 2e-4,
    };
    solve_frame(model, markers, &mut d, &mut q, &observed, &options);
    let reached = markers.wrists(&d)[wrist];
    (q, (reached - goal).length())
}

/// Makes one reach of `scene`'s actor to target `target` (1–18).
pub fn synthesize(
    scene: &Scene,
    target: usize,
    options: &SynthOptions,
) -> Result<SynthTrial, Error> {
    let model = &scene.model;
    if !(1..=scene.targets.len()).contains(&target) {
        return Err(Error::Usage(format!(
            "target {target} does not exist: targets are 1 to {}",
            scene.targets.len()
        )));
    }
    let markers = Markers::new(model)?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(
        options.seed ^ (target as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
    );
    let normal =
        |sd: f64| Normal::new(0.0, sd.max(1e-300)).map_err(|e| Error::Usage(format!("noise: {e}")));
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
    let end_error = normal(0.015)?;
    let goal = Scene::reach_point(goal_object)
        + DVec3::new(end_error.sample(&mut rng), end_error.sample(&mut rng), 0.0);
    let (q1, miss) = pose_reaching(model, &markers, &q0, wrist, goal);
    if miss > 0.03 {
        return Err(Error::Model(format!(
            "target {target} is out of reach for {} in {}: the {} wrist gets no closer than {:.0} cm",
            scene.actor,
            scene.environment,
            if wrist == 1 { "right" } else { "left" },
            miss * 100.0
        )));
    }
    // Over the panel, if one stands between the wrist and the target.
    let start_wrist = markers.wrists(&d)[wrist];
    let via = model
        .geoms
        .iter()
        .position(|g| g.name == "panel")
        .and_then(|p| {
            let (c, g) = (d.geom_xpos[p], &model.geoms[p]);
            let crate::model::GeomShape::Box { half_size } = g.shape else {
                return None;
            };
            let crosses = (start_wrist.y - c.y) * (goal.y - c.y) < 0.0;
            crosses.then(|| {
                let mid = (start_wrist + goal) / 2.0;
                DVec3::new(mid.x, c.y, c.z + half_size.z + 0.12)
            })
        });
    let qv = via.map(|v| pose_reaching(model, &markers, &q0, wrist, v).0);

    let walk: f64 = model
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| {
            j.name.starts_with("platform_") && j.kind == crate::model::JointKind::Slide
        })
        .map(|(i, _)| (q1[i] - q0[i]).powi(2))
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
    let is_platform: Vec<bool> = model
        .joints
        .iter()
        .map(|j| j.name.starts_with("platform_"))
        .collect();
    let dt = 1.0 / PANOPTIC_FPS;
    let frames = ((hold_start + total + hold_end) / dt).ceil() as usize + 1;
    let noise = normal(options.noise)?;
    let conf = rand_distr::Uniform::new(0.85, 1.0).map_err(|e| Error::Usage(format!("{e}")))?;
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
    for i in 0..frames {
        let time = i as f64 * dt;
        let t = time - hold_start;
        let q: Vec<f64> = (0..model.nv())
            .map(|j| {
                let (t0, span) = if is_platform[j] && walk_time > 0.0 {
                    (0.0, walk_time)
                } else {
                    (arm_start, arm_time)
                };
                let tau = (t - t0) / span;
                let mut x = q0[j] + (q1[j] - q0[j]) * min_jerk(tau);
                if let Some(qv) = &qv {
                    // The via pose less the straight line at mid-reach, bumped in.
                    let mid = q0[j] + (q1[j] - q0[j]) * min_jerk(0.5);
                    x += (qv[j] - mid) * bump(tau);
                }
                x
            })
            .collect();
        d.qpos.copy_from_slice(&q);
        kinematics(model, &mut d);
        let kp = markers.keypoints(&d);
        let mut joints = [None; 19];
        for (slot, p) in joints.iter_mut().zip(kp) {
            *slot = p.map(|p| Keypoint {
                position: p + DVec3::new(
                    noise.sample(&mut rng),
                    noise.sample(&mut rng),
                    noise.sample(&mut rng),
                ),
                confidence: conf.sample(&mut rng),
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
    Ok(trial)
}

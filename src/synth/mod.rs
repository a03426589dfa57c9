//! The synthetic actor: human-like reaches made *independently of the
//! planner*, so that inference can be tested on motion the planner did not
//! produce.
//!
//! The end pose puts the chosen wrist at the target's reach point, 5 cm
//! above its centre ([`Scene::reach_point`]), plus a random end-point error
//! ([`EndScatter`]), by inverse kinematics from the start pose, moving as
//! little as it must (so the platform walks only when the arm cannot reach,
//! as for the left targets when sitting). The platform's joints walk there on
//! a minimum-jerk profile `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵` (about 0.8 m/s) and the
//! arm starts halfway through the walk. The reaching wrist goes on a straight
//! line relative to the walk, on the same profile, as people's hands do
//! (Morasso 1981; Flash & Hogan 1985); the other joints' minimum-jerk
//! interpolation is only the prior of each frame's pose. Durations vary by
//! ±15 % from trial to trial.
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
//!   trial before). The idle hand is lifted over what the walk carries it
//!   over (the seated hands hang beside the chair's seat, below its top).
//!   Kept clear, each frame starts from the last and places the wrists before
//!   the body is pushed clear ([`place_wrists`]). Where the model cannot
//!   reach a target clear by a straight walk ([`pose_reaching`]), it walks
//!   round the box the target lies on and reaches from another side of it
//!   ([`walk`]: seated, the chest met the table's near edge before the wrist
//!   reached the far left corner); where that fails too, the reach goes
//!   through. A trial whose frames kept clear would leave a wrist far from
//!   where it should be is posed without clearance, and a trial with a
//!   frame that still overlaps a box is made to the next end point that
//!   keeps clear ([`FRAMES_CLEAR`]).
//!
//! Keypoints come from the model ([`crate::ik::markers`]) at 29.97 fps with
//! 1 cm Gaussian noise per axis, as a multi-camera rig reconstructs them,
//! after 0.3 s of standing still and before 0.2 s of holding at the target.
//!
//! [`planned`] records the planner's own reaches the same way: the positive
//! control.

pub mod planned;
mod walk;

use glam::{DVec2, DVec3};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

use crate::dynamics::{Data, kinematics};
use crate::error::Error;
use crate::ik::{Clearance, IkOptions, Markers, Moving, solve_frame_moving};
use crate::model::{JointKind, Model};
use crate::planner::tempo::{min_jerk, min_jerk_phase, reach_duration};
use crate::recording::{Frame, Keypoint, PANOPTIC_FPS, Recording, joint};
use crate::scene::Scene;
use walk::{EndPose, Platform};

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

/// Largest keypoint noise, m per axis (a marker 20 cm off is no longer on the body).
pub const MAX_KEYPOINT_NOISE: f64 = 0.2;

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
    /// Where the reaching wrist was sent (world, m): the target's reach
    /// point plus the actor's end-point scatter (the planner's: the reach
    /// point).
    pub goal: DVec3,
    /// True joint positions per frame.
    pub qpos: Vec<Vec<f64>>,
    /// True wrists (left, right) per frame, m.
    pub wrists: Vec<[DVec3; 2]>,
    /// Where the walk went round a box to reach from another side of it:
    /// the path of the platform's turning point (world x, y, m, from start
    /// to end), which turns the body to face that side; none for a
    /// straight walk.
    pub round_walk: Option<Vec<DVec2>>,
}

/// The seed of target `target`'s trial in a stimulus set made with `seed`
/// (`bodygen synth --experiment exp1 --seed`).
pub fn trial_seed(seed: u64, target: usize) -> u64 {
    seed.wrapping_mul(1000).wrapping_add(target as u64)
}

/// How far people's reaches end from where they aim, in the table's plane:
/// a standard deviation that grows with the reach's length and is larger
/// along the reach than across it (Gordon, Ghilardi & Ghez 1994, "Accuracy
/// of planar reaching movements I", Exp Brain Res 99: extent and direction
/// errors independent, extent's larger and growing with distance; Jaric et
/// al. 1999, J Motor Behav 31: variable error grows with displacement), and
/// larger again for a target the actor cannot see past a box (an occluded
/// target is reached from memory and touch). The sizes are a modelling
/// choice, a few centimetres for a 40–60 cm reach to an object on a table
/// (where the wrist ends depends on the grasp as well as on aim), not a
/// fit to data.
#[derive(Clone, Copy, Debug)]
pub struct EndScatter {
    /// Along the reach: this much, m …
    pub base: f64,
    /// … plus this fraction of the reach's length, m/m …
    pub per_metre: f64,
    /// … up to this length, m (the arm's part of a reach that walks first).
    pub arm: f64,
    /// Across the reach, as a fraction of along.
    pub across: f64,
    /// Both, for a target hidden from the head by a box.
    pub occluded: f64,
}

impl EndScatter {
    /// The synthetic actor's: 1.5 cm + 5 % of the reach (at most 70 cm)
    /// along it, 60 % of that across, 1.5 × behind an opaque box (a 50 cm reach: 4 cm along,
    /// 2.4 cm across; no built-in target is hidden: Obstacle's panel is
    /// glass).
    pub const PEOPLE: EndScatter = EndScatter {
        base: 0.015,
        per_metre: 0.05,
        arm: 0.7,
        across: 0.6,
        occluded: 1.5,
    };

    /// The standard deviations (along, across), m, of a reach from `start`
    /// to `aim` by the body in `d` (kinematics computed).
    pub fn sd(&self, model: &Model, d: &Data, start: DVec3, aim: DVec3) -> (f64, f64) {
        let head = model
            .geoms
            .iter()
            .position(|g| g.name == "head")
            .map_or(start, |g| d.geom_xpos[g]);
        let hidden = occluded(model, d, head, aim);
        let reach = (aim - start).length().min(self.arm);
        let along = (self.base + self.per_metre * reach) * if hidden { self.occluded } else { 1.0 };
        (along, along * self.across)
    }
}

/// Whether the segment from `eye` to `point` passes through an opaque box of
/// the world other than one `point` is on (the table under a target).
fn occluded(model: &Model, d: &Data, eye: DVec3, point: DVec3) -> bool {
    model.geoms.iter().enumerate().any(|(g, geom)| {
        let crate::model::GeomShape::Box { half_size } = geom.shape else {
            return false;
        };
        // A see-through box (Obstacle's glass panel, alpha 0.3) hides nothing.
        if geom.body != 0 || geom.rgba[3] < 0.5 {
            return false;
        }
        let local = |p: DVec3| d.geom_xmat[g].transpose() * (p - d.geom_xpos[g]);
        let (a, b) = (local(eye), local(point));
        // The point on or just above the box's top (a target on the table).
        if b.x.abs() <= half_size.x && b.y.abs() <= half_size.y && b.z <= half_size.z + 0.1 {
            return false;
        }
        crate::scene::passage::segment_meets_box(a, b, half_size)
    })
}

/// Inverse kinematics for a pose with `wrist` (0 left, 1 right) at `goal`,
/// the other wrist where it is, moving as little as possible from `from`:
/// the pose, how far the wrist misses (m), and whether it keeps
/// `clearance`. The pose kept clear from `from` comes first; where it
/// misses (the legs meet the table's edge before the body has walked
/// along it), one solved freely and then pushed clear; where that fails
/// too (a seated chest meets the table before the wrist reaches a far
/// target), the free pose, through the box. Where that pose walks, the
/// walk is then laid on the line towards the goal, if the body reaches
/// the goal clear from there.
fn pose_reaching(
    model: &Model,
    markers: &Markers,
    from: &[f64],
    wrist: usize,
    goal: DVec3,
    clearance: &Clearance,
) -> Solved {
    let mut reacher = Reacher::new(model, markers, from, wrist, goal, clearance);
    let start = reacher.start;
    let every = vec![true; model.nv()];
    let walk = |name: &str| {
        model
            .joint_id(name)
            .filter(|&j| model.joints[j].kind == JointKind::Slide)
    };
    let slides = [walk("platform_x"), walk("platform_y")];
    // The least-moving pose, the walk free: kept clear from `from`, or
    // solved freely and pushed clear, or else through the box.
    let free = {
        let kept = reacher.solve(from, &every, &[Some(clearance)]);
        if kept.1 <= REACHED {
            kept
        } else {
            let pushed = reacher.solve(from, &every, &[None, Some(clearance)]);
            if pushed.1 <= REACHED && pushed.2 {
                pushed
            } else {
                reacher.solve(from, &every, &[None])
            }
        }
    };
    let [Some(px), Some(py)] = slides else {
        return free;
    };
    // People step towards what they reach for, but the least-moving pose
    // steps where it is cheapest in joint space: up to 80° off the line to
    // the target (15 cm to the right for the standing left hand's reach to a
    // target ahead of it), and the wrist set off along the step. So the walk
    // keeps the free pose's length but is laid on the line from the wrist's
    // start towards the goal; where the body does not reach the goal clear
    // from there, the nearest length that does, in STEP_SCAN increments;
    // where none does (seated, the line runs into the table), the free pose.
    let axes = [model.joints[px].axis, model.joints[py].axis];
    let walk_of = |q: &[f64]| axes[0] * (q[px] - from[px]) + axes[1] * (q[py] - from[py]);
    let length = walk_of(&free.0).length();
    if length < WALKS {
        return free;
    }
    // The walk there keeps clear as well, the body still in its start
    // posture (the walk leads, the arm starts halfway): seated, a step
    // along the line slid the legs under the table on the way.
    let mut walking = Data::new(model);
    let mut walk_clear = |to: &[f64]| {
        (1..=WALK_CHECKS).all(|k| {
            let f = k as f64 / WALK_CHECKS as f64;
            walking.qpos.copy_from_slice(from);
            for j in [px, py] {
                walking.qpos[j] += f * (to[j] - from[j]);
            }
            kinematics(model, &mut walking);
            clearance.lacking(model, &walking) <= CLEAR_ENOUGH
        })
    };
    let toward = (goal - start).with_z(0.0).normalize_or_zero();
    let fixed: Vec<bool> = (0..model.nv()).map(|j| j != px && j != py).collect();
    let scans = (STEP_LONGEST / STEP_SCAN).ceil() as i64;
    let mut lengths: Vec<f64> = (-scans..=scans)
        .map(|k| length + k as f64 * STEP_SCAN)
        .filter(|l| (0.0..=STEP_LONGEST.max(length)).contains(l))
        .collect();
    lengths.sort_by(|a, b| (a - length).abs().total_cmp(&(b - length).abs()));
    for l in lengths {
        let step = toward * l;
        let mut stepped_from = from.to_vec();
        stepped_from[px] += step.dot(axes[0]);
        stepped_from[py] += step.dot(axes[1]);
        let stepped = reacher.solve(&stepped_from, &fixed, &[Some(clearance)]);
        if stepped.1 <= free.1.max(STEPPED_CLOSE) && stepped.2 && walk_clear(&stepped_from) {
            return stepped;
        }
    }
    free
}

/// A pose solved for a reach: the joint positions, how far the wrist misses
/// its goal (m), and whether the pose keeps the body's clearance.
type Solved = (Vec<f64>, f64, bool);

/// Inverse kinematics for a pose with one wrist at a goal and the other
/// where it starts, keeping a body's clearance.
struct Reacher<'a> {
    model: &'a Model,
    markers: &'a Markers,
    clearance: &'a Clearance,
    /// The reaching wrist: 0 left, 1 right.
    wrist: usize,
    /// Where it goes (world, m).
    goal: DVec3,
    /// Where it starts (world, m).
    start: DVec3,
    observed: [(usize, DVec3, f64); 2],
    options: IkOptions,
    d: Data,
}

impl<'a> Reacher<'a> {
    /// `wrist` (0 left, 1 right) to `goal` from the pose `from`, keeping
    /// `clearance`.
    fn new(
        model: &'a Model,
        markers: &'a Markers,
        from: &[f64],
        wrist: usize,
        goal: DVec3,
        clearance: &'a Clearance,
    ) -> Reacher<'a> {
        let mut d = Data::new(model);
        d.qpos.copy_from_slice(from);
        kinematics(model, &mut d);
        let [left, right] = markers.wrists(&d);
        let (start, other) = if wrist == 0 {
            (left, right)
        } else {
            (right, left)
        };
        let (jw, jo) = if wrist == 0 {
            (joint::L_WRIST, joint::R_WRIST)
        } else {
            (joint::R_WRIST, joint::L_WRIST)
        };
        Reacher {
            model,
            markers,
            clearance,
            wrist,
            goal,
            start,
            observed: [(jw, goal, 1.0), (jo, other, 0.05)],
            options: IkOptions {
                max_iterations: 400,
                tolerance: 1e-10,
                smoothness: 2e-4,
            },
            d,
        }
    }

    /// The pose solved from `start`, moving the joints `joints` marks and
    /// keeping the clearances `passes` gives, in turn: the pose, how far the
    /// wrist misses its goal (m), and whether the pose keeps the body's
    /// clearance.
    fn solve(&mut self, start: &[f64], joints: &[bool], passes: &[Option<&Clearance>]) -> Solved {
        let (model, markers) = (self.model, self.markers);
        let mut q = start.to_vec();
        for &keep in passes {
            let moving = Moving {
                joints,
                clearance: keep,
            };
            solve_frame_moving(
                model,
                markers,
                &mut self.d,
                &mut q,
                &self.observed,
                &self.options,
                moving,
            );
        }
        let miss = (markers.wrists(&self.d)[self.wrist] - self.goal).length();
        let clear = self.clearance.lacking(model, &self.d) <= CLEAR_ENOUGH;
        (q, miss, clear)
    }
}

/// Where the wrists rest at a moment of the walk: the start pose translated
/// by the platform's slides in `q` (not turned), m.
fn carried_wrists(
    model: &Model,
    markers: &Markers,
    d: &mut Data,
    q: &[f64],
    q0: &[f64],
    walks: &[bool],
) -> [DVec3; 2] {
    let carried: Vec<f64> = (0..q.len())
        .map(|j| if walks[j] { q[j] } else { q0[j] })
        .collect();
    d.qpos.copy_from_slice(&carried);
    kinematics(model, d);
    markers.wrists(d)
}

/// The pose nearest `q` that puts the reaching wrist (`wrist`) at `reach`
/// and the idle one at `rest`, moving only the joints `body` marks (torso
/// and arms: the platform's walk and turn stay as interpolated) and keeping
/// its clearance. Kept clear, the wrists are placed first and the body
/// pushed clear after: from a pose whose hand is still in a box, the
/// clearance's pull alone turns the forearm to lift the hand's sphere off
/// the wrist, or pushes the hand out under a table's edge, rather than move
/// the wrist to where it goes over. Leaves `d` at the returned pose.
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
    let observed = [(jw, reach, 1.0), (jo, rest, 1.0)];
    if body.clearance.is_some() {
        let free = Moving {
            clearance: None,
            ..body
        };
        solve_frame_moving(model, markers, d, &mut q, &observed, &options, free);
    }
    solve_frame_moving(model, markers, d, &mut q, &observed, &options, body);
    q
}

/// How close any part of the body comes to a box it does not start on, m
/// (touching, not overlapping): a pose through the table or the panel is
/// one the planner's physics cannot start from (its contacts throw the
/// body off).
const BODY_CLEARANCE: f64 = 0.0;
/// How far an end pose's wrist may miss the reach point, m.
const REACHED: f64 = 0.03;
/// How close a pose stepped towards the goal may leave the wrist, m, where
/// the free pose came closer: about the keypoints' noise (the solve's
/// smoothness and the idle wrist's hold leave about a centimetre even where
/// the arm reaches).
const STEPPED_CLOSE: f64 = 0.015;
/// The step towards the goal is sought in increments of this, m.
const STEP_SCAN: f64 = 0.04;
/// The longest step towards the goal sought, m.
const STEP_LONGEST: f64 = 1.2;
/// A walk shorter than this is standing still, m.
const WALKS: f64 = 0.02;
/// Points along a step towards the goal at which the body is checked clear.
const WALK_CHECKS: usize = 4;
/// How many end points are drawn before the aim itself is taken.
const END_DRAWS: usize = 8;
/// How far a frame kept clear may leave the reaching wrist from where it
/// should be before the trial is posed without clearance, m: the hand
/// rising a few centimetres more over the table's edge is what clearance is
/// for; a hand pushed out under the table top is not.
const KEPT_CLEAR_REACHING: f64 = 0.08;
/// The same for the idle wrist, m.
const KEPT_CLEAR_IDLE: f64 = 0.06;
/// How far a frame's body may overlap a box before the reach is made to
/// another end point, m: each frame's clearance is a penalty of its solve,
/// not a constraint, and keeps within a millimetre where the pose can.
const FRAMES_CLEAR: f64 = 0.005;
/// Overlap with a box still counted as clear, m.
const CLEAR_ENOUGH: f64 = 0.002;
/// How far the wrist passes over a box it would otherwise go through or
/// graze, m (the hand's thickness and a little air).
const BOX_CLEARANCE: f64 = 0.05;
/// How far beyond a box's edges the hand, not a point, still meets it, m.
const HAND_MARGIN: f64 = 0.03;
/// How long the hand takes to rise to a lift and to come down from it, s.
const LIFT_TIME: f64 = 0.3;
/// How far the idle hand's lowest point passes over a box it is carried
/// over, m.
const IDLE_AIR: f64 = 0.01;

/// How a hand passes over the boxes below it: how far beyond a box's edges
/// its wrist still meets the box, and how high over the box's top the wrist
/// goes, m.
#[derive(Clone, Copy, Debug)]
struct Passing {
    margin: f64,
    above: f64,
}

impl Passing {
    /// The reaching hand: it points ahead, palm down, a hand's thickness and
    /// a little air over the table.
    const REACHING: Passing = Passing {
        margin: HAND_MARGIN,
        above: BOX_CLEARANCE,
    };

    /// The idle hand as it hangs in the start pose in `d` (kinematics
    /// computed): its wrist over a box only where it is over the box's top,
    /// its lowest point [`IDLE_AIR`] above it (the seated hands hang beside
    /// the chair's seat, lower than its top, and the walk carries them over
    /// it).
    fn hanging(model: &Model, markers: &Markers, d: &Data, wrist: usize) -> Passing {
        let body = markers.wrist_bodies(model)[wrist];
        let height = markers.wrists(d)[wrist].z;
        let lowest = model
            .geoms
            .iter()
            .enumerate()
            .filter(|(_, g)| g.body == body)
            .map(|(i, g)| d.geom_xpos[i].z - g.shape.vertical_half_extent(&d.geom_xmat[i]))
            .fold(height, f64::min);
        Passing {
            margin: 0.0,
            above: height - lowest + IDLE_AIR,
        }
    }
}

/// How far (m) the wrist on `path` (world, one point per frame `dt` s
/// apart) is lifted at each frame to pass `hand.above` over every box of the
/// world (the table, the panel, a seat) whose footprint, widened by
/// `hand.margin`, it enters:
/// per frame the height it lacks, spread smoothly over [`LIFT_TIME`] on
/// either side (the upper envelope of `(1 − (Δt/T)²)²` kernels), so the hand
/// rises before it reaches an edge and comes down after. Boxes the wrist
/// starts over (a chair's seat under the lap) are not obstacles. Boxes are
/// taken as upright (turned about z at most), as in the built-in scenes.
fn lift_over_boxes(
    model: &Model,
    d: &Data,
    start: DVec3,
    path: &[DVec3],
    dt: f64,
    hand: Passing,
) -> Vec<f64> {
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
            l.x.abs() < half_size.x + hand.margin && l.y.abs() < half_size.y + hand.margin
        };
        if over(local(start)) {
            continue;
        }
        for (lack, p) in lacking.iter_mut().zip(path) {
            let l = local(*p);
            if over(l) {
                *lack = lack.max(half_size.z + hand.above - l.z);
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

/// The hand that reaches for target `target` (1–18) of `scene` where the
/// trial does not say ([`Hand::Auto`]): the one on the target's side of the
/// torso's frame in the actor's start pose. The planner's reaches of the
/// positive control ([`planned`]) use it too, so both stimulus sets reach
/// for a target with the same hand.
pub fn side_hand(scene: &Scene, target: usize) -> Result<Hand, Error> {
    let model = &scene.model;
    let goal_object = scene.targets.get(target.wrapping_sub(1)).ok_or_else(|| {
        Error::Invalid(format!(
            "target {target} does not exist: targets are 1 to {}",
            scene.targets.len()
        ))
    })?;
    let torso = model
        .body_id("torso")
        .ok_or_else(|| Error::Model("the actor has no torso".into()))?;
    let mut d = Data::new(model);
    kinematics(model, &mut d);
    let lateral = (*goal_object - d.xpos[torso]).dot(d.xmat[torso].x_axis);
    Ok(if lateral >= 0.0 {
        Hand::Right
    } else {
        Hand::Left
    })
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
    if !(0.0..=MAX_KEYPOINT_NOISE).contains(&options.noise) {
        return Err(Error::Invalid(format!(
            "keypoint noise {} m: needs 0 to {MAX_KEYPOINT_NOISE} m per axis",
            crate::error::readable(options.noise)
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
    let goal_object = scene.targets[target - 1];
    let hand = match options.hand {
        Hand::Auto => side_hand(scene, target)?,
        h => h,
    };
    let wrist = usize::from(hand == Hand::Right);
    kinematics(model, &mut d);
    let start_wrist = markers.wrists(&d)[wrist];
    let aim = Scene::reach_point(goal_object);
    let (along, across) = EndScatter::PEOPLE.sd(model, &d, start_wrist, aim);
    let forward = (aim - start_wrist).with_z(0.0).normalize_or(DVec3::X);
    let sideways = DVec3::Z.cross(forward);
    let (along, across) = (
        normal("the end point's scatter along the reach", along)?,
        normal("the end point's scatter across the reach", across)?,
    );
    let clearance = Clearance::from_start(model, &d, BODY_CLEARANCE);
    // A person's reach ends where their body can be. Of the end points
    // drawn (and after a few draws the aim itself), the reach goes to the
    // first the body reaches clear by a straight walk (not past the table's
    // far edge, behind the panel), else by a walk round the box the goal
    // lies on; and of those, to the first whose every frame keeps clear.
    let mut draws = (0..END_DRAWS)
        .map(|_| aim + forward * along.sample(&mut rng) + sideways * across.sample(&mut rng))
        .collect::<Vec<_>>();
    draws.push(aim);
    let mut ends = draws.iter().map(|&goal| {
        let straight = pose_reaching(model, &markers, &q0, wrist, goal, &clearance);
        (goal, EndPose::straight(straight))
    });
    let scale = rng.random_range(0.85..1.15);
    let reach = Reach {
        model,
        markers: &markers,
        clearance: &clearance,
        wrist,
        start: start_wrist,
        scale,
    };
    let reached = |e: &(DVec3, EndPose)| e.1.miss <= REACHED && e.1.clear;
    let first = ends.next().expect("at least one draw");
    let rounds = draws.iter().filter_map(|&goal| {
        let mut reacher = Reacher::new(model, &markers, &q0, wrist, goal, &clearance);
        walk::round_the_box(&mut reacher, &q0).map(|end| (goal, end))
    });
    let candidates = std::iter::once(first.clone())
        .filter(reached)
        .chain(ends.filter(reached))
        .chain(rounds);
    let mut earliest = None;
    let mut chosen = None;
    for (goal, end) in candidates {
        let posed = reach.pose(goal, end);
        if posed.clear {
            chosen = Some(posed);
            break;
        }
        earliest.get_or_insert(posed);
    }
    let posed = match chosen.or(earliest) {
        Some(posed) => posed,
        None => {
            let miss = first.1.miss;
            if miss > REACHED {
                return Err(Error::Model(format!(
                    "target {target} is out of reach for {} in {}: the {} wrist gets no closer than {:.0} cm",
                    scene.actor,
                    scene.environment,
                    if wrist == 1 { "right" } else { "left" },
                    miss * 100.0
                )));
            }
            reach.pose(first.0, first.1)
        }
    };
    let Posed {
        goal, round, poses, ..
    } = posed;
    let frames = poses.len();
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
        goal,
        qpos: Vec::with_capacity(frames),
        wrists: Vec::with_capacity(frames),
        round_walk: round,
    };
    observe(model, &markers, poses, options.noise, &mut rng, &mut trial)?;
    Ok(trial)
}

/// What a reach is made with, beside its end: the actor, its clearance,
/// the reaching wrist (0 left, 1 right) and where it starts (world, m), and
/// the trial's pace (its durations' factor).
#[derive(Clone, Copy)]
struct Reach<'a> {
    model: &'a Model,
    markers: &'a Markers,
    clearance: &'a Clearance,
    wrist: usize,
    start: DVec3,
    scale: f64,
}

/// A reach's frames: where the wrist was sent, the walk round a box (if it
/// went round), the joint positions per frame, and whether every frame
/// keeps the body off the boxes (within [`FRAMES_CLEAR`]).
struct Posed {
    goal: DVec3,
    round: Option<Vec<DVec2>>,
    poses: Vec<Vec<f64>>,
    clear: bool,
}

impl Reach<'_> {
    /// The frames of the reach to `goal` by the end pose `end` (the walk
    /// there, then the arm).
    fn pose(&self, goal: DVec3, end: EndPose) -> Posed {
        let Reach {
            model,
            markers,
            clearance,
            wrist,
            start: start_wrist,
            scale,
        } = *self;
        let q0 = model.qpos0();
        let mut d = Data::new(model);
        let EndPose {
            q: q1,
            clear,
            walk: round,
            ..
        } = end;
        let is_platform: Vec<bool> = model
            .joints
            .iter()
            .map(|j| j.name.starts_with("platform_"))
            .collect();
        // What carries the hands: the platform's slides, and its turn on a walk
        // round a box, which turns the body to face another side of it.
        let walks: Vec<bool> = model
            .joints
            .iter()
            .zip(&is_platform)
            .map(|(j, &p)| p && (j.kind == JointKind::Slide || round.is_some()))
            .collect();
        let body: Vec<bool> = is_platform.iter().map(|p| !p).collect();
        let walk: f64 = match &round {
            Some(path) => walk::length(path),
            None => (0..model.nv())
                .filter(|&j| walks[j])
                .map(|j| (q1[j] - q0[j]).powi(2))
                .sum::<f64>()
                .sqrt(),
        };
        let reach = (goal - start_wrist).length();
        let walk_time = if walk > WALKS {
            (0.6 + walk / 0.8) * scale
        } else {
            0.0
        };
        // The arm starts halfway through the walk's last leg: round a box, once
        // the body has turned the last corner.
        let arm_start = match &round {
            Some(path) => {
                let last = walk::length(&path[path.len() - 2..]);
                let turned = walk_time * min_jerk_phase(1.0 - last / walk);
                (turned + walk_time) * 0.5
            }
            None => walk_time * 0.5,
        };
        let arm_time = reach_duration(reach) * scale;
        let total = arm_start + arm_time;
        let (hold_start, hold_end) = (0.3, 0.2);
        let dt = 1.0 / PANOPTIC_FPS;
        let frames = ((hold_start + total + hold_end) / dt).ceil() as usize + 1;
        // Joint-space minimum jerk, the prior of each frame's pose: the platform
        // walks first (round a box, along the walk's path), the arm starts
        // halfway through its last leg.
        let platform = Platform::of(model);
        let interpolate = |t: f64| -> Vec<f64> {
            let walked = match (&round, &platform) {
                (Some(path), Some(platform)) if walk_time > 0.0 => {
                    Some(walk::at(platform, &q0, &q1, path, min_jerk(t / walk_time)))
                }
                _ => None,
            };
            (0..model.nv())
                .map(|j| {
                    if let Some(walked) = walked.as_ref().filter(|_| is_platform[j]) {
                        return walked[j];
                    }
                    let (t0, span) = if is_platform[j] && walk_time > 0.0 {
                        (0.0, walk_time)
                    } else {
                        (arm_start, arm_time)
                    };
                    q0[j] + (q1[j] - q0[j]) * min_jerk((t - t0) / span)
                })
                .collect()
        };
        // The reaching wrist goes straight, relative to the walk, from where the
        // walk carries its start to the end point, on the arm's minimum-jerk
        // profile, and is lifted where it would pass through, or too close
        // above, a box of the scene. People's hand paths are nearly straight
        // lines with a bell-shaped speed (Morasso 1981, Exp Brain Res 42;
        // Flash & Hogan 1985, J Neurosci 5: minimum jerk of the hand, not of
        // the joints); the wrist where joint-space interpolation puts it set
        // off up to 35° from the line to its target and curved back.
        let carried: Vec<[DVec3; 2]> = (0..frames)
            .map(|i| {
                let q = interpolate(i as f64 * dt - hold_start);
                carried_wrists(model, markers, &mut d, &q, &q0, &walks)
            })
            .collect();
        let walked_end = carried.last().expect("at least one frame")[wrist];
        let swept: Vec<DVec3> = carried
            .iter()
            .enumerate()
            .map(|(i, carried)| {
                let t = i as f64 * dt - hold_start;
                carried[wrist] + (goal - walked_end) * min_jerk((t - arm_start) / arm_time)
            })
            .collect();
        // Only the world's boxes are read from `d`: the pose it holds does not
        // matter to either lift.
        let lift = lift_over_boxes(model, &d, start_wrist, &swept, dt, Passing::REACHING);
        // The idle wrist where the walk carries it, lifted over what it would be
        // carried into.
        let carried: Vec<DVec3> = carried.iter().map(|w| w[1 - wrist]).collect();
        d.qpos.copy_from_slice(&q0);
        kinematics(model, &mut d);
        let hanging = Passing::hanging(model, markers, &d, 1 - wrist);
        let idle_lift = lift_over_boxes(model, &d, carried[0], &carried, dt, hanging);
        // Every frame's pose, kept clear of the boxes where the end pose is; a
        // trial where that takes a wrist more than a few centimetres from where
        // it should be is posed again without clearance. Kept clear, a frame's
        // torso and arms start from the last frame's, moved as the interpolation
        // moves them: clearance makes the solve one of many local answers, and
        // frames solved from the interpolation alone hopped between them (an arm
        // pushed out under the table's edge in one frame, over it in the next).
        // Also the most any frame's body overlaps a box, m.
        let pose_frames = |keep: Option<&Clearance>, d: &mut Data| -> (Vec<Vec<f64>>, bool, f64) {
            let mut kept = true;
            let mut deepest = 0.0_f64;
            let mut last: Option<Vec<f64>> = None;
            let poses = (0..frames)
                .map(|i| {
                    let t = i as f64 * dt - hold_start;
                    let reaching = swept[i] + DVec3::Z * lift[i];
                    let rest = carried[i] + DVec3::Z * idle_lift[i];
                    let mut prior = interpolate(t);
                    if let (Some(last), Some(_)) = (&last, keep) {
                        let before = interpolate(t - dt);
                        for j in (0..prior.len()).filter(|&j| body[j]) {
                            prior[j] = last[j] + prior[j] - before[j];
                        }
                    }
                    let q = place_wrists(
                        model,
                        markers,
                        d,
                        prior,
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
                    deepest = deepest.max(clearance.lacking(model, d));
                    last = Some(q.clone());
                    q
                })
                .collect();
            (poses, kept, deepest)
        };
        let (poses, deepest) = match pose_frames(clear.then_some(clearance), &mut d) {
            (poses, true, deepest) => (poses, deepest),
            _ => {
                let (poses, _, deepest) = pose_frames(None, &mut d);
                (poses, deepest)
            }
        };
        let clear = deepest <= FRAMES_CLEAR;
        Posed {
            goal,
            round,
            poses,
            clear,
        }
    }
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

//! Inverse kinematics: per frame, the actor model's joint coordinates that
//! best place its keypoints ([`markers`]) on the observed ones, by
//! Levenberg–Marquardt within the joint limits, warm-started from the
//! previous frame; velocities from smoothed differences.
//!
//! Data flow: [`crate::recording::Recording`] → **this module** → joint
//! trajectories (start states for the planner) and wrist paths (for the
//! heuristics and DTW).

pub mod local_fit;
pub mod markers;

use glam::DVec3;
use nalgebra::{DMatrix, DVector};

use self::local_fit::LocalFit;
use crate::dynamics::{Data, kinematics};
use crate::error::Error;
use crate::model::Model;
use crate::recording::Recording;
pub use markers::{FITTED, Markers};

/// Levenberg–Marquardt settings.
#[derive(Clone, Copy, Debug)]
pub struct IkOptions {
    /// Most iterations per frame.
    pub max_iterations: usize,
    /// Stop when the step is shorter than this (rad or m).
    pub tolerance: f64,
    /// Regularisation toward the previous frame's solution, per unit of q², m² — keeps
    /// joints that the keypoints do not see (e.g. shoulder rotation of a straight arm) still.
    /// The default, 3·10⁻³, weighs a 0.1 rad step like 5 mm of one keypoint's
    /// error. With 10⁻⁶ a straight arm's rotation followed the keypoint noise
    /// (velocity errors up to 20 rad/s: the planner then starts from a spinning
    /// arm); from 10⁻² the seated arms lag noise-free keypoints by over a
    /// centimetre (`kernels-tests/observations.rs` measures both).
    pub smoothness: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            max_iterations: 60,
            tolerance: 1e-9,
            smoothness: 3e-3,
        }
    }
}

/// The fitted trajectory.
#[derive(Clone, Debug)]
pub struct IkFit {
    /// Frame times, s.
    pub times: Vec<f64>,
    /// Joint positions per frame.
    pub qpos: Vec<Vec<f64>>,
    /// Joint velocities per frame (smoothed differences).
    pub qvel: Vec<Vec<f64>>,
    /// Reconstructed wrists (left, right) per frame, m.
    pub wrists: Vec<[DVec3; 2]>,
    /// RMS keypoint residual per frame, m (NaN for frames with nothing to fit).
    pub residual: Vec<f64>,
}

/// Clamps `q` into the joint ranges.
fn clamp_to_limits(model: &Model, q: &mut [f64]) {
    for (x, j) in q.iter_mut().zip(&model.joints) {
        if let Some((lo, hi)) = j.range {
            *x = x.clamp(lo, hi);
        }
    }
}

/// Stacked weighted residuals (model keypoint − observation) for the fitted keypoints.
fn residuals(
    markers: &Markers,
    d: &Data,
    observed: &[(usize, DVec3, f64)],
    out: &mut DVector<f64>,
) {
    let kp = markers.keypoints(d);
    for (r, &(j, o, w)) in observed.iter().enumerate() {
        let p = kp[j].unwrap_or(o);
        let e = (p - o) * w.sqrt();
        out[3 * r] = e.x;
        out[3 * r + 1] = e.y;
        out[3 * r + 2] = e.z;
    }
}

/// Keeping the actor's spheres and capsules off the world's boxes while
/// solving: what makes the synthetic actor's poses ones the planner's
/// physics can start from (tracking observations does without).
#[derive(Clone, Debug, PartialEq)]
pub struct Clearance {
    /// Per pair of [`Model::contact_pairs`]: the least separation allowed, m.
    least: Vec<f64>,
}

/// How much a millimetre of lacking clearance weighs against a millimetre
/// of keypoint error: a wrist gives up its goal by centimetres rather than
/// let a hand sink millimetres into the table.
const CLEARANCE_WEIGHT: f64 = 10.0;

impl Clearance {
    /// No pair closer than `margin` m, or than it is in the pose in `start`
    /// (kinematics computed): a seat under the pelvis, a hand resting on it.
    pub fn from_start(model: &Model, start: &Data, margin: f64) -> Clearance {
        let least = model
            .contact_pairs
            .iter()
            .map(|&(gp, gb)| {
                crate::dynamics::contact::separation(model, start, gp, gb, margin)
                    .map_or(margin, |s| s.min(margin))
            })
            .collect();
        Clearance { least }
    }

    /// The most clearance any pair lacks in the pose in `d` (kinematics
    /// computed), m; 0 when every pair keeps its least.
    pub fn lacking(&self, model: &Model, d: &Data) -> f64 {
        self.most_lacking(model, d, |_| true)
    }

    /// The most clearance any of the [`Model::contact_pairs`] marked in
    /// `pairs` lacks in the pose in `d` (kinematics computed), m.
    pub fn lacking_of(&self, model: &Model, d: &Data, pairs: &[bool]) -> f64 {
        self.most_lacking(model, d, |i| pairs[i])
    }

    /// The most clearance lacked by a pair `counted` takes (by pair index), m.
    fn most_lacking(&self, model: &Model, d: &Data, counted: impl Fn(usize) -> bool) -> f64 {
        let mut r = vec![0.0; self.least.len()];
        self.residuals(model, d, &mut r);
        r.iter()
            .enumerate()
            .filter(|&(i, _)| counted(i))
            .fold(0.0_f64, |a, (_, &b)| a.max(b))
            / CLEARANCE_WEIGHT
    }

    /// Weighted clearance lacking per pair, m, into `out` (kinematics computed).
    fn residuals(&self, model: &Model, d: &Data, out: &mut [f64]) {
        for ((r, &(gp, gb)), &least) in out.iter_mut().zip(&model.contact_pairs).zip(&self.least) {
            *r = crate::dynamics::contact::separation(model, d, gp, gb, least)
                .map_or(0.0, |s| CLEARANCE_WEIGHT * (least - s).max(0.0));
        }
    }
}

/// Solves one frame from `q` (updated in place); returns the RMS residual, m.
pub fn solve_frame(
    model: &Model,
    markers: &Markers,
    d: &mut Data,
    q: &mut [f64],
    observed: &[(usize, DVec3, f64)],
    options: &IkOptions,
) -> f64 {
    let every = vec![true; model.nv()];
    let moving = Moving {
        joints: &every,
        clearance: None,
    };
    solve_frame_moving(model, markers, d, q, observed, options, moving)
}

/// What a frame's solve may change: which joints move, and whether the body
/// keeps clear of the world's boxes while they do.
#[derive(Clone, Copy, Debug)]
pub struct Moving<'a> {
    /// One flag per joint: the joints the solve moves (the others keep
    /// their values in `q`).
    pub joints: &'a [bool],
    /// Given one, the actor is kept off the world's boxes.
    pub clearance: Option<&'a Clearance>,
}

/// [`solve_frame`] moving only the joints marked in `moving.joints`, and,
/// given a `moving.clearance`, keeping the actor off the world's boxes.
pub fn solve_frame_moving(
    model: &Model,
    markers: &Markers,
    d: &mut Data,
    q: &mut [f64],
    observed: &[(usize, DVec3, f64)],
    options: &IkOptions,
    moving: Moving,
) -> f64 {
    let Moving {
        joints: moving,
        clearance,
    } = moving;
    let nv = model.nv();
    assert_eq!(moving.len(), nv, "one flag per joint");
    let fitted = 3 * observed.len();
    let m = fitted + clearance.map_or(0, |_| model.contact_pairs.len());
    let residuals = |d: &Data, out: &mut DVector<f64>| {
        residuals(markers, d, observed, out);
        if let Some(c) = clearance {
            c.residuals(model, d, &mut out.as_mut_slice()[fitted..]);
        }
    };
    let prior = q.to_vec();
    let mut r = DVector::zeros(m);
    let mut jac = DMatrix::zeros(m, nv);
    let mut probe = DVector::zeros(m);
    let cost = |d: &mut Data, q: &[f64], r: &mut DVector<f64>| {
        d.qpos.copy_from_slice(q);
        kinematics(model, d);
        residuals(d, r);
        let reg: f64 = q.iter().zip(&prior).map(|(a, b)| (a - b).powi(2)).sum();
        r.norm_squared() + options.smoothness * reg
    };
    let mut current = cost(d, q, &mut r);
    let mut mu = 1e-3;
    for _ in 0..options.max_iterations {
        // Forward-difference Jacobian.
        // A held joint's column stays zero, so its step is zero too.
        for j in (0..nv).filter(|&j| moving[j]) {
            let mut qj = q.to_vec();
            let h = 1e-7;
            qj[j] += h;
            d.qpos.copy_from_slice(&qj);
            kinematics(model, d);
            residuals(d, &mut probe);
            jac.set_column(j, &((&probe - &r) / h));
        }
        let jtj = jac.transpose() * &jac;
        let reg = DVector::from_iterator(nv, q.iter().zip(&prior).map(|(a, b)| a - b));
        let g = jac.transpose() * &r + reg * options.smoothness;
        let mut improved = false;
        let mut step_len = 0.0;
        for _ in 0..10 {
            let mut a = jtj.clone();
            for i in 0..nv {
                a[(i, i)] += mu * jtj[(i, i)].max(1e-9) + options.smoothness;
            }
            let Some(chol) = a.cholesky() else {
                mu *= 10.0;
                continue;
            };
            let delta = chol.solve(&(-&g));
            let mut trial: Vec<f64> = q.iter().zip(delta.iter()).map(|(x, s)| x + s).collect();
            clamp_to_limits(model, &mut trial);
            let mut rt = DVector::zeros(m);
            let c = cost(d, &trial, &mut rt);
            if c < current {
                step_len = trial
                    .iter()
                    .zip(q.iter())
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt();
                q.copy_from_slice(&trial);
                r = rt;
                current = c;
                mu = (mu / 3.0).max(1e-12);
                improved = true;
                break;
            }
            mu *= 4.0;
        }
        if !improved || step_len < options.tolerance {
            break;
        }
    }
    d.qpos.copy_from_slice(q);
    kinematics(model, d);
    residuals(d, &mut r);
    (r.rows(0, fitted).norm_squared() / observed.len().max(1) as f64).sqrt()
}

/// One frame's solution.
#[derive(Clone, Debug, PartialEq)]
pub struct IkFrame {
    /// Joint positions.
    pub qpos: Vec<f64>,
    /// Reconstructed wrists (left, right), m.
    pub wrists: [DVec3; 2],
    /// RMS keypoint residual, m (NaN when too little was seen to fit).
    pub residual: f64,
}

/// Frame-by-frame inverse kinematics, warm-started from the previous frame
/// (the first from the model's initial pose, with 5× the iterations): what
/// [`fit`] runs over a recording and `bodygen stream` runs as frames arrive.
pub struct IkTracker<'m> {
    model: &'m Model,
    markers: Markers,
    options: IkOptions,
    data: Data,
    q: Vec<f64>,
    frames: usize,
}

impl<'m> IkTracker<'m> {
    /// A tracker for `model`.
    pub fn new(model: &'m Model, options: &IkOptions) -> Result<IkTracker<'m>, Error> {
        Ok(IkTracker {
            model,
            markers: Markers::new(model)?,
            options: *options,
            data: Data::new(model),
            q: model.qpos0(),
            frames: 0,
        })
    }

    /// Solves the next frame's keypoints ([`crate::recording::JOINTS`] order).
    pub fn push(&mut self, joints: &[Option<crate::recording::Keypoint>; 19]) -> IkFrame {
        let observed: Vec<(usize, DVec3, f64)> = FITTED
            .iter()
            .filter_map(|&j| joints[j].map(|k| (j, k.position, k.confidence)))
            .collect();
        let residual = if observed.len() >= 3 {
            // A first frame gets more iterations: it starts from the model's pose.
            let opts = if self.frames == 0 {
                IkOptions {
                    max_iterations: self.options.max_iterations * 5,
                    ..self.options
                }
            } else {
                self.options
            };
            solve_frame(
                self.model,
                &self.markers,
                &mut self.data,
                &mut self.q,
                &observed,
                &opts,
            )
        } else {
            // Too little seen (a dropped frame): hold the previous pose.
            self.data.qpos.copy_from_slice(&self.q);
            kinematics(self.model, &mut self.data);
            f64::NAN
        };
        self.frames += 1;
        IkFrame {
            qpos: self.q.clone(),
            wrists: self.markers.wrists(&self.data),
            residual,
        }
    }
}

/// Fits every frame of `recording` (see [`IkTracker`]).
pub fn fit(model: &Model, recording: &Recording, options: &IkOptions) -> Result<IkFit, Error> {
    let mut tracker = IkTracker::new(model, options)?;
    let n = recording.frames.len();
    let mut out = IkFit {
        times: Vec::with_capacity(n),
        qpos: Vec::with_capacity(n),
        qvel: Vec::new(),
        wrists: Vec::with_capacity(n),
        residual: Vec::with_capacity(n),
    };
    for frame in &recording.frames {
        let solved = tracker.push(&frame.joints);
        out.times.push(frame.time);
        out.qpos.push(solved.qpos);
        out.wrists.push(solved.wrists);
        out.residual.push(solved.residual);
    }
    out.qvel = smoothed_velocities(&out.times, &out.qpos);
    Ok(out)
}

/// Velocities by the 5-point Savitzky–Golay first derivative (a least-squares
/// line through ±2 frames), one-sided at the ends.
pub fn smoothed_velocities(times: &[f64], q: &[Vec<f64>]) -> Vec<Vec<f64>> {
    (0..q.len())
        .map(|i| smoothed_velocity(times, q, i, q.len()))
        .collect()
}

/// The velocity of frame `i` of a recording of `n` frames (see
/// [`smoothed_velocities`]), from `times` and `q` of at least frames
/// `i − 2 ..= min(i + 2, n − 1)`: a stream can compute it two frames later.
pub fn smoothed_velocity(times: &[f64], q: &[Vec<f64>], i: usize, n: usize) -> Vec<f64> {
    let (lo, hi) = (i.saturating_sub(2), (i + 2).min(n - 1));
    LocalFit::line(times, lo, hi, i)
        .state_of(|k| q[k].as_slice())
        .1
}

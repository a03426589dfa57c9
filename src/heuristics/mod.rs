//! The three heuristic rivals of BodyGen (paper eq. 4–6): target
//! probabilities from the wrist's position (Distance), from a straight line
//! fitted to its recent path (LinH), or from a per-axis parabola in time
//! (ParamH), each extrapolated forward.
//!
//! Data flow: observed wrist paths (from IK or keypoints) → **this module** →
//! log-likelihoods per target → posteriors at the stopping points.
//!
//! # Two wrists
//! All three use the **active wrist**: the one that has gone farther from
//! where it was in the first frame, at the stopping point ([`active_wrist`]).
//! The other wrist, at rest, says nothing about the target.
//!
//! # Forward extrapolation
//! - LinH fits a 3-D line to the last `h1` points (least squares: the centroid
//!   and the principal direction, oriented along the motion) and measures the
//!   distance from each target to the **forward ray**, which starts at the
//!   fitted point of the newest sample and points the way the wrist moves
//!   (a target behind the hand is as far as it is from that start).
//! - ParamH fits `x(t) = a t² + b t + c` per axis to the last `h2` points
//!   (time in seconds from the newest sample) and measures the distance to the
//!   curve for `t ∈ [0, extrapolate]` ahead (default 1 s).
//! - Each is repeated for the α + 1 windows ending 0, 1, …, α samples before the
//!   stop; the log-likelihood of a target is `−β · Σ distances`.

use glam::DVec3;

use crate::error::Error;

/// How far ahead ParamH follows its parabola by default, s.
pub const DEFAULT_EXTRAPOLATION: f64 = 1.0;

/// A ray: origin and unit direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Start, m.
    pub origin: DVec3,
    /// Unit direction.
    pub direction: DVec3,
}

impl Ray {
    /// Distance from `p` to the ray (to its origin when `p` is behind it), m.
    pub fn distance(&self, p: DVec3) -> f64 {
        let t = (p - self.origin).dot(self.direction).max(0.0);
        (p - (self.origin + self.direction * t)).length()
    }
}

/// The least-squares line through `points` as a forward ray (see the module
/// docs); `None` if the points do not move (no direction).
pub fn fit_line(points: &[DVec3]) -> Option<Ray> {
    let n = points.len();
    if n < 2 {
        return None;
    }
    let centroid = points.iter().copied().sum::<DVec3>() / n as f64;
    let mut scatter = nalgebra::Matrix3::<f64>::zeros();
    for p in points {
        let d = nalgebra::Vector3::new(p.x - centroid.x, p.y - centroid.y, p.z - centroid.z);
        scatter += d * d.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(scatter);
    let (k, largest) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .fold(
            (0, f64::MIN),
            |best, (i, &v)| if v > best.1 { (i, v) } else { best },
        );
    if largest <= 1e-18 {
        return None;
    }
    let v = eig.eigenvectors.column(k);
    let mut direction = DVec3::new(v[0], v[1], v[2]).normalize();
    let (first, last) = (points[0], points[n - 1]);
    if (last - first).dot(direction) < 0.0 {
        direction = -direction;
    }
    let origin = centroid + direction * (last - centroid).dot(direction);
    Some(Ray { origin, direction })
}

/// A per-axis parabola in time: `p(t) = a t² + b t + c`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parabola {
    /// Quadratic coefficients (per axis).
    pub a: DVec3,
    /// Linear coefficients.
    pub b: DVec3,
    /// Constant terms: the fitted position at t = 0, m.
    pub c: DVec3,
}

impl Parabola {
    /// The position at time `t`, s.
    pub fn at(&self, t: f64) -> DVec3 {
        self.a * t * t + self.b * t + self.c
    }

    /// Distance from `p` to the curve over `t ∈ [0, horizon]`, m: the cubic
    /// `d/dt |p(t) − p|² = 0` solved over a fine grid and refined by Newton steps.
    pub fn distance(&self, p: DVec3, horizon: f64) -> f64 {
        let f = |t: f64| (self.at(t) - p).length_squared();
        let df = |t: f64| 2.0 * (self.at(t) - p).dot(self.a * 2.0 * t + self.b);
        let ddf = |t: f64| {
            let v = self.a * 2.0 * t + self.b;
            2.0 * (v.dot(v) + (self.at(t) - p).dot(self.a * 2.0))
        };
        let samples = 64;
        let mut best = f(0.0).min(f(horizon));
        for i in 0..=samples {
            let mut t = horizon * i as f64 / samples as f64;
            for _ in 0..20 {
                let h = ddf(t);
                if h <= 0.0 {
                    break;
                }
                let next = (t - df(t) / h).clamp(0.0, horizon);
                if (next - t).abs() < 1e-14 {
                    break;
                }
                t = next;
            }
            best = best.min(f(t));
        }
        best.sqrt()
    }
}

/// Sweeps nalgebra's SVD may take before it gives up: a 3-column design
/// converges in a few dozen; without a cap, one with huge or non-finite
/// entries never does.
const SVD_MAX_SWEEPS: usize = 1000;

/// Least-squares parabola per axis through `points` sampled at `times` (s);
/// `None` when there are fewer than three, the design is not finite (times
/// so large that their squares overflow), or its SVD does not converge.
pub fn fit_parabola(points: &[DVec3], times: &[f64]) -> Option<Parabola> {
    if points.len() < 3 || points.len() != times.len() {
        return None;
    }
    let n = points.len();
    let design = nalgebra::DMatrix::from_fn(n, 3, |i, j| times[i].powi(2 - j as i32));
    if design.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let svd = nalgebra::SVD::try_new(design, true, true, f64::EPSILON, SVD_MAX_SWEEPS)?;
    let mut coef = [DVec3::ZERO; 3];
    for axis in 0..3 {
        let y = nalgebra::DVector::from_fn(n, |i, _| points[i][axis]);
        let x = svd.solve(&y, 1e-12).ok()?;
        for (k, c) in coef.iter_mut().enumerate() {
            c[axis] = x[k];
        }
    }
    Some(Parabola {
        a: coef[0],
        b: coef[1],
        c: coef[2],
    })
}

/// Index of the active wrist (0 or 1) over `frames` of (wrist 0, wrist 1)
/// positions: the one that has gone farther from where it was in the first
/// frame. Not the longer path: keypoint noise lengthens a path by about as
/// much each frame whether the wrist moves or not (1 cm per axis, some 2 cm a
/// frame), so over a two-second trial the idle wrist, carried 30 cm by the
/// walk, outran a straight 60 cm reach in a tenth of the stops.
pub fn active_wrist(wrists: &[[DVec3; 2]]) -> usize {
    let (Some(first), Some(last)) = (wrists.first(), wrists.last()) else {
        return 0;
    };
    let gone = |k: usize| (last[k] - first[k]).length();
    usize::from(gone(1) > gone(0))
}

/// Parameters of the three heuristics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Heuristic {
    /// `Pr(g) ∝ exp(−θ·d(wrist, g))`.
    Distance {
        /// 1/m.
        theta: f64,
    },
    /// Line extrapolation over the last `history` samples, `shifts` + 1 windows.
    LinH {
        /// h1: samples per fit.
        history: usize,
        /// α1: extra windows, each one sample earlier.
        shifts: usize,
        /// β1, 1/m.
        beta: f64,
    },
    /// Parabola extrapolation over the last `history` samples, `shifts` + 1 windows.
    ParamH {
        /// h2: samples per fit.
        history: usize,
        /// α2: extra windows.
        shifts: usize,
        /// β2, 1/m.
        beta: f64,
        /// How far ahead the parabola is followed, s.
        extrapolate: f64,
    },
}

impl Heuristic {
    /// The model `name` (`distance`, `linh`, `paramh`) with the default
    /// parameters `bodygen infer` and `bodygen stream` use.
    pub fn named(name: &str) -> Result<Heuristic, Error> {
        match name {
            "distance" => Ok(Heuristic::Distance { theta: 10.0 }),
            "linh" => Ok(Heuristic::LinH {
                history: 5,
                shifts: 2,
                beta: 10.0,
            }),
            "paramh" => Ok(Heuristic::ParamH {
                history: 8,
                shifts: 2,
                beta: 10.0,
                extrapolate: DEFAULT_EXTRAPOLATION,
            }),
            other => Err(Error::Invalid(format!(
                "no model \"{other}\": use bodygen, distance, linh, paramh"
            ))),
        }
    }

    /// The model's name as the CLI spells it.
    pub fn name(&self) -> &'static str {
        match self {
            Heuristic::Distance { .. } => "distance",
            Heuristic::LinH { .. } => "linh",
            Heuristic::ParamH { .. } => "paramh",
        }
    }

    /// The most windows ends before the stop that model fitting considers:
    /// α ∈ 0..=`FIT_SHIFTS` (a grid of 11 values).
    pub const FIT_SHIFTS: usize = 10;

    /// Samples one window of the model reads (Distance: the one at the stop):
    /// before that many, it has no evidence.
    pub fn samples_per_fit(&self) -> usize {
        match *self {
            Heuristic::Distance { .. } => 1,
            Heuristic::LinH { history, .. } => history,
            Heuristic::ParamH { history, .. } => history.max(3),
        }
    }

    /// α: how many extra windows the likelihood sums (0 for Distance).
    pub fn shifts(&self) -> usize {
        match *self {
            Heuristic::Distance { .. } => 0,
            Heuristic::LinH { shifts, .. } | Heuristic::ParamH { shifts, .. } => shifts,
        }
    }

    /// β (θ for Distance), 1/m.
    pub fn beta(&self) -> f64 {
        match *self {
            Heuristic::Distance { theta } => theta,
            Heuristic::LinH { beta, .. } | Heuristic::ParamH { beta, .. } => beta,
        }
    }

    /// Log-likelihood of each target given the active wrist's samples
    /// `path[..=stop]` at `times` (s): `−β · Σ_{k ≤ α} distance_k`.
    pub fn log_likelihoods(
        &self,
        path: &[DVec3],
        times: &[f64],
        stop: usize,
        targets: &[DVec3],
    ) -> Result<Vec<f64>, Error> {
        let per_shift = self.distances(path, times, stop, targets, self.shifts())?;
        Ok(summed_distances(&per_shift, self.shifts(), targets.len())
            .into_iter()
            .map(|d| -self.beta() * d)
            .collect())
    }

    /// Distance (m) from each target to the extrapolation of the window that
    /// ends `k` samples before the stop, for `k = 0..=shifts` (Distance: the
    /// wrist at the stop, `k = 0` only). `None` where that window does not
    /// fit before the first sample, or the hand in it has not moved (a hand
    /// at rest points nowhere: no evidence from it).
    pub fn distances(
        &self,
        path: &[DVec3],
        times: &[f64],
        stop: usize,
        targets: &[DVec3],
        shifts: usize,
    ) -> Result<Vec<Option<Vec<f64>>>, Error> {
        if stop >= path.len() || path.len() != times.len() {
            return Err(Error::Invalid(format!(
                "stop {stop} is past the {} samples of the path",
                path.len()
            )));
        }
        let windows = || -> Result<Vec<Option<std::ops::Range<usize>>>, Error> {
            // A stop earlier than one window's samples (a quick reach's 20 %
            // stop) has no window at all: no evidence, as for a hand at rest.
            let history = self.samples_per_fit();
            if history < 2 {
                return Err(Error::Invalid(format!(
                    "{}: {history} samples per fit (at least 2)",
                    self.name()
                )));
            }
            Ok((0..=shifts)
                .map(|k| (k + history <= stop + 1).then(|| stop + 1 - k - history..stop + 1 - k))
                .collect())
        };
        match *self {
            Heuristic::Distance { .. } => Ok(vec![Some(
                targets.iter().map(|g| (path[stop] - *g).length()).collect(),
            )]),
            Heuristic::LinH { .. } => Ok(windows()?
                .into_iter()
                .map(|w| {
                    let ray = fit_line(&path[w?])?;
                    Some(targets.iter().map(|g| ray.distance(*g)).collect())
                })
                .collect()),
            Heuristic::ParamH { extrapolate, .. } => Ok(windows()?
                .into_iter()
                .map(|w| {
                    let w = w?;
                    let t_end = times[w.end - 1];
                    let ts: Vec<f64> = times[w.clone()].iter().map(|t| t - t_end).collect();
                    let curve = fit_parabola(&path[w], &ts)?;
                    Some(
                        targets
                            .iter()
                            .map(|g| curve.distance(*g, extrapolate))
                            .collect(),
                    )
                })
                .collect()),
        }
    }
}

/// Per target, the sum of the windows' distances for `k = 0..=shifts` (those
/// that gave one), m: what β multiplies.
pub fn summed_distances(per_shift: &[Option<Vec<f64>>], shifts: usize, targets: usize) -> Vec<f64> {
    let mut sum = vec![0.0; targets];
    for d in per_shift.iter().take(shifts + 1).flatten() {
        for (s, x) in sum.iter_mut().zip(d) {
            *s += x;
        }
    }
    sum
}

/// Normalised probabilities from log-likelihoods with a uniform prior.
pub fn posterior(log_likelihoods: &[f64]) -> Vec<f64> {
    crate::stats::softmax(log_likelihoods)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stop before the first window's samples are in gives no evidence
    /// (every target alike), not an error; a window of fewer than 2 samples is refused.
    #[test]
    fn a_stop_before_the_first_window_gives_no_evidence() {
        let path: Vec<DVec3> = (0..6)
            .map(|i| DVec3::new(i as f64 * 0.05, 0.0, 0.0))
            .collect();
        let times: Vec<f64> = (0..6).map(|i| i as f64 / 30.0).collect();
        let targets = [DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 1.0, 0.0)];
        for model in [
            Heuristic::LinH {
                history: 8,
                shifts: 2,
                beta: 10.0,
            },
            Heuristic::ParamH {
                history: 8,
                shifts: 2,
                beta: 10.0,
                extrapolate: DEFAULT_EXTRAPOLATION,
            },
        ] {
            let windows = model
                .distances(&path, &times, 5, &targets, 2)
                .expect("no error");
            assert!(windows.iter().all(Option::is_none), "{}", model.name());
            let l = model
                .log_likelihoods(&path, &times, 5, &targets)
                .expect("likelihoods");
            assert_eq!(l, vec![0.0, 0.0], "{}", model.name());
        }
        let tiny = Heuristic::LinH {
            history: 1,
            shifts: 0,
            beta: 10.0,
        };
        assert!(tiny.distances(&path, &times, 5, &targets, 0).is_err());
    }

    #[test]
    fn ray_distances_by_hand() {
        let pts: Vec<DVec3> = (0..5)
            .map(|i| DVec3::new(i as f64 * 0.1, 0.0, 0.0))
            .collect();
        let ray = fit_line(&pts).expect("line");
        assert!((ray.origin - DVec3::new(0.4, 0.0, 0.0)).length() < 1e-12);
        assert!((ray.direction - DVec3::X).length() < 1e-12);
        assert!(ray.distance(DVec3::new(2.0, 0.0, 0.0)) < 1e-12);
        assert!((ray.distance(DVec3::new(1.0, 1.0, 0.0)) - 1.0).abs() < 1e-12);
        // Behind the hand: the distance to the ray's start.
        assert!((ray.distance(DVec3::new(0.0, 0.3, 0.0)) - 0.5).abs() < 1e-12);
        assert!(fit_line(&[DVec3::ONE; 4]).is_none());
    }

    #[test]
    fn a_parabola_through_overflowing_times_is_no_fit() {
        let points = [DVec3::X, DVec3::Y, DVec3::Z, DVec3::ONE];
        let huge = [-3e155, -2e155, -1e155, 0.0];
        assert!(fit_parabola(&points, &huge).is_none());
        let nan = [-0.1, f64::NAN, -0.03, 0.0];
        assert!(fit_parabola(&points, &nan).is_none());
    }

    #[test]
    fn parabola_fit_is_exact_on_a_parabola() {
        let truth = Parabola {
            a: DVec3::new(0.5, -1.0, 0.0),
            b: DVec3::new(1.0, 0.2, -0.3),
            c: DVec3::new(0.1, 0.2, 0.3),
        };
        let ts: Vec<f64> = (0..6).map(|i| -0.1 * (5 - i) as f64).collect();
        let pts: Vec<DVec3> = ts.iter().map(|&t| truth.at(t)).collect();
        let fit = fit_parabola(&pts, &ts).expect("fit");
        assert!(
            (fit.a - truth.a).length() < 1e-10
                && (fit.b - truth.b).length() < 1e-10
                && (fit.c - truth.c).length() < 1e-10
        );
        // A point on the curve ahead is at distance zero.
        assert!(fit.distance(truth.at(0.7), 1.0) < 1e-9);
    }

    #[test]
    fn the_target_ahead_of_a_straight_reach_wins() {
        let times: Vec<f64> = (0..20).map(|i| i as f64 / 30.0).collect();
        let path: Vec<DVec3> = times
            .iter()
            .map(|t| DVec3::new(0.0, 0.5 * t, 1.0 - 0.2 * t))
            .collect();
        let targets = [
            DVec3::new(0.0, 0.6, 0.76),
            DVec3::new(0.4, 0.6, 0.76),
            DVec3::new(-0.4, 0.2, 0.76),
        ];
        for h in [
            Heuristic::LinH {
                history: 8,
                shifts: 2,
                beta: 5.0,
            },
            Heuristic::ParamH {
                history: 8,
                shifts: 2,
                beta: 5.0,
                extrapolate: 2.0,
            },
            Heuristic::Distance { theta: 5.0 },
        ] {
            let p = posterior(&h.log_likelihoods(&path, &times, 19, &targets).expect("ll"));
            assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            if !matches!(h, Heuristic::Distance { .. }) {
                assert!(p[0] > p[1] && p[0] > p[2], "{}: {p:?}", h.name());
            }
        }
    }

    #[test]
    fn the_moving_wrist_is_active() {
        let frames: Vec<[DVec3; 2]> = (0..10)
            .map(|i| [DVec3::ZERO, DVec3::new(i as f64 * 0.01, 0.0, 0.0)])
            .collect();
        assert_eq!(active_wrist(&frames), 1);
        // A wrist that jitters in place by 2 cm a frame has the longer path,
        // but the one that went 30 cm is the one reaching.
        let frames: Vec<[DVec3; 2]> = (0..31)
            .map(|i| {
                let jitter = if i % 2 == 0 { 0.0 } else { 0.02 };
                [
                    DVec3::new(i as f64 * 0.01, 0.0, 0.0),
                    DVec3::new(0.0, jitter, 0.0),
                ]
            })
            .collect();
        assert_eq!(active_wrist(&frames), 0);
        assert_eq!(active_wrist(&[]), 0);
    }
}

//! Local polynomial smoothing of IK's trajectories (Savitzky–Golay's least
//! squares, on a window that may be cut short): a frame's value and slope
//! from a quadratic (or a line) through the frames around it. Keypoint noise is
//! independent from frame to frame, so a quadratic through nine frames
//! halves it, while a reach's wrist, whose acceleration changes slowly
//! (minimum jerk), bends from it by under a millimetre.
//!
//! The window is given as frames `lo..=hi`, so that a caller can end it
//! where what it may read ends (inference reads nothing after a window's
//! last frame): at a window cut short on one side the fit is one-sided,
//! noisier but never reading ahead.

use nalgebra::DMatrix;

/// Weights over frames `lo..=hi` that give the local fit's value and slope
/// at one frame: `value = Σ value[k] · y[lo + k]`.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalFit {
    /// First frame weighed.
    pub lo: usize,
    /// Weights of the value (they sum to 1).
    pub value: Vec<f64>,
    /// Weights of the slope, per s (they sum to 0).
    pub slope: Vec<f64>,
}

impl LocalFit {
    /// The least-squares polynomial of degree 2 (fewer where there are
    /// fewer than 3 frames) through frames `lo..=hi` of `times` (s),
    /// evaluated at frame `at`, which need not be among them.
    pub fn quadratic(times: &[f64], lo: usize, hi: usize, at: usize) -> LocalFit {
        Self::polynomial(times, lo, hi, at, 2)
    }

    /// The least-squares line through frames `lo..=hi` (a constant through
    /// one frame), at frame `at`: its slope is Savitzky–Golay's first
    /// derivative.
    pub fn line(times: &[f64], lo: usize, hi: usize, at: usize) -> LocalFit {
        Self::polynomial(times, lo, hi, at, 1)
    }

    /// The least-squares polynomial of degree `degree` or, where there are
    /// no more frames than that, one degree under the frames.
    fn polynomial(times: &[f64], lo: usize, hi: usize, at: usize, degree: usize) -> LocalFit {
        debug_assert!(lo <= hi && hi < times.len());
        let n = hi - lo + 1;
        let degree = (n - 1).min(degree);
        // Time about the frame estimated, in units of the window's span
        // (well conditioned whatever the frame rate).
        let span = (times[hi] - times[lo]).max(1e-9);
        let a = DMatrix::from_fn(n, degree + 1, |r, c| {
            ((times[lo + r] - times[at]) / span).powi(c as i32)
        });
        // Rows of (AᵀA)⁻¹Aᵀ: the value is coefficient 0, the slope 1.
        let ata = a.transpose() * &a;
        let Some(inverse) = ata.try_inverse() else {
            // Frames at one time (a duplicated time stamp): their mean, no slope.
            return LocalFit {
                lo,
                value: vec![1.0 / n as f64; n],
                slope: vec![0.0; n],
            };
        };
        let rows = inverse * a.transpose();
        let value = rows.row(0).iter().copied().collect();
        let slope = if degree == 0 {
            vec![0.0; n]
        } else {
            rows.row(1).iter().map(|w| w / span).collect()
        };
        LocalFit { lo, value, slope }
    }

    /// The weighted sum `Σ w[k] · y(lo + k)` of values `y` by frame.
    pub fn apply<T>(weights: &[f64], lo: usize, y: impl Fn(usize) -> T) -> T
    where
        T: std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>,
    {
        let mut terms = weights.iter().enumerate().map(|(k, &w)| y(lo + k) * w);
        let first = terms.next().expect("a local fit weighs at least one frame");
        terms.fold(first, |sum, t| sum + t)
    }

    /// The fitted value of `y` (by frame).
    pub fn value_of<T>(&self, y: impl Fn(usize) -> T) -> T
    where
        T: std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>,
    {
        Self::apply(&self.value, self.lo, y)
    }

    /// The fitted values and slopes of the joint coordinates `q` (by frame).
    pub fn state_of<'q>(&self, q: impl Fn(usize) -> &'q [f64]) -> (Vec<f64>, Vec<f64>) {
        let rows: Vec<&[f64]> = (0..self.value.len()).map(|k| q(self.lo + k)).collect();
        let nq = rows.first().map_or(0, |r| r.len());
        let weigh = |w: &[f64]| -> Vec<f64> {
            (0..nq)
                .map(|j| w.iter().zip(&rows).map(|(w, r)| w * r[j]).sum())
                .collect()
        };
        (weigh(&self.value), weigh(&self.slope))
    }
}

/// The fitted values at frames `first..=last`, each from the frames within
/// `half_width` of it that are no later than `last` (or `y` itself where
/// `half_width` is 0).
pub fn smoothed_until<T>(
    times: &[f64],
    first: usize,
    last: usize,
    half_width: usize,
    y: impl Fn(usize) -> T + Copy,
) -> Vec<T>
where
    T: std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>,
{
    (first..=last)
        .map(|f| {
            if half_width == 0 {
                return y(f);
            }
            let lo = f.saturating_sub(half_width);
            let hi = (f + half_width).min(last);
            LocalFit::quadratic(times, lo, hi, f).value_of(y)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// The least-squares polynomial's value and slope at `at`, solved directly.
    fn solved(times: &[f64], y: &[f64], lo: usize, hi: usize, at: usize) -> (f64, f64) {
        let n = hi - lo + 1;
        let degree = (n - 1).min(2);
        let a = DMatrix::from_fn(n, degree + 1, |r, c| {
            (times[lo + r] - times[at]).powi(c as i32)
        });
        let b = DVector::from_iterator(n, y[lo..=hi].iter().copied());
        let x = a
            .svd(true, true)
            .solve(&b, 1e-12)
            .expect("a least-squares solve");
        (x[0], if degree > 0 { x[1] } else { 0.0 })
    }

    fn frames(n: usize) -> Vec<f64> {
        (0..n).map(|i| i as f64 / 30.0).collect()
    }

    #[test]
    fn a_quadratic_is_fitted_exactly_centred_or_one_sided() {
        let t = frames(20);
        let y = |f: usize| 0.3 - 1.2 * t[f] + 4.0 * t[f] * t[f];
        let slope = |f: usize| -1.2 + 8.0 * t[f];
        for (lo, hi, at) in [(4, 12, 8), (4, 8, 8), (0, 3, 0), (10, 16, 17), (5, 7, 6)] {
            let fit = LocalFit::quadratic(&t, lo, hi, at);
            assert!(
                (fit.value_of(y) - y(at)).abs() < 1e-12,
                "{lo}..={hi} at {at}"
            );
            let s = LocalFit::apply(&fit.slope, fit.lo, y);
            assert!((s - slope(at)).abs() < 1e-9, "{lo}..={hi} at {at}: {s}");
            assert!((fit.value.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn the_weights_are_the_least_squares_solution_on_noisy_data() {
        // Uneven frame times and values with no polynomial behind them.
        let t: Vec<f64> = (0..15)
            .map(|i| i as f64 * 0.031 + 0.002 * ((i * 7) % 5) as f64)
            .collect();
        let y: Vec<f64> = (0..15).map(|i| ((i * 37) % 11) as f64 * 0.01).collect();
        for (lo, hi, at) in [(2, 10, 6), (6, 10, 10), (0, 1, 0), (3, 3, 3), (9, 14, 8)] {
            let fit = LocalFit::quadratic(&t, lo, hi, at);
            let (value, slope) = solved(&t, &y, lo, hi, at);
            assert!(
                (fit.value_of(|f| y[f]) - value).abs() < 1e-10,
                "{lo}..={hi} at {at}"
            );
            let s = LocalFit::apply(&fit.slope, fit.lo, |f| y[f]);
            assert!(
                (s - slope).abs() < 1e-7,
                "{lo}..={hi} at {at}: {s} against {slope}"
            );
        }
    }

    #[test]
    fn smoothing_reads_nothing_after_the_last_frame_and_halves_white_noise() {
        let t = frames(400);
        // Uniform noise of sd 1/√12 · 0.02 m, a fixed pseudo-random sequence.
        let mut state = 12345_u64;
        let noise: Vec<f64> = (0..400)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.02
            })
            .collect();
        let smoothed = smoothed_until(&t, 0, 399, 4, |f| noise[f]);
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        let ratio = rms(&smoothed[4..396]) / rms(&noise[4..396]);
        // A centred quadratic through nine frames keeps √(59/231) = 0.51 of the noise.
        assert!((ratio - 0.505).abs() < 0.05, "noise kept: {ratio}");
        // Cut at frame 200, frames up to 200 do not see what follows.
        let mut changed = noise.clone();
        for x in &mut changed[201..] {
            *x += 1.0;
        }
        let before = smoothed_until(&t, 190, 200, 4, |f| noise[f]);
        let after = smoothed_until(&t, 190, 200, 4, |f| changed[f]);
        assert_eq!(before, after);
        assert_eq!(
            smoothed_until(&t, 3, 5, 0, |f| noise[f]),
            noise[3..=5].to_vec()
        );
    }
}

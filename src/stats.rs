//! Statistics shared by the layers above: the paired bootstrap of a mean
//! change (an experiment's steps between stops), the bootstrap interval of a
//! mean and Pearson's correlation (model fitting).

use rand::{Rng, SeedableRng};

/// A mean change over trials and its 95 % paired bootstrap interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Change {
    /// Mean over trials of the later stop's score minus the earlier's.
    pub mean: f64,
    /// 2.5th percentile of the bootstrap means.
    pub low: f64,
    /// 97.5th percentile of the bootstrap means.
    pub high: f64,
}

/// The mean of `changes` and its percentile interval over `resamples`
/// bootstrap resamples (trials drawn with replacement) from `rng`.
pub fn paired_bootstrap(changes: &[f64], resamples: usize, rng: &mut impl Rng) -> Change {
    let n = changes.len();
    let mean = changes.iter().sum::<f64>() / n as f64;
    let mut means: Vec<f64> = (0..resamples)
        .map(|_| (0..n).map(|_| changes[rng.random_range(0..n)]).sum::<f64>() / n as f64)
        .collect();
    means.sort_by(f64::total_cmp);
    let at = |q: f64| means[((q * (resamples - 1) as f64).round() as usize).min(resamples - 1)];
    Change {
        mean,
        low: at(0.025),
        high: at(0.975),
    }
}

/// The mean of `x` (0 when empty).
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

/// Pearson's correlation (NaN with fewer than 2 points or no spread).
pub fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let (mx, my) = (mean(x), mean(y));
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx).powi(2);
        syy += (b - my).powi(2);
    }
    sxy / (sxx * syy).sqrt()
}

/// The 2.5 and 97.5 percentiles of the mean of `x` over `resamples` bootstrap resamples.
pub fn bootstrap_mean(x: &[f64], resamples: usize, seed: u64) -> (f64, f64) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut means: Vec<f64> = (0..resamples.max(1))
        .map(|_| {
            (0..x.len())
                .map(|_| x[rng.random_range(0..x.len())])
                .sum::<f64>()
                / x.len() as f64
        })
        .collect();
    means.sort_by(f64::total_cmp);
    let at = |q: f64| means[((means.len() - 1) as f64 * q).round() as usize];
    (at(0.025), at(0.975))
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    #[test]
    fn equal_changes_have_no_spread() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(1);
        let c = paired_bootstrap(&[0.25; 12], 1000, &mut rng);
        assert_eq!((c.mean, c.low, c.high), (0.25, 0.25, 0.25));
    }
}

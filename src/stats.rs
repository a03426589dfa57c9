//! Statistics shared by the layers above, each written once: the softmax
//! (every model's posterior, the observers' answers), quantiles (latencies,
//! bootstrap intervals), the bootstrap of a mean (an experiment's steps
//! between stops, a fit's intervals) and Pearson's correlation.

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
    let means = bootstrap_means(changes, resamples, rng);
    Change {
        mean,
        low: quantile_of_sorted(&means, 0.025),
        high: quantile_of_sorted(&means, 0.975),
    }
}

/// The means of `resamples` bootstrap resamples of `x` (drawn with
/// replacement from `rng`), sorted.
pub fn bootstrap_means(x: &[f64], resamples: usize, rng: &mut impl Rng) -> Vec<f64> {
    let n = x.len();
    let mut means: Vec<f64> = (0..resamples)
        .map(|_| (0..n).map(|_| x[rng.random_range(0..n)]).sum::<f64>() / n as f64)
        .collect();
    means.sort_by(f64::total_cmp);
    means
}

/// The `p`-quantile (0–1) of sorted `x`: the nearest-rank value.
pub fn quantile_of_sorted(x: &[f64], p: f64) -> f64 {
    x[((x.len() - 1) as f64 * p).round() as usize]
}

/// The `p`-quantile (0–1) of `x` (nearest rank); NaN when empty.
pub fn quantile(x: &[f64], p: f64) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    quantile_of_sorted(&v, p)
}

/// Probabilities from log-weights: `exp(l − max l)`, normalised (a uniform
/// prior over what the weights score).
pub fn softmax(log_weights: &[f64]) -> Vec<f64> {
    let max = log_weights
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = log_weights.iter().map(|l| (l - max).exp()).collect();
    let total: f64 = w.iter().sum();
    w.iter().map(|x| x / total).collect()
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

/// The 2.5 and 97.5 percentiles of the mean of `x` over `resamples`
/// bootstrap resamples (at least one), seeded with `seed`.
pub fn bootstrap_mean(x: &[f64], resamples: usize, seed: u64) -> (f64, f64) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let means = bootstrap_means(x, resamples.max(1), &mut rng);
    (
        quantile_of_sorted(&means, 0.025),
        quantile_of_sorted(&means, 0.975),
    )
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

    #[test]
    fn quantiles_by_nearest_rank() {
        let x = [3.0, 1.0, 2.0, 5.0, 4.0];
        assert_eq!(quantile(&x, 0.5), 3.0);
        assert_eq!((quantile(&x, 0.0), quantile(&x, 1.0)), (1.0, 5.0));
        assert!(quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn softmax_by_hand() {
        let p = softmax(&[0.0, (2.0_f64).ln()]);
        assert!((p[0] - 1.0 / 3.0).abs() < 1e-15 && (p[1] - 2.0 / 3.0).abs() < 1e-15);
        // Shifted log-weights give the same probabilities, and huge ones do not overflow.
        assert_eq!(softmax(&[1000.0, 1000.0]), vec![0.5, 0.5]);
    }
}

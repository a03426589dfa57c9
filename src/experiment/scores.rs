//! What an experiment's posteriors score (like the paper's Fig. 2): per
//! condition × stop × model, the mean probability of the true target and the
//! argmax accuracy; and whether each model's scores rise from stop to stop
//! beyond what the choice of trials explains. Per condition × model, the
//! change in mean P(true target) and in argmax accuracy from one stop to the
//! next (and from the first stop to the last) with a 95 % paired bootstrap
//! interval over the trials: the same trials are seen at both stops, so each
//! trial's own change is resampled, which is far tighter than comparing two
//! independent means. With 36 trials a condition, one trial lost is 0.028 of
//! argmax accuracy: a step down that small is noise unless its interval says
//! otherwise.
//!
//! Argmax accuracy counts a trial as `1/k` when the true target ties with
//! `k − 1` others for the highest probability. `chance` is the mean of
//! `1 / shown targets`.

use rand::SeedableRng;

use super::Experiment;
use super::run::TrialResult;
pub use crate::stats::Change;
use crate::stats::paired_bootstrap;

/// Bootstrap resamples per step.
pub const RESAMPLES: usize = 10_000;
/// Seed of every step's resampling, so that tables are reproducible and a
/// merged set of shards writes what one run writes.
pub const SEED: u64 = 0x5EED_57E9;

/// One row of `summary.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct SummaryRow {
    /// Environment.
    pub environment: String,
    /// The experiment's stop.
    pub stop: f64,
    /// Model.
    pub model: String,
    /// Trials.
    pub trials: usize,
    /// Mean P(true target).
    pub mean_p_correct: f64,
    /// Argmax accuracy.
    pub accuracy: f64,
    /// Mean 1/shown.
    pub chance: f64,
}

/// P(true target) and the argmax credit of one posterior.
pub fn scores(r: &TrialResult, probabilities: &[f64]) -> (f64, f64) {
    let Some(i) = r.shown.iter().position(|(id, _)| *id == r.target) else {
        return (0.0, 0.0);
    };
    let p = probabilities[i];
    let best = probabilities
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let ties = probabilities.iter().filter(|&&x| x == best).count();
    (p, if p == best { 1.0 / ties as f64 } else { 0.0 })
}

/// Models in order of first appearance.
pub fn models(results: &[TrialResult]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in results {
        for p in &r.posteriors {
            if !out.contains(&p.model) {
                out.push(p.model.clone());
            }
        }
    }
    out
}

/// The summary rows, in experiment order (environment, stop, model).
pub fn summarize(experiment: &Experiment, results: &[TrialResult]) -> Vec<SummaryRow> {
    let models = models(results);
    let mut rows = Vec::new();
    for c in &experiment.conditions {
        for &stop in &experiment.stops {
            for m in &models {
                let (mut n, mut p, mut acc, mut chance) = (0, 0.0, 0.0, 0.0);
                for r in results.iter().filter(|r| r.environment == c.environment) {
                    for post in r
                        .posteriors
                        .iter()
                        .filter(|x| x.stop == stop && &x.model == m)
                    {
                        let (pc, a) = scores(r, &post.probabilities);
                        n += 1;
                        p += pc;
                        acc += a;
                        chance += 1.0 / r.shown.len() as f64;
                    }
                }
                if n > 0 {
                    rows.push(SummaryRow {
                        environment: c.environment.clone(),
                        stop,
                        model: m.clone(),
                        trials: n,
                        mean_p_correct: p / n as f64,
                        accuracy: acc / n as f64,
                        chance: chance / n as f64,
                    });
                }
            }
        }
    }
    rows
}

/// What a step's intervals say.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// A measure's interval lies wholly above zero and none wholly below.
    Rises,
    /// A measure's interval lies wholly below zero.
    Falls,
    /// Both intervals hold zero.
    WithinNoise,
}

impl Verdict {
    /// As `steps.csv` writes it.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Rises => "rises",
            Verdict::Falls => "falls",
            Verdict::WithinNoise => "within-noise",
        }
    }
}

/// One model's change between two stops in one condition.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// Environment.
    pub environment: String,
    /// Model.
    pub model: String,
    /// The earlier stop.
    pub from: f64,
    /// The later stop.
    pub to: f64,
    /// Trials with a posterior at both stops.
    pub trials: usize,
    /// Change in P(true target).
    pub p_correct: Change,
    /// Change in argmax accuracy.
    pub accuracy: Change,
}

impl Step {
    /// What the intervals say.
    pub fn verdict(&self) -> Verdict {
        let (p, a) = (self.p_correct, self.accuracy);
        if p.high < 0.0 || a.high < 0.0 {
            Verdict::Falls
        } else if p.low > 0.0 || a.low > 0.0 {
            Verdict::Rises
        } else {
            Verdict::WithinNoise
        }
    }

    /// Whether this is the first-to-last row rather than a step between
    /// neighbouring stops.
    pub fn spans_all(&self, experiment: &Experiment) -> bool {
        experiment.stops.len() > 2
            && Some(&self.from) == experiment.stops.first()
            && Some(&self.to) == experiment.stops.last()
    }
}

/// The steps between neighbouring stops, then first to last, per condition
/// and model, in experiment order.
pub fn steps(experiment: &Experiment, results: &[TrialResult]) -> Vec<Step> {
    let stops = &experiment.stops;
    let mut pairs: Vec<(f64, f64)> = stops.windows(2).map(|w| (w[0], w[1])).collect();
    if let (true, Some(&first), Some(&last)) = (stops.len() > 2, stops.first(), stops.last()) {
        pairs.push((first, last));
    }
    let models = models(results);
    let mut out = Vec::new();
    for c in &experiment.conditions {
        for m in &models {
            for &(from, to) in &pairs {
                let score = |r: &TrialResult, stop: f64| {
                    r.posteriors
                        .iter()
                        .find(|p| p.stop == stop && &p.model == m)
                        .map(|p| scores(r, &p.probabilities))
                };
                let (dp, da): (Vec<f64>, Vec<f64>) = results
                    .iter()
                    .filter(|r| r.environment == c.environment)
                    .filter_map(|r| {
                        let (a, b) = (score(r, from)?, score(r, to)?);
                        Some((b.0 - a.0, b.1 - a.1))
                    })
                    .unzip();
                if dp.is_empty() {
                    continue;
                }
                let mut rng = rand::rngs::StdRng::seed_from_u64(SEED);
                let p_correct = paired_bootstrap(&dp, RESAMPLES, &mut rng);
                let accuracy = paired_bootstrap(&da, RESAMPLES, &mut rng);
                out.push(Step {
                    environment: c.environment.clone(),
                    model: m.clone(),
                    from,
                    to,
                    trials: dp.len(),
                    p_correct,
                    accuracy,
                });
            }
        }
    }
    out
}

/// BodyGen against one heuristic at one stop of one condition: the mean over
/// trials of BodyGen's P(true target) less the heuristic's, with its 95 %
/// paired bootstrap interval (both models see the same trials).
#[derive(Clone, Debug, PartialEq)]
pub struct Margin {
    /// Environment.
    pub environment: String,
    /// The stop.
    pub stop: f64,
    /// The BodyGen model (`bodygen-q<q>`).
    pub model: String,
    /// The heuristic it is set against.
    pub against: String,
    /// Trials with both posteriors at the stop.
    pub trials: usize,
    /// P(true target) of `model` less that of `against`.
    pub p_correct: Change,
}

impl Margin {
    /// `ahead` (the interval wholly above zero), `behind` (wholly below) or
    /// `within-noise`.
    pub fn verdict(&self) -> &'static str {
        margin_verdict(&self.p_correct)
    }
}

/// How a margin's interval reads: `ahead` (wholly above zero), `behind`
/// (wholly below) or `within-noise`.
pub fn margin_verdict(c: &Change) -> &'static str {
    if c.low > 0.0 {
        "ahead"
    } else if c.high < 0.0 {
        "behind"
    } else {
        "within-noise"
    }
}

/// Every BodyGen model against every heuristic, per condition × stop, in
/// experiment order. Empty when either kind is missing.
pub fn margins(experiment: &Experiment, results: &[TrialResult]) -> Vec<Margin> {
    let models = models(results);
    let (bodygen, heuristics): (Vec<&String>, Vec<&String>) =
        models.iter().partition(|m| m.starts_with("bodygen"));
    let mut out = Vec::new();
    for c in &experiment.conditions {
        for &stop in &experiment.stops {
            for b in &bodygen {
                for h in &heuristics {
                    let score = |r: &TrialResult, m: &str| {
                        r.posteriors
                            .iter()
                            .find(|p| p.stop == stop && p.model == m)
                            .map(|p| scores(r, &p.probabilities).0)
                    };
                    let differences: Vec<f64> = results
                        .iter()
                        .filter(|r| r.environment == c.environment)
                        .filter_map(|r| Some(score(r, b)? - score(r, h)?))
                        .collect();
                    if differences.is_empty() {
                        continue;
                    }
                    let mut rng = rand::rngs::StdRng::seed_from_u64(SEED);
                    out.push(Margin {
                        environment: c.environment.clone(),
                        stop,
                        model: (*b).clone(),
                        against: (*h).clone(),
                        trials: differences.len(),
                        p_correct: paired_bootstrap(&differences, RESAMPLES, &mut rng),
                    });
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One trial in 36 losing its argmax: the count of losses in a resample
    /// is Binomial(36, 1/36), whose 2.5 % and 97.5 % quantiles are 0 and 3
    /// (P(≤ 2) = 0.921, P(≤ 3) = 0.980), so the interval is [−3/36, 0].
    #[test]
    fn one_trial_lost_in_36_is_within_noise() {
        let mut changes = vec![0.0; 36];
        changes[7] = -1.0;
        let mut rng = rand::rngs::StdRng::seed_from_u64(SEED);
        let c = paired_bootstrap(&changes, RESAMPLES, &mut rng);
        assert_eq!(c.mean, -1.0 / 36.0);
        assert_eq!((c.low, c.high), (-3.0 / 36.0, 0.0));
    }

    /// BodyGen 0.6 on every trial; Distance 0.4 (BodyGen ahead by exactly
    /// 0.2, every resample the same); LinH 0.6 but 0.9 in one trial of ten
    /// (the resamples that miss it hold zero: within noise); ParamH 0.8
    /// (behind). Only BodyGen is set against the heuristics.
    #[test]
    fn margins_say_where_bodygen_leads_and_trails() {
        use super::super::run::Posterior;
        let experiment = super::super::run::standing_experiment(&[0.5]);
        let results: Vec<TrialResult> = (0..10)
            .map(|i| {
                let posterior = |model: &str, p: f64| Posterior {
                    stop: 0.5,
                    model: model.into(),
                    probabilities: vec![p, 1.0 - p],
                };
                super::super::run::two_target_trial(
                    &format!("standing-male-t{i:02}"),
                    vec![
                        posterior("distance", 0.4),
                        posterior("bodygen-q10", 0.6),
                        posterior("linh", if i == 3 { 0.9 } else { 0.6 }),
                        posterior("paramh", 0.8),
                    ],
                )
            })
            .collect();
        let margins = margins(&experiment, &results);
        let found: Vec<(&str, &str, &str)> = margins
            .iter()
            .map(|m| (m.model.as_str(), m.against.as_str(), m.verdict()))
            .collect();
        assert_eq!(
            found,
            [
                ("bodygen-q10", "distance", "ahead"),
                ("bodygen-q10", "linh", "within-noise"),
                ("bodygen-q10", "paramh", "behind"),
            ]
        );
        assert!((margins[0].p_correct.mean - 0.2).abs() < 1e-12);
        assert!((margins[0].p_correct.low - 0.2).abs() < 1e-12);
        assert!((margins[1].p_correct.mean + 0.03).abs() < 1e-12);
        assert_eq!(margins[1].p_correct.high, 0.0);
        assert!(margins.iter().all(|m| m.trials == 10 && m.stop == 0.5));
    }
}

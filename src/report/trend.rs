//! Does a model's accuracy rise with the stopping point, beyond what the
//! choice of trials explains? Per condition × model, the change in mean
//! P(true target) and in argmax accuracy from one stop to the next (and from
//! the first stop to the last) with a 95 % paired bootstrap interval over the
//! trials: the same trials are seen at both stops, so each trial's own
//! change is resampled, which is far tighter than comparing two independent
//! means. With 36 trials a condition, one trial lost is 0.028 of argmax
//! accuracy: a step down that small is noise unless its interval says
//! otherwise.
//!
//! `steps.csv`: one row per step, its verdict `rises` (an interval wholly
//! above zero, and neither wholly below), `falls` (an interval wholly below
//! zero) or `within-noise`.

use std::fmt::Write as _;

use rand::{Rng, SeedableRng};

use super::summary::{models, scores};
use crate::experiment::Experiment;
use crate::experiment::run::TrialResult;

/// Bootstrap resamples per step.
pub const RESAMPLES: usize = 10_000;
/// Seed of every step's resampling, so that tables are reproducible and a
/// merged set of shards writes what one run writes.
const SEED: u64 = 0x5EED_57E9;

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

/// `steps.csv`.
pub fn csv(steps: &[Step]) -> String {
    let mut s = String::from(
        "environment,model,from_stop,to_stop,trials,mean_p_change,mean_p_low,mean_p_high,\
         accuracy_change,accuracy_low,accuracy_high,verdict\n",
    );
    for st in steps {
        let (p, a) = (st.p_correct, st.accuracy);
        let _ = writeln!(
            s,
            "{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{}",
            st.environment,
            st.model,
            st.from,
            st.to,
            st.trials,
            p.mean,
            p.low,
            p.high,
            a.mean,
            a.low,
            a.high,
            st.verdict().name()
        );
    }
    s
}

/// One line for people: the steps between neighbouring stops that fall, and
/// the first-to-last changes that do not rise.
pub fn describe(experiment: &Experiment, steps: &[Step]) -> String {
    let name = |s: &Step| format!("{} {} {}→{}", s.environment, s.model, s.from, s.to);
    let falls: Vec<String> = steps
        .iter()
        .filter(|s| !s.spans_all(experiment) && s.verdict() == Verdict::Falls)
        .map(name)
        .collect();
    let flat: Vec<String> = steps
        .iter()
        .filter(|s| s.spans_all(experiment) && s.verdict() != Verdict::Rises)
        .map(name)
        .collect();
    let mut line = if falls.is_empty() {
        "no step between neighbouring stops falls beyond the trials' noise".to_string()
    } else {
        format!("falls beyond the trials' noise: {}", falls.join(", "))
    };
    if experiment.stops.len() > 2 {
        if flat.is_empty() {
            line += "; every model rises from the first stop to the last";
        } else {
            let _ = write!(
                line,
                "; no rise from the first stop to the last: {}",
                flat.join(", ")
            );
        }
    }
    line + " (95 % paired bootstrap, steps.csv)"
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;
    use crate::experiment::run::Posterior;

    /// A trial whose true target (1 of 2 shown) has probability `p[k]` at
    /// stop `k` for `model`.
    fn trial(name: &str, model: &str, stops: &[f64], p: &[f64]) -> TrialResult {
        let posteriors = stops
            .iter()
            .zip(p)
            .map(|(&stop, &p)| Posterior {
                stop,
                model: model.into(),
                probabilities: vec![p, 1.0 - p],
            })
            .collect();
        TrialResult {
            trial: name.into(),
            environment: "standing".into(),
            actor: "male".into(),
            target: 1,
            shown: vec![(1, [0.0; 3]), (2, [0.1, 0.0, 0.0])],
            frames: 0,
            ik_rms: 0.0,
            stops: Vec::new(),
            evidence: Vec::new(),
            heuristic_evidence: Vec::new(),
            posteriors,
        }
    }

    fn experiment(stops: &[f64]) -> Experiment {
        let text = format!(
            "name = \"t\"\nstops = {stops:?}\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\n"
        );
        Experiment::parse(&text, "t.toml").expect("parses")
    }

    #[test]
    fn equal_changes_have_no_spread() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(1);
        let c = paired_bootstrap(&[0.25; 12], 1000, &mut rng);
        assert_eq!((c.mean, c.low, c.high), (0.25, 0.25, 0.25));
    }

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

    #[test]
    fn verdicts_tell_rises_falls_and_noise_apart() {
        let stops = [0.2, 0.5, 0.8];
        let e = experiment(&stops);
        let mut results = Vec::new();
        for i in 0..36 {
            let name = format!("standing-male-t{i:02}");
            // Rising: every trial gains. Falling: every trial loses at the
            // last stop. Noisy: one trial's true target loses the argmax.
            let noisy = if i == 7 {
                [0.6, 0.6, 0.4]
            } else {
                [0.6, 0.6, 0.6]
            };
            let mut r = trial(&name, "rising", &stops, &[0.3, 0.5, 0.9]);
            r.posteriors
                .extend(trial(&name, "falling", &stops, &[0.7, 0.8, 0.3]).posteriors);
            r.posteriors
                .extend(trial(&name, "noisy", &stops, &noisy).posteriors);
            results.push(r);
        }
        let steps = steps(&e, &results);
        let verdict = |model: &str, from: f64, to: f64| {
            steps
                .iter()
                .find(|s| s.model == model && s.from == from && s.to == to)
                .map(|s| s.verdict())
                .expect("step")
        };
        assert_eq!(steps.len(), 3 * 3);
        assert_eq!(verdict("rising", 0.2, 0.5), Verdict::Rises);
        assert_eq!(verdict("rising", 0.2, 0.8), Verdict::Rises);
        assert_eq!(verdict("falling", 0.2, 0.5), Verdict::Rises);
        assert_eq!(verdict("falling", 0.5, 0.8), Verdict::Falls);
        assert_eq!(verdict("falling", 0.2, 0.8), Verdict::Falls);
        assert_eq!(verdict("noisy", 0.5, 0.8), Verdict::WithinNoise);
        let line = describe(&e, &steps);
        assert!(
            line.contains("falls beyond the trials' noise: standing falling 0.5→0.8")
                && !line.contains("noisy 0.5")
                && line.contains("no rise from the first stop to the last: standing falling 0.2→0.8, standing noisy 0.2→0.8"),
            "{line}"
        );
        let table = csv(&steps);
        assert_eq!(table.lines().count(), 1 + 9);
        assert!(table.contains("standing,falling,0.5,0.8,36,-0.500000,-0.500000,-0.500000,-1.000000,-1.000000,-1.000000,falls"), "{table}");
    }
}

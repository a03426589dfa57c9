//! `steps.csv` and its one-line verdict: whether each model's scores rise
//! from stop to stop beyond the trials' noise (computed by
//! [`crate::experiment::scores::steps`]). One row per step, its verdict
//! `rises` (an interval wholly above zero, and neither wholly below), `falls`
//! (an interval wholly below zero) or `within-noise`.

use std::fmt::Write as _;

use serde::Serialize;

use super::table::{fixed6, shortest, to_csv};
use crate::error::Error;
use crate::experiment::Experiment;
use crate::experiment::scores::{Step, Verdict};

/// A row of `steps.csv`.
#[derive(Default, Serialize)]
struct StepLine<'a> {
    environment: &'a str,
    model: &'a str,
    #[serde(serialize_with = "shortest")]
    from_stop: f64,
    #[serde(serialize_with = "shortest")]
    to_stop: f64,
    trials: usize,
    #[serde(serialize_with = "fixed6")]
    mean_p_change: f64,
    #[serde(serialize_with = "fixed6")]
    mean_p_low: f64,
    #[serde(serialize_with = "fixed6")]
    mean_p_high: f64,
    #[serde(serialize_with = "fixed6")]
    accuracy_change: f64,
    #[serde(serialize_with = "fixed6")]
    accuracy_low: f64,
    #[serde(serialize_with = "fixed6")]
    accuracy_high: f64,
    verdict: &'a str,
}

/// `steps.csv`.
pub fn csv(steps: &[Step]) -> Result<String, Error> {
    let lines: Vec<StepLine> = steps
        .iter()
        .map(|st| StepLine {
            environment: &st.environment,
            model: &st.model,
            from_stop: st.from,
            to_stop: st.to,
            trials: st.trials,
            mean_p_change: st.p_correct.mean,
            mean_p_low: st.p_correct.low,
            mean_p_high: st.p_correct.high,
            accuracy_change: st.accuracy.mean,
            accuracy_low: st.accuracy.low,
            accuracy_high: st.accuracy.high,
            verdict: st.verdict().name(),
        })
        .collect();
    to_csv(&lines)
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
    use super::*;
    use crate::experiment::run::{Posterior, TrialResult, two_target_trial};
    use crate::experiment::scores::steps;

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
        two_target_trial(name, posteriors)
    }

    fn experiment(stops: &[f64]) -> Experiment {
        crate::experiment::run::standing_experiment(stops)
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
        let table = csv(&steps).expect("steps.csv");
        assert_eq!(table.lines().count(), 1 + 9);
        assert!(table.contains("standing,falling,0.5,0.8,36,-0.500000,-0.500000,-0.500000,-1.000000,-1.000000,-1.000000,falls"), "{table}");
    }
}

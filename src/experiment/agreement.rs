//! Do two runs of one experiment that differ only in BodyGen's planner seed
//! say the same? A model's posterior should be a property of the model and
//! the observed motion, not of the Monte-Carlo draw that made it: per
//! condition × stop × model, the share of trials whose most probable target
//! is the same in both runs, Pearson's r of the log-posteriors over every
//! (trial, shown target), and the mean total-variation distance between the
//! two posteriors (½ Σ |p − q|, 0 for the same posterior, 1 for disjoint
//! ones). The heuristics draw nothing, so they agree perfectly: a check that
//! the two folders hold the same trials.

use std::collections::BTreeMap;
use std::path::Path;

use super::run::{Posterior, RunSettings, TrialResult, read_settings, read_trials};
use crate::error::Error;
use crate::stats::pearson;

/// Below this a probability counts as this, so its logarithm stays finite
/// (a posterior that underflowed to 0 is as sure as the arithmetic allows).
pub const LEAST_PROBABILITY: f64 = 1e-300;

/// How two runs agree in one condition × stop × model.
#[derive(Clone, Debug, PartialEq)]
pub struct Agreement {
    /// Environment.
    pub environment: String,
    /// The experiment's stop.
    pub stop: f64,
    /// Model (`distance`, `linh`, `paramh`, `bodygen-q<q>`).
    pub model: String,
    /// Trials with this model's posterior at this stop in both runs.
    pub trials: usize,
    /// Share of them whose most probable target is the same.
    pub same_argmax: f64,
    /// Pearson r of ln P over every (trial, shown target).
    pub log_posterior_r: f64,
    /// Mean over trials of ½ Σ |p − q|.
    pub mean_total_variation: f64,
}

/// The first index of the largest value.
fn argmax(p: &[f64]) -> usize {
    p.iter()
        .enumerate()
        .fold(0, |best, (i, &v)| if v > p[best] { i } else { best })
}

/// A run's settings with BodyGen's seed (or the seeds of a pool) and the
/// experiment's description (words for people) left out: what two runs must
/// share to be compared.
pub(super) fn comparable(settings: &RunSettings) -> RunSettings {
    let mut s = settings.clone();
    s.experiment.models.bodygen_seed = 0;
    s.experiment.description.clear();
    s.pooled.clear();
    s
}

/// The BodyGen seeds that the runs in results folders `a` and `b` both drew
/// from: their agreement is then partly that of a draw with itself.
pub fn shared_seeds(a: &Path, b: &Path) -> Result<Vec<u32>, Error> {
    let (sa, sb) = (read_settings(a)?, read_settings(b)?);
    let theirs: Vec<u32> = sb.draws().iter().map(|d| d.seed).collect();
    Ok(sa
        .draws()
        .iter()
        .map(|d| d.seed)
        .filter(|s| theirs.contains(s))
        .collect())
}

/// How the runs in results folders `a` and `b` agree, per condition × stop ×
/// model in the experiment's order. The folders must hold runs of the same
/// experiment, models and settings but for BodyGen's seed; trials finished
/// in only one of them are left out (and counted in the second value
/// returned).
pub fn agreement(a: &Path, b: &Path) -> Result<(Vec<Agreement>, usize), Error> {
    let (sa, sb) = (read_settings(a)?, read_settings(b)?);
    if comparable(&sa) != comparable(&sb) {
        return Err(Error::Invalid(format!(
            "{} and {} hold runs of different settings (beyond BodyGen's seed; {}): compare two runs of one experiment with the same models",
            a.display(),
            b.display(),
            super::run::first_difference(&comparable(&sa), &comparable(&sb))
        )));
    }
    let (ta, tb) = (read_trials(a, &sa)?, read_trials(b, &sb)?);
    let by_name: BTreeMap<&str, &TrialResult> = tb.iter().map(|t| (t.trial.as_str(), t)).collect();
    let pairs: Vec<(&TrialResult, &TrialResult)> = ta
        .iter()
        .filter_map(|t| Some((t, *by_name.get(t.trial.as_str())?)))
        .collect();
    let unmatched = ta.len() + tb.len() - 2 * pairs.len();
    if pairs.is_empty() {
        return Err(Error::Invalid(format!(
            "{} and {} have no finished trial in common",
            a.display(),
            b.display()
        )));
    }
    let mut models: Vec<String> = Vec::new();
    for (t, _) in &pairs {
        for p in &t.posteriors {
            if !models.contains(&p.model) {
                models.push(p.model.clone());
            }
        }
    }
    let find = |t: &'_ TrialResult, stop: f64, model: &str| -> Option<Vec<f64>> {
        t.posteriors
            .iter()
            .find(|p: &&Posterior| p.stop == stop && p.model == model)
            .map(|p| p.probabilities.clone())
    };
    let experiment = &sa.experiment;
    let mut rows = Vec::new();
    for c in &experiment.conditions {
        for &stop in &experiment.stops {
            for model in &models {
                let (mut trials, mut same, mut tv) = (0, 0, 0.0);
                let (mut la, mut lb) = (Vec::new(), Vec::new());
                for (x, y) in pairs.iter().filter(|(x, _)| x.environment == c.environment) {
                    let (Some(p), Some(q)) = (find(x, stop, model), find(y, stop, model)) else {
                        continue;
                    };
                    if p.len() != q.len() {
                        return Err(Error::Invalid(format!(
                            "trial {}: {model} at stop {stop} has {} targets in {} and {} in {}",
                            x.trial,
                            p.len(),
                            a.display(),
                            q.len(),
                            b.display()
                        )));
                    }
                    trials += 1;
                    same += usize::from(argmax(&p) == argmax(&q));
                    tv += 0.5 * p.iter().zip(&q).map(|(u, v)| (u - v).abs()).sum::<f64>();
                    la.extend(p.iter().map(|u| u.max(LEAST_PROBABILITY).ln()));
                    lb.extend(q.iter().map(|v| v.max(LEAST_PROBABILITY).ln()));
                }
                if trials == 0 {
                    continue;
                }
                rows.push(Agreement {
                    environment: c.environment.clone(),
                    stop,
                    model: model.clone(),
                    trials,
                    same_argmax: same as f64 / trials as f64,
                    log_posterior_r: pearson(&la, &lb),
                    mean_total_variation: tv / trials as f64,
                });
            }
        }
    }
    Ok((rows, unmatched))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::Experiment;
    use crate::experiment::run::Posterior;

    /// A results folder with BodyGen seed `seed` whose trials give `model`
    /// the posteriors `posteriors` (one per trial, at the one stop).
    fn folder(name: &str, seed: u32, posteriors: &[Vec<f64>]) -> tempfile::TempDir {
        let tmp = tempfile::Builder::new()
            .prefix(&format!("bodygen-agreement-{name}-"))
            .tempdir()
            .expect("dir");
        let dir = tmp.path();
        let text = "name = \"t\"\nstops = [0.5]\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\ntargets = [1, 2]\n";
        let mut experiment = Experiment::parse(text, "t.toml").expect("parses");
        experiment.models.bodygen_seed = seed;
        let settings = RunSettings::new(&experiment, &["bodygen".to_string()]);
        let json = serde_json::to_string_pretty(&settings).expect("json");
        crate::io::write_file(&dir.join("run.json"), json.as_bytes()).expect("run.json");
        for (t, trial) in experiment.trials().iter().zip(posteriors) {
            let result = TrialResult {
                trial: t.name.clone(),
                experiment: experiment.name.clone(),
                environment: t.environment.clone(),
                actor: t.actor.clone(),
                target: t.target,
                shown: vec![(1, [0.0; 3]), (2, [0.1, 0.0, 0.0]), (3, [0.2, 0.0, 0.0])],
                frames: 10,
                ik_rms: 0.0,
                stops: vec![crate::experiment::run::Stop {
                    fraction: 0.5,
                    stop: 0.5,
                    frame: 0,
                }],
                evidence: Vec::new(),
                heuristic_evidence: Vec::new(),
                posteriors: vec![Posterior {
                    stop: 0.5,
                    model: "bodygen-q10".into(),
                    probabilities: trial.clone(),
                }],
            };
            let json = serde_json::to_string(&result).expect("json");
            let path = dir.join("trials").join(format!("{}.json", t.name));
            crate::io::write_file(&path, json.as_bytes()).expect("trial");
        }
        tmp
    }

    #[test]
    fn two_seeds_compared_by_hand() {
        let a = folder("a", 1, &[vec![0.7, 0.2, 0.1], vec![0.1, 0.5, 0.4]]);
        let b = folder("b", 2, &[vec![0.6, 0.3, 0.1], vec![0.1, 0.4, 0.5]]);
        let (a, b) = (a.path(), b.path());
        let (rows, unmatched) = agreement(a, b).expect("compares");
        assert_eq!((rows.len(), unmatched), (1, 0));
        let r = &rows[0];
        assert_eq!((r.trials, r.model.as_str()), (2, "bodygen-q10"));
        // The first trial keeps its top target, the second does not.
        assert_eq!(r.same_argmax, 0.5);
        // ½ Σ |p − q|: 0.1 in both trials.
        assert!((r.mean_total_variation - 0.1).abs() < 1e-12, "{r:?}");
        let la: Vec<f64> = [0.7, 0.2, 0.1, 0.1, 0.5, 0.4]
            .iter()
            .map(|p: &f64| p.ln())
            .collect();
        let lb: Vec<f64> = [0.6, 0.3, 0.1, 0.1, 0.4, 0.5]
            .iter()
            .map(|p: &f64| p.ln())
            .collect();
        assert_eq!(r.log_posterior_r, pearson(&la, &lb));
        // A run against itself agrees perfectly.
        let (same, _) = agreement(a, a).expect("compares");
        assert_eq!(
            (same[0].same_argmax, same[0].mean_total_variation),
            (1.0, 0.0)
        );
        assert!((same[0].log_posterior_r - 1.0).abs() < 1e-12);
    }

    #[test]
    fn runs_of_other_settings_are_refused() {
        let a = folder("c", 1, &[vec![0.5, 0.5, 0.0]]);
        let b = folder("d", 2, &[vec![0.5, 0.5, 0.0]]);
        let (a, b) = (a.path(), b.path());
        let mut settings = read_settings(b).expect("settings");
        settings.experiment.models.bodygen_runs += 1;
        let json = serde_json::to_string_pretty(&settings).expect("json");
        crate::io::write_file(&b.join("run.json"), json.as_bytes()).expect("run.json");
        let e = agreement(a, b).expect_err("other settings");
        let runs = settings.experiment.models.bodygen_runs;
        let says = format!("experiment.models.bodygen_runs: {}, not {runs}", runs - 1);
        assert!(
            format!("{e}").contains("different settings") && format!("{e}").contains(&says),
            "{e}"
        );
    }

    #[test]
    fn argmax_takes_the_first_of_ties() {
        assert_eq!(argmax(&[0.2, 0.4, 0.4]), 1);
        assert_eq!(argmax(&[1.0]), 0);
    }
}

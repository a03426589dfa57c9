//! Each model at the temperature its own trials favour. Mean P(true target)
//! rewards a sure model: a posterior near one-hot scores its argmax accuracy,
//! one that hedges scores less even where it ranks the true target first.
//! Models shipped with different temperatures (β) are then compared on
//! their temperatures as much as on their evidence, and a model too sure of
//! itself is not penalised for its confident mistakes.
//!
//! Here every model's posterior is tempered, `p' ∝ p^τ` (the same as its β
//! and its log prior times τ), with the τ that maximises the mean
//! log-probability of the true target over the *other* trials: K-fold
//! cross-validation, trial `i` of the results (in experiment order) in fold
//! `i mod K`, one τ per model over every condition and stop (a model's
//! temperature is one of its parameters, not one per stop). Each trial is
//! scored at the τ fitted without it, by mean P(true target) and by mean
//! ln P(true target), and BodyGen is set against each heuristic with the
//! paired bootstrap of `versus.csv` ([`super::scores::margins`]).
//!
//! A posterior whose true target is not among the shown ones is left out:
//! its P(true) is 0 at every τ and says nothing about the temperature.

use argmin::core::{CostFunction, Executor};
use argmin::solver::brent::BrentOpt;
use rand::SeedableRng;

use super::Experiment;
use super::agreement::LEAST_PROBABILITY;
use super::run::TrialResult;
use super::scores::{Change, Margin, RESAMPLES, SEED, margin_verdict, models};
use crate::error::Error;
use crate::stats::{mean, paired_bootstrap};

/// Folds of the cross-validation (fewer when there are fewer trials).
pub const FOLDS: usize = 5;
/// The temperatures searched, as multiples of each model's own.
pub const TEMPERATURES: (f64, f64) = (1e-3, 1e3);

/// One model's fitted temperature.
#[derive(Clone, Debug, PartialEq)]
pub struct Temperature {
    /// Model.
    pub model: String,
    /// τ fitted on every trial.
    pub all: f64,
    /// τ fitted without each fold's trials (what those trials are scored at).
    pub folds: Vec<f64>,
}

/// One condition × stop × model at its cross-validated temperature.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibratedScore {
    /// Environment.
    pub environment: String,
    /// The stop.
    pub stop: f64,
    /// Model.
    pub model: String,
    /// Trials scored.
    pub trials: usize,
    /// Mean P(true target), tempered.
    pub mean_p_correct: f64,
    /// Mean ln P(true target), tempered.
    pub mean_log_p_correct: f64,
}

/// BodyGen against one heuristic, both at their cross-validated
/// temperatures: by P(true target) as `versus.csv` compares them, and by
/// ln P(true target).
#[derive(Clone, Debug, PartialEq)]
pub struct CalibratedMargin {
    /// The condition, stop, models and trials, and the margin by P(true target).
    pub margin: Margin,
    /// ln P(true target) of the BodyGen model less that of the heuristic.
    pub log_p_correct: Change,
}

impl CalibratedMargin {
    /// `ahead`, `behind` or `within-noise` by ln P(true target).
    pub fn log_p_verdict(&self) -> &'static str {
        margin_verdict(&self.log_p_correct)
    }
}

/// What [`calibrate`] finds.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// Per model, in order of first appearance.
    pub temperatures: Vec<Temperature>,
    /// Per condition × stop × model, in experiment order.
    pub scores: Vec<CalibratedScore>,
    /// Every BodyGen model against every heuristic, per condition × stop.
    pub margins: Vec<CalibratedMargin>,
}

/// One posterior to temper: its log-probabilities and where the truth is.
struct Case {
    /// Index of its trial in the results.
    trial: usize,
    /// Index of the condition (environment) in the experiment.
    condition: usize,
    /// Index of the stop in the experiment.
    stop: usize,
    /// ln p over the shown targets, each at least ln [`LEAST_PROBABILITY`].
    log_p: Vec<f64>,
    /// Index of the true target among the shown.
    truth: usize,
}

/// ln of the true target's probability after tempering `log_p` by `tau`:
/// τ l_t − ln Σ exp(τ l).
fn tempered_log_p(log_p: &[f64], truth: usize, tau: f64) -> f64 {
    let max = log_p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let total: f64 = log_p.iter().map(|l| (tau * (l - max)).exp()).sum();
    tau * (log_p[truth] - max) - total.ln()
}

/// Minus the mean tempered ln P(true) of some cases, over x = ln τ.
struct NegativeLogLikelihood<'a>(Vec<&'a Case>);

impl CostFunction for NegativeLogLikelihood<'_> {
    type Param = f64;
    type Output = f64;

    fn cost(&self, x: &f64) -> Result<f64, argmin::core::Error> {
        let tau = x.exp();
        Ok(-mean(
            &self
                .0
                .iter()
                .map(|c| tempered_log_p(&c.log_p, c.truth, tau))
                .collect::<Vec<_>>(),
        ))
    }
}

/// The τ within [`TEMPERATURES`] that maximises the mean ln P(true) of
/// `cases` (1 when there are none). ln P(true) is concave in τ (a linear
/// term less a log-sum-exp), so Brent's method over ln τ finds its maximum.
fn fit_temperature(cases: Vec<&Case>) -> Result<f64, Error> {
    if cases.is_empty() {
        return Ok(1.0);
    }
    let (lo, hi) = (TEMPERATURES.0.ln(), TEMPERATURES.1.ln());
    let solver = BrentOpt::new(lo, hi).set_tolerance(1e-8, 1e-6);
    let result = Executor::new(NegativeLogLikelihood(cases), solver)
        .configure(|s| s.max_iters(200))
        .run()
        .map_err(|e| Error::Invalid(format!("fitting a temperature: {e}")))?;
    Ok(result.state().best_param.unwrap_or(0.0).exp())
}

/// Each model's cross-validated temperature and the scores and margins at
/// it. Needs at least two trials (one to fit on, one to score).
pub fn calibrate(experiment: &Experiment, results: &[TrialResult]) -> Result<Calibration, Error> {
    if results.len() < 2 {
        return Err(Error::Invalid(format!(
            "calibrating the models' temperatures needs at least 2 finished trials (one to fit on, one to score); there are {}",
            results.len()
        )));
    }
    let folds = FOLDS.min(results.len());
    let model_names = models(results);
    // Per model, every posterior that can be scored.
    let mut cases: Vec<Vec<Case>> = model_names.iter().map(|_| Vec::new()).collect();
    for (trial, r) in results.iter().enumerate() {
        let Some(truth) = r.shown.iter().position(|(id, _)| *id == r.target) else {
            continue;
        };
        let Some(condition) = experiment
            .conditions
            .iter()
            .position(|c| c.environment == r.environment)
        else {
            continue;
        };
        for p in &r.posteriors {
            let (Some(m), Some(stop)) = (
                model_names.iter().position(|m| *m == p.model),
                experiment.stops.iter().position(|&s| s == p.stop),
            ) else {
                continue;
            };
            let log_p = p
                .probabilities
                .iter()
                .map(|&x| x.max(LEAST_PROBABILITY).ln())
                .collect();
            cases[m].push(Case {
                trial,
                condition,
                stop,
                log_p,
                truth,
            });
        }
    }
    let mut temperatures = Vec::new();
    // Per model and case, the tempered (P, ln P) at the τ fitted without its fold.
    let mut tempered: Vec<Vec<(f64, f64)>> = Vec::new();
    for (name, model_cases) in model_names.iter().zip(&cases) {
        let all = fit_temperature(model_cases.iter().collect())?;
        let mut per_fold = Vec::with_capacity(folds);
        for k in 0..folds {
            per_fold.push(fit_temperature(
                model_cases
                    .iter()
                    .filter(|c| c.trial % folds != k)
                    .collect(),
            )?);
        }
        tempered.push(
            model_cases
                .iter()
                .map(|c| {
                    let l = tempered_log_p(&c.log_p, c.truth, per_fold[c.trial % folds]);
                    (l.exp(), l)
                })
                .collect(),
        );
        temperatures.push(Temperature {
            model: name.clone(),
            all,
            folds: per_fold,
        });
    }
    // Per model, condition and stop: (trial, P, ln P).
    let cell = |m: usize, condition: usize, stop: usize| -> Vec<(usize, f64, f64)> {
        cases[m]
            .iter()
            .zip(&tempered[m])
            .filter(|(c, _)| c.condition == condition && c.stop == stop)
            .map(|(c, &(p, l))| (c.trial, p, l))
            .collect()
    };
    let (bodygen, heuristics): (Vec<usize>, Vec<usize>) =
        (0..model_names.len()).partition(|&m| model_names[m].starts_with("bodygen"));
    let mut scores = Vec::new();
    let mut margins = Vec::new();
    for (ci, c) in experiment.conditions.iter().enumerate() {
        for (si, &stop) in experiment.stops.iter().enumerate() {
            for (m, name) in model_names.iter().enumerate() {
                let here = cell(m, ci, si);
                if here.is_empty() {
                    continue;
                }
                scores.push(CalibratedScore {
                    environment: c.environment.clone(),
                    stop,
                    model: name.clone(),
                    trials: here.len(),
                    mean_p_correct: mean(&here.iter().map(|x| x.1).collect::<Vec<_>>()),
                    mean_log_p_correct: mean(&here.iter().map(|x| x.2).collect::<Vec<_>>()),
                });
            }
            for &b in &bodygen {
                let ours = cell(b, ci, si);
                for &h in &heuristics {
                    let theirs = cell(h, ci, si);
                    let (mut dp, mut dl) = (Vec::new(), Vec::new());
                    for &(trial, p, l) in &ours {
                        if let Some(&(_, q, k)) = theirs.iter().find(|x| x.0 == trial) {
                            dp.push(p - q);
                            dl.push(l - k);
                        }
                    }
                    if dp.is_empty() {
                        continue;
                    }
                    // The same resampling of trials for both measures.
                    let mut rng = rand::rngs::StdRng::seed_from_u64(SEED);
                    let p_correct = paired_bootstrap(&dp, RESAMPLES, &mut rng);
                    let mut rng = rand::rngs::StdRng::seed_from_u64(SEED);
                    let log_p_correct = paired_bootstrap(&dl, RESAMPLES, &mut rng);
                    margins.push(CalibratedMargin {
                        margin: Margin {
                            environment: c.environment.clone(),
                            stop,
                            model: model_names[b].clone(),
                            against: model_names[h].clone(),
                            trials: dp.len(),
                            p_correct,
                        },
                        log_p_correct,
                    });
                }
            }
        }
    }
    Ok(Calibration {
        temperatures,
        scores,
        margins,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tempering_by_hand() {
        // p = (0.5, 0.25, 0.25): τ 1 gives ln 0.5; τ 2 gives 0.25 / 0.375;
        // τ 0 gives the uniform 1/3.
        let log_p = [0.5_f64.ln(), 0.25_f64.ln(), 0.25_f64.ln()];
        assert!((tempered_log_p(&log_p, 0, 1.0) - 0.5_f64.ln()).abs() < 1e-12);
        assert!((tempered_log_p(&log_p, 0, 2.0) - (0.25_f64 / 0.375).ln()).abs() < 1e-12);
        assert!((tempered_log_p(&log_p, 1, 0.0) - (1.0_f64 / 3.0).ln()).abs() < 1e-12);
    }

    /// Cases of two targets whose log-odds for the truth are `margins`.
    fn two_target_cases(margins: &[f64]) -> Vec<Case> {
        margins
            .iter()
            .enumerate()
            .map(|(trial, &d)| Case {
                trial,
                condition: 0,
                stop: 0,
                log_p: vec![0.0, -d],
                truth: 0,
            })
            .collect()
    }

    #[test]
    fn the_fitted_temperature_is_the_logistic_maximum_likelihood() {
        // Two targets, log-odds d for the truth in 3 cases and −d in 1: the
        // likelihood 3 ln σ(τd) + ln σ(−τd) is greatest where σ(τd) = 3/4,
        // τ = ln 3 / d.
        let d = 2.0;
        let cases = two_target_cases(&[d, d, d, -d]);
        let tau = fit_temperature(cases.iter().collect()).expect("fits");
        assert!((tau - 3.0_f64.ln() / d).abs() < 1e-4, "τ {tau}");
    }

    /// 40 trials of two targets, in 5 folds of 8 (trial i in fold i mod 5,
    /// so every fold holds the same mix). A heuristic shipped sure of
    /// itself, P(true) 0.99 or 0.01, is right in 6 of each 8; BodyGen,
    /// P(true) 0.8 or 0.2, in 7 of each 8, wrong where the heuristic is
    /// right. As shipped the heuristic leads in mean P(true), 0.745 against
    /// 0.725. Tempered, each fold's τ makes P(true) of a right answer the
    /// share of right answers in the other folds: 0.75 and 0.875, so means
    /// of 0.625 and 0.78125, at τ = ln 3 / ln 99 and ln 7 / ln 4.
    #[test]
    fn an_overconfident_heuristic_loses_its_lead_at_fitted_temperatures() {
        use super::super::run::Posterior;
        let experiment = super::super::run::standing_experiment(&[0.5]);
        let results: Vec<TrialResult> = (0..40)
            .map(|i| {
                let within_fold = i / 5;
                let posterior = |model: &str, p: f64| Posterior {
                    stop: 0.5,
                    model: model.into(),
                    probabilities: vec![p, 1.0 - p],
                };
                super::super::run::two_target_trial(
                    &format!("standing-male-t{i:02}"),
                    vec![
                        posterior("linh", if within_fold < 2 { 0.01 } else { 0.99 }),
                        posterior("bodygen-q10", if within_fold == 2 { 0.2 } else { 0.8 }),
                    ],
                )
            })
            .collect();
        let shipped = super::super::scores::margins(&experiment, &results);
        assert!((shipped[0].p_correct.mean - (0.725 - 0.745)).abs() < 1e-12);
        let c = calibrate(&experiment, &results).expect("calibrates");
        let close = |a: f64, b: f64| (a - b).abs() < 1e-4;
        let linh = 3.0_f64.ln() / 99.0_f64.ln();
        let bodygen = 7.0_f64.ln() / 4.0_f64.ln();
        assert_eq!(c.temperatures.len(), 2);
        assert!(c.temperatures[0].folds.iter().all(|&t| close(t, linh)));
        assert!(close(c.temperatures[1].all, bodygen));
        let score = |m: &str| c.scores.iter().find(|s| s.model == m).expect("scored");
        assert!(close(score("linh").mean_p_correct, 0.625));
        assert!(close(score("bodygen-q10").mean_p_correct, 0.78125));
        let log_p = 0.75 * 0.75_f64.ln() + 0.25 * 0.25_f64.ln();
        assert!(close(score("linh").mean_log_p_correct, log_p));
        assert_eq!(c.margins.len(), 1);
        let m = &c.margins[0].margin;
        assert!(close(m.p_correct.mean, 0.15625));
        assert_eq!(
            (m.against.as_str(), m.verdict(), m.trials),
            ("linh", "ahead", 40)
        );
        // By ln P: per fold 5 both right, 2 only BodyGen right, 1 only LinH.
        let (right, wrong) = ((0.875_f64 / 0.75).ln(), (0.125_f64 / 0.75).ln());
        let only_bodygen = (0.875_f64 / 0.25).ln();
        let by_log = (5.0 * right + 2.0 * only_bodygen + wrong) / 8.0;
        assert!(close(c.margins[0].log_p_correct.mean, by_log));
        // One trial cannot be both fitted on and scored.
        assert!(calibrate(&experiment, &results[..1]).is_err());
    }

    #[test]
    fn a_model_always_right_is_sharpened_until_it_is_sure() {
        // The likelihood rises towards 1 without end; Brent's method stops
        // where it is 1 to the arithmetic's precision.
        let cases = two_target_cases(&[1.0, 0.5, 2.0]);
        let tau = fit_temperature(cases.iter().collect()).expect("fits");
        assert!(tau > 50.0, "τ {tau}");
        for c in &cases {
            assert!(tempered_log_p(&c.log_p, c.truth, tau) > -1e-9, "τ {tau}");
        }
        assert_eq!(fit_temperature(Vec::new()).expect("fits"), 1.0);
    }
}

//! Every answer's log-likelihood under every model, one by one: what model
//! comparison by PSIS-LOO or WAIC (ArviZ's `loo`, `compare`) takes.
//!
//! Two views of the same answers:
//!
//! - [`pointwise`]: each answer under its subject's training fit (the fit
//!   of the odd targets). The even targets' answers were held out of that
//!   fit, and are marked so: their sum per subject and model is the
//!   subject's test log-likelihood, the rest sum to the training fit's own.
//!   `bodygen fit` writes this as `pointwise.csv`.
//! - [`draws`]: each answer under `draws` bootstrap refits of its subject's
//!   fit to all of its answers (each subject's answers resampled with
//!   replacement, β and ε refitted at the fit's grid point, which is held).
//!   The refits stand in for posterior draws, which a maximum-likelihood fit
//!   does not have; ArviZ's PSIS then estimates each answer's held-out
//!   log-likelihood from them.

use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use super::analysis::{FitReport, is_training};
use super::mle::{Params, answer_probability, fit_continuous};
use super::responses::{Observation, Observations};
use super::stimuli::{Family, Stimuli};
use crate::error::Error;

/// One answer's log-likelihood under one model's training fit.
#[derive(Clone, Debug, PartialEq)]
pub struct Pointwise {
    /// Index into [`Observations::observations`].
    pub answer: usize,
    /// The model.
    pub family: Family,
    /// Whether the answer was held out of the fit (an even target).
    pub held_out: bool,
    /// ln P(answer | the subject's training fit).
    pub log_likelihood: f64,
}

/// ln P(answer `o` | `family` with `params`).
fn answer_log_likelihood(
    stimuli: &Stimuli,
    family: Family,
    params: &Params,
    o: &Observation,
) -> f64 {
    let costs = stimuli.stimuli[o.stimulus].costs(family, params.grid, o.stop);
    answer_probability(costs, params.beta, params.lapse, o.choice).ln()
}

/// The fit of `subject` × `family` in `report`.
fn subject_fit<'r>(
    report: &'r FitReport,
    answers: &Observations,
    subject: usize,
    family: Family,
) -> Result<&'r super::analysis::SubjectFit, Error> {
    let id = &answers.subjects[subject];
    report
        .subjects
        .iter()
        .find(|s| &s.subject == id && s.all.family == family)
        .ok_or_else(|| {
            Error::Invalid(format!(
                "the fit has no {} fit of subject {id}",
                family.name()
            ))
        })
}

/// Every answer under every model's training fit of its subject, answer-major.
pub fn pointwise(
    stimuli: &Stimuli,
    answers: &Observations,
    report: &FitReport,
) -> Result<Vec<Pointwise>, Error> {
    let mut out = Vec::with_capacity(answers.observations.len() * report.families.len());
    for (i, o) in answers.observations.iter().enumerate() {
        for &family in &report.families {
            let fit = subject_fit(report, answers, o.subject, family)?;
            out.push(Pointwise {
                answer: i,
                family,
                held_out: !is_training(stimuli, o),
                log_likelihood: answer_log_likelihood(stimuli, family, &fit.train.params, o),
            });
        }
    }
    Ok(out)
}

/// One model's bootstrap draws.
#[derive(Clone, Debug, PartialEq)]
pub struct Draws {
    /// The model.
    pub family: Family,
    /// Per draw, per subject: β.
    pub beta: Vec<Vec<f64>>,
    /// Per draw, per subject: the lapse rate ε.
    pub lapse: Vec<Vec<f64>>,
    /// Per draw, per answer (in file order): ln P(answer | the draw).
    pub log_likelihood: Vec<Vec<f64>>,
}

/// Most draws per model.
pub const MAX_DRAWS: usize = 10_000;

/// `draws` bootstrap refits of every subject under every model (see the
/// module docs); reproducible from `seed`.
pub fn draws(
    stimuli: &Stimuli,
    answers: &Observations,
    report: &FitReport,
    draws: usize,
    seed: u64,
) -> Result<Vec<Draws>, Error> {
    if !(2..=MAX_DRAWS).contains(&draws) {
        return Err(Error::Usage(format!(
            "draws {draws}: needs 2 to {MAX_DRAWS} (PSIS needs more than one)"
        )));
    }
    let subjects = answers.subjects.len();
    let mine: Vec<Vec<usize>> = (0..subjects)
        .map(|s| {
            (0..answers.observations.len())
                .filter(|&i| answers.observations[i].subject == s)
                .collect()
        })
        .collect();
    let mut out = Vec::new();
    for (f, &family) in report.families.iter().enumerate() {
        // Per subject: its draws of (β, ε) at its fit's grid point.
        let per_subject: Vec<Vec<Params>> = (0..subjects)
            .into_par_iter()
            .map(|s| -> Result<Vec<Params>, Error> {
                let grid = subject_fit(report, answers, s, family)?.all.params.grid;
                let data: Vec<(&[f64], usize)> = mine[s]
                    .iter()
                    .map(|&i| {
                        let o = &answers.observations[i];
                        (
                            stimuli.stimuli[o.stimulus].costs(family, grid, o.stop),
                            o.choice,
                        )
                    })
                    .collect();
                let key = seed ^ ((f as u64) << 48) ^ ((s as u64) << 16);
                let mut rng = rand::rngs::StdRng::seed_from_u64(key);
                Ok((0..draws)
                    .map(|_| {
                        let resampled: Vec<(&[f64], usize)> = (0..data.len())
                            .map(|_| data[rng.random_range(0..data.len())])
                            .collect();
                        let (beta, lapse, _) = fit_continuous(&resampled);
                        Params { grid, beta, lapse }
                    })
                    .collect())
            })
            .collect::<Result<_, _>>()?;
        let log_likelihood = (0..draws)
            .map(|d| {
                answers
                    .observations
                    .iter()
                    .map(|o| answer_log_likelihood(stimuli, family, &per_subject[o.subject][d], o))
                    .collect()
            })
            .collect();
        let column = |get: fn(&Params) -> f64| -> Vec<Vec<f64>> {
            (0..draws)
                .map(|d| per_subject.iter().map(|p| get(&p[d])).collect())
                .collect()
        };
        out.push(Draws {
            family,
            beta: column(|p| p.beta),
            lapse: column(|p| p.lapse),
            log_likelihood,
        });
    }
    Ok(out)
}

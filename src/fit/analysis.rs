//! `bodygen fit`: every model fitted to the answers, cross-validated the
//! paper's way, per subject and per target, and — when the answers come from
//! synthetic observers — how well the fits recover the truth.
//!
//! - **Split**: answers to stimuli with odd target ids train, even ones test;
//!   the same split for every model.
//! - **Group fits** (`group.csv`, `crossval.csv`): per condition × model, one
//!   fit to every subject's training answers (all stops pooled); the test
//!   answers' log-likelihood per answer per condition × stop × model, with a
//!   95 % bootstrap interval (percentiles of 1000 resamples of the answers).
//! - **Subjects** (`subjects.csv`): per subject × model, a fit to the
//!   subject's training answers and its log-likelihood on their test answers
//!   (the best model is the one with the highest), and a fit to all of the
//!   subject's answers (the parameters to compare with the truth; AIC).
//! - **Targets** (`targets.csv`): per condition × target × model, the
//!   log-likelihood per answer with the parameters fitted to the *other*
//!   half of the targets (two folds), so every target is scored out of sample.
//! - **Recovery** (`recovery.csv`, with `--truth`): each subject's best model
//!   against the one that generated it, and per model the correlation of the
//!   fitted β with the true β.

use std::collections::BTreeMap;

use rayon::prelude::*;

use super::mle::{Fit, fit, log_likelihood};
use super::observers::Subject;
use super::responses::{Observation, Observations};
use super::stimuli::{Family, Stimuli};
use crate::error::Error;
use crate::stats::{bootstrap_mean, mean, pearson};

/// Most bootstrap resamples per interval (100 000 already gives the 2.5 %
/// quantile to a few parts in a thousand; more only fills memory).
pub const MAX_BOOTSTRAP: usize = 100_000;

/// Settings of an analysis.
#[derive(Clone, Copy, Debug)]
pub struct FitOptions {
    /// Bootstrap resamples per interval.
    pub bootstrap: usize,
    /// Seed of the resampling.
    pub seed: u64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            bootstrap: 1000,
            seed: 1,
        }
    }
}

/// A group fit of one model in one condition.
#[derive(Clone, Debug)]
pub struct GroupFit {
    /// Condition.
    pub condition: String,
    /// The fit to the training answers.
    pub fit: Fit,
    /// Test answers and their total log-likelihood.
    pub test_answers: usize,
    /// See `test_answers`.
    pub test_log_likelihood: f64,
}

/// One cell of the cross-validated comparison.
#[derive(Clone, Debug)]
pub struct CvCell {
    /// Condition.
    pub condition: String,
    /// The experiment's stop.
    pub stop: f64,
    /// Model.
    pub family: Family,
    /// Test answers.
    pub answers: usize,
    /// Mean log-likelihood per test answer, nats.
    pub mean: f64,
    /// 95 % bootstrap interval of `mean`.
    pub low: f64,
    /// See `low`.
    pub high: f64,
    /// Mean log-probability of a random guess, nats.
    pub chance: f64,
}

/// One subject's fits of one model.
#[derive(Clone, Debug)]
pub struct SubjectFit {
    /// Subject id.
    pub subject: String,
    /// Fitted to the training answers.
    pub train: Fit,
    /// Test answers and their log-likelihood under `train`.
    pub test_answers: usize,
    /// See `test_answers`.
    pub test_log_likelihood: f64,
    /// Fitted to all the subject's answers.
    pub all: Fit,
}

impl SubjectFit {
    /// Akaike's criterion of the fit to all answers (parameters: β, ε and the grid's, if any).
    pub fn aic(&self, stimuli: &Stimuli) -> f64 {
        let k = 2 + usize::from(stimuli.grid(self.all.family).len() > 1);
        2.0 * k as f64 - 2.0 * self.all.log_likelihood
    }
}

/// One target's out-of-sample score under one model.
#[derive(Clone, Debug)]
pub struct TargetFit {
    /// Condition.
    pub condition: String,
    /// Target id.
    pub target: usize,
    /// Model.
    pub family: Family,
    /// Answers.
    pub answers: usize,
    /// Mean log-likelihood per answer, nats.
    pub mean: f64,
}

/// How well one model's parameters are recovered, over the subjects it generated.
#[derive(Clone, Copy, Debug)]
pub struct ParameterRecovery {
    /// The generating model.
    pub family: Family,
    /// Its subjects.
    pub subjects: usize,
    /// Pearson r of the fitted β (all answers) with the true β.
    pub beta_r: f64,
    /// The same of ln β (the subjects' β are log-uniform).
    pub log_beta_r: f64,
    /// Pearson r of ln(β · (α + 1)) (LinH, ParamH; ln β for the others): the
    /// scale of the summed distances, which is identified even where α is not
    /// (the windows' distances are nearly proportional to one another).
    pub log_scale_r: f64,
    /// Share whose discrete parameter was found exactly.
    pub grid_exact: f64,
}

/// How well the subjects' fits recover the truth.
#[derive(Clone, Debug)]
pub struct Recovery {
    /// Per subject: (id, true model, best by test log-likelihood, best by AIC).
    pub subjects: Vec<(String, Family, Family, Family)>,
    /// Per true model: its parameters' recovery.
    pub parameters: Vec<ParameterRecovery>,
}

impl Recovery {
    /// Share of subjects whose best model (by test log-likelihood; by AIC) is the true one.
    pub fn rates(&self) -> (f64, f64) {
        let n = self.subjects.len().max(1) as f64;
        let cv = self.subjects.iter().filter(|s| s.1 == s.2).count() as f64 / n;
        let aic = self.subjects.iter().filter(|s| s.1 == s.3).count() as f64 / n;
        (cv, aic)
    }
}

/// Everything `bodygen fit` computes.
#[derive(Clone, Debug)]
pub struct FitReport {
    /// Models fitted, in table order.
    pub families: Vec<Family>,
    /// Group fits.
    pub group: Vec<GroupFit>,
    /// Cross-validated comparison.
    pub cells: Vec<CvCell>,
    /// Subject fits (subject-major, models in `families` order).
    pub subjects: Vec<SubjectFit>,
    /// Target scores.
    pub targets: Vec<TargetFit>,
    /// Recovery, when the truth is known.
    pub recovery: Option<Recovery>,
}

impl FitReport {
    /// Per subject: its fits (in `families` order) and its best model by test
    /// log-likelihood and by AIC.
    pub fn subjects_best<'a>(
        &'a self,
        stimuli: &Stimuli,
    ) -> Vec<(&'a [SubjectFit], Family, Family)> {
        self.subjects
            .chunks(self.families.len().max(1))
            .map(|chunk| {
                let fits: Vec<&SubjectFit> = chunk.iter().collect();
                let (by_test, by_aic) = best_models(stimuli, &fits);
                (chunk, by_test, by_aic)
            })
            .collect()
    }
}

/// Training answers: odd target ids.
pub fn is_training(stimuli: &Stimuli, o: &Observation) -> bool {
    stimuli.stimuli[o.stimulus].target % 2 == 1
}

/// A fit as `bodygen fit` (and the Python package's `fit`) makes it from
/// files: the stimuli of the results folders (one run, or runs of one
/// experiment made apart, [`Stimuli::load_all`]), the answers checked
/// against them, and with `truth` (from `bodygen observers`) the subjects'
/// true models for recovery; then [`analyse`].
pub fn analyse_files<P: AsRef<std::path::Path>>(
    results: &[P],
    responses: &std::path::Path,
    truth: Option<&std::path::Path>,
    options: &FitOptions,
) -> Result<(Stimuli, Observations, FitReport), Error> {
    let stimuli = Stimuli::load_all(results)?;
    let answers = super::responses::read(responses, &stimuli)?;
    let truth = truth
        .map(|t| super::observers::read_truth(t, &stimuli))
        .transpose()?;
    let report = analyse(&stimuli, &answers, truth.as_deref(), options)?;
    Ok((stimuli, answers, report))
}

/// Runs the analysis.
pub fn analyse(
    stimuli: &Stimuli,
    answers: &Observations,
    truth: Option<&[Subject]>,
    options: &FitOptions,
) -> Result<FitReport, Error> {
    if !(1..=MAX_BOOTSTRAP).contains(&options.bootstrap) {
        return Err(Error::Usage(format!(
            "bootstrap {}: needs 1 to {MAX_BOOTSTRAP} resamples",
            options.bootstrap
        )));
    }
    let families = stimuli.families();
    let obs = &answers.observations;
    let conditions = stimuli.conditions();
    let in_condition = |c: &str, o: &Observation| stimuli.stimuli[o.stimulus].condition == c;

    // Group fits: per condition × model × fold (0: odd targets train, 1: even).
    let jobs: Vec<(usize, Family, bool)> = conditions
        .iter()
        .enumerate()
        .flat_map(|(c, _)| {
            families
                .iter()
                .flat_map(move |&f| [(c, f, true), (c, f, false)])
        })
        .collect();
    let folds: Vec<Fit> = jobs
        .par_iter()
        .map(|&(c, f, odd)| {
            let train: Vec<Observation> = obs
                .iter()
                .copied()
                .filter(|o| in_condition(&conditions[c], o) && is_training(stimuli, o) == odd)
                .collect();
            fit(stimuli, f, &train)
        })
        .collect::<Result<_, _>>()?;
    let fold = |c: usize, f: Family, odd: bool| -> &Fit {
        let i = jobs
            .iter()
            .position(|j| *j == (c, f, odd))
            .expect("every condition × model × fold was fitted");
        &folds[i]
    };

    let mut group = Vec::new();
    let mut cells = Vec::new();
    let mut targets = Vec::new();
    for (c, condition) in conditions.iter().enumerate() {
        for &f in &families {
            let train = fold(c, f, true);
            let test: Vec<Observation> = obs
                .iter()
                .copied()
                .filter(|o| in_condition(condition, o) && !is_training(stimuli, o))
                .collect();
            group.push(GroupFit {
                condition: condition.clone(),
                fit: *train,
                test_answers: test.len(),
                test_log_likelihood: log_likelihood(stimuli, f, &train.params, &test),
            });
            for (k, &stop) in stimuli.stops.iter().enumerate() {
                let here: Vec<f64> = test
                    .iter()
                    .filter(|o| o.stop == k)
                    .map(|o| log_likelihood(stimuli, f, &train.params, std::slice::from_ref(o)))
                    .collect();
                if here.is_empty() {
                    continue;
                }
                let chance = test
                    .iter()
                    .filter(|o| o.stop == k)
                    .map(|o| -(stimuli.stimuli[o.stimulus].shown.len() as f64).ln())
                    .sum::<f64>()
                    / here.len() as f64;
                let seed = options.seed ^ ((c as u64) << 40 | (k as u64) << 20 | f as u64);
                let (low, high) = bootstrap_mean(&here, options.bootstrap, seed);
                cells.push(CvCell {
                    condition: condition.clone(),
                    stop,
                    family: f,
                    answers: here.len(),
                    mean: mean(&here),
                    low,
                    high,
                    chance,
                });
            }
            // Targets, each scored with the fold that did not see it.
            let mut ids: Vec<usize> = stimuli
                .stimuli
                .iter()
                .filter(|s| &s.condition == condition)
                .map(|s| s.target)
                .collect();
            ids.sort_unstable();
            ids.dedup();
            for target in ids {
                let params = fold(c, f, target % 2 == 0).params;
                let here: Vec<Observation> = obs
                    .iter()
                    .copied()
                    .filter(|o| {
                        let s = &stimuli.stimuli[o.stimulus];
                        &s.condition == condition && s.target == target
                    })
                    .collect();
                if here.is_empty() {
                    continue;
                }
                targets.push(TargetFit {
                    condition: condition.clone(),
                    target,
                    family: f,
                    answers: here.len(),
                    mean: log_likelihood(stimuli, f, &params, &here) / here.len() as f64,
                });
            }
        }
    }

    let per_subject: Vec<(usize, Family)> = (0..answers.subjects.len())
        .flat_map(|s| families.iter().map(move |&f| (s, f)))
        .collect();
    let subjects: Vec<SubjectFit> = per_subject
        .par_iter()
        .map(|&(s, f)| -> Result<SubjectFit, Error> {
            let mine: Vec<Observation> = obs.iter().copied().filter(|o| o.subject == s).collect();
            let (train, test): (Vec<Observation>, Vec<Observation>) =
                mine.iter().partition(|o| is_training(stimuli, o));
            let train_fit = fit(stimuli, f, &train)?;
            Ok(SubjectFit {
                subject: answers.subjects[s].clone(),
                test_answers: test.len(),
                test_log_likelihood: log_likelihood(stimuli, f, &train_fit.params, &test),
                train: train_fit,
                all: fit(stimuli, f, &mine)?,
            })
        })
        .collect::<Result<_, _>>()?;

    let recovery = truth
        .map(|truth| recover(stimuli, &families, &subjects, truth))
        .transpose()?;
    Ok(FitReport {
        families,
        group,
        cells,
        subjects,
        targets,
        recovery,
    })
}

/// The best model of `subject` by test log-likelihood and by AIC.
pub fn best_models(stimuli: &Stimuli, fits: &[&SubjectFit]) -> (Family, Family) {
    let by_test = fits
        .iter()
        .max_by(|a, b| a.test_log_likelihood.total_cmp(&b.test_log_likelihood))
        .expect("a subject has fits");
    let by_aic = fits
        .iter()
        .min_by(|a, b| a.aic(stimuli).total_cmp(&b.aic(stimuli)))
        .expect("a subject has fits");
    (by_test.all.family, by_aic.all.family)
}

fn recover(
    stimuli: &Stimuli,
    families: &[Family],
    subjects: &[SubjectFit],
    truth: &[Subject],
) -> Result<Recovery, Error> {
    let mut rows = Vec::new();
    // Per true model, per subject: [true β, fitted β, true scale, fitted scale], grid found.
    let mut pairs: BTreeMap<Family, Vec<([f64; 4], bool)>> = BTreeMap::new();
    let scale = |f: Family, p: &super::mle::Params| match f {
        Family::LinH | Family::ParamH => p.beta * (stimuli.grid(f)[p.grid] + 1) as f64,
        _ => p.beta,
    };
    for (i, t) in truth.iter().enumerate() {
        let fits: Vec<&SubjectFit> = subjects.iter().filter(|s| s.subject == t.name).collect();
        if fits.is_empty() {
            // `read_truth` keeps the file's order, a subject a row after the header.
            return Err(Error::Invalid(format!(
                "the truth's line {} names subject {}, who has no answers",
                i + 2,
                t.name
            )));
        }
        let (cv, aic) = best_models(stimuli, &fits);
        rows.push((t.name.clone(), t.family, cv, aic));
        if let Some(own) = fits.iter().find(|s| s.all.family == t.family) {
            pairs.entry(t.family).or_default().push((
                [
                    t.params.beta,
                    own.all.params.beta,
                    scale(t.family, &t.params),
                    scale(t.family, &own.all.params),
                ],
                own.all.params.grid == t.params.grid,
            ));
        }
    }
    let parameters = families
        .iter()
        .filter_map(|f| {
            let p = pairs.get(f)?;
            let column = |k: usize| -> Vec<f64> { p.iter().map(|r| r.0[k]).collect() };
            let ln = |v: Vec<f64>| v.iter().map(|x| x.ln()).collect::<Vec<f64>>();
            Some(ParameterRecovery {
                family: *f,
                subjects: p.len(),
                beta_r: pearson(&column(0), &column(1)),
                log_beta_r: pearson(&ln(column(0)), &ln(column(1))),
                log_scale_r: pearson(&ln(column(2)), &ln(column(3))),
                grid_exact: p.iter().filter(|q| q.1).count() as f64 / p.len() as f64,
            })
        })
        .collect();
    Ok(Recovery {
        subjects: rows,
        parameters,
    })
}

//! Synthetic observers: simulated subjects, each following one model with
//! its own parameters and lapse rate, answering every stimulus once at a
//! stop drawn at random (like the paper's subjects), so that fitting can be
//! run end to end and model recovery measured.
//!
//! Per subject (all drawn from `seed` and the subject's number):
//! - the model: the mix's shares apportioned to whole subjects (largest
//!   remainders), in the mix's order;
//! - the discrete parameter: uniform over the model's grid;
//! - β: log-uniform over [2, 10] × the model's reference β, which is 1 / the
//!   median spread (sd) of its costs over the stimuli and stops at that grid
//!   point — so the answers are neither random nor all the same;
//! - the lapse rate: uniform over [0, 0.1].

use rand::{Rng, SeedableRng};

use super::mle::{Params, softmax};
use super::responses::Response;
use super::stimuli::{Family, Stimuli};
use crate::error::Error;

/// The range of a subject's β, in units of the model's reference β: from
/// answers that favour the model's best targets mildly (2) to ones that
/// nearly always pick its favourite (10).
pub const BETA_RANGE: (f64, f64) = (2.0, 10.0);

/// Shares of subjects per model.
#[derive(Clone, Debug, PartialEq)]
pub struct Mix(pub Vec<(Family, f64)>);

impl Mix {
    /// Parses `bodygen:0.4,paramh:0.3,…`.
    pub fn parse(text: &str) -> Result<Mix, Error> {
        let mut shares = Vec::new();
        for part in text.split(',').filter(|p| !p.trim().is_empty()) {
            let (name, share) = part.split_once(':').ok_or_else(|| {
                Error::Invalid(format!(
                    "--mix {text}: expected model:share, got \"{part}\""
                ))
            })?;
            let family = Family::parse(name)?;
            let share: f64 = share
                .trim()
                .parse()
                .ok()
                .filter(|s: &f64| s.is_finite() && *s >= 0.0)
                .ok_or_else(|| {
                    Error::Invalid(format!(
                        "--mix {text}: the share of {name} must be a number ≥ 0"
                    ))
                })?;
            if shares.iter().any(|(f, _)| *f == family) {
                return Err(Error::Invalid(format!(
                    "--mix {text}: {name} appears twice"
                )));
            }
            shares.push((family, share));
        }
        if shares.iter().map(|(_, s)| s).sum::<f64>() <= 0.0 {
            return Err(Error::Invalid(format!(
                "--mix {text}: no model has a share"
            )));
        }
        Ok(Mix(shares))
    }

    /// How many of `subjects` follow each model (largest remainders).
    pub fn apportion(&self, subjects: usize) -> Vec<(Family, usize)> {
        let total: f64 = self.0.iter().map(|(_, s)| s).sum();
        let exact: Vec<f64> = self
            .0
            .iter()
            .map(|(_, s)| s / total * subjects as f64)
            .collect();
        let mut counts: Vec<usize> = exact.iter().map(|x| x.floor() as usize).collect();
        let mut order: Vec<usize> = (0..exact.len()).collect();
        order.sort_by(|&a, &b| {
            (exact[b] - exact[b].floor()).total_cmp(&(exact[a] - exact[a].floor()))
        });
        let mut left = subjects - counts.iter().sum::<usize>();
        for i in order {
            if left == 0 {
                break;
            }
            counts[i] += 1;
            left -= 1;
        }
        self.0.iter().map(|(f, _)| *f).zip(counts).collect()
    }
}

/// A simulated subject.
#[derive(Clone, Debug, PartialEq)]
pub struct Subject {
    /// Id (`s01`, …).
    pub name: String,
    /// The model it follows.
    pub family: Family,
    /// Its parameters.
    pub params: Params,
}

/// The reference β of `family` at grid index `g`: 1 / the median spread of its costs.
pub fn reference_beta(stimuli: &Stimuli, family: Family, g: usize) -> f64 {
    let mut spreads: Vec<f64> = Vec::new();
    for s in &stimuli.stimuli {
        for k in 0..stimuli.stops.len() {
            let d = s.costs(family, g, k);
            let mean = d.iter().sum::<f64>() / d.len() as f64;
            let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
            if sd > 0.0 {
                spreads.push(sd);
            }
        }
    }
    if spreads.is_empty() {
        return 1.0;
    }
    spreads.sort_by(f64::total_cmp);
    1.0 / spreads[spreads.len() / 2]
}

/// Most simulated observers in one call (each answers every stimulus).
pub const MAX_SUBJECTS: usize = 100_000;

/// Simulates `subjects` observers of `stimuli` mixed as `mix`.
pub fn simulate(
    stimuli: &Stimuli,
    subjects: usize,
    mix: &Mix,
    seed: u64,
) -> Result<(Vec<Subject>, Vec<Response>), Error> {
    if !(1..=MAX_SUBJECTS).contains(&subjects) {
        return Err(Error::Usage(format!(
            "{subjects} subjects: needs 1 to {MAX_SUBJECTS}"
        )));
    }
    for (f, _) in &mix.0 {
        if !stimuli.grids.contains_key(f) {
            return Err(Error::Invalid(format!(
                "--mix has {}, but the results were run without it",
                f.name()
            )));
        }
    }
    // Each model's reference β per grid value, computed once for all its subjects.
    let references: std::collections::BTreeMap<Family, Vec<f64>> = mix
        .0
        .iter()
        .map(|&(f, _)| {
            let per_grid = (0..stimuli.grid(f).len())
                .map(|g| reference_beta(stimuli, f, g))
                .collect();
            (f, per_grid)
        })
        .collect();
    let width = subjects.to_string().len().max(2);
    let mut people = Vec::new();
    let mut answers = Vec::new();
    let mut number = 0;
    for (family, count) in mix.apportion(subjects) {
        for _ in 0..count {
            number += 1;
            let mut rng = rand::rngs::StdRng::seed_from_u64(
                seed ^ (number as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15),
            );
            let grid = rng.random_range(0..stimuli.grid(family).len());
            let beta = references[&family][grid]
                * (rng.random_range(BETA_RANGE.0.ln()..BETA_RANGE.1.ln())).exp();
            let lapse = rng.random_range(0.0..0.1);
            let subject = Subject {
                name: format!("s{number:0width$}"),
                family,
                params: Params { grid, beta, lapse },
            };
            for s in &stimuli.stimuli {
                let stop = rng.random_range(0..stimuli.stops.len());
                let p = softmax(s.costs(family, grid, stop), beta);
                let choice = if rng.random::<f64>() < lapse {
                    rng.random_range(0..s.shown.len())
                } else {
                    let u: f64 = rng.random();
                    let mut acc = 0.0;
                    p.iter()
                        .position(|&x| {
                            acc += x;
                            u < acc
                        })
                        .unwrap_or(p.len() - 1)
                };
                answers.push(Response {
                    subject: subject.name.clone(),
                    experiment: stimuli.experiment.clone(),
                    condition: s.condition.clone(),
                    actor: s.actor.clone(),
                    target: s.target,
                    stop: stimuli.stops[stop],
                    response: s.shown[choice],
                });
            }
            people.push(subject);
        }
    }
    Ok((people, answers))
}

/// Writes the subjects' truth (`subject,model,grid_name,grid,beta_name,beta,lapse`).
pub fn write_truth(
    path: &std::path::Path,
    stimuli: &Stimuli,
    subjects: &[Subject],
) -> Result<(), Error> {
    use std::fmt::Write as _;
    let mut text = String::from("subject,model,grid_name,grid,beta_name,beta,lapse\n");
    for s in subjects {
        let _ = writeln!(
            text,
            "{},{},{},{},{},{},{}",
            s.name,
            s.family.name(),
            s.family.grid_name(),
            stimuli.grid(s.family)[s.params.grid],
            s.family.beta_name(),
            s.params.beta,
            s.params.lapse
        );
    }
    crate::io::write_file(path, text.as_bytes())
}

/// Reads what [`write_truth`] wrote.
pub fn read_truth(path: &std::path::Path, stimuli: &Stimuli) -> Result<Vec<Subject>, Error> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let (mut rdr, _) = crate::trajectory::open_csv(file, path)?;
    let mut out = Vec::new();
    for (i, record) in rdr.records().enumerate() {
        let line = i as u64 + 2;
        let row = crate::trajectory::full_row(record, 7, path, line)?;
        let bad = |m: String| crate::trajectory::csv_error(path, line, m);
        let family = Family::parse(&row[1]).map_err(|e| bad(format!("{e}")))?;
        let value: usize = row[3]
            .parse()
            .map_err(|_| bad(format!("grid value \"{}\"", &row[3])))?;
        let grid = stimuli
            .grids
            .get(&family)
            .and_then(|g| g.iter().position(|&x| x == value))
            .ok_or_else(|| {
                bad(format!(
                    "{} = {value} is not on the results' grid",
                    family.grid_name()
                ))
            })?;
        let num = |k: usize| -> Result<f64, Error> {
            row[k]
                .parse()
                .map_err(|_| bad(format!("\"{}\" is not a number", &row[k])))
        };
        let (beta, lapse) = (num(5)?, num(6)?);
        if !(beta.is_finite() && beta > 0.0) {
            return Err(bad(format!(
                "beta {beta} is not a temperature (finite, above 0)"
            )));
        }
        if !(0.0..=1.0).contains(&lapse) {
            return Err(bad(format!("lapse {lapse} is not a rate (0 to 1)")));
        }
        if out.iter().any(|s: &Subject| s.name == row[0]) {
            return Err(bad(format!("subject {} is listed twice", &row[0])));
        }
        out.push(Subject {
            name: row[0].to_string(),
            family,
            params: Params { grid, beta, lapse },
        });
    }
    if out.is_empty() {
        return Err(crate::trajectory::csv_error(
            path,
            1,
            "no subjects: the truth file names none (write it with bodygen observers)".into(),
        ));
    }
    Ok(out)
}

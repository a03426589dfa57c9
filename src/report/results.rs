//! The tables and figures of a results folder (`bodygen run`, `merge`):
//! `evidence.csv` and `posteriors.csv` over every finished trial, in the
//! experiment's trial order (so a merged set of shards writes what one
//! unsharded run writes), then the summaries ([`super::summary`]) and, with
//! two trials or more, the models at their cross-validated temperatures
//! ([`super::calibration`]).

use std::path::Path;

use serde::Serialize;

use super::table::{shortest, write_csv};
use crate::error::Error;
use crate::experiment::Experiment;
use crate::experiment::calibration::{Calibration, calibrate};
use crate::experiment::run::{RunSettings, TrialResult, read_trials};
use crate::experiment::scores::Step;
use crate::io::write_file;

/// A row of `evidence.csv`: one (trial, window, goal) of BodyGen's evidence.
#[derive(Default, Serialize)]
struct EvidenceRow<'a> {
    trial: &'a str,
    environment: &'a str,
    actor: &'a str,
    target: usize,
    q: usize,
    window_start: usize,
    window_frames: usize,
    goal: usize,
    #[serde(serialize_with = "shortest")]
    mean_dtw: f64,
    #[serde(serialize_with = "shortest")]
    sd_dtw: f64,
}

/// A row of `posteriors.csv`: one model's probability of one shown target at one stop.
#[derive(Default, Serialize)]
struct PosteriorRow<'a> {
    trial: &'a str,
    environment: &'a str,
    actor: &'a str,
    target: usize,
    #[serde(serialize_with = "shortest")]
    stop: f64,
    frame: usize,
    model: &'a str,
    shown_target: usize,
    #[serde(serialize_with = "shortest")]
    probability: f64,
}

/// Refuses tables that no longer match `out`'s finished trials: a trial file
/// deleted (or one added by hand) since `posteriors.csv` was written leaves
/// every table describing trials that are not there (or missing one that
/// is). Nothing to check where no table has been written yet.
pub fn check_tables_current(out: &Path, settings: &RunSettings) -> Result<(), Error> {
    let path = out.join("posteriors.csv");
    if !path.is_file() {
        return Ok(());
    }
    let mut reader = csv::Reader::from_path(&path)
        .map_err(|e| Error::Invalid(format!("{}: {e}", path.display())))?;
    let column = reader
        .headers()
        .map_err(|e| Error::Invalid(format!("{}: {e}", path.display())))?
        .iter()
        .position(|h| h == "trial")
        .ok_or_else(|| Error::Invalid(format!("{}: no trial column", path.display())))?;
    let mut tabled = std::collections::BTreeSet::new();
    for (i, record) in reader.records().enumerate() {
        let record = record
            .map_err(|e| Error::Invalid(format!("{}: row {}: {e}", path.display(), i + 2)))?;
        tabled.insert(record.get(column).unwrap_or_default().to_string());
    }
    let finished: std::collections::BTreeSet<String> = read_trials(out, settings)?
        .into_iter()
        .map(|r| r.trial)
        .collect();
    if tabled == finished {
        return Ok(());
    }
    let list = |names: Vec<&String>| {
        let shown: Vec<&str> = names.iter().take(5).map(|s| s.as_str()).collect();
        let more = names.len().saturating_sub(5);
        if more > 0 {
            format!("{} and {more} more", shown.join(", "))
        } else {
            shown.join(", ")
        }
    };
    let gone: Vec<&String> = tabled.difference(&finished).collect();
    let new: Vec<&String> = finished.difference(&tabled).collect();
    let mut what = Vec::new();
    if !gone.is_empty() {
        what.push(format!("no trial file for {}", list(gone)));
    }
    if !new.is_empty() {
        what.push(format!("trial files not in the tables: {}", list(new)));
    }
    Err(Error::Invalid(format!(
        "{}: its tables were written from {} trials, but trials/ holds {} ({}): `bodygen run --resume` with the same experiment and recordings rewrites them",
        out.display(),
        tabled.len(),
        finished.len(),
        what.join("; ")
    )))
}

/// What [`write_tables`] found, for the command to say.
pub struct Tables {
    /// The steps between stops ([`crate::experiment::scores::steps`]).
    pub steps: Vec<Step>,
    /// The models at their cross-validated temperatures (none with fewer
    /// than two trials).
    pub calibration: Option<Calibration>,
}

/// Writes the tables and figures of every finished trial in `out`.
pub fn write_tables(out: &Path, settings: &RunSettings) -> Result<Tables, Error> {
    let results = read_trials(out, settings)?;
    let mut evidence = Vec::new();
    let mut posteriors = Vec::new();
    for r in &results {
        for e in &r.evidence {
            evidence.push(EvidenceRow {
                trial: &r.trial,
                environment: &r.environment,
                actor: &r.actor,
                target: r.target,
                q: e.q,
                window_start: e.start,
                window_frames: e.frames,
                goal: e.goal,
                mean_dtw: e.mean,
                sd_dtw: e.sd,
            });
        }
        for p in &r.posteriors {
            let frame = r
                .stops
                .iter()
                .find(|s| s.stop == p.stop)
                .map_or(0, |s| s.frame);
            for ((id, _), &probability) in r.shown.iter().zip(&p.probabilities) {
                posteriors.push(PosteriorRow {
                    trial: &r.trial,
                    environment: &r.environment,
                    actor: &r.actor,
                    target: r.target,
                    stop: p.stop,
                    frame,
                    model: &p.model,
                    shown_target: *id,
                    probability,
                });
            }
        }
    }
    write_csv(&out.join("evidence.csv"), &evidence)?;
    write_csv(&out.join("posteriors.csv"), &posteriors)?;
    let steps = super::summary::write(out, &settings.experiment, &results)?;
    let calibration = write_calibration(out, &settings.experiment, &results)?;
    Ok(Tables { steps, calibration })
}

/// `calibrated.csv` and `calibrated-versus.csv` ([`super::calibration`]),
/// when there are two trials or more to fit and score on.
fn write_calibration(
    out: &Path,
    experiment: &Experiment,
    results: &[TrialResult],
) -> Result<Option<Calibration>, Error> {
    if results.len() < 2 {
        return Ok(None);
    }
    let c = calibrate(experiment, results)?;
    write_file(
        &out.join("calibrated.csv"),
        super::calibration::scores_csv(&c)?.as_bytes(),
    )?;
    write_file(
        &out.join("calibrated-versus.csv"),
        super::calibration::versus_csv(&c)?.as_bytes(),
    )?;
    Ok(Some(c))
}

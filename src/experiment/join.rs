//! `bodygen join`: the BodyGen evidence of runs that differ only in their
//! window lengths (`bodygen_q`), joined into one results folder, as if one
//! run had planned every window length.
//!
//! Why: the fit chooses q over a grid ([fitting.md](../../docs/fitting.md)),
//! and a run plans every q it is given, one after another, so a grid of
//! three costs about three runs. Joined, the runs of a grid can be made a q
//! at a time (a day, a machine or a shard at a time), and the run at the
//! inference defaults' q is one of them.
//!
//! Each q is planned in its own call whose noise is keyed by the seed and
//! each pair's place in that call, not by the other q a run holds, so the
//! rows of a run of q 8 alone are the q 8 rows of a run of q 8 and 12: a
//! joined trial is the trial that run writes, byte for byte. Everything that
//! draws nothing (the fit, the stops, the shown targets, the heuristics'
//! distances and posteriors) must be the same in every folder, and the
//! draws themselves (seed, runs, pooled seeds) too.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use super::pool::{
    Written, check_undrawn, combined_inputs, finished_alike, window_length, write_combined,
};
use super::run::{RunSettings, TrialResult};
use crate::error::Error;

/// What runs of one experiment must share to be joined: everything but
/// BodyGen's window lengths and the description (words for people). The
/// seed stays: each q's rows are drawn from it, and a joined trial is one
/// run's only when every q is drawn from the same seeds.
fn joinable(settings: &RunSettings) -> RunSettings {
    let mut s = settings.clone();
    s.experiment.description.clear();
    s.experiment.models.bodygen_q.clear();
    s
}

/// The settings of the join of `folders` (their settings, checked): the
/// first's, with every folder's window lengths in increasing order.
fn joined_settings(folders: &[PathBuf], all: &[RunSettings]) -> Result<RunSettings, Error> {
    let first = &all[0];
    if !first.models.iter().any(|m| m == "bodygen") {
        return Err(Error::Invalid(format!(
            "{} holds no BodyGen run (models {}): only BodyGen has window lengths to join",
            folders[0].display(),
            first.models.join(",")
        )));
    }
    let mut q = BTreeSet::new();
    let mut owner: Vec<(usize, &Path)> = Vec::new();
    for (dir, s) in folders.iter().zip(all) {
        if let Some([i, n]) = s.shard {
            return Err(Error::Invalid(format!(
                "{} is shard {i} of {n}: bodygen merge the shards of a run first, then join whole runs",
                dir.display()
            )));
        }
        if joinable(s) != joinable(first) {
            return Err(Error::Invalid(format!(
                "{} and {} hold runs of different settings (beyond BodyGen's window lengths; {}): only runs of one experiment, models, seed and settings join",
                folders[0].display(),
                dir.display(),
                super::run::first_difference(&joinable(first), &joinable(s))
            )));
        }
        for &length in &s.experiment.models.bodygen_q {
            if let Some((_, other)) = owner.iter().find(|(l, _)| *l == length) {
                return Err(Error::Invalid(format!(
                    "{} and {} both hold BodyGen's windows of q {length}: join runs of distinct window lengths",
                    other.display(),
                    dir.display()
                )));
            }
            owner.push((length, dir));
            q.insert(length);
        }
    }
    let mut settings = first.clone();
    settings.experiment.models.bodygen_q = q.into_iter().collect();
    Ok(settings)
}

/// Trial `name`'s results in every folder, joined: the evidence rows and
/// BodyGen's posteriors of every q in increasing q, each q's in its own
/// folder's order, after the heuristics' posteriors (as a run writes them).
fn join_trial(
    name: &str,
    folders: &[PathBuf],
    results: &[&TrialResult],
) -> Result<TrialResult, Error> {
    // The heuristics' posteriors are every folder's alike (checked): the
    // first's are taken.
    check_undrawn(name, folders, results, "BodyGen's windows")?;
    let is_bodygen = |model: &str| model.starts_with("bodygen");
    let mut evidence: Vec<_> = results.iter().flat_map(|r| r.evidence.clone()).collect();
    evidence.sort_by_key(|e| e.q);
    let mut bodygen = results
        .iter()
        .flat_map(|r| r.posteriors.iter().filter(|p| is_bodygen(&p.model)))
        .map(|p| Ok((window_length(name, &p.model)?, p.clone())))
        .collect::<Result<Vec<_>, Error>>()?;
    bodygen.sort_by_key(|(q, _)| *q);
    let mut out = results[0].clone();
    out.posteriors.retain(|p| !is_bodygen(&p.model));
    out.posteriors.extend(bodygen.into_iter().map(|(_, p)| p));
    out.evidence = evidence;
    Ok(out)
}

/// Joins the BodyGen evidence of the whole runs in `folders` into `out`;
/// returns the trial files written and kept, and the join's settings.
/// Everything is checked before anything is written: the folders' settings
/// agree but for the window lengths, no q is in two of them, each holds the
/// same finished trials, and those trials agree in all that BodyGen did not
/// plan; what `out` already holds belongs to the same join and agrees byte
/// for byte.
pub fn join(out: &Path, folders: &[PathBuf]) -> Result<(Written, RunSettings), Error> {
    let all = combined_inputs(out, folders, "join")?;
    let settings = joined_settings(folders, &all)?;
    let results = finished_alike(folders, &all, "join")?;
    let mut joined = Vec::with_capacity(results[0].len());
    for i in 0..results[0].len() {
        let these: Vec<&TrialResult> = results.iter().map(|r| &r[i]).collect();
        joined.push(join_trial(&these[0].trial, folders, &these)?);
    }
    let written = write_combined(out, &settings, &joined, "join")?;
    Ok((written, settings))
}

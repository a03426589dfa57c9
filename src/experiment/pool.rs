//! `bodygen pool`: the BodyGen evidence of runs that differ only in its seed
//! (and in how many planner runs each made), pooled into one results folder,
//! as if one run had made all their planner runs.
//!
//! Why: BodyGen's evidence is a Monte-Carlo mean over R planner runs, and
//! two seeds' posteriors come together only as R grows ([the seed
//! agreement](../../docs/results.md#seed-agreement)). Every noise sample is
//! keyed by a hash of the seed, so runs made with distinct seeds draw
//! independent noise, and their planner runs together are R₁ + R₂ + … runs of
//! the same estimator. More runs can then be bought a machine, a shard or a
//! day at a time, and agreement against compute measured from runs already
//! made (two pools of disjoint seeds against each other).
//!
//! Each evidence row's mean is the runs-weighted mean of the folders' means,
//! its sd the sample sd of all the runs' distances (from each folder's mean
//! and sd), and BodyGen's posteriors are computed anew from the pooled rows.
//! Everything else in a trial (the fit, the stops, the shown targets, the
//! heuristics' distances and posteriors) draws nothing and must be the same
//! in every folder; a seed in two folders would count the same draws twice
//! and is refused.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::agreement::comparable;
use super::run::{Draw, RunSettings, TrialResult, claim, read_settings, read_trials, trial_path};
use crate::error::Error;
use crate::inference::Evidence;
use crate::inference::evidence::posterior;
use crate::io::write_file;

/// One evidence row's runs: their count, mean and sample sd (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Runs {
    /// How many.
    pub n: u32,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1 in the denominator; 0 for one run).
    pub sd: f64,
}

/// The count, mean and sample sd of all the runs of `parts` together.
pub fn pool_runs(parts: &[Runs]) -> Runs {
    let n: u32 = parts.iter().map(|p| p.n).sum();
    let total = f64::from(n.max(1));
    let mean = parts.iter().map(|p| f64::from(p.n) * p.mean).sum::<f64>() / total;
    // Σ (x − mean)² over every run: each part's own spread plus its offset.
    let squares: f64 = parts
        .iter()
        .map(|p| {
            f64::from(p.n.saturating_sub(1)) * p.sd * p.sd
                + f64::from(p.n) * (p.mean - mean).powi(2)
        })
        .sum();
    let sd = if n > 1 {
        (squares / f64::from(n - 1)).sqrt()
    } else {
        0.0
    };
    Runs { n, mean, sd }
}

/// The window length of trial `name`'s BodyGen posterior of model `model`
/// (`bodygen-q<q>`).
pub(super) fn window_length(name: &str, model: &str) -> Result<usize, Error> {
    model
        .strip_prefix("bodygen-q")
        .and_then(|q| q.parse().ok())
        .ok_or_else(|| Error::Invalid(format!("trial {name}: no window length in model {model}")))
}

/// What runs of one experiment must share to be pooled: everything but
/// BodyGen's seed and runs (and the description, words for people).
fn poolable(settings: &RunSettings) -> RunSettings {
    let mut s = comparable(settings);
    s.experiment.models.bodygen_runs = 0;
    s
}

/// A trial less what BodyGen drew: what must agree between the folders.
fn undrawn(t: &TrialResult) -> TrialResult {
    let mut t = t.clone();
    t.evidence.clear();
    t.posteriors.retain(|p| !p.model.starts_with("bodygen"));
    t
}

/// The settings of the pool of `folders` (their settings, checked), in order.
fn pooled_settings(folders: &[PathBuf], all: &[RunSettings]) -> Result<RunSettings, Error> {
    let first = &all[0];
    if !first.models.iter().any(|m| m == "bodygen") {
        return Err(Error::Invalid(format!(
            "{} holds no BodyGen run (models {}): only BodyGen draws, so there is nothing to pool",
            folders[0].display(),
            first.models.join(",")
        )));
    }
    let mut seen: BTreeMap<u32, &Path> = BTreeMap::new();
    let mut draws = Vec::new();
    for (dir, s) in folders.iter().zip(all) {
        if let Some([i, n]) = s.shard {
            return Err(Error::Invalid(format!(
                "{} is shard {i} of {n}: bodygen merge the shards of a run first, then pool whole runs",
                dir.display()
            )));
        }
        if poolable(s) != poolable(first) {
            return Err(Error::Invalid(format!(
                "{} and {} hold runs of different settings (beyond BodyGen's seed and runs; {}): only runs of one experiment, models and settings pool",
                folders[0].display(),
                dir.display(),
                super::run::first_difference(&poolable(first), &poolable(s))
            )));
        }
        for d in s.draws() {
            if let Some(other) = seen.insert(d.seed, dir) {
                return Err(Error::Invalid(format!(
                    "{} and {} both hold BodyGen seed {}: the same draws would count twice; pool runs of distinct seeds",
                    other.display(),
                    dir.display(),
                    d.seed
                )));
            }
            draws.push(d);
        }
    }
    let mut settings = first.clone();
    let runs: u64 = draws.iter().map(|d| u64::from(d.runs)).sum();
    settings.experiment.models.bodygen_runs = u32::try_from(runs)
        .map_err(|_| Error::Invalid(format!("pool: {runs} runs in all are too many")))?;
    settings.experiment.models.bodygen_seed = draws[0].seed;
    settings.pooled = draws;
    Ok(settings)
}

/// Trial `name`'s results in every folder, pooled.
fn pool_trial(
    name: &str,
    folders: &[PathBuf],
    results: &[&TrialResult],
    draws: &[Vec<Draw>],
    settings: &RunSettings,
) -> Result<TrialResult, Error> {
    let first = results[0];
    check_undrawn(name, folders, results, "BodyGen's evidence")?;
    for (dir, r) in folders.iter().zip(results).skip(1) {
        if r.evidence.len() != first.evidence.len() {
            return Err(Error::Invalid(format!(
                "trial {name}: {} evidence rows in {} and {} in {}",
                first.evidence.len(),
                folders[0].display(),
                r.evidence.len(),
                dir.display()
            )));
        }
    }
    let runs: Vec<u32> = draws
        .iter()
        .map(|d| d.iter().map(|x| x.runs).sum())
        .collect();
    let mut evidence = Vec::with_capacity(first.evidence.len());
    for (i, row) in first.evidence.iter().enumerate() {
        let mut parts = Vec::with_capacity(results.len());
        for ((dir, r), &n) in folders.iter().zip(results).zip(&runs) {
            let e: &Evidence = &r.evidence[i];
            if (e.q, e.start, e.frames, e.goal) != (row.q, row.start, row.frames, row.goal) {
                return Err(Error::Invalid(format!(
                    "trial {name}: evidence row {} is window {}+{} of q {} for goal {} in {} but window {}+{} of q {} for goal {} in {}",
                    i + 1,
                    row.start,
                    row.frames,
                    row.q,
                    row.goal,
                    folders[0].display(),
                    e.start,
                    e.frames,
                    e.q,
                    e.goal,
                    dir.display()
                )));
            }
            parts.push(Runs {
                n,
                mean: e.mean,
                sd: e.sd,
            });
        }
        let pooled = pool_runs(&parts);
        evidence.push(Evidence {
            mean: pooled.mean,
            sd: pooled.sd,
            ..row.clone()
        });
    }
    let beta3 = settings.experiment.models.bodygen_beta3;
    let ids: Vec<usize> = first.shown.iter().map(|(id, _)| *id).collect();
    let mut out = first.clone();
    for p in out.posteriors.iter_mut() {
        if !p.model.starts_with("bodygen") {
            continue;
        }
        let q = window_length(name, &p.model)?;
        let stop = first
            .stops
            .iter()
            .find(|s| s.stop == p.stop)
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "trial {name}: {} at stop {} that the trial does not have",
                    p.model, p.stop
                ))
            })?;
        p.probabilities = posterior(&evidence, q, stop.frame, beta3, &ids);
    }
    out.evidence = evidence;
    Ok(out)
}

/// How many trial files a pool or join wrote into its `out`, and how many
/// it found there already, the same byte for byte (a second pool or join of
/// the same runs into one `out` writes none).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Written {
    /// Trial files this pool or join wrote.
    pub new: usize,
    /// Trial files `out` held already, equal to what it would have written.
    pub kept: usize,
}

impl Written {
    /// The trials the folder now holds from these runs.
    pub fn trials(self) -> usize {
        self.new + self.kept
    }
}

/// "N trial(s)", with how many of them were there already.
impl std::fmt::Display for Written {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.kept {
            0 => write!(f, "{} trial(s)", self.new),
            kept => write!(
                f,
                "{} trial(s) ({kept} of them there already, the same)",
                self.trials()
            ),
        }
    }
}

/// Pools the BodyGen evidence of the whole runs in `folders` into `out`;
/// returns the trial files written and kept, and the pool's settings.
/// Everything is checked before anything is written: the folders' settings
/// agree but for the seed and runs, no seed is in two of them, each holds
/// the same finished trials, and those trials agree in all that draws
/// nothing; what `out` already holds belongs to the same pool and agrees byte
/// for byte.
pub fn pool(out: &Path, folders: &[PathBuf]) -> Result<(Written, RunSettings), Error> {
    let all = combined_inputs(out, folders, "pool")?;
    let settings = pooled_settings(folders, &all)?;
    let results = finished_alike(folders, &all, "pool")?;
    let draws: Vec<Vec<Draw>> = all.iter().map(RunSettings::draws).collect();
    let mut pooled = Vec::with_capacity(results[0].len());
    for i in 0..results[0].len() {
        let these: Vec<&TrialResult> = results.iter().map(|r| &r[i]).collect();
        let name = &these[0].trial;
        pooled.push(pool_trial(name, folders, &these, &draws, &settings)?);
    }
    let written = write_combined(out, &settings, &pooled, "pool")?;
    Ok((written, settings))
}

/// The settings of each of `folders`, to be combined into `out` by `verb`:
/// refused unless there are two folders or more and `out` is none of them
/// and inside none of them.
pub(super) fn combined_inputs(
    out: &Path,
    folders: &[PathBuf],
    verb: &str,
) -> Result<Vec<RunSettings>, Error> {
    if folders.len() < 2 {
        return Err(Error::Usage(format!(
            "{verb}: {} results folder(s) given; {verb} two or more runs",
            folders.len()
        )));
    }
    crate::io::refuse_inputs("--out", out, folders.iter().map(PathBuf::as_path))?;
    crate::io::refuse_inside("--out", out, folders.iter().map(PathBuf::as_path))?;
    folders.iter().map(|d| read_settings(d)).collect()
}

/// Refuses trial `name`'s `results` (one per folder) unless they agree in
/// everything BodyGen drew nothing for: its fit, stops, targets and
/// heuristics; `what` may differ, says the error.
pub(super) fn check_undrawn(
    name: &str,
    folders: &[PathBuf],
    results: &[&TrialResult],
    what: &str,
) -> Result<(), Error> {
    let plain = undrawn(results[0]);
    for (dir, r) in folders.iter().zip(results).skip(1) {
        if undrawn(r) != plain {
            return Err(Error::Invalid(format!(
                "trial {name}: its fit, targets or heuristics differ between {} and {} (runs of other recordings or another build?); only {what} may differ",
                folders[0].display(),
                dir.display()
            )));
        }
    }
    Ok(())
}

/// The finished trials of each of `folders` (run with `all`), in the same
/// order in each: refused unless every folder has finished the same trials,
/// and at least one. `verb` says what is being made of them.
pub(super) fn finished_alike(
    folders: &[PathBuf],
    all: &[RunSettings],
    verb: &str,
) -> Result<Vec<Vec<TrialResult>>, Error> {
    let results: Vec<Vec<TrialResult>> = folders
        .iter()
        .zip(all)
        .map(|(d, s)| read_trials(d, s))
        .collect::<Result<_, _>>()?;
    let names = |r: &[TrialResult]| -> Vec<String> { r.iter().map(|t| t.trial.clone()).collect() };
    let first = names(&results[0]);
    if first.is_empty() {
        return Err(Error::Invalid(format!(
            "{} has no finished trial to {verb}",
            folders[0].display()
        )));
    }
    for (dir, r) in folders.iter().zip(&results).skip(1) {
        let these = names(r);
        if these != first {
            let missing = |a: &[String], b: &[String]| a.iter().find(|t| !b.contains(t)).cloned();
            let why = match (missing(&first, &these), missing(&these, &first)) {
                (Some(t), _) => format!(
                    "trial {t} is finished in {} but not in {}",
                    folders[0].display(),
                    dir.display()
                ),
                (None, Some(t)) => format!(
                    "trial {t} is finished in {} but not in {}",
                    dir.display(),
                    folders[0].display()
                ),
                (None, None) => "their trials differ".to_string(),
            };
            return Err(Error::Invalid(format!(
                "{verb}: {why}; finish both runs (bodygen run --resume) before you {verb} them"
            )));
        }
    }
    Ok(results)
}

/// Writes `trials`, made of other folders' by `verb`, into `out` under
/// `settings`; returns how many trial files were written. Each is checked
/// first; what `out` already holds must belong to the same settings and
/// agree byte for byte, and nothing is written before all of it does.
pub(super) fn write_combined(
    out: &Path,
    settings: &RunSettings,
    trials: &[TrialResult],
    verb: &str,
) -> Result<Written, Error> {
    let mut made = Vec::with_capacity(trials.len());
    for trial in trials {
        let name = &trial.trial;
        if let Some(why) = super::run::damage(trial, settings) {
            return Err(Error::Invalid(format!(
                "{verb}: trial {name} made is not a trial result ({why}): check its folders' evidence"
            )));
        }
        let text = serde_json::to_string(trial).map_err(|e| {
            Error::Invalid(format!(
                "trial {name}: the {verb}'s result cannot be written as JSON ({e})"
            ))
        })?;
        made.push((trial_path(out, name), text.into_bytes()));
    }
    // An --out of other settings is refused before its trials are compared;
    // run.json is written only after they have been, where there is none.
    let claimed = out.join("run.json").exists();
    if claimed {
        claim(out, settings, true)?;
    }
    let mut writes = Vec::new();
    for (path, bytes) in made {
        if path.exists() {
            let there = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
            if there != bytes {
                return Err(Error::Invalid(format!(
                    "{} differs from the {verb} of these runs: {verb} into another --out",
                    path.display()
                )));
            }
            continue;
        }
        writes.push((path, bytes));
    }
    if !claimed {
        std::fs::create_dir_all(out.join("trials"))
            .map_err(|e| Error::io(out.join("trials"), e))?;
        claim(out, settings, true)?;
    }
    let written = Written {
        new: writes.len(),
        kept: trials.len() - writes.len(),
    };
    for (path, bytes) in writes {
        write_file(&path, &bytes)?;
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pooled_runs_have_the_mean_and_sd_of_all_their_distances() {
        // Runs 1, 2, 4 (mean 7/3, sd √(7/3)) and 3, 5 (mean 4, sd √2):
        // together 1, 2, 3, 4, 5, mean 3, sample sd √2.5.
        let a = Runs {
            n: 3,
            mean: 7.0 / 3.0,
            sd: (7.0_f64 / 3.0).sqrt(),
        };
        let b = Runs {
            n: 2,
            mean: 4.0,
            sd: 2.0_f64.sqrt(),
        };
        let p = pool_runs(&[a, b]);
        assert_eq!(p.n, 5);
        assert!((p.mean - 3.0).abs() < 1e-12, "{p:?}");
        assert!((p.sd - 2.5_f64.sqrt()).abs() < 1e-12, "{p:?}");
        // Two single runs: their mean, and |a − b| / √2.
        let one = |x| Runs {
            n: 1,
            mean: x,
            sd: 0.0,
        };
        let p = pool_runs(&[one(0.25), one(0.75)]);
        assert_eq!((p.n, p.mean), (2, 0.5));
        assert!((p.sd - 0.5 / 2.0_f64.sqrt()).abs() < 1e-15);
        // One part is itself.
        let same = pool_runs(&[a]);
        assert_eq!(same.n, a.n);
        assert!((same.mean - a.mean).abs() < 1e-15 && (same.sd - a.sd).abs() < 1e-15);
    }
}

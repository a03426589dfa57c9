//! Observers' responses: `subject,experiment,condition,actor,target,stop,response`
//! CSV, one row per answer (the target the subject clicked when stimulus
//! `condition`/`actor`/`target` was paused at `stop`). Every id is checked
//! against the results being fitted; bad rows are reported by line, all of
//! them at once.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::stimuli::Stimuli;
use crate::error::Error;
use crate::trajectory::{full_row, open_csv};

/// The CSV header.
pub const HEADER: &str = "subject,experiment,condition,actor,target,stop,response";

/// One answer, as written.
#[derive(Clone, Debug, PartialEq)]
pub struct Response {
    /// Subject id.
    pub subject: String,
    /// Experiment name.
    pub experiment: String,
    /// Condition (environment).
    pub condition: String,
    /// Actor.
    pub actor: String,
    /// The stimulus' true target.
    pub target: usize,
    /// The experiment's stop at which the video paused.
    pub stop: f64,
    /// The target the subject chose.
    pub response: usize,
}

/// One answer, resolved against the stimuli.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Observation {
    /// Index into [`Observations::subjects`].
    pub subject: usize,
    /// Index into [`Stimuli::stimuli`].
    pub stimulus: usize,
    /// Index into [`Stimuli::stops`].
    pub stop: usize,
    /// Index of the chosen target in the stimulus' shown targets.
    pub choice: usize,
}

/// Every answer of a responses file.
#[derive(Clone, Debug, PartialEq)]
pub struct Observations {
    /// Subject ids, in order of first appearance.
    pub subjects: Vec<String>,
    /// The answers, in file order.
    pub observations: Vec<Observation>,
}

/// Writes `responses` as CSV.
pub fn write(path: &Path, responses: &[Response]) -> Result<(), Error> {
    let mut text = format!("{HEADER}\n");
    for r in responses {
        let _ = writeln!(
            text,
            "{},{},{},{},{},{},{}",
            r.subject, r.experiment, r.condition, r.actor, r.target, r.stop, r.response
        );
    }
    crate::io::write_file(path, text.as_bytes())
}

/// Reads `path` and resolves every row against `stimuli`.
pub fn read(path: &Path, stimuli: &Stimuli) -> Result<Observations, Error> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let (mut rdr, header) = open_csv(file, path)?;
    let columns: Vec<&str> = HEADER.split(',').collect();
    if header.iter().collect::<Vec<_>>() != columns {
        return Err(crate::trajectory::csv_error(
            path,
            1,
            format!("the header must be `{HEADER}`"),
        ));
    }
    let mut subjects: Vec<String> = Vec::new();
    let mut observations = Vec::new();
    let mut bad: Vec<String> = Vec::new();
    let mut seen: BTreeMap<(usize, usize), u64> = BTreeMap::new();
    for (i, record) in rdr.records().enumerate() {
        let line = i as u64 + 2;
        let row = match full_row(record, columns.len(), path, line) {
            Ok(row) => row,
            Err(e) => {
                bad.push(format!("{e}"));
                continue;
            }
        };
        match resolve(&row, stimuli) {
            Ok((subject, stimulus, stop, choice)) => {
                let s = match subjects.iter().position(|x| x == subject) {
                    Some(s) => s,
                    None => {
                        subjects.push(subject.to_string());
                        subjects.len() - 1
                    }
                };
                if let Some(first) = seen.insert((s, stimulus), line) {
                    bad.push(format!(
                        "line {line}: subject {subject} already answered {} on line {first} (each stimulus is shown once per subject)",
                        stimuli.stimuli[stimulus].trial
                    ));
                    continue;
                }
                observations.push(Observation {
                    subject: s,
                    stimulus,
                    stop,
                    choice,
                });
            }
            Err(message) => bad.push(format!("line {line}: {message}")),
        }
    }
    if !bad.is_empty() {
        let shown = 20;
        let mut message = format!("{}: {} bad row(s):", path.display(), bad.len());
        for b in bad.iter().take(shown) {
            let _ = write!(message, "\n  {b}");
        }
        if bad.len() > shown {
            let _ = write!(message, "\n  … and {} more", bad.len() - shown);
        }
        return Err(Error::Invalid(message));
    }
    if observations.is_empty() {
        return Err(Error::Invalid(format!("{}: no responses", path.display())));
    }
    Ok(Observations {
        subjects,
        observations,
    })
}

/// (subject, stimulus, stop index, choice index) of a row, or what is wrong with it.
fn resolve<'a>(
    row: &'a csv::StringRecord,
    stimuli: &Stimuli,
) -> Result<(&'a str, usize, usize, usize), String> {
    let subject = &row[0];
    if subject.is_empty() {
        return Err("empty subject".into());
    }
    if row[1] != stimuli.experiment {
        return Err(format!(
            "experiment \"{}\", but the results are of \"{}\"",
            &row[1], stimuli.experiment
        ));
    }
    let (condition, actor) = (&row[2], &row[3]);
    let id = |column: &str, text: &str| -> Result<usize, String> {
        text.parse()
            .map_err(|_| format!("{column} \"{text}\" is not a target id"))
    };
    let target = id("target", &row[4])?;
    let stimulus = stimuli.find(condition, actor, target).ok_or_else(|| {
        let known: Vec<String> = {
            let mut v: Vec<String> = stimuli
                .stimuli
                .iter()
                .map(|s| format!("{}/{}", s.condition, s.actor))
                .collect();
            v.dedup();
            v
        };
        if known.iter().any(|k| k == &format!("{condition}/{actor}")) {
            format!("no stimulus of condition {condition}, actor {actor} with target {target} in the results")
        } else {
            format!(
                "no condition/actor {condition}/{actor} in the results (they have {})",
                known.join(", ")
            )
        }
    })?;
    let stop: f64 = row[5]
        .parse()
        .map_err(|_| format!("stop \"{}\" is not a number", &row[5]))?;
    let stop = stimuli.stop_index(stop).ok_or_else(|| {
        format!(
            "stop {stop} is not one of the experiment's stops {:?}",
            stimuli.stops
        )
    })?;
    let response = id("response", &row[6])?;
    let choice = stimuli.stimuli[stimulus]
        .shown
        .iter()
        .position(|&t| t == response)
        .ok_or_else(|| {
            format!(
                "response {response} was not shown in {} (shown: {:?})",
                stimuli.stimuli[stimulus].trial, stimuli.stimuli[stimulus].shown
            )
        })?;
    Ok((subject, stimulus, stop, choice))
}

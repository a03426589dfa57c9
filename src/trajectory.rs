//! The CSV formats of `bodygen simulate`: controls in, trajectories out.
//!
//! Controls: a header row of actuator names; row k holds the controls applied
//! during step k. Trajectory: header `step,time,<joint>…,<joint>.v…,<site>.x,
//! <site>.y,<site>.z…` (joints and sites in MJCF order); row 0 the initial
//! state, row k the state after k steps. Numbers are written in Rust's
//! shortest round-trip form, so nothing is lost in the file.

use std::io::Write;
use std::path::Path;

use crate::dynamics::Data;
use crate::error::Error;
use crate::model::Model;

pub(crate) fn csv_error(path: &Path, line: u64, message: String) -> Error {
    Error::Csv {
        file: path.to_path_buf(),
        line,
        message,
    }
}

/// A CSV reader over `reader` (fields trimmed) and its header row.
pub(crate) fn open_csv<R: std::io::Read>(
    reader: R,
    path: &Path,
) -> Result<(csv::Reader<R>, csv::StringRecord), Error> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        // Rows of the wrong width reach `full_row`, which says how wrong.
        .flexible(true)
        .from_reader(reader);
    let header = rdr
        .headers()
        .map_err(|e| csv_error(path, 1, format!("cannot read the header: {e}")))?
        .clone();
    Ok((rdr, header))
}

/// Row `line` of a CSV with `width` columns, or an error saying what is wrong with it.
pub(crate) fn full_row(
    record: Result<csv::StringRecord, csv::Error>,
    width: usize,
    path: &Path,
    line: u64,
) -> Result<csv::StringRecord, Error> {
    let record = record.map_err(|e| csv_error(path, line, format!("{e}")))?;
    if record.len() != width {
        return Err(csv_error(
            path,
            line,
            format!("{} values for {width} columns", record.len()),
        ));
    }
    Ok(record)
}

/// A control sequence: `rows[k][a]` is actuator `a`'s control during step k.
#[derive(Clone, Debug, PartialEq)]
pub struct Controls {
    /// One row per step, one value per model actuator (model order).
    pub rows: Vec<Vec<f64>>,
    /// Actuators the file did not name (held at zero).
    pub missing: Vec<String>,
}

/// Reads a controls CSV for `model`. Every column must name one of the
/// model's actuators; actuators without a column are held at zero (and listed
/// in [`Controls::missing`]); every value must be a finite number.
pub fn read_controls(path: &Path, model: &Model) -> Result<Controls, Error> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    parse_controls(file, path, model)
}

/// [`read_controls`] from any reader; `path` names it in errors.
pub fn parse_controls(
    reader: impl std::io::Read,
    path: &Path,
    model: &Model,
) -> Result<Controls, Error> {
    let err = |line: u64, message: String| csv_error(path, line, message);
    let (mut rdr, header) = open_csv(reader, path)?;
    let mut columns = Vec::with_capacity(header.len());
    for name in header.iter() {
        let a = model.actuator_id(name).ok_or_else(|| {
            let known: Vec<&str> = model.actuators.iter().map(|a| a.name.as_str()).collect();
            err(
                1,
                format!(
                    "column \"{name}\" is not an actuator of the model (actuators: {})",
                    known.join(", ")
                ),
            )
        })?;
        if columns.contains(&a) {
            return Err(err(1, format!("actuator \"{name}\" has two columns")));
        }
        columns.push(a);
    }
    let missing = (0..model.nu())
        .filter(|a| !columns.contains(a))
        .map(|a| model.actuators[a].name.clone())
        .collect();
    let mut rows = Vec::new();
    for (k, record) in rdr.records().enumerate() {
        let line = k as u64 + 2;
        let record = full_row(record, columns.len(), path, line)?;
        let mut row = vec![0.0; model.nu()];
        for (field, &a) in record.iter().zip(&columns) {
            let x: f64 = field
                .parse()
                .map_err(|_| err(line, format!("\"{field}\" is not a number")))?;
            if !x.is_finite() {
                return Err(err(
                    line,
                    format!(
                        "control {} is {x}; controls must be finite",
                        model.actuators[a].name
                    ),
                ));
            }
            row[a] = x;
        }
        rows.push(row);
    }
    Ok(Controls { rows, missing })
}

/// Writes trajectory rows as they are simulated (so a failure keeps the rows before it).
pub struct TrajectoryWriter<W: Write> {
    out: csv::Writer<W>,
}

impl<W: Write> TrajectoryWriter<W> {
    /// Writes the header for `model`.
    pub fn new(out: W, model: &Model) -> Result<Self, csv::Error> {
        let mut out = csv::Writer::from_writer(out);
        let mut header = vec!["step".to_string(), "time".to_string()];
        header.extend(model.joints.iter().map(|j| j.name.clone()));
        header.extend(model.joints.iter().map(|j| format!("{}.v", j.name)));
        for s in &model.sites {
            for axis in ["x", "y", "z"] {
                header.push(format!("{}.{axis}", s.name));
            }
        }
        out.write_record(&header)?;
        Ok(TrajectoryWriter { out })
    }

    /// Writes the state in `d` as one row.
    pub fn row(&mut self, d: &Data) -> Result<(), csv::Error> {
        let mut rec = vec![d.steps.to_string(), d.time.to_string()];
        rec.extend(d.qpos.iter().map(f64::to_string));
        rec.extend(d.qvel.iter().map(f64::to_string));
        for p in &d.site_xpos {
            rec.extend([p.x.to_string(), p.y.to_string(), p.z.to_string()]);
        }
        self.out.write_record(&rec)
    }

    /// Flushes buffered rows.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// A start state read by [`read_state`]: positions and velocities in model order.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Joint positions (rad or m).
    pub qpos: Vec<f64>,
    /// Joint velocities (rad/s or m/s).
    pub qvel: Vec<f64>,
}

/// Reads a state from a trajectory CSV (as `bodygen simulate` writes, or by
/// hand): a header naming every joint (`<joint>`) and optionally its velocity
/// (`<joint>.v`, zero when absent); `step`, `time` and site columns
/// (`<site>.x|y|z`) are allowed and ignored. The last row is the state.
pub fn read_state(path: &Path, model: &Model) -> Result<State, Error> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    parse_state(file, path, model)
}

/// [`read_state`] from any reader; `path` names it in errors.
pub fn parse_state(reader: impl std::io::Read, path: &Path, model: &Model) -> Result<State, Error> {
    let err = |line: u64, message: String| csv_error(path, line, message);
    let (mut rdr, header) = open_csv(reader, path)?;
    // Per column: Some((joint, is_velocity)) or None (ignored).
    let mut columns = Vec::with_capacity(header.len());
    for name in header.iter() {
        let (joint, velocity) = match name.strip_suffix(".v") {
            Some(j) => (j, true),
            None => (name, false),
        };
        if let Some(j) = model.joints.iter().position(|x| x.name == joint) {
            if columns.contains(&Some((j, velocity))) {
                return Err(err(1, format!("column \"{name}\" appears twice")));
            }
            columns.push(Some((j, velocity)));
            continue;
        }
        let site_column = [".x", ".y", ".z"].iter().any(|axis| {
            name.strip_suffix(axis)
                .is_some_and(|s| model.sites.iter().any(|x| x.name == s))
        });
        if name == "step" || name == "time" || site_column {
            columns.push(None);
            continue;
        }
        let known: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
        return Err(err(
            1,
            format!(
                "column \"{name}\" is no joint of model {} (joints: {}; velocities as <joint>.v)",
                model.name,
                known.join(", ")
            ),
        ));
    }
    let missing: Vec<&str> = (0..model.nv())
        .filter(|j| !columns.contains(&Some((*j, false))))
        .map(|j| model.joints[j].name.as_str())
        .collect();
    if !missing.is_empty() {
        return Err(err(
            1,
            format!("no column for joint(s) {}", missing.join(", ")),
        ));
    }
    let mut last = None;
    for (k, record) in rdr.records().enumerate() {
        let line = k as u64 + 2;
        let record = full_row(record, columns.len(), path, line)?;
        let mut state = State {
            qpos: vec![0.0; model.nv()],
            qvel: vec![0.0; model.nv()],
        };
        for (field, column) in record.iter().zip(&columns) {
            let Some((j, velocity)) = *column else {
                continue;
            };
            let x: f64 = field
                .parse()
                .ok()
                .filter(|x: &f64| x.is_finite())
                .ok_or_else(|| err(line, format!("\"{field}\" is not a finite number")))?;
            if velocity {
                state.qvel[j] = x;
            } else {
                state.qpos[j] = x;
            }
        }
        if let Some(fault) = state_fault(model, &state) {
            return Err(err(line, fault));
        }
        last = Some(state);
    }
    last.ok_or_else(|| err(2, "no state row after the header".into()))
}

/// How far past its range a limited joint's position may be read, rad or m
/// (the limits are soft: a simulated state can overshoot them a little).
pub const RANGE_MARGIN: f64 = 0.25;

/// Largest position of an unlimited joint, rad or m (a scene is a few metres).
pub const MAX_FREE_POSITION: f64 = 100.0;

/// Largest joint speed in a state, rad/s or m/s.
pub const MAX_JOINT_SPEED: f64 = 100.0;

/// Why `state` is no state of `model` a body could be in: a position past
/// its joint's range by more than [`RANGE_MARGIN`], an unlimited one beyond
/// [`MAX_FREE_POSITION`], or a speed beyond [`MAX_JOINT_SPEED`].
pub fn state_fault(model: &Model, state: &State) -> Option<String> {
    for (j, joint) in model.joints.iter().enumerate() {
        let (q, v) = (state.qpos[j], state.qvel[j]);
        let (lo, hi) = joint
            .range
            .map_or((-MAX_FREE_POSITION, MAX_FREE_POSITION), |(lo, hi)| {
                (lo - RANGE_MARGIN, hi + RANGE_MARGIN)
            });
        if !(lo..=hi).contains(&q) {
            return Some(format!(
                "joint {} at {} is outside {lo} to {hi} (its range{})",
                joint.name,
                crate::error::readable(q),
                if joint.range.is_some() {
                    format!(" ± {RANGE_MARGIN}")
                } else {
                    String::new()
                }
            ));
        }
        if v.is_nan() || v.abs() > MAX_JOINT_SPEED {
            return Some(format!(
                "joint {} moves at {}, faster than {MAX_JOINT_SPEED} per second",
                joint.name,
                crate::error::readable(v)
            ));
        }
    }
    None
}

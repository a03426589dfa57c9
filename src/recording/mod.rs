//! Recordings of a person's 3D body motion: CMU Panoptic Studio folders of
//! `body3DScene_*.json` frames, and bodygen's compact one-file CSV.
//!
//! Data flow: recording files → **this module** → [`Recording`] (keypoints in
//! the scene's world frame, metres) → inverse kinematics and the heuristics.
//!
//! # Panoptic
//! Each frame file holds `{"univTime", "bodies": [{"id", "joints19": [x, y, z,
//! confidence] × 19}]}` in centimetres, in Panoptic's COCO-19 order (see
//! [`JOINTS`]), with y pointing down. bodygen maps a point (x, y, z) cm to
//! (x, z, −y)/100 m (z up, still right-handed); a recording made elsewhere
//! needs its own alignment to the table before inference. The frame number
//! comes from the file name; the time from `univTime` (ms), else 29.97 fps.
//!
//! # Compact CSV
//! Header `frame,time,<joint>.x,<joint>.y,<joint>.z,<joint>.c` for the 19
//! joints; metres in bodygen's world frame, seconds; an empty cell is a
//! missing value.
//!
//! # Missing data
//! A joint whose confidence is below the threshold (default 0.1) or that is
//! absent counts as missing; a frame without the chosen body is a dropped
//! frame. Both are kept (as `None`) and counted in [`Recording::report`].
//! A recording in which fewer than [`MIN_USABLE_FRAMES`] frames show a wrist
//! is refused ([`Recording::load`]): every model would otherwise answer from
//! the inverse kinematics' rest pose, which is no observation at all.
//!
//! # What is refused where it is read
//! A position more than [`MAX_COORDINATE`] from the origin (a scene is a
//! few metres across), a confidence outside 0–1 (Panoptic writes −1 for a
//! joint it did not reconstruct: missing), a frame number that is not a
//! whole number ≥ 0 or does not increase, a time that does not increase, and
//! a recording longer than [`MAX_DURATION`]. Times are made relative to the
//! first frame in both formats.

use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::error::Error;

/// Panoptic's joints19 order.
pub const JOINTS: [&str; 19] = [
    "neck",
    "nose",
    "body_center",
    "l_shoulder",
    "l_elbow",
    "l_wrist",
    "l_hip",
    "l_knee",
    "l_ankle",
    "r_shoulder",
    "r_elbow",
    "r_wrist",
    "r_hip",
    "r_knee",
    "r_ankle",
    "l_eye",
    "l_ear",
    "r_eye",
    "r_ear",
];

/// Index of a joint in [`JOINTS`].
pub mod joint {
    #![allow(missing_docs, reason = "the names are Panoptic's joints")]
    pub const NECK: usize = 0;
    pub const NOSE: usize = 1;
    pub const BODY_CENTER: usize = 2;
    pub const L_SHOULDER: usize = 3;
    pub const L_ELBOW: usize = 4;
    pub const L_WRIST: usize = 5;
    pub const L_HIP: usize = 6;
    pub const R_SHOULDER: usize = 9;
    pub const R_ELBOW: usize = 10;
    pub const R_WRIST: usize = 11;
    pub const R_HIP: usize = 12;
    pub const L_EYE: usize = 15;
    pub const L_EAR: usize = 16;
    pub const R_EYE: usize = 17;
    pub const R_EAR: usize = 18;
}

/// Panoptic HD video rate, frames per second.
pub const PANOPTIC_FPS: f64 = 29.97;
/// Default confidence below which a joint counts as missing.
pub const MIN_CONFIDENCE: f64 = 0.1;

/// Farthest a keypoint may be from the world origin, m.
pub const MAX_COORDINATE: f64 = 100.0;

/// Longest recording read, s (an hour: a reach takes seconds, and every
/// model's cost grows with the frames).
pub const MAX_DURATION: f64 = 3600.0;

/// Fewest frames showing a wrist that a recording needs.
pub const MIN_USABLE_FRAMES: usize = 2;

/// Why a keypoint cannot be read: a position out of [`MAX_COORDINATE`], or a
/// confidence outside `lowest`–1.
pub(crate) fn keypoint_fault(position: [f64; 3], confidence: f64, lowest: f64) -> Option<String> {
    if let Some(x) = position.iter().find(|x| x.abs() > MAX_COORDINATE) {
        return Some(format!(
            "coordinate {} m is more than {MAX_COORDINATE} m from the origin",
            crate::error::readable(*x)
        ));
    }
    (!(lowest..=1.0).contains(&confidence))
        .then(|| format!("confidence {confidence} is outside {lowest}–1"))
}

/// One observed keypoint: position (m, world frame) and confidence (0–1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Keypoint {
    /// Position, m.
    pub position: DVec3,
    /// Confidence.
    pub confidence: f64,
}

/// One frame: its number, time and the 19 keypoints (None: missing).
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Frame number (from the file name for Panoptic).
    pub index: u64,
    /// Time, s.
    pub time: f64,
    /// Keypoints in [`JOINTS`] order; `None` when missing; all `None` for a dropped frame.
    pub joints: [Option<Keypoint>; 19],
}

/// A recording of one body.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// Where it came from.
    pub source: PathBuf,
    /// Frames in time order.
    pub frames: Vec<Frame>,
}

/// What was missing in a recording.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Report {
    /// Frames.
    pub frames: usize,
    /// Frames without the body.
    pub dropped: usize,
    /// Missing joints in the other frames.
    pub missing_joints: usize,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} frames, {} dropped, {} missing joints",
            self.frames, self.dropped, self.missing_joints
        )
    }
}

fn from_panoptic_cm(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, z, -y) / 100.0
}

fn to_panoptic_cm(p: DVec3) -> [f64; 3] {
    [p.x * 100.0, -p.z * 100.0, p.y * 100.0]
}

#[derive(serde::Deserialize)]
struct PanopticFrame {
    #[serde(rename = "univTime")]
    univ_time: Option<f64>,
    bodies: Vec<PanopticBody>,
}

#[derive(serde::Deserialize)]
struct PanopticBody {
    id: i64,
    joints19: Vec<f64>,
}

/// The frame number of a Panoptic frame file's name (`body3DScene_<n>.json`), if it is one.
pub fn panoptic_frame_number(path: &Path) -> Option<Result<u64, Error>> {
    let name = path.file_name()?.to_str()?;
    let number = name.strip_prefix("body3DScene_")?.strip_suffix(".json")?;
    Some(number.parse().map_err(|_| {
        Error::Invalid(format!(
            "{}: the frame number \"{number}\" is not a number",
            path.display()
        ))
    }))
}

/// Reads one Panoptic frame file (frame `index`); `chosen` is the body to take
/// (the only one in the first frame with a body, when `None`). Its time is
/// `univTime` (s), else `index / 29.97`, not yet made relative to the first frame.
pub fn panoptic_frame(
    path: &Path,
    index: u64,
    chosen: &mut Option<i64>,
    min_confidence: f64,
) -> Result<Frame, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let bad = |what: String| Error::Invalid(format!("{} (frame {index}): {what}", path.display()));
    let parsed: PanopticFrame = serde_json::from_str(&text).map_err(|e| {
        bad(format!(
            "malformed JSON at line {}, column {}: {e}",
            e.line(),
            e.column()
        ))
    })?;
    let ids: Vec<i64> = parsed.bodies.iter().map(|b| b.id).collect();
    if let Some(twice) = ids
        .iter()
        .enumerate()
        .find(|(i, id)| ids[..*i].contains(id))
    {
        return Err(bad(format!("body id {} is given twice", twice.1)));
    }
    if chosen.is_none() {
        match ids.as_slice() {
            [] => {}
            [one] => *chosen = Some(*one),
            many => {
                return Err(bad(format!(
                    "several bodies ({many:?}): choose one with --body"
                )));
            }
        }
    }
    let time = parsed
        .univ_time
        .map_or(index as f64 / PANOPTIC_FPS, |ms| ms / 1000.0);
    let mut joints = [None; 19];
    if let Some(b) = parsed.bodies.iter().find(|b| Some(b.id) == *chosen) {
        if b.joints19.len() != 76 {
            return Err(bad(format!(
                "body {} has {} joints19 values, expected 76 (19 × x, y, z, confidence)",
                b.id,
                b.joints19.len()
            )));
        }
        for (k, slot) in joints.iter_mut().enumerate() {
            let v = &b.joints19[4 * k..4 * k + 4];
            if v.iter().any(|x| !x.is_finite()) {
                return Err(bad(format!("joint {} is not finite", JOINTS[k])));
            }
            let position = from_panoptic_cm(v[0], v[1], v[2]);
            if let Some(fault) = keypoint_fault(position.to_array(), v[3], -1.0) {
                return Err(bad(format!("joint {}: {fault}", JOINTS[k])));
            }
            if v[3] >= min_confidence {
                *slot = Some(Keypoint {
                    position,
                    confidence: v[3],
                });
            }
        }
    }
    Ok(Frame {
        index,
        time,
        joints,
    })
}

impl Recording {
    /// Reads a recording: a Panoptic folder, or a compact CSV file. `body`
    /// picks the Panoptic body id (default: the only one, else an error listing them).
    /// Refuses one in which fewer than [`MIN_USABLE_FRAMES`] frames show a wrist.
    pub fn load(path: &Path, body: Option<i64>) -> Result<Recording, Error> {
        let rec = if path.is_dir() {
            Self::load_panoptic(path, body, MIN_CONFIDENCE)?
        } else {
            Self::load_compact(path)?
        };
        rec.check_usable()?;
        Ok(rec)
    }

    /// Frames showing at least one wrist.
    pub fn usable_frames(&self) -> usize {
        self.frames
            .iter()
            .filter(|f| f.joints[joint::L_WRIST].is_some() || f.joints[joint::R_WRIST].is_some())
            .count()
    }

    /// An error unless at least [`MIN_USABLE_FRAMES`] frames show a wrist,
    /// saying how many did and why the others did not.
    pub fn check_usable(&self) -> Result<(), Error> {
        let usable = self.usable_frames();
        if usable >= MIN_USABLE_FRAMES {
            return Ok(());
        }
        Err(Error::Invalid(format!(
            "{}: {usable} of {} frames show a wrist with confidence ≥ {MIN_CONFIDENCE} \
             ({}), and inference needs at least {MIN_USABLE_FRAMES}: there is too little \
             observed to answer from",
            self.source.display(),
            self.frames.len(),
            self.report()
        )))
    }

    /// Reads a Panoptic folder of `body3DScene_<frame>.json` files.
    pub fn load_panoptic(
        dir: &Path,
        body: Option<i64>,
        min_confidence: f64,
    ) -> Result<Recording, Error> {
        let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
        let mut files = Vec::new();
        for entry in entries {
            let path = entry.map_err(|e| Error::io(dir, e))?.path();
            if let Some(index) = panoptic_frame_number(&path) {
                files.push((index?, path));
            }
        }
        if files.is_empty() {
            return Err(Error::Invalid(format!(
                "{}: no body3DScene_*.json files",
                dir.display()
            )));
        }
        files.sort();
        let mut chosen = body;
        let mut frames: Vec<Frame> = Vec::with_capacity(files.len());
        for (index, path) in &files {
            let frame = panoptic_frame(path, *index, &mut chosen, min_confidence)?;
            if let Some(last) = frames.last()
                && frame.time <= last.time
            {
                return Err(Error::Invalid(format!(
                    "{} (frame {index}): its time {} s does not come after frame {}'s {} s",
                    path.display(),
                    frame.time,
                    last.index,
                    last.time
                )));
            }
            frames.push(frame);
        }
        if let Some(id) = body
            && frames.iter().all(|f| f.joints.iter().all(Option::is_none))
        {
            let seen = panoptic_bodies(&files)?;
            if !seen.contains(&id) {
                return Err(Error::Invalid(format!(
                    "{}: body {id} is in none of its {} frames (bodies there: {seen:?})",
                    dir.display(),
                    frames.len(),
                )));
            }
        }
        let mut rec = Recording {
            source: dir.to_path_buf(),
            frames,
        };
        rec.relative_to_first()?;
        Ok(rec)
    }

    /// Reads bodygen's compact CSV.
    pub fn load_compact(path: &Path) -> Result<Recording, Error> {
        let err = |line: u64, message: String| Error::Csv {
            file: path.to_path_buf(),
            line,
            message,
        };
        let mut rdr = csv::Reader::from_path(path).map_err(|e| match e.into_kind() {
            csv::ErrorKind::Io(io) => Error::io(path, io),
            other => err(1, format!("{other:?}")),
        })?;
        let header = rdr
            .headers()
            .map_err(|e| err(1, format!("cannot read the header: {e}")))?
            .clone();
        let expected = compact_header();
        let given: Vec<&str> = header.iter().collect();
        if given != expected.iter().map(String::as_str).collect::<Vec<_>>() {
            // The first column that is not where the format puts it.
            let at = given
                .iter()
                .zip(&expected)
                .position(|(g, e)| g != e)
                .unwrap_or(given.len().min(expected.len()));
            let what = match (given.get(at), expected.get(at)) {
                (Some(g), Some(e)) => format!("column {} is {g:?}, where {e:?} belongs", at + 1),
                (None, Some(e)) => format!("it ends after {at} columns, before {e:?}"),
                (Some(g), None) => format!("column {} ({g:?}) is one too many", at + 1),
                (None, None) => String::new(),
            };
            return Err(err(
                1,
                format!(
                    "the header is not bodygen's compact recording header ({} …): {what}",
                    expected[..4].join(",")
                ),
            ));
        }
        let mut frames = Vec::new();
        for (k, rec) in rdr.records().enumerate() {
            let line = k as u64 + 2;
            let rec = rec.map_err(|e| match e.kind() {
                // The csv crate's own message names its count of lines too.
                csv::ErrorKind::UnequalLengths {
                    expected_len, len, ..
                } => err(
                    line,
                    format!("the row has {len} columns, the header {expected_len}"),
                ),
                _ => err(line, e.to_string()),
            })?;
            let num = |i: usize| -> Result<Option<f64>, Error> {
                let s = rec.get(i).unwrap_or("").trim();
                if s.is_empty() {
                    return Ok(None);
                }
                let x: f64 = s.parse().map_err(|_| {
                    err(
                        line,
                        format!("column {}: \"{s}\" is not a number", expected[i]),
                    )
                })?;
                if !x.is_finite() {
                    return Err(err(
                        line,
                        format!("column {}: {x} is not finite", expected[i]),
                    ));
                }
                Ok(Some(x))
            };
            let index = num(0)?.ok_or_else(|| err(line, "the frame number is missing".into()))?;
            if !(index >= 0.0 && index.fract() == 0.0 && index < 2f64.powi(53)) {
                return Err(err(
                    line,
                    format!("frame number {index} is not a whole number ≥ 0"),
                ));
            }
            let index = index as u64;
            let time = num(1)?.ok_or_else(|| err(line, "the time is missing".into()))?;
            let mut joints = [None; 19];
            for (j, slot) in joints.iter_mut().enumerate() {
                let c = 2 + 4 * j;
                if let (Some(x), Some(y), Some(z), Some(conf)) =
                    (num(c)?, num(c + 1)?, num(c + 2)?, num(c + 3)?)
                {
                    if let Some(fault) = keypoint_fault([x, y, z], conf, 0.0) {
                        return Err(err(line, format!("{}: {fault}", JOINTS[j])));
                    }
                    if conf >= MIN_CONFIDENCE {
                        *slot = Some(Keypoint {
                            position: DVec3::new(x, y, z),
                            confidence: conf,
                        });
                    }
                }
            }
            if let Some(last) = frames.last() {
                let last: &Frame = last;
                if index <= last.index {
                    return Err(err(
                        line,
                        format!("frame {index} does not come after frame {}", last.index),
                    ));
                }
                if time <= last.time {
                    return Err(err(
                        line,
                        format!("time {time} s does not come after {} s", last.time),
                    ));
                }
            }
            frames.push(Frame {
                index,
                time,
                joints,
            });
        }
        if frames.is_empty() {
            return Err(err(2, "no frames".into()));
        }
        let mut rec = Recording {
            source: path.to_path_buf(),
            frames,
        };
        rec.relative_to_first()?;
        Ok(rec)
    }

    /// Writes bodygen's compact CSV (atomically).
    pub fn write_compact(&self, path: &Path) -> Result<(), Error> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let io = |e: csv::Error| Error::io(path, std::io::Error::other(e));
        w.write_record(compact_header()).map_err(io)?;
        for f in &self.frames {
            let mut rec = vec![f.index.to_string(), f.time.to_string()];
            for j in &f.joints {
                match j {
                    Some(k) => rec.extend(
                        [k.position.x, k.position.y, k.position.z, k.confidence]
                            .map(|x| x.to_string()),
                    ),
                    None => rec.extend(std::iter::repeat_n(String::new(), 4)),
                }
            }
            w.write_record(&rec).map_err(io)?;
        }
        let bytes = w
            .into_inner()
            .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))?;
        crate::io::write_file(path, &bytes)
    }

    /// Writes a Panoptic folder (one `body3DScene_<frame>.json` per frame, body id 0).
    pub fn write_panoptic(&self, dir: &Path) -> Result<(), Error> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        for f in &self.frames {
            let mut joints19 = Vec::with_capacity(76);
            let mut any = false;
            for j in &f.joints {
                match j {
                    Some(k) => {
                        joints19.extend(to_panoptic_cm(k.position));
                        joints19.push(k.confidence);
                        any = true;
                    }
                    None => joints19.extend([0.0, 0.0, 0.0, 0.0]),
                }
            }
            let bodies = if any {
                serde_json::json!([{"id": 0, "joints19": joints19}])
            } else {
                serde_json::json!([])
            };
            let doc = serde_json::json!({"version": 0.7, "univTime": f.time * 1000.0, "fpsType": "hd_29_97", "bodies": bodies});
            let path = dir.join(format!("body3DScene_{:08}.json", f.index));
            crate::io::write_file(&path, doc.to_string().as_bytes())?;
        }
        Ok(())
    }

    /// Counts dropped frames and missing joints.
    pub fn report(&self) -> Report {
        let dropped = self
            .frames
            .iter()
            .filter(|f| f.joints.iter().all(Option::is_none))
            .count();
        let missing = self
            .frames
            .iter()
            .filter(|f| f.joints.iter().any(Option::is_some))
            .map(|f| f.joints.iter().filter(|j| j.is_none()).count())
            .sum();
        Report {
            frames: self.frames.len(),
            dropped,
            missing_joints: missing,
        }
    }

    /// Times from the first frame on; an error if the recording lasts
    /// longer than [`MAX_DURATION`] (or so long that its times lose their
    /// order once made relative).
    fn relative_to_first(&mut self) -> Result<(), Error> {
        let duration = self.duration();
        if duration > MAX_DURATION {
            return Err(Error::Invalid(format!(
                "{}: it lasts {} s, more than the {MAX_DURATION} s bodygen reads",
                self.source.display(),
                crate::error::readable(duration)
            )));
        }
        let t0 = self.frames[0].time;
        for f in &mut self.frames {
            f.time -= t0;
        }
        if let Some(w) = self.frames.windows(2).find(|w| w[1].time <= w[0].time) {
            return Err(Error::Invalid(format!(
                "{}: frames {} and {} are at the same time once made relative to the first frame",
                self.source.display(),
                w[0].index,
                w[1].index
            )));
        }
        Ok(())
    }

    /// Duration from the first to the last frame, s.
    pub fn duration(&self) -> f64 {
        self.frames.last().map_or(0.0, |f| f.time) - self.frames.first().map_or(0.0, |f| f.time)
    }
}

/// Every body id in a Panoptic folder's frames (to name them when a chosen one is in none).
fn panoptic_bodies(files: &[(u64, PathBuf)]) -> Result<std::collections::BTreeSet<i64>, Error> {
    let mut seen = std::collections::BTreeSet::new();
    for (_, path) in files {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        if let Ok(parsed) = serde_json::from_str::<PanopticFrame>(&text) {
            seen.extend(parsed.bodies.iter().map(|b| b.id));
        }
    }
    Ok(seen)
}

fn compact_header() -> Vec<String> {
    let mut h = vec!["frame".to_string(), "time".to_string()];
    for j in JOINTS {
        for a in ["x", "y", "z", "c"] {
            h.push(format!("{j}.{a}"));
        }
    }
    h
}

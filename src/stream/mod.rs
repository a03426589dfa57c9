//! Continuously updated inference: frames arrive one at a time and, after
//! each, every model's posterior over the targets is brought up to date
//! (the paper's "continuously updated inference of the intended target").
//!
//! Data flow: a frame of keypoints → inverse kinematics warm-started from the
//! previous frame ([`IkTracker`]) → the heuristics' posteriors at this frame;
//! and whenever a BodyGen window of `q` frames completes, a [`WindowJob`] to
//! plan it (on the device, while later frames keep arriving: [`live`]), whose
//! evidence rows are folded into per-goal sums.
//!
//! # The same numbers as `bodygen infer`
//! Every step is the offline one, on the same inputs: the IK is the same
//! per-frame solve in the same order; a window's start state uses the same
//! ±2-frame velocity (known two frames later, before the window ends) and the
//! same smoothing of its frames ([`Window::read`]); the
//! heuristics see the same samples (the windows they fit never reach further
//! back than the frames kept); a window is planned alone with the noise its
//! pairs draw in the whole trial's call (`PlanConfig::noise_offset`), and its
//! controls are counted from its own span (the offline call counts them from
//! the longest window, the same at a steady frame rate). Tested.
//!
//! # Bounded state
//! The last `max(q + 1 + max(s, 2), h + α)` frames (positions, wrists,
//! times; `s` BodyGen's smoothing), the IK's pose, where each wrist
//! started, and per window length the sum of each goal's DTW — not the
//! stream's history.

pub mod live;

use std::collections::BTreeMap;

use glam::DVec3;
use serde::Deserialize;

use crate::error::Error;
use crate::heuristics::{Heuristic, active_wrist};
use crate::ik::{FITTED, IkOptions, IkTracker};
use crate::inference::{
    BodyGenConfig, BodyPoints, Evidence, FitFrames, Observer, OnsetDetector, PlannedHand, Window,
    posterior_of_sums,
};
use crate::recording::{JOINTS, Keypoint, MIN_CONFIDENCE, joint, keypoint_fault};
use crate::scene::Scene;

/// One frame as it arrives: time (s) and keypoints (m, world frame).
#[derive(Clone, Debug, PartialEq)]
pub struct InputFrame {
    /// Seconds, increasing.
    pub time: f64,
    /// Keypoints in [`JOINTS`] order; `None`: missing.
    pub joints: [Option<Keypoint>; 19],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FrameLine {
    time: f64,
    joints: Entries,
}

/// A JSON object's entries in the order given, duplicates kept (a map would
/// keep the last of a joint given twice without a word).
struct Entries(Vec<(String, Vec<f64>)>);

impl<'de> Deserialize<'de> for Entries {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Entries;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object of joint name: [x, y, z(, confidence)]")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<Entries, A::Error> {
                let mut entries = Vec::new();
                while let Some(entry) = map.next_entry()? {
                    entries.push(entry);
                }
                Ok(Entries(entries))
            }
        }
        d.deserialize_map(Visitor)
    }
}

/// Parses one input line: `{"time": s, "joints": {"r_wrist": [x, y, z] or
/// [x, y, z, confidence], …}}` (metres, bodygen's world frame; Panoptic's
/// joint names). A joint below the confidence threshold counts as missing;
/// a frame needs both wrists and at least three of the joints IK fits.
pub fn parse_frame(line: &str) -> Result<InputFrame, String> {
    let parsed: FrameLine = serde_json::from_str(line)
        .map_err(|e| format!("malformed frame at column {}: {e}", e.column()))?;
    if !parsed.time.is_finite() {
        return Err(format!("time {} is not finite", parsed.time));
    }
    let mut joints = [None; 19];
    let mut given = [false; 19];
    for (name, v) in &parsed.joints.0 {
        let k = JOINTS
            .iter()
            .position(|j| j == name)
            .ok_or_else(|| format!("unknown joint \"{name}\" (known: {})", JOINTS.join(", ")))?;
        if v.len() != 3 && v.len() != 4 {
            return Err(format!(
                "joint {name} has {} values: expected [x, y, z] or [x, y, z, confidence]",
                v.len()
            ));
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(format!("joint {name} is not finite: {v:?}"));
        }
        if std::mem::replace(&mut given[k], true) {
            return Err(format!("joint {name} is given twice"));
        }
        let confidence = v.get(3).copied().unwrap_or(1.0);
        if let Some(fault) = keypoint_fault([v[0], v[1], v[2]], confidence, 0.0) {
            return Err(format!("joint {name}: {fault}"));
        }
        if confidence >= MIN_CONFIDENCE {
            joints[k] = Some(Keypoint {
                position: DVec3::new(v[0], v[1], v[2]),
                confidence,
            });
        }
    }
    let fitted = FITTED.iter().filter(|&&j| joints[j].is_some()).count();
    if joints[joint::L_WRIST].is_none() || joints[joint::R_WRIST].is_none() || fitted < 3 {
        let have: Vec<&str> = (0..19)
            .filter(|&j| joints[j].is_some())
            .map(|j| JOINTS[j])
            .collect();
        return Err(format!(
            "missing joints: it has [{}]; a frame needs l_wrist, r_wrist and 3 of [{}]",
            have.join(", "),
            FITTED
                .iter()
                .map(|&j| JOINTS[j])
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    Ok(InputFrame {
        time: parsed.time,
        joints,
    })
}

/// The input line of a recorded frame (what [`parse_frame`] reads).
pub fn frame_line(time: f64, joints: &[Option<Keypoint>; 19]) -> String {
    let map: serde_json::Map<String, serde_json::Value> = joints
        .iter()
        .enumerate()
        .filter_map(|(j, k)| {
            let k = k.as_ref()?;
            let p = k.position;
            Some((
                JOINTS[j].to_string(),
                serde_json::json!([p.x, p.y, p.z, k.confidence]),
            ))
        })
        .collect();
    serde_json::json!({"time": time, "joints": map}).to_string()
}

/// Which models a stream runs, and BodyGen's settings.
#[derive(Clone, Debug)]
pub struct StreamOptions {
    /// Heuristics (with their parameters).
    pub heuristics: Vec<Heuristic>,
    /// BodyGen, if it runs.
    pub bodygen: Option<BodyGenConfig>,
}

/// A completed window, to be planned.
#[derive(Clone, Debug)]
pub struct WindowJob {
    /// Its number among the windows of its length (0, 1, …).
    pub index: usize,
    /// The window.
    pub window: Window,
}

/// The frames a stream keeps, oldest first, field by field: what a window
/// reads from them is what it reads from a whole fit's ([`FitFrames`]).
#[derive(Clone, Debug, Default)]
struct Kept {
    /// The number of the first frame kept.
    first: usize,
    /// Times, s.
    times: Vec<f64>,
    /// IK's joint positions.
    qpos: Vec<Vec<f64>>,
    /// Wrists (left, right), m.
    wrists: Vec<[DVec3; 2]>,
}

impl Kept {
    /// Keeps a frame, and lets the oldest go past `capacity` (tens of
    /// frames: moving them down costs nothing beside a frame's IK).
    fn push(&mut self, time: f64, qpos: Vec<f64>, wrists: [DVec3; 2], capacity: usize) {
        self.times.push(time);
        self.qpos.push(qpos);
        self.wrists.push(wrists);
        if self.times.len() > capacity {
            self.times.remove(0);
            self.qpos.remove(0);
            self.wrists.remove(0);
            self.first += 1;
        }
    }

    /// Frames taken so far.
    fn taken(&self) -> usize {
        self.first + self.times.len()
    }

    fn frames(&self) -> FitFrames<'_> {
        FitFrames {
            first: self.first,
            times: &self.times,
            qpos: &self.qpos,
            wrists: &self.wrists,
        }
    }
}

/// One model's posterior after a frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelPosterior {
    /// `distance`, `linh`, `paramh` or `bodygen-q<q>`.
    pub model: String,
    /// Probability per target (ids 1…), or `None` while too few frames have arrived.
    pub probabilities: Option<Vec<f64>>,
}

/// The stream's state.
pub struct Stream<'m> {
    tracker: IkTracker<'m>,
    /// BodyGen's body points, read off IK's poses for its windows.
    body: BodyPoints<'m>,
    options: StreamOptions,
    /// The heuristics' observer (BodyGen's plans on the planner's thread).
    observer: Observer<'m>,
    kept: Kept,
    capacity: usize,
    /// The wrists in the first frame: the active wrist is the one that has
    /// gone farther from there ([`active_wrist`]).
    first_wrists: Option<[DVec3; 2]>,
    /// Each wrist's reach onset (left, right, as IK numbers them), for
    /// BodyGen's paced plans: the frames it needs are long gone by the
    /// windows that read it.
    onsets: [OnsetDetector; 2],
    /// Per window length: each goal's summed mean DTW, and windows folded in.
    sums: BTreeMap<usize, (Vec<f64>, usize)>,
    /// Per window length: windows handed out.
    handed: BTreeMap<usize, usize>,
}

impl<'m> Stream<'m> {
    /// A stream over `scene`'s actor and targets.
    pub fn new(scene: &'m Scene, options: StreamOptions) -> Result<Stream<'m>, Error> {
        let mut capacity = 1;
        for h in &options.heuristics {
            capacity = capacity.max(h.samples_per_fit() + h.shifts());
        }
        let mut sums = BTreeMap::new();
        if let Some(b) = &options.bodygen {
            if let Some(q) = b.q.iter().find(|&&q| q < 2) {
                return Err(Error::Invalid(format!(
                    "stream: BodyGen windows of {q} frame(s): a window's start velocity needs the two frames after it, so q ≥ 2"
                )));
            }
            for &q in &b.q {
                // The window, the frame before it and what smooths that
                // frame's state (two frames back for its velocity at least).
                capacity = capacity.max(q + 1 + b.smoothing.max(2));
                sums.insert(q, (vec![0.0; scene.targets.len()], 0));
            }
        }
        let points = options
            .bodygen
            .as_ref()
            .map_or(&[][..], |b| b.body_points.as_slice());
        Ok(Stream {
            tracker: IkTracker::new(&scene.model, &IkOptions::default())?,
            body: BodyPoints::new(&scene.model, points)?,
            observer: Observer::of_scene(scene, options.heuristics.clone(), None)?,
            options,
            kept: Kept::default(),
            capacity,
            first_wrists: None,
            onsets: Default::default(),
            sums,
            handed: BTreeMap::new(),
        })
    }

    /// Frames taken so far.
    pub fn frames(&self) -> usize {
        self.kept.taken()
    }

    /// The time of the last frame taken, s.
    pub fn time(&self) -> Option<f64> {
        self.kept.times.last().copied()
    }

    /// How many frames are kept (the bound on the stream's history).
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Takes the next frame; returns the windows it completes. A frame not
    /// after the previous one is refused (and changes nothing).
    pub fn push(&mut self, frame: &InputFrame) -> Result<Vec<WindowJob>, String> {
        if let Some(last) = self.time()
            && frame.time <= last
        {
            return Err(format!(
                "time {} s is not after the previous frame's {last} s",
                frame.time
            ));
        }
        let solved = self.tracker.push(&frame.joints);
        self.first_wrists.get_or_insert(solved.wrists);
        for (detector, &wrist) in self.onsets.iter_mut().zip(&solved.wrists) {
            detector.push(frame.time, wrist);
        }
        self.kept
            .push(frame.time, solved.qpos, solved.wrists, self.capacity);
        let current = self.kept.taken() - 1;
        let mut jobs = Vec::new();
        if let Some(b) = &self.options.bodygen {
            for &q in &b.q {
                let k = self.handed.get(&q).copied().unwrap_or(0);
                let start = 1 + k * q;
                if start + q - 1 == current {
                    jobs.push(WindowJob {
                        index: k,
                        window: self.window(start, q),
                    });
                    self.handed.insert(q, k + 1);
                }
            }
        }
        Ok(jobs)
    }

    /// Window `start` of length `q`, which has just completed, read as
    /// `bodygen infer` reads it ([`Window::read`]).
    fn window(&self, start: usize, q: usize) -> Window {
        let held = self.kept.frames();
        let wrist = self.active_wrist();
        let onset = self.onsets[wrist].at(held.times[start - 1 - held.first]);
        let (smoothing, hand) = self
            .options
            .bodygen
            .as_ref()
            .map_or((0, PlannedHand::Watched), |b| (b.smoothing, b.hand));
        Window::read(&held, start, q, q, wrist, onset, &self.body, smoothing).planned_with(hand)
    }

    /// Folds a planned window's evidence rows into the sums.
    pub fn add_evidence(&mut self, rows: &[Evidence]) {
        let mut seen = Vec::new();
        for e in rows {
            if let Some((sum, windows)) = self.sums.get_mut(&e.q) {
                sum[e.goal - 1] += e.mean;
                if !seen.contains(&e.q) {
                    *windows += 1;
                    seen.push(e.q);
                }
            }
        }
    }

    /// Windows folded in, per length.
    pub fn windows(&self) -> BTreeMap<usize, usize> {
        self.sums.iter().map(|(&q, (_, n))| (q, *n)).collect()
    }

    /// The active wrist after the last frame ([`active_wrist`] over the
    /// first frame and the last).
    fn active_wrist(&self) -> usize {
        match (self.first_wrists, self.kept.wrists.last()) {
            (Some(first), Some(&last)) => active_wrist(&[first, last]),
            _ => 0,
        }
    }

    /// Every model's posterior after the last frame.
    pub fn posteriors(&self) -> Vec<ModelPosterior> {
        let mut out = Vec::new();
        let wrist = self.active_wrist();
        let path: Vec<DVec3> = self.kept.wrists.iter().map(|w| w[wrist]).collect();
        let times = &self.kept.times;
        for h in self.observer.heuristics() {
            // None until the model's first window is in (it would say
            // nothing: every target alike).
            let probabilities = (path.len() >= h.samples_per_fit())
                .then(|| {
                    self.observer
                        .heuristic_posterior(h, &path, times, path.len() - 1)
                        .ok()
                })
                .flatten();
            out.push(ModelPosterior {
                model: h.name().to_string(),
                probabilities,
            });
        }
        if let Some(b) = &self.options.bodygen {
            for (q, (sum, _)) in &self.sums {
                out.push(ModelPosterior {
                    model: format!("bodygen-q{q}"),
                    probabilities: Some(posterior_of_sums(sum, b.beta3)),
                });
            }
        }
        out
    }
}

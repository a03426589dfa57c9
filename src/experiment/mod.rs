//! Experiments as data (`scenes/experiments/*.toml`): which environments and
//! actors, which recorded reaches, which targets each trial shows, where the
//! observer is stopped, and the models' settings. [`run`] runs one over a
//! folder of recordings.
//!
//! A trial is one recorded reach, named `<environment>-<actor>-t<NN>` (as
//! `bodygen synth --experiment` writes them): the compact CSV `<name>.csv`
//! or the Panoptic folder `<name>/` in the recordings folder.
//!
//! Targets a trial shows (`[targets] layout`):
//! - `fixed`: the environment's 18 targets.
//! - `end-points` (Experiment 2): each target moved to where the actor's
//!   active wrist ended its reach for it (the recording's last frame, dropped
//!   to the target's height); targets that land off the table are dropped,
//!   with their trials.
//! - `distractors` (Experiment 3): the true target and `min`–`max`
//!   distractors, no two of the shown targets neighbours in a row or column
//!   of the 3 × 6 grid, drawn per trial from `seed` and the trial's name;
//!   with `positions = "end-points"` (as the paper's Experiment 3 and the
//!   built-in one) each at Experiment 2's position, the end of the actor's
//!   reach for it (a drawn distractor that `end-points` drops is not shown;
//!   a trial whose target it drops is dropped).

pub mod agreement;
pub mod calibration;
pub mod join;
pub mod pool;
pub mod run;
pub mod scores;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::DVec3;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::heuristics::Heuristic;
use crate::scene::{Scene, TARGET_COUNT};

/// The built-in experiments, by name.
pub const BUILTIN: [(&str, &str); 3] = [
    ("exp1", include_str!("../../scenes/experiments/exp1.toml")),
    ("exp2", include_str!("../../scenes/experiments/exp2.toml")),
    ("exp3", include_str!("../../scenes/experiments/exp3.toml")),
];

/// An experiment file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Short name (`exp1`).
    pub name: String,
    /// What it is.
    #[serde(default)]
    pub description: String,
    /// Stopping points, fractions of each recording's duration.
    pub stops: Vec<f64>,
    /// Environments with their actors and recorded targets.
    pub conditions: Vec<Condition>,
    /// Which targets each trial shows.
    #[serde(default)]
    pub targets: TargetLayout,
    /// The models' settings.
    #[serde(default)]
    pub models: Models,
}

/// One environment of an experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    /// Environment (`standing`, `sitting`, `obstacle`).
    pub environment: String,
    /// Actors (`male`, `female`).
    pub actors: Vec<String>,
    /// Recorded targets (ids); all 18 when absent.
    #[serde(default)]
    pub targets: Option<Vec<usize>>,
    /// Added to every stop in this condition (Sitting: +0.1 in Exp. 2 and 3).
    #[serde(default)]
    pub stop_shift: f64,
}

/// Which targets a trial shows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "layout", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TargetLayout {
    /// The environment's 18 targets. (Empty braces rather than a unit
    /// variant: serde lets a unit variant of a tagged enum ignore fields it
    /// does not know, and `layout = "fixed"` with a `seed` is a mistake to
    /// say.)
    Fixed {},
    /// Targets moved to the actor's wrist end-points; off-table ones dropped.
    EndPoints {},
    /// The true target and `min`–`max` non-adjacent distractors per trial.
    Distractors {
        /// Fewest distractors.
        min: usize,
        /// Most distractors.
        max: usize,
        /// Seed of the draw.
        seed: u64,
        /// Where the shown targets are.
        #[serde(default)]
        positions: Positions,
    },
}

impl Default for TargetLayout {
    fn default() -> TargetLayout {
        TargetLayout::Fixed {}
    }
}

/// Where a layout's targets are.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Positions {
    /// The environment's.
    #[default]
    Fixed,
    /// Moved to the actor's wrist end-points, as `end-points` moves them.
    EndPoints,
}

/// Largest inverse temperature (θ, β, β3) an experiment takes: far beyond
/// where every posterior is already one-hot.
pub const MAX_TEMPERATURE: f64 = 1e4;

/// Most frames a window, history or shift count may span (10 s at 30 fps).
pub const MAX_FRAMES: usize = 300;

/// Which value ensembles BodyGen's planners add: `true` the shipped one for
/// each actor and environment, `false` none, or a folder (relative to the
/// working directory) holding `<actor>-<environment>.safetensors` for every
/// scene of the experiment, as `scenes/values` does: values trained for other
/// planner settings (`bodygen train-value --speed-weight`, other weights)
/// without rebuilding the binary.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ValueSetting {
    /// The shipped ensembles (`true`) or none (`false`).
    Shipped(bool),
    /// A folder of `<actor>-<environment>.safetensors` files.
    Folder(std::path::PathBuf),
}

impl<'de> Deserialize<'de> for ValueSetting {
    /// As the derived untagged form, with an error that says what it takes
    /// (the derived one names only the Rust type).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<ValueSetting, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Given {
            Shipped(bool),
            Folder(std::path::PathBuf),
        }
        match Given::deserialize(d) {
            Ok(Given::Shipped(b)) => Ok(ValueSetting::Shipped(b)),
            Ok(Given::Folder(f)) => Ok(ValueSetting::Folder(f)),
            Err(_) => Err(serde::de::Error::custom(
                "bodygen_value takes true (the shipped value ensembles), false (none) or a folder's path",
            )),
        }
    }
}

impl ValueSetting {
    /// The planner's choice of value for every scene.
    pub fn choice(&self) -> crate::planner::ValueChoice {
        use crate::planner::ValueChoice;
        match self {
            ValueSetting::Shipped(true) => ValueChoice::Builtin,
            ValueSetting::Shipped(false) => ValueChoice::None,
            ValueSetting::Folder(folder) => ValueChoice::Folder(folder.clone()),
        }
    }
}

/// `bodygen_tempo`: a scale, or `false` (TOML, which has no null) or null
/// (`run.json`) for none.
fn scale_or_off<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Given {
        Off(bool),
        Scale(f32),
    }
    match Option::<Given>::deserialize(d) {
        Ok(None | Some(Given::Off(false))) => Ok(None),
        Ok(Some(Given::Scale(scale))) => Ok(Some(scale)),
        Ok(Some(Given::Off(true))) | Err(_) => Err(serde::de::Error::custom(
            "bodygen_tempo takes a scale of people's reach duration (1.3 is their pace) or false (the goals stand at the targets)",
        )),
    }
}

/// Settings of the four models.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Models {
    /// Distance: θ, 1/m.
    pub distance_theta: f64,
    /// LinH: h1, α1, β1 (1/m).
    pub linh_history: usize,
    /// See `linh_history`.
    pub linh_shifts: usize,
    /// See `linh_history`.
    pub linh_beta: f64,
    /// ParamH: h2, α2, β2 (1/m).
    pub paramh_history: usize,
    /// See `paramh_history`.
    pub paramh_shifts: usize,
    /// See `paramh_history`.
    pub paramh_beta: f64,
    /// BodyGen: window lengths q (frames), runs R, β3 (1/m).
    pub bodygen_q: Vec<usize>,
    /// See `bodygen_q`.
    pub bodygen_runs: u32,
    /// See `bodygen_q`.
    pub bodygen_beta3: f64,
    /// BodyGen's planner: K samples, H controls, MPPI iterations, seed.
    pub bodygen_samples: u32,
    /// See `bodygen_samples`.
    pub bodygen_horizon: u32,
    /// See `bodygen_samples`.
    pub bodygen_iterations: u32,
    /// See `bodygen_samples`.
    pub bodygen_seed: u32,
    /// BodyGen's planner: control noise σ of the torso's and arms' motors,
    /// and of the platform's (controls are −1…1).
    pub bodygen_noise: f64,
    /// See `bodygen_noise`.
    pub bodygen_platform_noise: f64,
    /// BodyGen's MPPI temperature: relative to each pair's spread of
    /// rollout costs ([`crate::planner::PlanConfig::relative_lambda`]), or,
    /// when `bodygen_relative_lambda` is 0, `bodygen_lambda` in cost units.
    pub bodygen_lambda: f32,
    /// See `bodygen_lambda`.
    pub bodygen_relative_lambda: f32,
    /// BodyGen's cost weights per physics step: p1 wrist distance (per m), p2
    /// head height (per m), p3 effort (per squared control), p4 contact (per N).
    /// The shipped value ensembles were trained with the default weights.
    pub bodygen_weights: [f32; 4],
    /// BodyGen's cost per physics step of each wrist's squared speed, per
    /// (m/s)² ([`crate::planner::PlanConfig::speed_weight`]).
    pub bodygen_speed_weight: f32,
    /// Which wrist BodyGen's plans reach with: `watched` (the one it
    /// compares) or `nearer` ([`crate::inference::PlannedHand`]). A
    /// run.json written before the key existed reads as `nearer`.
    pub bodygen_hand: crate::inference::PlannedHand,
    /// BodyGen's cost per physics step of the idle wrist's squared speed
    /// relative to the platform, per (m/s)², where its plans reach with the
    /// watched wrist ([`crate::planner::PlanConfig::idle_weight`]). A
    /// run.json written before the key existed reads as 0.
    pub bodygen_idle_weight: f32,
    /// The value ensembles BodyGen's planners add at the horizon's end.
    pub bodygen_value: ValueSetting,
    /// How planned paths meet the observed frames (`matched` or `clock`).
    pub bodygen_timing: crate::inference::Timing,
    /// Under clock timing, planner seconds per observed second
    /// ([`crate::inference::Pace`]).
    pub bodygen_clock_scale: f64,
    /// Where each window's paced reference stands at its start: `elapsed`
    /// (by the time since the observed onset) or `travelled` (by how far
    /// the wrist has gone; [`crate::inference::ReferencePhase`]). A
    /// run.json written before the key existed reads as `elapsed`.
    pub bodygen_reference_phase: crate::inference::ReferencePhase,
    /// Every goal of one planner run draws the same noise (common random numbers).
    pub bodygen_common_noise: bool,
    /// BodyGen's planner draws its samples in antithetic pairs
    /// ([`crate::planner::PlanConfig::antithetic`]).
    pub bodygen_antithetic: bool,
    /// Each of BodyGen's windows is planned from the nominal controls the
    /// previous window's plans left ([`crate::inference::BodyGenConfig::warm_start`]).
    pub bodygen_warm_start: bool,
    /// Body points BodyGen compares beside the active wrist
    /// ([`crate::inference::BodyGenConfig::body_points`]; none by default).
    pub bodygen_body_points: Vec<crate::inference::BodyPoint>,
    /// Frames either side of each observed frame that BodyGen smooths it
    /// with ([`crate::inference::BodyGenConfig::smoothing`]; 0: none).
    pub bodygen_smoothing: usize,
    /// BodyGen's planner paces its goals: they move at people's pace, their
    /// duration this times the reach's ([`crate::planner::Tempo`], each
    /// window's reference from the observed reach's onset,
    /// [`crate::inference::onset`]); 1.3 by default; `false` (none): the
    /// goals stand at the targets.
    #[serde(deserialize_with = "scale_or_off")]
    pub bodygen_tempo: Option<f32>,
    /// With `bodygen_tempo`: how far ahead of each executed control the goal
    /// is taken on the reference, s.
    pub bodygen_tempo_lead: f32,
}

impl Default for Models {
    fn default() -> Self {
        let b = crate::inference::BodyGenConfig::default();
        Models {
            distance_theta: 10.0,
            linh_history: 5,
            linh_shifts: 2,
            linh_beta: 10.0,
            paramh_history: 8,
            paramh_shifts: 2,
            paramh_beta: 10.0,
            bodygen_q: b.q,
            bodygen_runs: b.runs,
            bodygen_beta3: b.beta3,
            bodygen_samples: b.plan.samples,
            bodygen_horizon: b.plan.horizon,
            bodygen_iterations: b.plan.iterations,
            bodygen_seed: b.plan.seed,
            bodygen_noise: b.plan.noise,
            bodygen_platform_noise: b.plan.platform_noise,
            bodygen_lambda: b.plan.lambda,
            bodygen_relative_lambda: b.plan.relative_lambda.unwrap_or(0.0),
            bodygen_weights: b.plan.weights,
            bodygen_speed_weight: b.plan.speed_weight,
            bodygen_hand: b.hand,
            bodygen_idle_weight: b.plan.idle_weight,
            // BodyGenConfig's `ValueChoice::None` (a test holds them equal).
            bodygen_value: ValueSetting::Shipped(false),
            bodygen_timing: b.timing,
            bodygen_clock_scale: b.clock_scale,
            bodygen_reference_phase: b.reference_phase,
            bodygen_common_noise: b.common_noise,
            bodygen_antithetic: b.plan.antithetic,
            bodygen_warm_start: b.warm_start,
            bodygen_body_points: b.body_points,
            bodygen_smoothing: b.smoothing,
            bodygen_tempo: b.plan.tempo.map(|t| t.scale),
            bodygen_tempo_lead: b.plan.tempo.unwrap_or_default().lead,
        }
    }
}

impl Models {
    /// Every setting within the range where it means something: an error
    /// naming the first that is not (the heuristics' and BodyGen's counts
    /// bounded, so that no setting makes a run allocate or loop without end).
    pub fn check(&self) -> Result<(), String> {
        let positive = |name: &str, x: f64, most: f64| -> Result<(), String> {
            if x.is_finite() && x > 0.0 && x <= most {
                Ok(())
            } else {
                Err(format!(
                    "{name} = {}: needs a number > 0 and ≤ {most}",
                    crate::error::readable(x)
                ))
            }
        };
        let count = |name: &str, n: usize, least: usize, most: usize| -> Result<(), String> {
            if (least..=most).contains(&n) {
                Ok(())
            } else {
                Err(format!("{name} = {n}: needs {least} to {most}"))
            }
        };
        positive("distance_theta", self.distance_theta, MAX_TEMPERATURE)?;
        positive("linh_beta", self.linh_beta, MAX_TEMPERATURE)?;
        positive("paramh_beta", self.paramh_beta, MAX_TEMPERATURE)?;
        positive("bodygen_beta3", self.bodygen_beta3, MAX_TEMPERATURE)?;
        count("linh_history", self.linh_history, 2, MAX_FRAMES)?;
        count("paramh_history", self.paramh_history, 3, MAX_FRAMES)?;
        count("linh_shifts", self.linh_shifts, 0, MAX_FRAMES)?;
        count("paramh_shifts", self.paramh_shifts, 0, MAX_FRAMES)?;
        count("bodygen_smoothing", self.bodygen_smoothing, 0, MAX_FRAMES)?;
        if self.bodygen_q.is_empty() {
            return Err("bodygen_q = []: needs at least one window length".into());
        }
        for (i, &q) in self.bodygen_q.iter().enumerate() {
            count("bodygen_q", q, 1, MAX_FRAMES)?;
            if self.bodygen_q[..i].contains(&q) {
                return Err(format!("bodygen_q: {q} is listed twice"));
            }
        }
        for (i, p) in self.bodygen_body_points.iter().enumerate() {
            if self.bodygen_body_points[..i].contains(p) {
                return Err(format!(
                    "bodygen_body_points: \"{}\" is listed twice",
                    p.name()
                ));
            }
        }
        count("bodygen_runs", self.bodygen_runs as usize, 1, 64)?;
        count("bodygen_samples", self.bodygen_samples as usize, 1, 1 << 16)?;
        count("bodygen_horizon", self.bodygen_horizon as usize, 1, 1000)?;
        count(
            "bodygen_iterations",
            self.bodygen_iterations as usize,
            1,
            100,
        )?;
        positive("bodygen_noise", self.bodygen_noise, 10.0)?;
        positive("bodygen_clock_scale", self.bodygen_clock_scale, 10.0)?;
        if !(self.bodygen_platform_noise.is_finite()
            && (0.0..=10.0).contains(&self.bodygen_platform_noise))
        {
            return Err(format!(
                "bodygen_platform_noise = {}: needs 0 to 10",
                self.bodygen_platform_noise
            ));
        }
        positive("bodygen_lambda", f64::from(self.bodygen_lambda), 1e6)?;
        if !(self.bodygen_relative_lambda.is_finite()
            && (0.0..=100.0).contains(&self.bodygen_relative_lambda))
        {
            return Err(format!(
                "bodygen_relative_lambda = {}: needs 0 (λ in cost units) to 100",
                self.bodygen_relative_lambda
            ));
        }
        if let Some(w) = self
            .bodygen_weights
            .iter()
            .find(|w| !w.is_finite() || **w < 0.0)
        {
            return Err(format!(
                "bodygen_weights: {w} is not a weight (finite, ≥ 0)"
            ));
        }
        // f32 settings print as written (1.3, not 1.2999999523162842).
        if let Some(scale) = self
            .bodygen_tempo
            .filter(|s| !(s.is_finite() && *s > 0.0 && *s <= 10.0))
        {
            return Err(format!(
                "bodygen_tempo = {scale}: needs a number > 0 and ≤ 10"
            ));
        }
        let lead = self.bodygen_tempo_lead;
        if !(lead.is_finite() && (0.0..=2.0).contains(&lead)) {
            return Err(format!("bodygen_tempo_lead = {lead}: needs 0 to 2 s"));
        }
        let p5 = self.bodygen_speed_weight;
        if !(p5.is_finite() && p5 >= 0.0) {
            return Err(format!(
                "bodygen_speed_weight = {p5}: not a weight (finite, ≥ 0)"
            ));
        }
        let p6 = self.bodygen_idle_weight;
        if !(p6.is_finite() && p6 >= 0.0) {
            return Err(format!(
                "bodygen_idle_weight = {p6}: not a weight (finite, ≥ 0)"
            ));
        }
        Ok(())
    }

    /// The three heuristics with these settings.
    pub fn heuristics(&self) -> [Heuristic; 3] {
        [
            Heuristic::Distance {
                theta: self.distance_theta,
            },
            Heuristic::LinH {
                history: self.linh_history,
                shifts: self.linh_shifts,
                beta: self.linh_beta,
            },
            Heuristic::ParamH {
                history: self.paramh_history,
                shifts: self.paramh_shifts,
                beta: self.paramh_beta,
                extrapolate: crate::heuristics::DEFAULT_EXTRAPOLATION,
            },
        ]
    }

    /// BodyGen's settings.
    pub fn bodygen(&self) -> crate::inference::BodyGenConfig {
        let b = crate::inference::BodyGenConfig::default();
        crate::inference::BodyGenConfig {
            q: self.bodygen_q.clone(),
            runs: self.bodygen_runs,
            hand: self.bodygen_hand,
            beta3: self.bodygen_beta3,
            timing: self.bodygen_timing,
            clock_scale: self.bodygen_clock_scale,
            reference_phase: self.bodygen_reference_phase,
            common_noise: self.bodygen_common_noise,
            warm_start: self.bodygen_warm_start,
            body_points: self.bodygen_body_points.clone(),
            smoothing: self.bodygen_smoothing,
            value: self.bodygen_value.choice(),
            plan: crate::planner::PlanConfig {
                samples: self.bodygen_samples,
                horizon: self.bodygen_horizon,
                iterations: self.bodygen_iterations,
                seed: self.bodygen_seed,
                noise: self.bodygen_noise,
                platform_noise: self.bodygen_platform_noise,
                lambda: self.bodygen_lambda,
                relative_lambda: (self.bodygen_relative_lambda != 0.0)
                    .then_some(self.bodygen_relative_lambda),
                weights: self.bodygen_weights,
                speed_weight: self.bodygen_speed_weight,
                idle_weight: self.bodygen_idle_weight,
                antithetic: self.bodygen_antithetic,
                tempo: self.bodygen_tempo.map(|scale| crate::planner::Tempo {
                    scale,
                    lead: self.bodygen_tempo_lead,
                }),
                ..b.plan
            },
        }
    }
}

/// One trial of an experiment.
#[derive(Clone, Debug, PartialEq)]
pub struct Trial {
    /// `<environment>-<actor>-t<NN>`.
    pub name: String,
    /// Environment.
    pub environment: String,
    /// Actor.
    pub actor: String,
    /// The recorded (true) target.
    pub target: usize,
    /// Added to the stops.
    pub stop_shift: f64,
}

impl Trial {
    /// The recording of this trial in `dir`: `<name>.csv`, else the folder `<name>/`.
    pub fn recording(&self, dir: &Path) -> PathBuf {
        let csv = dir.join(format!("{}.csv", self.name));
        if csv.exists() {
            csv
        } else {
            dir.join(&self.name)
        }
    }
}

/// The trial's name.
pub fn trial_name(environment: &str, actor: &str, target: usize) -> String {
    format!("{environment}-{actor}-t{target:02}")
}

impl Experiment {
    /// Parses an experiment file's text; `what` names it in errors.
    pub fn parse(text: &str, what: &str) -> Result<Experiment, Error> {
        let e: Experiment = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].lines().count().max(1))
                .unwrap_or(1);
            Error::Csv {
                file: what.into(),
                line: line as u64,
                message: e.message().to_string(),
            }
        })?;
        e.check(what)?;
        Ok(e)
    }

    /// Loads a built-in experiment by name or a file by path.
    pub fn load(name_or_path: &str) -> Result<Experiment, Error> {
        if let Some((n, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            return Self::parse(text, &format!("scenes/experiments/{n}.toml"));
        }
        let path = Path::new(name_or_path);
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&text, name_or_path)
    }

    fn check(&self, what: &str) -> Result<(), Error> {
        let bad = |m: String| Error::Invalid(format!("experiment {what}: {m}"));
        if self.name.trim().is_empty() {
            return Err(bad(
                "name = \"\": an experiment needs a name (its trial files carry it)".into(),
            ));
        }
        // The name goes unquoted into the answers' CSV and the tables, and
        // may one day name a folder: no separators of either.
        if !self
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            return Err(bad(format!(
                "name = {:?}: use letters, digits, '-', '_' and '.' (the name goes into \
                 answer files and tables)",
                self.name
            )));
        }
        if let Some(s) = self.stops.iter().find(|s| !(0.0..=1.0).contains(*s)) {
            return Err(bad(format!(
                "stop {s} is not a fraction of a recording (0 to 1)"
            )));
        }
        if self.stops.is_empty() || self.conditions.is_empty() {
            return Err(bad("needs stops and at least one condition".into()));
        }
        if let Some(w) = self.stops.windows(2).find(|w| w[1] <= w[0]) {
            return Err(bad(format!("stops must increase: {} then {}", w[0], w[1])));
        }
        for c in &self.conditions {
            let shifted =
                [self.stops[0], self.stops[self.stops.len() - 1]].map(|s| s + c.stop_shift);
            if !shifted.iter().all(|s| (0.0..=1.0).contains(s)) {
                return Err(bad(format!(
                    "condition {}: stop_shift {} moves the stops to {} … {}, outside 0 to 1",
                    c.environment, c.stop_shift, shifted[0], shifted[1]
                )));
            }
            if let Some(a) = c
                .actors
                .iter()
                .enumerate()
                .find(|(i, a)| c.actors[..*i].contains(a))
            {
                return Err(bad(format!(
                    "condition {}: actor {} is listed twice",
                    c.environment, a.1
                )));
            }
            if let Some(targets) = &c.targets {
                if targets.is_empty() {
                    return Err(bad(format!(
                        "condition {}: targets = [] leaves no trials (leave it out for all {TARGET_COUNT})",
                        c.environment
                    )));
                }
                if let Some(t) = targets
                    .iter()
                    .enumerate()
                    .find(|(i, t)| targets[..*i].contains(t))
                {
                    return Err(bad(format!(
                        "condition {}: target {} is listed twice",
                        c.environment, t.1
                    )));
                }
            }
        }
        self.models
            .check()
            .map_err(|m| bad(format!("[models] {m}")))?;
        for c in &self.conditions {
            if let Some(t) = c
                .targets
                .iter()
                .flatten()
                .find(|t| !(1..=TARGET_COUNT).contains(*t))
            {
                return Err(bad(format!(
                    "condition {}: target {t} does not exist (1 to {TARGET_COUNT})",
                    c.environment
                )));
            }
            if c.actors.is_empty() {
                return Err(bad(format!("condition {} has no actors", c.environment)));
            }
        }
        let trials = self.trials();
        if let Some((_, t)) = trials
            .iter()
            .enumerate()
            .find(|(i, t)| trials[..*i].iter().any(|u| u.name == t.name))
        {
            return Err(bad(format!(
                "trial {} is in two conditions (environment {}, actor {}): each trial once",
                t.name, t.environment, t.actor
            )));
        }
        if let TargetLayout::Distractors { min, max, .. } = self.targets
            && (min > max || max > 8)
        {
            return Err(bad(format!(
                "distractors {min} to {max}: need min ≤ max ≤ 8 (non-adjacent targets in a 3 × 6 grid)"
            )));
        }
        Ok(())
    }

    /// Every trial, in the experiment's order (condition, actor, target).
    pub fn trials(&self) -> Vec<Trial> {
        let mut out = Vec::new();
        for c in &self.conditions {
            for a in &c.actors {
                let targets: Vec<usize> = c
                    .targets
                    .clone()
                    .unwrap_or_else(|| (1..=TARGET_COUNT).collect());
                for t in targets {
                    out.push(Trial {
                        name: trial_name(&c.environment, a, t),
                        environment: c.environment.clone(),
                        actor: a.clone(),
                        target: t,
                        stop_shift: c.stop_shift,
                    });
                }
            }
        }
        out
    }
}

/// Whether targets `a` and `b` (ids) are neighbours in the 3 × 6 grid: next
/// to each other in a row or a column (4-neighbourhood; with diagonals, no
/// more than 6 targets of the grid are pairwise apart, too few for 6
/// distractors).
pub fn adjacent(a: usize, b: usize) -> bool {
    let (ra, ca) = ((a - 1) / 6, (a - 1) % 6);
    let (rb, cb) = ((b - 1) / 6, (b - 1) % 6);
    ra.abs_diff(rb) + ca.abs_diff(cb) == 1
}

pub(crate) fn name_seed(name: &str) -> u64 {
    // FNV-1a: stable across platforms and Rust versions.
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Trial `trial`'s shown targets for Experiment 3: the true one and
/// `min..=max` distractors, pairwise non-adjacent, drawn from `seed` and the name.
pub fn distractors(trial: &Trial, min: usize, max: usize, seed: u64) -> Vec<usize> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ name_seed(&trial.name));
    let want = rng.random_range(min..=max);
    // Greedy draws in random order; restart a few times if the grid fills early.
    let mut best = vec![trial.target];
    for _ in 0..32 {
        let mut order: Vec<usize> = (1..=TARGET_COUNT).filter(|&t| t != trial.target).collect();
        for i in (1..order.len()).rev() {
            order.swap(i, rng.random_range(0..=i));
        }
        let mut shown = vec![trial.target];
        for t in order {
            if shown.len() == want + 1 {
                break;
            }
            if shown.iter().all(|&s| !adjacent(s, t)) {
                shown.push(t);
            }
        }
        if shown.len() > best.len() {
            best = shown;
        }
        if best.len() == want + 1 {
            break;
        }
    }
    best.sort_unstable();
    best
}

/// The positions shown in a trial: target id → position (world, m).
pub type Shown = BTreeMap<usize, DVec3>;

/// Whether `p` lies over the table top (the built-in table: |x| ≤ 0.7, |y| ≤ 0.35).
pub fn on_table(p: DVec3) -> bool {
    p.x.abs() <= 0.7 && p.y.abs() <= 0.35
}

/// The environment's targets, all shown.
pub fn fixed_targets(scene: &Scene) -> Shown {
    scene
        .targets
        .iter()
        .enumerate()
        .map(|(i, &p)| (i + 1, p))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An experiment that sets nothing runs BodyGen as `bodygen infer` and
    /// `bodygen stream` do.
    #[test]
    fn the_models_defaults_are_bodygens() {
        assert_eq!(
            Models::default().bodygen(),
            crate::inference::BodyGenConfig::default()
        );
    }
}

//! `bodygen run`: an experiment over a folder of recordings, trial by trial,
//! resumable and shardable; `bodygen merge` joins shards.
//!
//! Output folder:
//! - `run.json`: the experiment and model settings the results belong to; a
//!   run (or merge) into a folder made with other settings is refused.
//! - `trials/<trial>.json`: one file per finished trial (evidence table rows,
//!   posteriors per stop and model), written atomically (a temporary file,
//!   then a rename), so a killed run loses at most the trial in flight and
//!   `--resume` skips the trials already there.
//! - `evidence.csv`, `posteriors.csv`, `summary.csv`, `steps.csv`, `targets.csv`,
//!   `summary.svg`, `targets-<model>.svg`, and with two trials or more
//!   `calibrated.csv` and `calibrated-versus.csv`
//!   ([`super::calibration`]): tables and figures over every trial
//!   file in the folder, in the experiment's trial order, so that a merged
//!   set of shards writes exactly what one unsharded run writes.
//!
//! Shard `i/n` takes the trials whose position in the experiment's order is
//! `i − 1` modulo `n`. Every trial's planner seed derives from the settings'
//! seed and the trial's name, never from its position, so a trial gives the
//! same numbers in any shard.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::{
    Experiment, Positions, Shown, TargetLayout, Trial, distractors, fixed_targets, name_seed,
    on_table,
};
use crate::error::Error;
use crate::gpu::context::{AdapterRequest, GpuContext};
use crate::heuristics::{Heuristic, active_wrist};
use crate::ik::{IkFit, IkOptions};
use crate::inference::{BodyGen, Evidence, Observer, stop_frame};
use crate::io::write_file;
use crate::planner::{Planner, ValueChoice};
use crate::recording::Recording;
use crate::scene::Scene;

/// The format of the files in a results folder.
/// 3: a BodyGen run's goals draw one noise stream (common random numbers).
/// 4: the planner's platform motors draw their own noise σ (`bodygen_platform_noise`).
/// 5: the window open at a stop counts with the frames it has (`Evidence::frames`).
/// 6: a trial file names its experiment, and `run.json` its shard.
const FORMAT: u32 = 6;

/// A part of the trials: `index` of `count` (1-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 1..=count.
    pub index: usize,
    /// Shards in all.
    pub count: usize,
}

impl Shard {
    /// Everything.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Parses `i/n`.
    pub fn parse(text: &str) -> Result<Shard, Error> {
        let bad = || Error::Invalid(format!("--shard {text}: expected i/n with 1 ≤ i ≤ n"));
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    fn takes(&self, position: usize) -> bool {
        position % self.count == self.index - 1
    }
}

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Folder of recordings (`<trial>.csv` or `<trial>/`).
    pub recordings: PathBuf,
    /// Results folder.
    pub out: PathBuf,
    /// Skip trials already in `out/trials/`.
    pub resume: bool,
    /// Which part of the trials.
    pub shard: Shard,
    /// GPU adapter (substring of its name).
    pub adapter: Option<String>,
    /// Models to run: any of `bodygen`, `distance`, `linh`, `paramh`.
    pub models: Vec<String>,
    /// Draw a progress bar on stderr.
    pub progress: bool,
}

/// The settings a results folder belongs to (`run.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSettings {
    /// File format.
    pub format: u32,
    /// The experiment.
    pub experiment: Experiment,
    /// The models run.
    pub models: Vec<String>,
    /// The shard `[i, n]` this folder holds, when the run was split; none
    /// for a whole run or a complete merge.
    #[serde(default)]
    pub shard: Option<[usize; 2]>,
    /// The runs `bodygen pool` pooled into this folder, each one's BodyGen
    /// seed and runs (the experiment's `bodygen_runs` is their sum, its
    /// `bodygen_seed` the first's); empty for a folder that one run made.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pooled: Vec<Draw>,
}

/// One run's BodyGen draw: its seed, and how many planner runs it made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Draw {
    /// `bodygen_seed`.
    pub seed: u32,
    /// `bodygen_runs`.
    pub runs: u32,
}

impl RunSettings {
    /// The settings of a whole run of `experiment` with `models`.
    pub fn new(experiment: &Experiment, models: &[String]) -> RunSettings {
        RunSettings {
            format: FORMAT,
            experiment: experiment.clone(),
            models: models.to_vec(),
            shard: None,
            pooled: Vec::new(),
        }
    }

    /// The draws BodyGen's evidence in this folder comes from: the pooled
    /// runs, or the one run that made it.
    pub fn draws(&self) -> Vec<Draw> {
        if self.pooled.is_empty() {
            vec![Draw {
                seed: self.experiment.models.bodygen_seed,
                runs: self.experiment.models.bodygen_runs,
            }]
        } else {
            self.pooled.clone()
        }
    }

    /// These settings less the shard: what the shards of one run share.
    fn whole(&self) -> RunSettings {
        RunSettings {
            shard: None,
            ..self.clone()
        }
    }
}

/// A stopping point of a trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stop {
    /// Fraction of the recording (shift included).
    pub fraction: f64,
    /// The experiment's stop it comes from.
    pub stop: f64,
    /// Frame index.
    pub frame: usize,
}

/// One model's posterior at one stop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Posterior {
    /// The experiment's stop.
    pub stop: f64,
    /// Model (`distance`, `linh`, `paramh`, `bodygen-q<q>`).
    pub model: String,
    /// Probability per shown target, in `TrialResult::shown` order.
    pub probabilities: Vec<f64>,
}

/// A heuristic's distances at one stop: what its posterior is made of, kept
/// so that model fitting can try other α and β without the recording.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeuristicEvidence {
    /// The experiment's stop.
    pub stop: f64,
    /// `distance`, `linh` or `paramh`.
    pub model: String,
    /// Per window ending `k` samples before the stop (`k = 0..=`
    /// [`Heuristic::FIT_SHIFTS`]; Distance: `k = 0` only), the distance of each
    /// shown target (m, `TrialResult::shown` order); `None`: no such window,
    /// or a hand at rest in it.
    ///
    /// Stored as f32 (sub-micrometre here) to keep trial files small; the
    /// posteriors are computed from the stored values.
    ///
    /// [`Heuristic::FIT_SHIFTS`]: crate::heuristics::Heuristic::FIT_SHIFTS
    pub distances: Vec<Option<Vec<f32>>>,
}

impl HeuristicEvidence {
    /// The distances as f64, per window.
    pub fn windows(&self) -> Vec<Option<Vec<f64>>> {
        self.distances
            .iter()
            .map(|w| {
                w.as_ref()
                    .map(|d| d.iter().map(|&x| f64::from(x)).collect())
            })
            .collect()
    }
}

/// What a trial produced (`trials/<trial>.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// Trial name.
    pub trial: String,
    /// The experiment's name.
    pub experiment: String,
    /// Environment.
    pub environment: String,
    /// Actor.
    pub actor: String,
    /// True target.
    pub target: usize,
    /// Shown targets: (id, position xyz m).
    pub shown: Vec<(usize, [f64; 3])>,
    /// Frames of the recording.
    pub frames: usize,
    /// RMS keypoint residual of the IK, m.
    pub ik_rms: f64,
    /// Stops.
    pub stops: Vec<Stop>,
    /// BodyGen's evidence table (empty if it was not run).
    pub evidence: Vec<Evidence>,
    /// The heuristics' distances per stop (those run).
    pub heuristic_evidence: Vec<HeuristicEvidence>,
    /// Posteriors.
    pub posteriors: Vec<Posterior>,
}

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct RunReport {
    /// Trials computed now.
    pub computed: usize,
    /// Trials found finished (resume).
    pub skipped: usize,
    /// Trials left out by the layout (their target is not shown).
    pub dropped: Vec<String>,
    /// Seconds.
    pub seconds: f64,
}

pub(super) fn trial_path(out: &Path, name: &str) -> PathBuf {
    out.join("trials").join(format!("{name}.json"))
}

/// The settings of the results folder `dir` (its `run.json`).
pub fn read_settings(dir: &Path) -> Result<RunSettings, Error> {
    let path = dir.join("run.json");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let not_ours = |e: serde_json::Error| {
        Error::Invalid(format!(
            "{}: not a bodygen run.json of this version ({e})",
            path.display()
        ))
    };
    let mut json: serde_json::Value = serde_json::from_str(&text).map_err(not_ours)?;
    // A run.json written before BodyGen's planner could pace its goals has
    // no `bodygen_tempo`: its runs planned unpaced, whatever the default is now.
    if let Some(models) = json
        .pointer_mut("/experiment/models")
        .and_then(serde_json::Value::as_object_mut)
    {
        models
            .entry("bodygen_tempo")
            .or_insert(serde_json::Value::Null);
        // Nor, before BodyGen smoothed its windows, `bodygen_smoothing`.
        models
            .entry("bodygen_smoothing")
            .or_insert(serde_json::Value::from(0));
        // Nor, before its plans reached with the wrist it watches and held
        // the other still, `bodygen_hand` and `bodygen_idle_weight`.
        models
            .entry("bodygen_hand")
            .or_insert(serde_json::Value::from("nearer"));
        models
            .entry("bodygen_idle_weight")
            .or_insert(serde_json::Value::from(0.0));
        // Nor, before a window's reference could be placed by the distance
        // gone, `bodygen_reference_phase`.
        models
            .entry("bodygen_reference_phase")
            .or_insert(serde_json::Value::from("elapsed"));
    }
    let settings: RunSettings = serde_json::from_value(json).map_err(not_ours)?;
    // What an experiment file must hold, a run.json must too: it is read as
    // the settings its trials were made with.
    if settings.format != FORMAT {
        return Err(Error::Invalid(format!(
            "{}: format {}, where this bodygen reads format {FORMAT}: made by another version",
            path.display(),
            settings.format
        )));
    }
    settings.experiment.check(&path.display().to_string())?;
    if let Some(d) = settings.pooled.iter().find(|d| d.runs == 0) {
        return Err(Error::Invalid(format!(
            "{}: pooled seed {} with 0 runs",
            path.display(),
            d.seed
        )));
    }
    Ok(settings)
}

/// Where two settings first differ, as `field: a, not b` (the field's path
/// in `run.json`), for an error that says what is other; empty if they do
/// not.
pub(crate) fn first_difference(a: &RunSettings, b: &RunSettings) -> String {
    fn walk(path: &str, a: &serde_json::Value, b: &serde_json::Value) -> Option<String> {
        use serde_json::Value;
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                keys.sort();
                keys.dedup();
                keys.into_iter().find_map(|k| {
                    let (u, v) = (
                        x.get(k).unwrap_or(&Value::Null),
                        y.get(k).unwrap_or(&Value::Null),
                    );
                    let at = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    walk(&at, u, v)
                })
            }
            _ if a == b => None,
            _ => Some(format!("{path}: {a}, not {b}")),
        }
    }
    let value = |s: &RunSettings| serde_json::to_value(s).unwrap_or_default();
    walk("", &value(a), &value(b)).unwrap_or_default()
}

/// Writes `run.json`, or checks that the one there matches.
pub(super) fn claim(out: &Path, settings: &RunSettings, resume: bool) -> Result<(), Error> {
    let path = out.join("run.json");
    let text = serde_json::to_string_pretty(settings).map_err(|e| {
        Error::Invalid(format!(
            "{}: the run's settings cannot be written as JSON ({e})",
            path.display()
        ))
    })?;
    if path.exists() {
        let there = read_settings(out)?;
        if &there != settings {
            let pooled = if there.pooled.is_empty() {
                String::new()
            } else {
                format!(", pooled from {} runs by bodygen pool", there.pooled.len())
            };
            return Err(Error::Invalid(format!(
                "{} holds results of other settings (experiment {} with models {}{pooled}; {}); use another --out",
                out.display(),
                there.experiment.name,
                there.models.join(","),
                first_difference(&there, settings)
            )));
        }
        let any = std::fs::read_dir(out.join("trials"))
            .map(|mut d| d.next().is_some())
            .unwrap_or(false);
        if any && !resume {
            return Err(Error::Invalid(format!(
                "{} already holds finished trials: pass --resume to continue, or use another --out",
                out.display()
            )));
        }
        return Ok(());
    }
    let stray = std::fs::read_dir(out.join("trials"))
        .into_iter()
        .flatten()
        .flatten()
        .find(|e| e.file_name().to_string_lossy().ends_with(".json"));
    if let Some(entry) = stray {
        return Err(Error::Invalid(format!(
            "{} holds trial files ({} …) but no run.json: what made them cannot be checked; \
             use another --out, or move them",
            out.display(),
            entry.path().display()
        )));
    }
    write_file(&path, text.as_bytes())
}

/// Loaded scenes, planners and per-(environment, actor) target layouts.
struct Cache<'a> {
    experiment: &'a Experiment,
    recordings: &'a Path,
    ctx: Option<GpuContext>,
    adapter: Option<String>,
    scenes: BTreeMap<(String, String), Scene>,
    planners: BTreeMap<(String, String), Planner>,
    layouts: BTreeMap<(String, String), Shown>,
}

impl Cache<'_> {
    fn scene(&mut self, env: &str, actor: &str) -> Result<&Scene, Error> {
        let key = (env.to_string(), actor.to_string());
        if !self.scenes.contains_key(&key) {
            self.scenes.insert(key.clone(), Scene::load(env, actor)?);
        }
        Ok(&self.scenes[&key])
    }

    fn ctx(&mut self) -> Result<&GpuContext, Error> {
        if self.ctx.is_none() {
            let ctx = GpuContext::new(&AdapterRequest {
                name: self.adapter.clone(),
                backends: None,
            })?;
            crate::gpu::context::announce(&ctx.info);
            self.ctx = Some(ctx);
        }
        Ok(self.ctx.as_ref().expect("set above"))
    }

    fn planner(&mut self, env: &str, actor: &str) -> Result<(), Error> {
        let key = (env.to_string(), actor.to_string());
        if self.planners.contains_key(&key) {
            return Ok(());
        }
        let config = self.experiment.models.bodygen();
        let scene = self.scene(env, actor)?.clone();
        // Where none ships, BodyGen plans without one (as `bodygen plan` says on stderr).
        let ctx = self.ctx()?;
        let planner = Planner::with_value_choice(ctx, &scene, &config.plan, &config.value)?;
        self.planners.insert(key, planner);
        Ok(())
    }

    /// The targets trial `trial` shows.
    fn shown(&mut self, trial: &Trial) -> Result<Shown, Error> {
        let scene = self.scene(&trial.environment, &trial.actor)?.clone();
        match self.experiment.targets {
            TargetLayout::Fixed {} => Ok(fixed_targets(&scene)),
            TargetLayout::Distractors {
                min,
                max,
                seed,
                positions,
            } => {
                let all = match positions {
                    Positions::Fixed => fixed_targets(&scene),
                    Positions::EndPoints => self.end_point_layout(&scene, trial)?,
                };
                Ok(distractors(trial, min, max, seed)
                    .into_iter()
                    .filter_map(|t| all.get(&t).map(|&p| (t, p)))
                    .collect())
            }
            TargetLayout::EndPoints {} => self.end_point_layout(&scene, trial),
        }
    }

    /// Experiment 2's layout of `trial`'s environment and actor, made once.
    fn end_point_layout(&mut self, scene: &Scene, trial: &Trial) -> Result<Shown, Error> {
        let key = (trial.environment.clone(), trial.actor.clone());
        if !self.layouts.contains_key(&key) {
            let layout = self.end_points(scene, trial)?;
            self.layouts.insert(key.clone(), layout);
        }
        Ok(self.layouts[&key].clone())
    }

    /// Experiment 2's layout: every target at the end of the actor's reach for it.
    fn end_points(&self, scene: &Scene, like: &Trial) -> Result<Shown, Error> {
        let mut shown = Shown::new();
        for t in self.experiment.trials() {
            if t.environment != like.environment || t.actor != like.actor {
                continue;
            }
            let fit = fit_trial(scene, &t, self.recordings)?;
            let last = fit.wrists.len() - 1;
            let wrist = active_wrist(&fit.wrists);
            let end = fit.wrists[last][wrist];
            let p = DVec3::new(end.x, end.y, scene.targets[t.target - 1].z);
            if on_table(p) {
                shown.insert(t.target, p);
            }
        }
        Ok(shown)
    }
}

fn fit_trial(scene: &Scene, trial: &Trial, recordings: &Path) -> Result<IkFit, Error> {
    let path = trial.recording(recordings);
    let rec = Recording::load(&path, None)
        .map_err(|e| Error::Invalid(format!("trial {}: {e}", trial.name)))?;
    if rec.frames.len() < 3 {
        return Err(Error::Invalid(format!(
            "trial {}: {} has {} frames; a reach needs at least 3",
            trial.name,
            path.display(),
            rec.frames.len()
        )));
    }
    crate::ik::fit(&scene.model, &rec, &IkOptions::default())
}

/// Computes one trial.
fn compute(
    cache: &mut Cache,
    trial: &Trial,
    models: &[String],
) -> Result<Option<TrialResult>, Error> {
    let shown = cache.shown(trial)?;
    if !shown.contains_key(&trial.target) {
        return Ok(None);
    }
    let scene = cache.scene(&trial.environment, &trial.actor)?.clone();
    let fit = fit_trial(&scene, trial, cache.recordings)?;
    let n = fit.times.len();
    let stops: Vec<Stop> = cache
        .experiment
        .stops
        .iter()
        .map(|&s| {
            let fraction = (s + trial.stop_shift).clamp(0.0, 1.0);
            Stop {
                fraction,
                stop: s,
                frame: stop_frame(n, fraction),
            }
        })
        .collect();
    let targets: Vec<(usize, DVec3)> = shown.iter().map(|(&id, &p)| (id, p)).collect();
    let heuristics: Vec<Heuristic> = cache
        .experiment
        .models
        .heuristics()
        .into_iter()
        .filter(|h| models.iter().any(|m| m == h.name()))
        .collect();
    let with_bodygen = models.iter().any(|m| m == "bodygen");
    if with_bodygen {
        cache.planner(&trial.environment, &trial.actor)?;
    }
    let mut config = cache.experiment.models.bodygen();
    config.plan.seed ^= name_seed(&trial.name) as u32;
    let key = (trial.environment.clone(), trial.actor.clone());
    let bodygen = match (&cache.ctx, cache.planners.get(&key)) {
        (Some(ctx), Some(planner)) if with_bodygen => Some(BodyGen {
            config: config.clone(),
            ctx,
            planner,
        }),
        _ => None,
    };
    let observer = Observer::new(&targets, heuristics, bodygen)?;
    let mut posteriors = Vec::new();
    let mut heuristic_evidence = Vec::new();
    for h in observer.heuristics() {
        for s in &stops {
            let shifts = h.shifts().max(Heuristic::FIT_SHIFTS);
            let evidence = HeuristicEvidence {
                stop: s.stop,
                model: h.name().to_string(),
                distances: observer
                    .heuristic_distances(h, &fit, s.frame, shifts)?
                    .into_iter()
                    .map(|w| w.map(|d| d.iter().map(|&x| x as f32).collect()))
                    .collect(),
            };
            posteriors.push(Posterior {
                stop: s.stop,
                model: h.name().to_string(),
                probabilities: observer.posterior_of_distances(h, &evidence.windows()),
            });
            heuristic_evidence.push(evidence);
        }
    }
    let mut rows = Vec::new();
    if let Some(b) = observer.bodygen() {
        let frames: Vec<usize> = stops.iter().map(|s| s.frame).collect();
        rows = observer.evidence(&fit, &frames)?;
        for (&q, model) in b.config.q.iter().zip(b.models()) {
            for s in &stops {
                posteriors.push(Posterior {
                    stop: s.stop,
                    model: model.clone(),
                    probabilities: observer.bodygen_posterior(&rows, q, s.frame),
                });
            }
        }
    }
    let residuals: Vec<f64> = fit
        .residual
        .iter()
        .copied()
        .filter(|r| r.is_finite())
        .collect();
    Ok(Some(TrialResult {
        trial: trial.name.clone(),
        experiment: cache.experiment.name.clone(),
        environment: trial.environment.clone(),
        actor: trial.actor.clone(),
        target: trial.target,
        shown: shown.iter().map(|(&id, p)| (id, p.to_array())).collect(),
        frames: n,
        ik_rms: (residuals.iter().map(|r| r * r).sum::<f64>() / residuals.len().max(1) as f64)
            .sqrt(),
        stops,
        evidence: rows,
        heuristic_evidence,
        posteriors,
    }))
}

/// The models an experiment runs: BodyGen and the three heuristics, by the
/// names `RunOptions::models` takes.
pub const MODELS: [&str; 4] = ["bodygen", "distance", "linh", "paramh"];

/// Runs `experiment` as `options` say.
pub fn run(experiment: &Experiment, options: &RunOptions) -> Result<RunReport, Error> {
    if let Some(m) = options
        .models
        .iter()
        .find(|m| !MODELS.contains(&m.as_str()))
    {
        return Err(Error::Invalid(format!(
            "no model \"{m}\": use {}",
            MODELS.join(", ")
        )));
    }
    if let Some((_, m)) = options
        .models
        .iter()
        .enumerate()
        .find(|(i, m)| options.models[..*i].contains(m))
    {
        return Err(Error::Usage(format!(
            "--models names {m} twice: name each model once"
        )));
    }
    if !options.recordings.is_dir() {
        return Err(Error::Usage(format!(
            "--recordings {}: no such folder (make the stimuli with bodygen synth --experiment, \
             or give the folder of the recordings)",
            options.recordings.display()
        )));
    }
    crate::io::refuse_inputs("--out", &options.out, [options.recordings.as_path()])?;
    let value = experiment.models.bodygen_value.choice();
    if options.models.iter().any(|m| m == "bodygen") && matches!(value, ValueChoice::Folder(_)) {
        // A value folder missing a scene's file is refused before anything
        // is written, not at that scene's first trial.
        let scenes: std::collections::BTreeSet<(String, String)> = experiment
            .trials()
            .into_iter()
            .map(|t| (t.environment, t.actor))
            .collect();
        for (env, actor) in scenes {
            value.resolve(&Scene::load(&env, &actor)?)?;
        }
    }
    let t0 = std::time::Instant::now();
    let settings = RunSettings {
        shard: (options.shard.count > 1).then_some([options.shard.index, options.shard.count]),
        ..RunSettings::new(experiment, &options.models)
    };
    std::fs::create_dir_all(options.out.join("trials"))
        .map_err(|e| Error::io(options.out.join("trials"), e))?;
    claim(&options.out, &settings, options.resume)?;
    let trials: Vec<Trial> = experiment
        .trials()
        .into_iter()
        .enumerate()
        .filter(|(i, _)| options.shard.takes(*i))
        .map(|(_, t)| t)
        .collect();
    let mut cache = Cache {
        experiment,
        recordings: &options.recordings,
        ctx: None,
        adapter: options.adapter.clone(),
        scenes: BTreeMap::new(),
        planners: BTreeMap::new(),
        layouts: BTreeMap::new(),
    };
    let bar = if options.progress {
        indicatif::ProgressBar::new(trials.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} trials, {per_sec}, ETA {eta} {msg}",
        )
        .map_err(|e| Error::Invalid(format!("the progress bar's template: {e}")))?,
    );
    let mut report = RunReport::default();
    for trial in &trials {
        let path = trial_path(&options.out, &trial.name);
        if path.exists() {
            read_trial(&path, trial, &settings)?;
            report.skipped += 1;
            bar.inc(1);
            continue;
        }
        bar.set_message(trial.name.clone());
        let computed =
            crate::interrupt::check().and_then(|()| compute(&mut cache, trial, &options.models));
        let computed = computed.map_err(|e| match e {
            Error::Interrupted(_) => {
                bar.abandon();
                interrupted(&options.out, trial, &report, trials.len())
            }
            e => e,
        })?;
        match computed {
            Some(result) => {
                let text = serde_json::to_string(&result).map_err(|e| {
                    Error::Invalid(format!(
                        "trial {}: its result cannot be written as JSON ({e})",
                        trial.name
                    ))
                })?;
                write_file(&path, text.as_bytes())?;
                report.computed += 1;
            }
            None => report.dropped.push(trial.name.clone()),
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    report.seconds = t0.elapsed().as_secs_f64();
    Ok(report)
}

/// What an interrupted run says: the trial it was on, how many of the run's
/// trials are finished (written now, there from before, or dropped by the
/// layout, as a resumed run drops them again), where, and how to go on.
/// The trial it was on left nothing behind.
fn interrupted(out: &Path, trial: &Trial, report: &RunReport, trials: usize) -> Error {
    let finished = report.computed + report.skipped + report.dropped.len();
    Error::Interrupted(format!(
        "interrupted during trial {}: {finished} of this run's {trials} trials are finished, in {}; \
         run it again with --resume (resume=True from Python) to go on from there",
        trial.name,
        out.join("trials").display()
    ))
}

/// Joins the trials of `shards` (the results folders of the shards of one
/// run) into `out`; returns how many trial files were copied, and the
/// settings. Everything is checked before anything is written: the shards'
/// settings agree, every shard `1..=n` is there once, every trial file is a
/// trial of this run under its own name, and what `out` already holds
/// belongs to the same run and agrees byte for byte.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<(usize, RunSettings), Error> {
    let first = shards
        .first()
        .ok_or_else(|| Error::Invalid("merge: no shards given".into()))?;
    crate::io::refuse_inside("--out", out, shards.iter().map(PathBuf::as_path))?;
    let settings = read_settings(first)?.whole();
    let mut count = None;
    let mut seen = BTreeMap::new();
    let mut copies: BTreeMap<std::ffi::OsString, (PathBuf, Vec<u8>)> = BTreeMap::new();
    let trials: BTreeMap<String, Trial> = settings
        .experiment
        .trials()
        .into_iter()
        .map(|t| (format!("{}.json", t.name), t))
        .collect();
    for dir in shards {
        let s = read_settings(dir)?;
        if s.whole() != settings {
            return Err(Error::Invalid(format!(
                "{} was run with other settings than {} ({}); only shards of one run merge",
                dir.display(),
                first.display(),
                first_difference(&s.whole(), &settings)
            )));
        }
        let [index, n] = s.shard.unwrap_or([1, 1]);
        if *count.get_or_insert(n) != n {
            return Err(Error::Invalid(format!(
                "{} is shard {index} of {n}, {} one of {}: only shards of one split merge",
                dir.display(),
                first.display(),
                count.unwrap_or(n)
            )));
        }
        if let Some(other) = seen.insert(index, dir.clone()) {
            return Err(Error::Invalid(format!(
                "{} and {} are both shard {index} of {n}",
                other.display(),
                dir.display()
            )));
        }
        let folder = dir.join("trials");
        let entries = std::fs::read_dir(&folder).map_err(|e| Error::io(&folder, e))?;
        for entry in entries {
            let entry = entry.map_err(|e| Error::io(&folder, e))?;
            let name = entry.file_name();
            let path = entry.path();
            if !name.to_string_lossy().ends_with(".json") {
                continue;
            }
            let trial = trials.get(name.to_string_lossy().as_ref()).ok_or_else(|| {
                Error::Invalid(format!(
                    "{}: no trial of experiment {} has this name",
                    path.display(),
                    settings.experiment.name
                ))
            })?;
            let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
            check_trial(&path, &bytes, trial, &s)?;
            if let Some((other, there)) = copies.get(&name) {
                if there != &bytes {
                    return Err(Error::Invalid(format!(
                        "trial {} differs between shards ({} and {})",
                        name.to_string_lossy(),
                        other.display(),
                        path.display()
                    )));
                }
                continue;
            }
            copies.insert(name, (path, bytes));
        }
    }
    let n = count.unwrap_or(1);
    let missing: Vec<String> = (1..=n)
        .filter(|i| !seen.contains_key(i))
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(Error::Invalid(format!(
            "merge: shard(s) {} of {n} are missing; give every shard's folder",
            missing.join(", ")
        )));
    }
    // An --out of other settings is refused before its trials are compared;
    // run.json is written only after they have been, where there is none.
    let claimed = out.join("run.json").exists();
    if claimed {
        claim(out, &settings, true)?;
    }
    let mut files = 0;
    let mut writes = Vec::new();
    for (name, (from, bytes)) in &copies {
        let target = out.join("trials").join(name);
        if target.exists() {
            let there = std::fs::read(&target).map_err(|e| Error::io(&target, e))?;
            if &there != bytes {
                return Err(Error::Invalid(format!(
                    "trial {} differs between {} and {}",
                    name.to_string_lossy(),
                    from.display(),
                    target.display()
                )));
            }
            continue;
        }
        writes.push((target, bytes));
    }
    if !claimed {
        claim(out, &settings, true)?;
    }
    std::fs::create_dir_all(out.join("trials")).map_err(|e| Error::io(out.join("trials"), e))?;
    for (target, bytes) in writes {
        write_file(&target, bytes)?;
        files += 1;
    }
    Ok((files, settings))
}

/// Reads the trial file `path` and checks that it is `trial` of the run of
/// `settings`: its name, experiment, environment, actor and target, its
/// stops and the models of its posteriors.
fn read_trial(path: &Path, trial: &Trial, settings: &RunSettings) -> Result<TrialResult, Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    check_trial(path, &bytes, trial, settings)
}

/// [`read_trial`] of a file's bytes already read; `path` names it in errors.
fn check_trial(
    path: &Path,
    bytes: &[u8],
    trial: &Trial,
    settings: &RunSettings,
) -> Result<TrialResult, Error> {
    let r: TrialResult = serde_json::from_slice(bytes).map_err(|e| {
        Error::Invalid(format!(
            "{}: not a trial result of this version ({e}); delete it and run with --resume",
            path.display()
        ))
    })?;
    let experiment = &settings.experiment;
    let stops: Vec<f64> = r.stops.iter().map(|s| s.stop).collect();
    let mut families: Vec<&str> = r
        .posteriors
        .iter()
        .map(|p| p.model.split("-q").next().unwrap_or(&p.model))
        .collect();
    families.sort_unstable();
    families.dedup();
    let mut models: Vec<&str> = settings.models.iter().map(String::as_str).collect();
    models.sort_unstable();
    let mismatch = if r.trial != trial.name {
        Some(format!("it holds trial {}", r.trial))
    } else if r.experiment != experiment.name {
        Some(format!("it belongs to experiment {:?}", r.experiment))
    } else if (r.environment.as_str(), r.actor.as_str(), r.target)
        != (
            trial.environment.as_str(),
            trial.actor.as_str(),
            trial.target,
        )
    {
        Some(format!(
            "it is {} {} reaching for {}",
            r.environment, r.actor, r.target
        ))
    } else if stops != experiment.stops {
        Some(format!(
            "its stops are {stops:?}, not {:?}",
            experiment.stops
        ))
    } else if families != models {
        Some(format!("its models are {families:?}, not {models:?}"))
    } else {
        None
    };
    if let Some(why) = mismatch {
        return Err(Error::Invalid(format!(
            "{}: not trial {} of this run of experiment {} ({why}); delete it, or use another --out",
            path.display(),
            trial.name,
            experiment.name
        )));
    }
    match damage(&r, settings) {
        None => Ok(r),
        Some(why) => Err(Error::Invalid(format!(
            "{}: {why}: not what bodygen writes; delete it and run with --resume",
            path.display()
        ))),
    }
}

/// What in a trial file that names the right trial no run could have
/// written: a posterior per stop and model of the run (one q of BodyGen
/// each), each a probability per shown target that sums to 1; finite,
/// non-negative evidence for shown goals; stops inside the recording.
pub(super) fn damage(r: &TrialResult, settings: &RunSettings) -> Option<String> {
    let shown: Vec<usize> = r.shown.iter().map(|(id, _)| *id).collect();
    if shown.is_empty() || !shown.contains(&r.target) {
        return Some(format!(
            "its shown targets {shown:?} leave out its target {}",
            r.target
        ));
    }
    if let Some((id, p)) = r
        .shown
        .iter()
        .find(|(_, p)| !p.iter().all(|x| x.is_finite()))
    {
        return Some(format!("shown target {id} is at {p:?}"));
    }
    if let Some(s) = r.stops.iter().find(|s| s.frame >= r.frames) {
        return Some(format!(
            "stop {} is frame {} of a {}-frame recording",
            s.stop, s.frame, r.frames
        ));
    }
    let mut expected: Vec<String> = Vec::new();
    for m in &settings.models {
        if m == "bodygen" {
            expected.extend(
                settings
                    .experiment
                    .models
                    .bodygen_q
                    .iter()
                    .map(|q| format!("bodygen-q{q}")),
            );
        } else {
            expected.push(m.clone());
        }
    }
    for stop in &settings.experiment.stops {
        for model in &expected {
            let n = r
                .posteriors
                .iter()
                .filter(|p| p.stop == *stop && &p.model == model)
                .count();
            if n != 1 {
                return Some(format!("{n} posteriors of {model} at stop {stop}, not one"));
            }
        }
    }
    for p in &r.posteriors {
        if !expected.contains(&p.model) || !settings.experiment.stops.contains(&p.stop) {
            return Some(format!(
                "a posterior of {} at stop {} that this run does not make",
                p.model, p.stop
            ));
        }
        let sum: f64 = p.probabilities.iter().sum();
        if p.probabilities.len() != shown.len()
            || !p.probabilities.iter().all(|x| (0.0..=1.0).contains(x))
            || (sum - 1.0).abs() > 1e-6
        {
            return Some(format!(
                "{}'s posterior at stop {} is {} numbers summing to {sum} for {} shown targets",
                p.model,
                p.stop,
                p.probabilities.len(),
                shown.len()
            ));
        }
    }
    if let Some(e) = r.evidence.iter().find(|e| {
        let fine = e.mean.is_finite() && e.mean >= 0.0 && e.sd.is_finite() && e.sd >= 0.0;
        !(fine && shown.contains(&e.goal))
    }) {
        return Some(format!(
            "evidence row (q {}, window {}, goal {}) has mean {} and sd {}",
            e.q, e.start, e.goal, e.mean, e.sd
        ));
    }
    None
}

/// Reads every finished trial of `out`, in the experiment's order.
pub fn read_trials(out: &Path, settings: &RunSettings) -> Result<Vec<TrialResult>, Error> {
    let mut results = Vec::new();
    for t in settings.experiment.trials() {
        let path = trial_path(out, &t.name);
        if !path.exists() {
            continue;
        }
        results.push(read_trial(&path, &t, settings)?);
    }
    Ok(results)
}

/// The experiment of [`two_target_trial`]s for tests: standing, the male
/// actor, at `stops`.
#[cfg(test)]
pub(crate) fn standing_experiment(stops: &[f64]) -> Experiment {
    let text = format!(
        "name = \"t\"\nstops = {stops:?}\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\n"
    );
    Experiment::parse(&text, "t.toml").expect("parses")
}

/// A standing trial of the male actor for tests: target 1 of two shown,
/// 10 cm apart, with `posteriors` and nothing else.
#[cfg(test)]
pub(crate) fn two_target_trial(name: &str, posteriors: Vec<Posterior>) -> TrialResult {
    TrialResult {
        trial: name.into(),
        experiment: "t".into(),
        environment: "standing".into(),
        actor: "male".into(),
        target: 1,
        shown: vec![(1, [0.0; 3]), (2, [0.1, 0.0, 0.0])],
        frames: 0,
        ik_rms: 0.0,
        stops: Vec::new(),
        evidence: Vec::new(),
        heuristic_evidence: Vec::new(),
        posteriors,
    }
}

//! `bodygen synth`: synthetic recordings of human-like reaches, one or a
//! whole stimulus set, each written as a Panoptic folder and a compact CSV;
//! with `--source planner`, the stimulus set made by BodyGen's own planner
//! (the positive control), by default the one its inference plans with.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use glam::DVec3;
use serde::Serialize;

use super::table::write_csv;
use crate::dynamics::Data;
use crate::error::Error;
use crate::inference::BodyGenConfig;
use crate::io::write_file;
use crate::planner::{Tempo, ValueChoice};
use crate::report::scene_view::scene_svg_with_paths;
use crate::scene::{ACTORS, Scene, TARGET_COUNT};
use crate::synth::planned::{PlannerSource, plan_reaches, record_planned};
use crate::synth::{Hand, SynthOptions, SynthTrial, synthesize, trial_seed};

/// The environments of Experiment 1 (the paper's three conditions).
const EXP1_ENVIRONMENTS: [&str; 3] = ["standing", "sitting", "obstacle"];

/// `bodygen synth`'s flags.
#[derive(Args, Debug)]
pub struct SynthArgs {
    /// Environment (name or MJCF path).
    #[arg(long, default_value = "standing")]
    scene: String,
    /// Actor (name or MJCF path).
    #[arg(long, default_value = "male")]
    actor: String,
    /// Target id, 1–18.
    #[arg(long)]
    target: Option<usize>,
    /// Which hand reaches.
    #[arg(long, value_enum, default_value_t = HandArg::Auto)]
    hand: HandArg,
    /// Seed of the trial's variability and keypoint noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Keypoint noise per axis, m.
    #[arg(long, default_value_t = 0.01)]
    noise: f64,
    /// Make a whole stimulus set instead (exp1: 3 environments × 2 actors × 18 targets).
    #[arg(long, conflicts_with_all = ["target", "scene", "actor", "hand"])]
    experiment: Option<String>,
    /// Who makes the stimulus set's reaches: the synthetic actor, or
    /// BodyGen's own forward planner (the positive control; on the GPU).
    #[arg(long, value_enum, default_value_t = Source::Actor, requires = "experiment")]
    source: Source,
    /// Only these trials of the set (names `<environment>-<actor>-tNN`,
    /// comma-separated); default all.
    #[arg(long, value_delimiter = ',', requires = "experiment")]
    trials: Vec<String>,
    /// --source planner: whose defaults the planner starts from: BodyGen's
    /// inference's (K 64 in antithetic pairs, λ 0.3 relative, σ 0.1, at
    /// people's pace, no value, one run per target) or `bodygen plan`'s (K
    /// 256, λ 0.05 in cost units, σ 0.5, racing, the shipped value, five
    /// runs per target); the flags below change them [default: inference].
    #[arg(long, value_enum)]
    planner: Option<PlannerDefaults>,
    /// --source planner: runs per target, the cheapest kept [default: 1; 5 like plan].
    #[arg(long)]
    restarts: Option<u32>,
    /// --source planner: MPPI iterations per control [default: 2].
    #[arg(long)]
    iterations: Option<u32>,
    /// --source planner: noisy rollouts per target and iteration [default: 64; 256 like plan].
    #[arg(long)]
    samples: Option<u32>,
    /// --source planner: MPPI's temperature relative to each target's spread
    /// of rollout costs, as BodyGen's evidence plans [default: 0.3; like
    /// plan, λ 0.05 in cost units].
    #[arg(long)]
    relative_lambda: Option<f32>,
    /// --source planner: MPPI's samples in antithetic pairs (`--antithetic
    /// false`: independent samples) [default: true; false like plan].
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL")]
    antithetic: Option<bool>,
    /// --source planner: control noise σ on the torso's and arms' motors
    /// [default: 0.2; 0.5 like plan].
    #[arg(long)]
    plan_noise: Option<f64>,
    /// --source planner: cost p6 per physics step of the idle wrist's squared
    /// speed relative to the platform, per (m/s)² [default: BodyGen's; 0
    /// like plan].
    #[arg(long)]
    idle_weight: Option<f32>,
    /// --source planner: reach at people's pace, the goal moving on a
    /// minimum-jerk profile over SCALE × (0.8 s + 0.7 s/m × the distance)
    /// (`bodygen plan --tempo`) [default: 1.3, the synthetic actor's pace;
    /// like plan, none: the goal stands at the target].
    #[arg(long, value_name = "SCALE")]
    tempo: Option<f32>,
    /// --source planner: the value ensemble at the horizon's end, as `bodygen
    /// plan --value` takes it: "builtin" (the scene's shipped one), "none", a
    /// safetensors file, or a folder of <actor>-<environment>.safetensors
    /// [default: none; builtin like plan].
    #[arg(long)]
    value: Option<String>,
    /// --source planner: executed controls of 20 ms [default: 100; 160 sitting].
    #[arg(long)]
    executed: Option<u32>,
    /// --source planner: GPU adapter (substring of its name).
    #[arg(long)]
    adapter: Option<String>,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Draw the wrist path over the scene (single reach).
    #[arg(long)]
    svg: Option<PathBuf>,
}

/// `--source`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Source {
    /// The synthetic actor (minimum-jerk reaches, independent of the planner).
    Actor,
    /// BodyGen's forward planner (`--planner`).
    Planner,
}

/// `--planner`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum PlannerDefaults {
    /// The planner BodyGen's inference plans with.
    Inference,
    /// `bodygen plan`'s planner, as `benches/reaches.sh` validated it.
    Plan,
}

/// `--hand`.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum HandArg {
    /// The left hand.
    Left,
    /// The right hand.
    Right,
    /// The hand on the target's side.
    Auto,
}

impl From<HandArg> for Hand {
    fn from(hand: HandArg) -> Hand {
        match hand {
            HandArg::Left => Hand::Left,
            HandArg::Right => Hand::Right,
            HandArg::Auto => Hand::Auto,
        }
    }
}

impl From<&SynthArgs> for SynthOptions {
    fn from(args: &SynthArgs) -> SynthOptions {
        SynthOptions {
            hand: args.hand.into(),
            seed: args.seed,
            noise: args.noise,
        }
    }
}

/// One line of a stimulus set's `manifest.csv`.
#[derive(Serialize)]
struct ManifestRow {
    name: String,
    environment: &'static str,
    actor: &'static str,
    target: usize,
    hand: &'static str,
    frames: usize,
    /// Seconds, to the millisecond.
    duration_s: String,
    seed: u64,
}

/// One line of a planned stimulus set's `manifest.csv`: [`ManifestRow`]'s
/// columns, then how close the planner came.
#[derive(Serialize)]
struct PlannedManifestRow {
    name: String,
    environment: &'static str,
    actor: &'static str,
    target: usize,
    hand: &'static str,
    frames: usize,
    /// Seconds, to the millisecond.
    duration_s: String,
    seed: u64,
    /// The reaching wrist's closest approach to the reach point, cm, to 0.1.
    closest_cm: String,
    /// Whether that is within 5 cm.
    reached: bool,
}

impl SynthArgs {
    /// One reach, or with `--experiment` a whole stimulus set, into `--out`.
    pub fn run(self) -> Result<(), Error> {
        let out = self.out.as_path();
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        let planner_flags = [
            ("--planner", self.planner.is_some()),
            ("--restarts", self.restarts.is_some()),
            ("--iterations", self.iterations.is_some()),
            ("--samples", self.samples.is_some()),
            ("--relative-lambda", self.relative_lambda.is_some()),
            ("--antithetic", self.antithetic.is_some()),
            ("--plan-noise", self.plan_noise.is_some()),
            ("--idle-weight", self.idle_weight.is_some()),
            ("--tempo", self.tempo.is_some()),
            ("--value", self.value.is_some()),
            ("--executed", self.executed.is_some()),
            ("--adapter", self.adapter.is_some()),
        ];
        if self.source == Source::Actor
            && let Some((flag, _)) = planner_flags.iter().find(|(_, given)| *given)
        {
            return Err(Error::Usage(format!(
                "{flag} is a setting of the planner: give --source planner with it"
            )));
        }
        if let Some(exp) = &self.experiment {
            let set = StimulusSet::new(exp, &self.trials)?;
            return match self.source {
                Source::Actor => set.synthesize(self.noise, self.seed, out),
                Source::Planner => set.plan(&self, out),
            };
        }
        let target = self
            .target
            .ok_or_else(|| Error::Usage("give --target 1..18 (or --experiment exp1)".into()))?;
        let scene = Scene::load(&self.scene, &self.actor)?;
        let trial = synthesize(&scene, target, &SynthOptions::from(&self))?;
        let name = format!("{}-{}-t{target:02}", scene.environment, scene.actor);
        write_trial(out, &name, &trial)?;
        if let Some(svg) = &self.svg {
            let path: Vec<DVec3> = reaching_wrist(&trial);
            let note = format!(
                "; line: the {} wrist's path to target {target}",
                hand_name(trial.hand)
            );
            write_file(
                svg,
                scene_svg_with_paths(&scene, &Data::new(&scene.model), &[path], &note).as_bytes(),
            )?;
        }
        eprintln!(
            "wrote {}/{name}/ and {name}.csv: {} frames ({:.2} s), {} hand",
            out.display(),
            trial.recording.frames.len(),
            trial.recording.duration(),
            hand_name(trial.hand)
        );
        Ok(())
    }
}

/// The trials of a stimulus set to make: per environment and actor of
/// Experiment 1, the targets asked for (all unless `--trials` names some).
struct StimulusSet {
    groups: Vec<(&'static str, &'static str, Vec<usize>)>,
}

/// A trial's name in a stimulus set (what `bodygen run` looks for).
fn trial_name(env: &str, actor: &str, target: usize) -> String {
    format!("{env}-{actor}-t{target:02}")
}

impl StimulusSet {
    /// Experiment `exp`'s set (only exp1 is known), or the trials of it named
    /// in `only` (none: all).
    fn new(exp: &str, only: &[String]) -> Result<StimulusSet, Error> {
        if exp != "exp1" {
            return Err(Error::Usage(format!(
                "no experiment \"{exp}\": bodygen synth knows exp1 (3 environments × 2 actors × 18 targets)"
            )));
        }
        let mut groups = Vec::new();
        let mut known = Vec::new();
        for env in EXP1_ENVIRONMENTS {
            for (actor, _) in ACTORS {
                let targets: Vec<usize> = (1..=TARGET_COUNT)
                    .filter(|&t| {
                        let name = trial_name(env, actor, t);
                        let wanted = only.is_empty() || only.contains(&name);
                        known.push(name);
                        wanted
                    })
                    .collect();
                if !targets.is_empty() {
                    groups.push((env, actor, targets));
                }
            }
        }
        if let Some(unknown) = only.iter().find(|n| !known.contains(n)) {
            return Err(Error::Usage(format!(
                "--trials: no trial \"{unknown}\" in exp1; names are <environment>-<actor>-tNN, e.g. sitting-female-t07"
            )));
        }
        Ok(StimulusSet { groups })
    }

    /// How many trials.
    fn len(&self) -> usize {
        self.groups.iter().map(|(_, _, t)| t.len()).sum()
    }

    /// The synthetic actor's reaches, with keypoint noise `noise` (m), each
    /// trial seeded from `seed` and its target, into `out` with a manifest
    /// and a picture of each scene's paths.
    fn synthesize(&self, noise: f64, seed: u64, out: &Path) -> Result<(), Error> {
        let mut manifest = Vec::new();
        for (env, actor, targets) in &self.groups {
            let scene = Scene::load(env, actor)?;
            let mut paths = Vec::new();
            for &t in targets {
                let trial_seed = trial_seed(seed, t);
                let trial = synthesize(
                    &scene,
                    t,
                    &SynthOptions {
                        hand: Hand::Auto,
                        seed: trial_seed,
                        noise,
                    },
                )?;
                let name = trial_name(env, actor, t);
                write_trial(out, &name, &trial)?;
                manifest.push(ManifestRow::new(name, env, actor, &trial, trial_seed));
                paths.push(reaching_wrist(&trial));
            }
            write_paths(out, &scene, &paths)?;
            eprintln!("{env}/{actor}: {} reaches", targets.len());
        }
        write_csv(&out.join("manifest.csv"), &manifest)?;
        eprintln!(
            "wrote {} recordings (Panoptic folders and compact CSVs) and manifest.csv to {}",
            self.len(),
            out.display()
        );
        Ok(())
    }

    /// The planner's reaches (the positive control), each scene and actor's
    /// targets in one planner call with `args`' planner settings, recorded
    /// with keypoint noise as [`StimulusSet::synthesize`]'s; the manifest adds
    /// each reach's closest approach and whether it came within 5 cm.
    fn plan(&self, args: &SynthArgs, out: &Path) -> Result<(), Error> {
        let mut source = match args.planner.unwrap_or(PlannerDefaults::Inference) {
            PlannerDefaults::Inference => {
                let bodygen = BodyGenConfig::default();
                PlannerSource::of(bodygen.plan, bodygen.value)
            }
            PlannerDefaults::Plan => PlannerSource::like_plan(),
        };
        let config = &mut source.config;
        config.iterations = args.iterations.unwrap_or(config.iterations);
        config.samples = args.samples.unwrap_or(config.samples);
        config.relative_lambda = args.relative_lambda.or(config.relative_lambda);
        config.antithetic = args.antithetic.unwrap_or(config.antithetic);
        config.noise = args.plan_noise.unwrap_or(config.noise);
        config.idle_weight = args.idle_weight.unwrap_or(config.idle_weight);
        if let Some(scale) = args.tempo {
            config.tempo = Some(Tempo {
                scale,
                ..Tempo::default()
            });
        }
        config.seed = planner_seed(args.seed);
        if let Some(value) = &args.value {
            source.value = ValueChoice::parse(value);
        }
        source.restarts = args.restarts.unwrap_or(source.restarts);
        source.executed = args.executed;
        if source.restarts == 0 {
            return Err(Error::Usage("--restarts must be at least 1".into()));
        }
        let ctx = super::adapters::open(args.adapter.clone())?;
        let mut manifest = Vec::new();
        let mut missed = Vec::new();
        let t0 = std::time::Instant::now();
        for (env, actor, targets) in &self.groups {
            let scene = Scene::load(env, actor)?;
            let started = std::time::Instant::now();
            let (reaches, notes) = plan_reaches(&ctx, &scene, targets, &source)?;
            for note in notes {
                eprintln!("{env}/{actor}: {note}");
            }
            let mut paths = Vec::new();
            for reach in &reaches {
                let t = reach.target;
                let trial_seed = trial_seed(args.seed, t);
                let trial = record_planned(&scene, reach, trial_seed, args.noise)?;
                let name = trial_name(env, actor, t);
                write_trial(out, &name, &trial)?;
                let row = ManifestRow::new(name.clone(), env, actor, &trial, trial_seed);
                manifest.push(PlannedManifestRow::new(row, reach.closest()));
                if !reach.reached() {
                    eprintln!(
                        "warning: {name}: the planner's {} wrist came no closer than {:.1} cm to the reach point (written; reached = false in the manifest)",
                        hand_name(reach.hand),
                        reach.closest() * 100.0
                    );
                    missed.push(name);
                }
                paths.push(reaching_wrist(&trial));
            }
            write_paths(out, &scene, &paths)?;
            let within = reaches.iter().filter(|r| r.reached()).count();
            eprintln!(
                "{env}/{actor}: {} planned reaches ({within} within 5 cm) in {:.0} s",
                reaches.len(),
                started.elapsed().as_secs_f64()
            );
        }
        write_csv(&out.join("manifest.csv"), &manifest)?;
        eprintln!(
            "wrote {} planned recordings (Panoptic folders and compact CSVs) and manifest.csv to {} in {:.0} s; {}",
            self.len(),
            out.display(),
            t0.elapsed().as_secs_f64(),
            if missed.is_empty() {
                "every reach came within 5 cm of its reach point".to_string()
            } else {
                format!("not within 5 cm: {}", missed.join(", "))
            }
        );
        Ok(())
    }
}

/// The planner's noise seed for a positive control made with `seed`: not a
/// small number, so it draws other noise than BodyGen's evidence does at any
/// small `bodygen_seed` (the control's reaches start where the evidence's
/// first windows do; with one seed the two would share their first noise).
fn planner_seed(seed: u64) -> u32 {
    (seed as u32)
        .wrapping_mul(0x9E37_79B9)
        .wrapping_add(0x5EED_0001)
}

impl ManifestRow {
    /// The manifest's line of `trial`, named `name`, made with `seed`.
    fn new(
        name: String,
        environment: &'static str,
        actor: &'static str,
        trial: &SynthTrial,
        seed: u64,
    ) -> ManifestRow {
        ManifestRow {
            name,
            environment,
            actor,
            target: trial.target,
            hand: hand_name(trial.hand),
            frames: trial.recording.frames.len(),
            duration_s: format!("{:.3}", trial.recording.duration()),
            seed,
        }
    }
}

impl PlannedManifestRow {
    /// `row` with the planned reach's closest approach (m).
    fn new(row: ManifestRow, closest: f64) -> PlannedManifestRow {
        PlannedManifestRow {
            name: row.name,
            environment: row.environment,
            actor: row.actor,
            target: row.target,
            hand: row.hand,
            frames: row.frames,
            duration_s: row.duration_s,
            seed: row.seed,
            closest_cm: format!("{:.1}", closest * 100.0),
            reached: closest <= crate::synth::planned::REACHED,
        }
    }
}

/// The picture of a scene's reaching wrists' paths, `<env>-<actor>-paths.svg`.
fn write_paths(out: &Path, scene: &Scene, paths: &[Vec<DVec3>]) -> Result<(), Error> {
    let picture = scene_svg_with_paths(
        scene,
        &Data::new(&scene.model),
        paths,
        "; lines: the reaching wrist's path to each target",
    );
    write_file(
        &out.join(format!("{}-{}-paths.svg", scene.environment, scene.actor)),
        picture.as_bytes(),
    )
}

/// The path of the wrist that reaches, one point per frame.
fn reaching_wrist(trial: &SynthTrial) -> Vec<DVec3> {
    let w = usize::from(trial.hand == Hand::Right);
    trial.wrists.iter().map(|p| p[w]).collect()
}

fn write_trial(dir: &Path, name: &str, trial: &SynthTrial) -> Result<(), Error> {
    trial.recording.write_panoptic(&dir.join(name))?;
    trial
        .recording
        .write_compact(&dir.join(format!("{name}.csv")))
}

fn hand_name(h: Hand) -> &'static str {
    match h {
        Hand::Left => "left",
        Hand::Right => "right",
        Hand::Auto => "auto",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The manifest's text is what `writeln!` made before it went through
    /// `csv`: the duration to the millisecond.
    #[test]
    fn manifest_rows_read_as_the_old_table() {
        let row = ManifestRow {
            name: "sitting-female-t07".into(),
            environment: "sitting",
            actor: "female",
            target: 7,
            hand: "right",
            frames: 61,
            duration_s: format!("{:.3}", 2.001_6),
            seed: 1007,
        };
        let text = super::super::table::csv_bytes([row]).expect("csv");
        assert_eq!(
            String::from_utf8(text).expect("utf-8"),
            "name,environment,actor,target,hand,frames,duration_s,seed\n\
             sitting-female-t07,sitting,female,7,right,61,2.002,1007\n"
        );
    }
}

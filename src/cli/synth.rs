//! `bodygen synth`: synthetic recordings of human-like reaches, one or a
//! whole stimulus set, each written as a Panoptic folder and a compact CSV.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use glam::DVec3;
use serde::Serialize;

use super::table::write_csv;
use crate::dynamics::Data;
use crate::error::Error;
use crate::io::write_file;
use crate::report::scene_view::scene_svg_with_paths;
use crate::scene::{ACTORS, Scene};
use crate::synth::{Hand, SynthOptions, SynthTrial, synthesize};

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
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Draw the wrist path over the scene (single reach).
    #[arg(long)]
    svg: Option<PathBuf>,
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

impl SynthArgs {
    /// One reach, or with `--experiment` a whole stimulus set, into `--out`.
    pub fn run(self) -> Result<(), Error> {
        let out = self.out.as_path();
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        if let Some(exp) = &self.experiment {
            return stimulus_set(exp, self.noise, self.seed, out);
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

/// Experiment `exp`'s stimuli (only exp1 is known) into `out`, with a
/// manifest and a picture of each scene's paths.
fn stimulus_set(exp: &str, noise: f64, seed: u64, out: &Path) -> Result<(), Error> {
    if exp != "exp1" {
        return Err(Error::Usage(format!(
            "no experiment \"{exp}\": bodygen synth knows exp1 (3 environments × 2 actors × 18 targets)"
        )));
    }
    let mut manifest = Vec::new();
    for env in EXP1_ENVIRONMENTS {
        for (actor, _) in ACTORS {
            let scene = Scene::load(env, actor)?;
            let mut paths = Vec::new();
            for t in 1..=scene.targets.len() {
                let trial_seed = seed.wrapping_mul(1000).wrapping_add(t as u64);
                let trial = synthesize(
                    &scene,
                    t,
                    &SynthOptions {
                        hand: Hand::Auto,
                        seed: trial_seed,
                        noise,
                    },
                )?;
                let name = format!("{env}-{actor}-t{t:02}");
                write_trial(out, &name, &trial)?;
                manifest.push(ManifestRow {
                    name,
                    environment: env,
                    actor,
                    target: t,
                    hand: hand_name(trial.hand),
                    frames: trial.recording.frames.len(),
                    duration_s: format!("{:.3}", trial.recording.duration()),
                    seed: trial_seed,
                });
                paths.push(reaching_wrist(&trial));
            }
            let picture = scene_svg_with_paths(
                &scene,
                &Data::new(&scene.model),
                &paths,
                "; lines: the reaching wrist's path to each target",
            );
            write_file(
                &out.join(format!("{env}-{actor}-paths.svg")),
                picture.as_bytes(),
            )?;
            eprintln!("{env}/{actor}: 18 reaches");
        }
    }
    write_csv(&out.join("manifest.csv"), &manifest)?;
    eprintln!(
        "wrote 108 recordings (Panoptic folders and compact CSVs) and manifest.csv to {}",
        out.display()
    );
    Ok(())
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

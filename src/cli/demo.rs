//! `bodygen demo`: the main job on a built-in trial per condition — a
//! synthetic reach (written as a Panoptic folder and a compact CSV), inverse
//! kinematics, BodyGen's evidence (planned on the GPU) and all four models'
//! posteriors at the stopping points, through `bodygen run` — written as a
//! small report (Markdown table, the run's tables and pictures) in the output
//! folder.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use glam::DVec3;

use crate::dynamics::Data;
use crate::error::Error;
use crate::experiment::run::{RunOptions, RunSettings, Shard, read_trials};
use crate::experiment::{Condition, Experiment, Models, TargetLayout, trial_name};
use crate::ik;
use crate::io::write_file;
use crate::report::scene_view::scene_svg_with_paths;
use crate::scene::Scene;
use crate::synth::{Hand, SynthOptions, synthesize};

/// `bodygen demo`'s flags.
#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Folder for the report.
    #[arg(long, default_value = "demo-out")]
    out: PathBuf,
}

/// One trial per condition: (environment, actor, target).
const TRIALS: [(&str, &str, usize); 3] = [
    ("standing", "male", 10),
    ("sitting", "female", 2),
    ("obstacle", "male", 16),
];
/// Experiment 1's stopping points, fractions of the reach.
const STOPS: [f64; 5] = [0.2, 0.35, 0.5, 0.65, 0.8];

/// The demo as an experiment: one trial per condition, BodyGen at a small budget.
fn experiment() -> Experiment {
    Experiment {
        name: "demo".into(),
        description: "one built-in trial per condition".into(),
        stops: STOPS.to_vec(),
        conditions: TRIALS
            .iter()
            .map(|&(env, actor, target)| Condition {
                environment: env.into(),
                actors: vec![actor.into()],
                targets: Some(vec![target]),
                stop_shift: 0.0,
            })
            .collect(),
        targets: TargetLayout::Fixed {},
        models: Models {
            bodygen_samples: 32,
            bodygen_runs: 2,
            ..Models::default()
        },
    }
}

impl DemoArgs {
    /// Runs the demo into `--out`.
    pub fn run(self) -> Result<(), Error> {
        let out = self.out.as_path();
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        let t0 = std::time::Instant::now();
        let mut table = String::from(
            "# bodygen demo\n\nOne synthetic reach per condition (keypoints with 1 cm noise), reconstructed by inverse \
         kinematics; the probability each model gives the true target at each stopping point (chance: 1/18 = 0.056). \
         BodyGen plans from the observed state before every 10-frame window to all 18 targets (MPPI on the GPU, \
         K = 32, 2 runs) and scores the plans against the observed wrist by DTW; the heuristics extrapolate the wrist. \
         Model parameters are the defaults, not fitted to observers.\n\n\
         | condition | actor | target | hand | frames | IK wrist RMS (cm) | model | 20 % | 35 % | 50 % | 65 % | 80 % |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
        );
        let recordings = out.join("recordings");
        let mut hands = Vec::new();
        for (env, actor, target) in TRIALS {
            let scene = Scene::load(env, actor)?;
            let trial = synthesize(
                &scene,
                target,
                &SynthOptions {
                    hand: Hand::Auto,
                    seed: 7,
                    noise: 0.01,
                },
            )?;
            let name = trial_name(env, actor, target);
            trial.recording.write_panoptic(&recordings.join(&name))?;
            trial
                .recording
                .write_compact(&recordings.join(format!("{name}.csv")))?;
            let fit = ik::fit(&scene.model, &trial.recording, &ik::IkOptions::default())?;
            let w = usize::from(trial.hand == Hand::Right);
            let sq: f64 = fit
                .wrists
                .iter()
                .zip(&trial.wrists)
                .map(|(a, b)| (a[w] - b[w]).length_squared())
                .sum();
            hands.push((w, (sq / fit.wrists.len() as f64).sqrt()));
            let path: Vec<DVec3> = fit.wrists.iter().map(|x| x[w]).collect();
            let picture = scene_svg_with_paths(
                &scene,
                &Data::new(&scene.model),
                &[path],
                "; line: the reconstructed reaching wrist",
            );
            write_file(&out.join(format!("{name}-scene.svg")), picture.as_bytes())?;
        }
        let exp = experiment();
        let results_dir = out.join("results");
        let options = RunOptions {
            recordings,
            out: results_dir.clone(),
            // The recordings are made again identically, so finished trials stand.
            resume: true,
            shard: Shard::ALL,
            adapter: None,
            models: crate::experiment::run::MODELS.map(String::from).to_vec(),
            progress: false,
        };
        crate::experiment::run::run(&exp, &options)?;
        let settings = RunSettings::new(&exp, &options.models);
        crate::report::results::write_tables(&results_dir, &settings)?;
        let results = read_trials(&results_dir, &settings)?;
        for (r, (w, rms)) in results.iter().zip(&hands) {
            let mut models: Vec<&str> = Vec::new();
            for p in &r.posteriors {
                if !models.contains(&p.model.as_str()) {
                    models.push(&p.model);
                }
            }
            let at = r
                .shown
                .iter()
                .position(|(id, _)| *id == r.target)
                .unwrap_or(0);
            for m in models {
                let _ = write!(
                    table,
                    "| {} | {} | {} | {} | {} | {:.2} | {m} |",
                    r.environment,
                    r.actor,
                    r.target,
                    if *w == 1 { "right" } else { "left" },
                    r.frames,
                    rms * 100.0
                );
                for p in r.posteriors.iter().filter(|p| p.model == m) {
                    let _ = write!(table, " {:.3} |", p.probabilities[at]);
                }
                let _ = writeln!(table);
            }
        }
        let _ = writeln!(
            table,
            "\nFiles: `recordings/` (Panoptic folders and compact CSVs), `results/` (what `bodygen run` writes: \
         `evidence.csv`, `posteriors.csv`, `summary.csv`, `summary.svg`, per-target heatmaps), `*-scene.svg` \
         (each scene with the reconstructed wrist path). Made in {:.0} s.",
            t0.elapsed().as_secs_f64()
        );
        write_file(&out.join("report.md"), table.as_bytes())?;
        print!("{table}");
        eprintln!("wrote {}/report.md and the files beside it", out.display());
        Ok(())
    }
}

//! `bodygen demo`: the pipeline so far on a built-in trial per condition —
//! a synthetic reach (recording written as a Panoptic folder), inverse
//! kinematics, and the three heuristics' posteriors at the stopping points —
//! written as a small report (Markdown table, CSVs, pictures) in the output
//! folder.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;

use super::observe::default_heuristic;
use super::write_file;
use crate::dynamics::Data;
use crate::error::Error;
use crate::heuristics::{active_wrist, posterior};
use crate::ik;
use crate::report::posterior_view::{PosteriorCurve, posterior_svg};
use crate::report::scene_view::scene_svg_with_paths;
use crate::scene::Scene;
use crate::synth::{Hand, SynthOptions, synthesize};

/// One trial per condition: (environment, actor, target).
const TRIALS: [(&str, &str, usize); 3] = [
    ("standing", "male", 10),
    ("sitting", "female", 2),
    ("obstacle", "male", 16),
];
/// Experiment 1's stopping points, fractions of the reach.
const STOPS: [f64; 5] = [0.2, 0.35, 0.5, 0.65, 0.8];
const MODELS: [&str; 3] = ["distance", "linh", "paramh"];

/// Runs the demo into `out`.
pub fn run(out: &Path) -> Result<(), Error> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut table = String::from(
        "# bodygen demo\n\nOne synthetic reach per condition (keypoints with 1 cm noise), reconstructed by inverse \
         kinematics; the probability each heuristic gives the true target at each stopping point (chance: 1/18 = 0.056).\n\n\
         | condition | actor | target | hand | frames | IK wrist RMS (cm) | model | 20 % | 35 % | 50 % | 65 % | 80 % |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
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
        let name = format!("{env}-{actor}-t{target:02}");
        trial
            .recording
            .write_panoptic(&out.join("recordings").join(&name))?;
        let fit = ik::fit(&scene.model, &trial.recording, &ik::IkOptions::default())?;
        let w = usize::from(trial.hand == Hand::Right);
        let sq: f64 = fit
            .wrists
            .iter()
            .zip(&trial.wrists)
            .map(|(a, b)| (a[w] - b[w]).length_squared())
            .sum();
        let rms = (sq / fit.wrists.len() as f64).sqrt();
        let n = fit.times.len();
        let mut curves: Vec<PosteriorCurve> = Vec::new();
        let mut csv = String::from("stop,frame,time,model,target,probability\n");
        for model in MODELS {
            let h = default_heuristic(model)?;
            let at = |stop: usize| -> Option<Vec<f64>> {
                let active = active_wrist(&fit.wrists[..=stop]);
                let path: Vec<DVec3> = fit.wrists.iter().map(|x| x[active]).collect();
                h.log_likelihoods(&path, &fit.times, stop, &scene.targets)
                    .ok()
                    .map(|ll| posterior(&ll))
            };
            curves.push((
                model.to_string(),
                (0..n)
                    .filter_map(|i| at(i).map(|p| (fit.times[i], p)))
                    .collect(),
            ));
            let mut row = format!(
                "| {env} | {actor} | {target} | {} | {n} | {:.2} | {model} |",
                if w == 1 { "right" } else { "left" },
                rms * 100.0
            );
            for s in STOPS {
                let stop = ((n - 1) as f64 * s).round() as usize;
                let p = at(stop)
                    .ok_or_else(|| Error::Model(format!("{model} has too few frames at {s}")))?;
                for (t, q) in p.iter().enumerate() {
                    let _ = writeln!(
                        csv,
                        "{s},{stop},{:.4},{model},{},{q:.6}",
                        fit.times[stop],
                        t + 1
                    );
                }
                let _ = write!(row, " {:.3} |", p[target - 1]);
            }
            let _ = writeln!(table, "{row}");
        }
        write_file(&out.join(format!("{name}-posterior.csv")), csv.as_bytes())?;
        let title = format!("{actor} reaching for target {target} in {env}");
        write_file(
            &out.join(format!("{name}-posterior.svg")),
            posterior_svg(&title, &curves, &STOPS, trial.recording.duration()).as_bytes(),
        )?;
        let path: Vec<DVec3> = fit.wrists.iter().map(|x| x[w]).collect();
        let picture = scene_svg_with_paths(
            &scene,
            &Data::new(&scene.model),
            &[path],
            "; line: the reconstructed reaching wrist",
        );
        write_file(&out.join(format!("{name}-scene.svg")), picture.as_bytes())?;
    }
    let _ = writeln!(
        table,
        "\nFiles: `recordings/` (Panoptic folders), `*-posterior.csv` and `*-posterior.svg` (each model's posterior over \
         the reach), `*-scene.svg` (the scene with the reconstructed wrist path)."
    );
    write_file(&out.join("report.md"), table.as_bytes())?;
    print!("{table}");
    eprintln!("wrote {}/report.md and the files beside it", out.display());
    Ok(())
}

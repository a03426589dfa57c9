//! `bodygen synth` and `bodygen infer`: synthetic recordings, and target
//! posteriors of BodyGen and the heuristics from a recording.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;

use crate::dynamics::Data;
use crate::error::Error;
use crate::gpu::context::{AdapterRequest, GpuContext, describe};
use crate::heuristics::Heuristic;
use crate::ik;
use crate::inference::{BodyGen, BodyGenConfig, Observer, stop_frame};
use crate::io::write_file;
use crate::planner::Planner;
use crate::recording::Recording;
use crate::report::posterior_view::{PosteriorCurve, posterior_svg};
use crate::report::scene_view::scene_svg_with_paths;
use crate::scene::{ACTORS, Scene};
use crate::synth::{Hand, SynthOptions, SynthTrial, synthesize};

/// The environments of Experiment 1 (the paper's three conditions).
const EXP1_ENVIRONMENTS: [&str; 3] = ["standing", "sitting", "obstacle"];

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

/// One reach, or with `experiment` a whole stimulus set.
#[allow(clippy::too_many_arguments, reason = "the command's flags")]
pub fn synth(
    scene: &str,
    actor: &str,
    target: Option<usize>,
    hand: Hand,
    seed: u64,
    noise: f64,
    experiment: Option<&str>,
    out: &Path,
    svg: Option<&Path>,
) -> Result<(), Error> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    if let Some(exp) = experiment {
        if exp != "exp1" {
            return Err(Error::Usage(format!(
                "no experiment \"{exp}\": bodygen synth knows exp1 (3 environments × 2 actors × 18 targets)"
            )));
        }
        let mut manifest =
            String::from("name,environment,actor,target,hand,frames,duration_s,seed\n");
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
                    let _ = writeln!(
                        manifest,
                        "{name},{env},{actor},{t},{},{},{:.3},{trial_seed}",
                        hand_name(trial.hand),
                        trial.recording.frames.len(),
                        trial.recording.duration()
                    );
                    let w = usize::from(trial.hand == Hand::Right);
                    paths.push(trial.wrists.iter().map(|p| p[w]).collect::<Vec<DVec3>>());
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
        write_file(&out.join("manifest.csv"), manifest.as_bytes())?;
        eprintln!(
            "wrote 108 recordings (Panoptic folders and compact CSVs) and manifest.csv to {}",
            out.display()
        );
        return Ok(());
    }
    let target =
        target.ok_or_else(|| Error::Usage("give --target 1..18 (or --experiment exp1)".into()))?;
    let scene = Scene::load(scene, actor)?;
    let trial = synthesize(&scene, target, &SynthOptions { hand, seed, noise })?;
    let name = format!("{}-{}-t{target:02}", scene.environment, scene.actor);
    write_trial(out, &name, &trial)?;
    if let Some(svg) = svg {
        let w = usize::from(trial.hand == Hand::Right);
        let path: Vec<DVec3> = trial.wrists.iter().map(|p| p[w]).collect();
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

/// Posteriors of `models` at the `stops` (fractions of the recording) of `recording`.
#[allow(clippy::too_many_arguments, reason = "the command's flags")]
pub fn infer(
    scene: &str,
    actor: &str,
    recording: &Path,
    body: Option<i64>,
    models: &[String],
    stops: &[f64],
    out: &Path,
    svg: Option<&Path>,
) -> Result<(), Error> {
    let scene = Scene::load(scene, actor)?;
    let rec = Recording::load(recording, body)?;
    let report = rec.report();
    eprintln!("{}: {report}", recording.display());
    if let Some(bad) = stops.iter().find(|s| !(0.0..=1.0).contains(*s)) {
        return Err(Error::Usage(format!(
            "stop {bad} is not a fraction of the recording (0 to 1)"
        )));
    }
    let heuristics: Vec<Heuristic> = models
        .iter()
        .filter(|m| m.trim() != "bodygen")
        .map(|m| Heuristic::named(m.trim()))
        .collect::<Result<_, _>>()?;
    let with_bodygen = models.iter().any(|m| m.trim() == "bodygen");
    let fit = ik::fit(&scene.model, &rec, &ik::IkOptions::default())?;
    let n = fit.times.len();
    let frames: Vec<usize> = stops.iter().map(|&s| stop_frame(n, s)).collect();
    let config = BodyGenConfig::default();
    let device = if with_bodygen {
        let ctx = GpuContext::new(&AdapterRequest::default())?;
        eprintln!("adapter: {}", describe(&ctx.info));
        let planner = Planner::with_shipped_value(&ctx, &scene, &config.plan)?;
        Some((ctx, planner))
    } else {
        None
    };
    let bodygen = device.as_ref().map(|(ctx, planner)| BodyGen {
        config: config.clone(),
        ctx,
        planner,
    });
    let observer = Observer::of_scene(&scene, heuristics, bodygen)?;
    let observed = observer.observe(&fit, &frames)?;
    let mut table = String::from("stop,frame,time,model,target,probability\n");
    for (model, at) in &observed.posteriors {
        for ((&s, &stop), p) in stops.iter().zip(&frames).zip(at) {
            for (id, p) in observer.ids().iter().zip(p) {
                let _ = writeln!(
                    table,
                    "{s},{stop},{:.4},{model},{id},{p:.6}",
                    fit.times[stop]
                );
            }
        }
    }
    // The posterior of every model at every frame where it can be computed (for the picture).
    let mut curves: Vec<PosteriorCurve> = Vec::new();
    for h in observer.heuristics() {
        let curve = (0..n)
            .filter_map(|f| {
                let p = observer.heuristic_posterior_at(h, &fit, f).ok()?;
                Some((fit.times[f], p))
            })
            .collect();
        curves.push((h.name().to_string(), curve));
    }
    let last = frames.iter().copied().max().unwrap_or(0);
    for (&q, name) in config
        .q
        .iter()
        .zip(observer.bodygen().map(BodyGen::models).unwrap_or_default())
    {
        let curve = (0..=last)
            .map(|f| {
                (
                    fit.times[f],
                    observer.bodygen_posterior(&observed.evidence, q, f),
                )
            })
            .collect();
        curves.push((name, curve));
    }
    write_file(out, table.as_bytes())?;
    if let Some(svg) = svg {
        let title = format!(
            "{} in {}, {}",
            scene.actor,
            scene.environment,
            recording.display()
        );
        write_file(
            svg,
            posterior_svg(&title, &curves, stops, rec.duration()).as_bytes(),
        )?;
    }
    eprintln!(
        "wrote {} ({} models × {} stops × 18 targets)",
        out.display(),
        curves.len(),
        stops.len()
    );
    Ok(())
}

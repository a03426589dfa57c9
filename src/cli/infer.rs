//! `bodygen infer`: target posteriors of BodyGen and the heuristics at
//! stopping points of a recording, as a table and a picture of each model's
//! posterior over the course of the reach.

use std::path::PathBuf;

use clap::Args;
use serde::Serialize;

use super::table::write_csv;
use crate::error::Error;
use crate::ik;
use crate::inference::{AtStops, BodyGen, BodyGenConfig, Observer, check_stops, split_models};
use crate::io::write_file;
use crate::planner::Planner;
use crate::recording::Recording;
use crate::report::posterior_view::{PosteriorCurve, posterior_svg};
use crate::scene::Scene;

/// `bodygen infer`'s flags.
#[derive(Args, Debug)]
pub struct InferArgs {
    /// Environment (name or MJCF path).
    #[arg(long, default_value = "standing")]
    scene: String,
    /// Actor (name or MJCF path).
    #[arg(long, default_value = "male")]
    actor: String,
    /// A Panoptic folder of body3DScene_*.json or a compact CSV.
    #[arg(long)]
    recording: PathBuf,
    /// Panoptic body id (when a recording holds several).
    #[arg(long)]
    body: Option<i64>,
    /// Models, comma-separated: bodygen (plans on the GPU), distance, linh, paramh.
    #[arg(long, value_delimiter = ',', default_value = "distance,linh,paramh")]
    models: Vec<String>,
    /// Stopping points as fractions of the recording's duration.
    #[arg(long, value_delimiter = ',', default_value = "0.2,0.35,0.5,0.65,0.8")]
    stops: Vec<f64>,
    /// Posterior CSV to write.
    #[arg(long)]
    out: PathBuf,
    /// Draw each model's posterior over the course of the reach.
    #[arg(long)]
    svg: Option<PathBuf>,
}

/// One line of the posterior table: a model's probability of a target at a stop.
#[derive(Serialize)]
struct PosteriorRow<'a> {
    /// The stop as given, a fraction of the recording.
    stop: String,
    frame: usize,
    /// Seconds, to 0.1 ms.
    time: String,
    model: &'a str,
    target: usize,
    /// Six decimals.
    probability: String,
}

impl InferArgs {
    /// Posteriors of `--models` at `--stops` of `--recording`, to `--out`
    /// (and `--svg`).
    pub fn run(self) -> Result<(), Error> {
        let (recording, stops) = (&self.recording, &self.stops);
        for (flag, out) in [("--out", Some(&self.out)), ("--svg", self.svg.as_ref())] {
            if let Some(out) = out {
                crate::io::refuse_inputs(flag, out, [recording.as_path()])?;
            }
        }
        let scene = Scene::load(&self.scene, &self.actor)?;
        let rec = Recording::load(recording, self.body)?;
        let report = rec.report();
        eprintln!("{}: {report}", recording.display());
        check_stops(stops)?;
        let (heuristics, with_bodygen) = split_models(&self.models)?;
        let fit = ik::fit(&scene.model, &rec, &ik::IkOptions::default())?;
        let n = fit.times.len();
        let config = BodyGenConfig::default();
        let device = if with_bodygen {
            let ctx = super::adapters::open(None)?;
            let planner = Planner::with_value_choice(&ctx, &scene, &config.plan, &config.value)?;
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
        let AtStops {
            frames,
            observation: observed,
            rows,
        } = observer.at_stops(&fit, stops)?;
        let table: Vec<PosteriorRow> = rows
            .iter()
            .map(|r| PosteriorRow {
                stop: r.stop.to_string(),
                frame: r.frame,
                time: format!("{:.4}", r.time),
                model: &r.model,
                target: r.target,
                probability: format!("{:.6}", r.probability),
            })
            .collect();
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
        write_csv(&self.out, table)?;
        if let Some(svg) = &self.svg {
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
            self.out.display(),
            curves.len(),
            stops.len()
        );
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The posterior table's text is what `writeln!` made before it went
    /// through `csv`: the stop as given, the time to 0.1 ms, six decimals.
    #[test]
    fn posterior_rows_read_as_the_old_table() {
        let (s, time, p) = (0.35_f64, 1.234_56_f64, 1e-7_f64);
        let row = PosteriorRow {
            stop: s.to_string(),
            frame: 12,
            time: format!("{time:.4}"),
            model: "bodygen-q10",
            target: 18,
            probability: format!("{p:.6}"),
        };
        let text = super::super::table::csv_bytes([row]).expect("csv");
        let old = format!(
            "stop,frame,time,model,target,probability\n{s},12,{time:.4},bodygen-q10,18,{p:.6}\n"
        );
        assert_eq!(String::from_utf8(text).expect("utf-8"), old);
    }
}

//! Experiment summaries (like the paper's Fig. 2) as tables and figures:
//! `summary.csv` and `summary.svg` (per condition × stop × model, the mean
//! probability of the true target and the argmax accuracy, from
//! [`crate::experiment::scores`]), `steps.csv` ([`super::trend`]), and per
//! condition × model × stop × target the mean probability of the true target
//! (`targets.csv`, the 3 × 6 heatmaps `targets-<model>.svg`), and BodyGen
//! against each heuristic per condition × stop (`versus.csv`, paired).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use super::chart;
use super::table::{fixed6, shortest, write_csv};
use crate::error::Error;
use crate::experiment::Experiment;
use crate::experiment::run::TrialResult;
use crate::experiment::scores::{Step, SummaryRow, margins, models, scores, steps, summarize};
use crate::io::write_file;

/// A row of `summary.csv`.
#[derive(Default, Serialize)]
struct SummaryLine<'a> {
    environment: &'a str,
    #[serde(serialize_with = "shortest")]
    stop: f64,
    model: &'a str,
    trials: usize,
    #[serde(serialize_with = "fixed6")]
    mean_p_correct: f64,
    #[serde(serialize_with = "fixed6")]
    accuracy: f64,
    #[serde(serialize_with = "fixed6")]
    chance: f64,
}

/// A row of `versus.csv`: BodyGen against one heuristic at one stop.
#[derive(Default, Serialize)]
struct VersusLine<'a> {
    environment: &'a str,
    #[serde(serialize_with = "shortest")]
    stop: f64,
    model: &'a str,
    against: &'a str,
    trials: usize,
    #[serde(serialize_with = "fixed6")]
    mean_p_difference: f64,
    #[serde(serialize_with = "fixed6")]
    low: f64,
    #[serde(serialize_with = "fixed6")]
    high: f64,
    verdict: &'a str,
}

/// A row of `targets.csv`: one condition × model × stop × target.
#[derive(Default, Serialize)]
struct TargetLine<'a> {
    environment: &'a str,
    model: &'a str,
    stop: &'a str,
    target: usize,
    trials: usize,
    #[serde(serialize_with = "fixed6")]
    mean_p_correct: f64,
}

/// Writes `summary.csv`, `steps.csv`, `targets.csv`, `summary.svg` and
/// `targets-<model>.svg` into `out`; returns the steps between stops
/// ([`super::trend`]).
pub fn write(
    out: &Path,
    experiment: &Experiment,
    results: &[TrialResult],
) -> Result<Vec<Step>, Error> {
    let rows = summarize(experiment, results);
    let lines: Vec<SummaryLine> = rows
        .iter()
        .map(|r| SummaryLine {
            environment: &r.environment,
            stop: r.stop,
            model: &r.model,
            trials: r.trials,
            mean_p_correct: r.mean_p_correct,
            accuracy: r.accuracy,
            chance: r.chance,
        })
        .collect();
    write_csv(&out.join("summary.csv"), &lines)?;
    let steps = steps(experiment, results);
    write_file(
        &out.join("steps.csv"),
        super::trend::csv(&steps)?.as_bytes(),
    )?;
    let margins = margins(experiment, results);
    let versus: Vec<VersusLine> = margins
        .iter()
        .map(|m| VersusLine {
            environment: &m.environment,
            stop: m.stop,
            model: &m.model,
            against: &m.against,
            trials: m.trials,
            mean_p_difference: m.p_correct.mean,
            low: m.p_correct.low,
            high: m.p_correct.high,
            verdict: m.verdict(),
        })
        .collect();
    write_csv(&out.join("versus.csv"), &versus)?;
    // Per target: (environment, model, stop, target) → (sum of P(correct), trials).
    let mut per_target: BTreeMap<(String, String, String, usize), (f64, usize)> = BTreeMap::new();
    for r in results {
        for p in &r.posteriors {
            let (pc, _) = scores(r, &p.probabilities);
            let e = per_target
                .entry((
                    r.environment.clone(),
                    p.model.clone(),
                    format!("{}", p.stop),
                    r.target,
                ))
                .or_default();
            e.0 += pc;
            e.1 += 1;
        }
    }
    let targets: Vec<TargetLine> = per_target
        .iter()
        .map(
            |((environment, model, stop, target), (sum, n))| TargetLine {
                environment,
                model,
                stop,
                target: *target,
                trials: *n,
                mean_p_correct: sum / *n as f64,
            },
        )
        .collect();
    write_csv(&out.join("targets.csv"), &targets)?;
    write_file(
        &out.join("summary.svg"),
        scores_svg(experiment, &rows).as_bytes(),
    )?;
    for m in models(results) {
        let svg = heatmap_svg(experiment, &m, &per_target);
        write_file(&out.join(format!("targets-{m}.svg")), svg.as_bytes())?;
    }
    Ok(steps)
}

/// A measure a summary row is drawn by: its name and how to read it.
type Measure = (&'static str, fn(&SummaryRow) -> f64);

/// Mean P(true target) (top row) and argmax accuracy (bottom row) against
/// the stop, one panel per condition, one line per model; dashed: chance.
/// The mean probability says something even of one trial a condition (the
/// demo's), where the accuracy is 0 or 1 and the models' lines coincide.
fn scores_svg(experiment: &Experiment, rows: &[SummaryRow]) -> String {
    let (pw, ph, m, gap) = (260.0, 170.0, 45.0, 60.0);
    let n = experiment.conditions.len().max(1) as f64;
    // Wide enough for the title even with one condition.
    let (w, h) = (
        (m + n * (pw + m)).max(620.0),
        40.0 + 2.0 * (ph + gap) + 30.0,
    );
    let mut doc = chart::figure(
        w,
        h,
        &format!(
            "{}: mean P(true target) and argmax accuracy against the stopping point (dashed: chance)",
            experiment.name
        ),
    );
    let mut models: Vec<&str> = Vec::new();
    for r in rows {
        if !models.contains(&r.model.as_str()) {
            models.push(&r.model);
        }
    }
    let looks = chart::looks(&models);
    let (lo, hi) = experiment
        .stops
        .iter()
        .fold((1.0_f64, 0.0_f64), |(a, b), &x| (a.min(x), b.max(x)));
    let span = (hi - lo).max(1e-6);
    let measures: [Measure; 2] = [
        ("mean P(true target)", |r| r.mean_p_correct),
        ("argmax accuracy", |r| r.accuracy),
    ];
    for (row, (measure, value)) in measures.iter().enumerate() {
        let top = 40.0 + row as f64 * (ph + gap);
        for (k, c) in experiment.conditions.iter().enumerate() {
            let left = m + k as f64 * (pw + m);
            let x = |stop: f64| left + 10.0 + (stop - lo) / span * (pw - 20.0);
            let y = |v: f64| top + ph - v * ph;
            let ticks: Vec<(String, f64)> = [0.0, 0.5, 1.0]
                .iter()
                .map(|&v| (format!("{v}"), y(v)))
                .collect();
            let label = format!("{}: {measure}", c.environment);
            doc = chart::panel(
                doc,
                (left, top, pw, ph),
                &label,
                &ticks,
                &experiment.stops,
                x,
            );
            let here: Vec<&SummaryRow> = rows
                .iter()
                .filter(|r| r.environment == c.environment)
                .collect();
            if let Some(first) = here.first() {
                doc = doc.add(chart::reference_line(
                    left,
                    y(first.chance),
                    left + pw,
                    y(first.chance),
                ));
            }
            for (model, look) in models.iter().zip(&looks) {
                let points: Vec<(f64, f64)> = here
                    .iter()
                    .filter(|r| r.model == *model)
                    .map(|r| (x(r.stop), y(value(r))))
                    .collect();
                doc = chart::series(doc, &points, *look);
            }
        }
    }
    chart::legend(doc, &models, &looks, m, h).to_string()
}

/// One model's 3 × 6 heatmaps of mean P(true target), averaged over stops,
/// one per condition; darker is surer of the true target (one hue, so it
/// reads the same to every eye and in grey).
fn heatmap_svg(
    experiment: &Experiment,
    model: &str,
    per_target: &BTreeMap<(String, String, String, usize), (f64, usize)>,
) -> String {
    let (cell, m) = (40.0, 30.0);
    let n = experiment.conditions.len().max(1) as f64;
    let (w, h) = ((m + n * (6.0 * cell + m)).max(620.0), 3.0 * cell + 90.0);
    let mut doc = chart::figure(
        w,
        h,
        &format!(
            "{}: {model}, mean P(true target) per target, over all stops (far row on top)",
            experiment.name
        ),
    );
    for (k, c) in experiment.conditions.iter().enumerate() {
        let left = m + k as f64 * (6.0 * cell + m);
        let top = 35.0;
        for target in 1..=18usize {
            let (sum, count) = per_target
                .iter()
                .filter(|((e, mo, _, t), _)| e == &c.environment && mo == model && *t == target)
                .fold((0.0, 0), |(s, c), (_, (v, n))| (s + v, c + n));
            let (row, col) = ((target - 1) / 6, (target - 1) % 6);
            let (x, y) = (left + col as f64 * cell, top + (2 - row) as f64 * cell);
            let (fill, label, ink) = if count > 0 {
                let v = sum / count as f64;
                let light = 95.0 - 60.0 * v;
                let ink = if light < 55.0 { "white" } else { "black" };
                (format!("hsl(210,70%,{light:.0}%)"), format!("{v:.2}"), ink)
            } else {
                ("#eeeeee".to_string(), "–".to_string(), "black")
            };
            doc = doc
                .add(
                    svg::node::element::Rectangle::new()
                        .set("x", x)
                        .set("y", y)
                        .set("width", cell)
                        .set("height", cell)
                        .set("fill", fill)
                        .set("stroke", "white"),
                )
                .add(
                    chart::text(x + cell / 2.0, y + cell / 2.0 + 3.0, label, 10.0, "middle")
                        .set("fill", ink),
                );
        }
        doc = doc.add(chart::text(
            left + 3.0 * cell,
            top + 3.0 * cell + 20.0,
            c.environment.as_str(),
            12.0,
            "middle",
        ));
    }
    doc.to_string()
}

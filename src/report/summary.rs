//! Experiment summaries (like the paper's Fig. 2) as tables and figures:
//! `summary.csv` and `summary.svg` (per condition × stop × model, the mean
//! probability of the true target and the argmax accuracy, from
//! [`crate::experiment::scores`]), `steps.csv` ([`super::trend`]), and per
//! condition × model × stop × target the mean probability of the true target
//! (`targets.csv`, the 3 × 6 heatmaps `targets-<model>.svg`).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::chart;
use crate::error::Error;
use crate::experiment::Experiment;
use crate::experiment::run::TrialResult;
use crate::experiment::scores::{Step, SummaryRow, models, scores, steps, summarize};
use crate::io::write_file;

/// Writes `summary.csv`, `steps.csv`, `targets.csv`, `summary.svg` and
/// `targets-<model>.svg` into `out`; returns the steps between stops
/// ([`super::trend`]).
pub fn write(
    out: &Path,
    experiment: &Experiment,
    results: &[TrialResult],
) -> Result<Vec<Step>, Error> {
    let rows = summarize(experiment, results);
    let mut csv = String::from("environment,stop,model,trials,mean_p_correct,accuracy,chance\n");
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{},{},{},{:.6},{:.6},{:.6}",
            r.environment, r.stop, r.model, r.trials, r.mean_p_correct, r.accuracy, r.chance
        );
    }
    write_file(&out.join("summary.csv"), csv.as_bytes())?;
    let steps = steps(experiment, results);
    write_file(&out.join("steps.csv"), super::trend::csv(&steps).as_bytes())?;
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
    let mut tcsv = String::from("environment,model,stop,target,trials,mean_p_correct\n");
    for ((env, model, stop, target), (sum, n)) in &per_target {
        let _ = writeln!(
            tcsv,
            "{env},{model},{stop},{target},{n},{:.6}",
            sum / *n as f64
        );
    }
    write_file(&out.join("targets.csv"), tcsv.as_bytes())?;
    write_file(
        &out.join("summary.svg"),
        accuracy_svg(experiment, &rows).as_bytes(),
    )?;
    for m in models(results) {
        let svg = heatmap_svg(experiment, &m, &per_target);
        write_file(&out.join(format!("targets-{m}.svg")), svg.as_bytes())?;
    }
    Ok(steps)
}

/// Argmax accuracy against stop, one panel per condition, one line per model.
fn accuracy_svg(experiment: &Experiment, rows: &[SummaryRow]) -> String {
    let (pw, ph, m) = (260.0, 200.0, 45.0);
    let n = experiment.conditions.len().max(1) as f64;
    // Wide enough for the title even with one condition.
    let (w, h) = ((m + n * (pw + m)).max(620.0), ph + 110.0);
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w} {h}" width="{w}" height="{h}"><rect width="100%" height="100%" fill="white"/><text x="{}" y="20" font-size="13" font-family="sans-serif" text-anchor="middle">{}: argmax accuracy against the stopping point (dashed: chance)</text>"#,
        w / 2.0,
        experiment.name
    );
    let models: Vec<&String> = {
        let mut v: Vec<&String> = Vec::new();
        for r in rows {
            if !v.contains(&&r.model) {
                v.push(&r.model);
            }
        }
        v
    };
    let (lo, hi) = experiment
        .stops
        .iter()
        .fold((1.0_f64, 0.0_f64), |(a, b), &x| (a.min(x), b.max(x)));
    let span = (hi - lo).max(1e-6);
    for (k, c) in experiment.conditions.iter().enumerate() {
        let left = m + k as f64 * (pw + m);
        let top = 40.0;
        let x = |stop: f64| left + (stop - lo) / span * pw;
        let y = |v: f64| top + ph - v * ph;
        let ticks: Vec<(String, f64)> = [0.0, 0.5, 1.0]
            .iter()
            .map(|&v| (format!("{v}"), y(v)))
            .collect();
        chart::panel(
            &mut s,
            (left, top, pw, ph),
            &c.environment,
            &ticks,
            &experiment.stops,
            x,
        );
        let here: Vec<&SummaryRow> = rows
            .iter()
            .filter(|r| r.environment == c.environment)
            .collect();
        if let Some(first) = here.first() {
            let _ = write!(
                s,
                r##"<line x1="{left}" y1="{0}" x2="{1}" y2="{0}" stroke="#777" stroke-dasharray="4 3"/>"##,
                y(first.chance),
                left + pw
            );
        }
        for (mi, model) in models.iter().enumerate() {
            let pts: Vec<String> = here
                .iter()
                .filter(|r| &&r.model == model)
                .map(|r| format!("{:.1},{:.1}", x(r.stop), y(r.accuracy)))
                .collect();
            let _ = write!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="2"/>"#,
                pts.join(" "),
                chart::colour(mi)
            );
        }
    }
    chart::legend(&mut s, &models, m, h);
    s.push_str("</svg>");
    s
}

/// One model's 3 × 6 heatmaps of mean P(true target), averaged over stops, one per condition.
fn heatmap_svg(
    experiment: &Experiment,
    model: &str,
    per_target: &BTreeMap<(String, String, String, usize), (f64, usize)>,
) -> String {
    let (cell, m) = (40.0, 30.0);
    let n = experiment.conditions.len().max(1) as f64;
    let (w, h) = ((m + n * (6.0 * cell + m)).max(620.0), 3.0 * cell + 90.0);
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w} {h}" width="{w}" height="{h}"><rect width="100%" height="100%" fill="white"/><text x="{}" y="18" font-size="13" font-family="sans-serif" text-anchor="middle">{}: {model}, mean P(true target) per target, over all stops (far row on top)</text>"#,
        w / 2.0,
        experiment.name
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
            let (fill, label) = if count > 0 {
                let v = sum / count as f64;
                (
                    format!("hsl(210,70%,{:.0}%)", 95.0 - 60.0 * v),
                    format!("{v:.2}"),
                )
            } else {
                ("#eee".to_string(), "–".to_string())
            };
            let _ = write!(
                s,
                r##"<rect x="{x}" y="{y}" width="{cell}" height="{cell}" fill="{fill}" stroke="white"/><text x="{}" y="{}" font-size="10" font-family="sans-serif" text-anchor="middle">{label}</text>"##,
                x + cell / 2.0,
                y + cell / 2.0 + 3.0
            );
        }
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" font-size="12" font-family="sans-serif" text-anchor="middle">{}</text>"#,
            left + 3.0 * cell,
            top + 3.0 * cell + 20.0,
            c.environment
        );
    }
    s.push_str("</svg>");
    s
}

//! The tables and figures of a fit (`bodygen fit`): `group.csv`,
//! `crossval.csv`, `subjects.csv`, `targets.csv` and, with the truth,
//! `recovery.csv`, `recovery-rates.csv`, `parameters.csv`, and `pointwise.csv`
//! (every answer's log-likelihood under every model: [`crate::fit::pointwise`])
//! ([`crate::fit::analysis`] says what each holds); and like the paper's
//! Fig. 4, `subjects.svg` (each subject's test log-likelihood per answer
//! under BodyGen against ParamH), `targets.svg` (the same per target) and
//! `crossval.svg` (the cross-validated log-likelihood per answer against the
//! stop, per condition, with 95 % intervals).

use std::path::Path;

use serde::Serialize;
use svg::node::element::{Line, Polyline, Rectangle};

use super::chart;
use super::table::{fixed4, fixed6, shortest, write_csv};
use crate::error::Error;
use crate::fit::analysis::FitReport;
use crate::fit::mle::Fit;
use crate::fit::pointwise::Pointwise;
use crate::fit::responses::Observations;
use crate::fit::stimuli::{Family, Stimuli};
use crate::io::write_file;

/// The pair of models the scatter plots compare: BodyGen (y) against ParamH
/// (x) when both were fitted, else the first two.
fn pair(families: &[Family]) -> Option<(Family, Family)> {
    if families.contains(&Family::BodyGen) && families.contains(&Family::ParamH) {
        return Some((Family::ParamH, Family::BodyGen));
    }
    match families {
        [a, b, ..] => Some((*b, *a)),
        _ => None,
    }
}

/// Writes the figures of `report` into `out`.
pub fn write_figures(out: &Path, stimuli: &Stimuli, report: &FitReport) -> Result<(), Error> {
    write_file(
        &out.join("crossval.svg"),
        crossval_svg(stimuli, report).as_bytes(),
    )?;
    let Some((x, y)) = pair(&report.families) else {
        return Ok(());
    };
    // Subjects, coloured by their best model (by test log-likelihood).
    let mut points = Vec::new();
    for (chunk, best, _) in report.subjects_best(stimuli) {
        let score = |f: Family| {
            chunk
                .iter()
                .find(|s| s.all.family == f)
                .map(|s| s.test_log_likelihood / s.test_answers.max(1) as f64)
        };
        if let (Some(a), Some(b)) = (score(x), score(y)) {
            let colour = report.families.iter().position(|f| *f == best).unwrap_or(0);
            points.push((a, b, colour));
        }
    }
    let legend: Vec<String> = report
        .families
        .iter()
        .map(|f| format!("best: {}", f.name()))
        .collect();
    let names: Vec<&str> = report.families.iter().map(|f| f.name()).collect();
    let svg = scatter_svg(
        "Subjects: test log-likelihood per answer",
        x.name(),
        y.name(),
        &points,
        &legend,
        &chart::looks(&names),
    );
    write_file(&out.join("subjects.svg"), svg.as_bytes())?;
    // Targets, coloured by condition.
    let conditions = stimuli.conditions();
    let mut points = Vec::new();
    for t in report.targets.iter().filter(|t| t.family == x) {
        if let Some(other) = report
            .targets
            .iter()
            .find(|o| o.family == y && o.condition == t.condition && o.target == t.target)
        {
            let colour = conditions
                .iter()
                .position(|c| *c == t.condition)
                .unwrap_or(0);
            points.push((t.mean, other.mean, colour));
        }
    }
    let svg = scatter_svg(
        "Targets: out-of-fold log-likelihood per answer",
        x.name(),
        y.name(),
        &points,
        &conditions,
        &chart::category_looks(conditions.len()),
    );
    write_file(&out.join("targets.svg"), svg.as_bytes())
}

/// A square scatter plot with the diagonal; `points` are (x, y, category),
/// each category drawn in its look and named in `legend`.
fn scatter_svg(
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[(f64, f64, usize)],
    legend: &[String],
    looks: &[chart::Look],
) -> String {
    let (size, m) = (320.0, 55.0);
    let (w, h) = (size + 2.0 * m + 120.0, size + 2.0 * m);
    let (mut lo, mut hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0).min(p.1), b.max(p.0).max(p.1))
        });
    if !lo.is_finite() {
        (lo, hi) = (-3.0, 0.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    let (lo, hi) = (lo - pad, hi + pad);
    let at = |v: f64| (v - lo) / (hi - lo) * size;
    let mut doc = chart::figure(w, h, title)
        .add(
            Rectangle::new()
                .set("x", m)
                .set("y", m)
                .set("width", size)
                .set("height", size)
                .set("fill", "#fbfbf8")
                .set("stroke", "#999999"),
        )
        .add(chart::reference_line(m, m + size, m + size, m))
        .add(chart::text(
            m + size / 2.0,
            m + size + 38.0,
            x_label,
            12.0,
            "middle",
        ))
        .add(
            chart::text(16.0, m + size / 2.0, y_label, 12.0, "middle")
                .set("transform", format!("rotate(-90 16 {})", m + size / 2.0)),
        );
    for k in 0..=4 {
        let v = lo + (hi - lo) * k as f64 / 4.0;
        doc = doc
            .add(chart::text(
                m + at(v),
                m + size + 14.0,
                format!("{v:.2}"),
                10.0,
                "middle",
            ))
            .add(chart::text(
                m - 4.0,
                m + size - at(v) + 3.0,
                format!("{v:.2}"),
                10.0,
                "end",
            ));
    }
    for &(x, y, c) in points {
        if let Some(look) = looks.get(c) {
            doc = chart::marker(doc, m + at(x), m + size - at(y), *look, 4.0);
        }
    }
    chart::marker_legend(doc, legend, looks, m + size + 20.0, m + 10.0).to_string()
}

/// Cross-validated log-likelihood per answer against the stop, one panel per
/// condition, one line per model with its 95 % intervals; dashed: chance.
fn crossval_svg(stimuli: &Stimuli, report: &FitReport) -> String {
    let conditions = stimuli.conditions();
    let (pw, ph, m) = (260.0, 200.0, 50.0);
    let n = conditions.len().max(1) as f64;
    let (w, h) = ((m + n * (pw + m)).max(620.0), ph + 110.0);
    let (mut lo, mut hi) = report
        .cells
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| {
            (a.min(c.low).min(c.chance), b.max(c.high))
        });
    if !lo.is_finite() {
        (lo, hi) = (-3.0, 0.0);
    }
    let hi = hi.max(lo + 1e-3);
    let (slo, shi) = stimuli
        .stops
        .iter()
        .fold((1.0_f64, 0.0_f64), |(a, b), &x| (a.min(x), b.max(x)));
    let span = (shi - slo).max(1e-6);
    let names: Vec<&str> = report.families.iter().map(|f| f.name()).collect();
    let looks = chart::looks(&names);
    let mut doc = chart::figure(
        w,
        h,
        &format!(
            "{}: cross-validated log-likelihood per answer (95 % intervals; dashed: chance)",
            stimuli.experiment
        ),
    );
    for (k, condition) in conditions.iter().enumerate() {
        let left = m + k as f64 * (pw + m);
        let top = 40.0;
        let x = |stop: f64| left + 10.0 + (stop - slo) / span * (pw - 20.0);
        let y = |v: f64| top + ph - (v - lo) / (hi - lo) * ph;
        let ticks: Vec<(String, f64)> = (0..=3)
            .map(|t| {
                let v = lo + (hi - lo) * t as f64 / 3.0;
                (format!("{v:.2}"), y(v))
            })
            .collect();
        doc = chart::panel(
            doc,
            (left, top, pw, ph),
            condition,
            &ticks,
            &stimuli.stops,
            x,
        );
        let here: Vec<_> = report
            .cells
            .iter()
            .filter(|c| &c.condition == condition)
            .collect();
        let chance: Vec<String> = here
            .iter()
            .filter(|c| Some(c.family) == report.families.first().copied())
            .map(|c| format!("{:.1},{:.1}", x(c.stop), y(c.chance)))
            .collect();
        doc = doc.add(
            Polyline::new()
                .set("points", chance.join(" "))
                .set("fill", "none")
                .set("stroke", chart::REFERENCE)
                .set("stroke-dasharray", "4 3"),
        );
        for (mi, (f, look)) in report.families.iter().zip(&looks).enumerate() {
            // Models side by side at each stop, so their intervals do not hide each other.
            let dx = (mi as f64 - (report.families.len() as f64 - 1.0) / 2.0) * 4.0;
            let cells: Vec<_> = here.iter().filter(|c| c.family == *f).collect();
            let points: Vec<(f64, f64)> =
                cells.iter().map(|c| (x(c.stop) + dx, y(c.mean))).collect();
            doc = chart::series(doc, &points, *look);
            for c in cells {
                doc = doc.add(
                    Line::new()
                        .set("x1", format!("{:.1}", x(c.stop) + dx))
                        .set("y1", format!("{:.1}", y(c.low)))
                        .set("x2", format!("{:.1}", x(c.stop) + dx))
                        .set("y2", format!("{:.1}", y(c.high)))
                        .set("stroke", look.colour),
                );
            }
        }
    }
    chart::legend(doc, &names, &looks, m, h).to_string()
}

/// A row of `group.csv`: one condition × model fitted to every subject.
#[derive(Default, Serialize)]
struct GroupLine<'a> {
    condition: &'a str,
    model: &'a str,
    grid_name: &'a str,
    grid: usize,
    beta_name: &'a str,
    #[serde(serialize_with = "fixed6")]
    beta: f64,
    #[serde(serialize_with = "fixed6")]
    lapse: f64,
    train_answers: usize,
    #[serde(serialize_with = "fixed4")]
    train_log_likelihood: f64,
    test_answers: usize,
    #[serde(serialize_with = "fixed4")]
    test_log_likelihood: f64,
    #[serde(serialize_with = "fixed6")]
    test_per_answer: f64,
}

/// A row of `crossval.csv`: one condition × stop × model, out of sample.
#[derive(Default, Serialize)]
struct CrossvalLine<'a> {
    condition: &'a str,
    #[serde(serialize_with = "shortest")]
    stop: f64,
    model: &'a str,
    test_answers: usize,
    #[serde(serialize_with = "fixed6")]
    log_likelihood_per_answer: f64,
    #[serde(serialize_with = "fixed6")]
    low95: f64,
    #[serde(serialize_with = "fixed6")]
    high95: f64,
    #[serde(serialize_with = "fixed6")]
    chance: f64,
}

/// A row of `subjects.csv`: one subject × model.
#[derive(Default, Serialize)]
struct SubjectLine<'a> {
    subject: &'a str,
    model: &'a str,
    best_by_test: u8,
    best_by_aic: u8,
    grid_name: &'a str,
    grid: usize,
    beta_name: &'a str,
    #[serde(serialize_with = "fixed6")]
    beta: f64,
    #[serde(serialize_with = "fixed6")]
    lapse: f64,
    answers: usize,
    #[serde(serialize_with = "fixed4")]
    log_likelihood: f64,
    #[serde(serialize_with = "fixed4")]
    aic: f64,
    train_answers: usize,
    test_answers: usize,
    #[serde(serialize_with = "fixed4")]
    test_log_likelihood: f64,
    #[serde(serialize_with = "fixed6")]
    test_per_answer: f64,
}

/// A row of `targets.csv`: one condition × target × model, out of fold.
#[derive(Default, Serialize)]
struct TargetLine<'a> {
    condition: &'a str,
    target: usize,
    model: &'a str,
    answers: usize,
    #[serde(serialize_with = "fixed6")]
    log_likelihood_per_answer: f64,
}

/// A row of `recovery.csv`: a subject's true model and the best fits.
#[derive(Default, Serialize)]
struct RecoveryLine<'a> {
    subject: &'a str,
    true_model: &'a str,
    best_by_test: &'a str,
    best_by_aic: &'a str,
}

/// The one row of `recovery-rates.csv`.
#[derive(Default, Serialize)]
struct RatesLine {
    subjects: usize,
    #[serde(serialize_with = "fixed4")]
    recovered_by_test: f64,
    #[serde(serialize_with = "fixed4")]
    recovered_by_aic: f64,
}

/// A row of `parameters.csv`: how well one model's parameters are recovered.
#[derive(Default, Serialize)]
struct ParameterLine<'a> {
    model: &'a str,
    subjects: usize,
    beta_name: &'a str,
    #[serde(serialize_with = "fixed4")]
    beta_r: f64,
    #[serde(serialize_with = "fixed4")]
    log_beta_r: f64,
    #[serde(serialize_with = "fixed4")]
    log_scale_r: f64,
    grid_name: &'a str,
    #[serde(serialize_with = "fixed4")]
    grid_exact: f64,
}

/// Writes the tables and figures of `report` into `out`.
pub fn write_tables(out: &Path, stimuli: &Stimuli, report: &FitReport) -> Result<(), Error> {
    let value = |f: &Fit| stimuli.grid(f.family)[f.params.grid];
    let group: Vec<GroupLine> = report
        .group
        .iter()
        .map(|r| {
            let f = &r.fit;
            GroupLine {
                condition: &r.condition,
                model: f.family.name(),
                grid_name: f.family.grid_name(),
                grid: value(f),
                beta_name: f.family.beta_name(),
                beta: f.params.beta,
                lapse: f.params.lapse,
                train_answers: f.answers,
                train_log_likelihood: f.log_likelihood,
                test_answers: r.test_answers,
                test_log_likelihood: r.test_log_likelihood,
                test_per_answer: r.test_log_likelihood / r.test_answers.max(1) as f64,
            }
        })
        .collect();
    write_csv(&out.join("group.csv"), &group)?;
    let cells: Vec<CrossvalLine> = report
        .cells
        .iter()
        .map(|r| CrossvalLine {
            condition: &r.condition,
            stop: r.stop,
            model: r.family.name(),
            test_answers: r.answers,
            log_likelihood_per_answer: r.mean,
            low95: r.low,
            high95: r.high,
            chance: r.chance,
        })
        .collect();
    write_csv(&out.join("crossval.csv"), &cells)?;
    let mut subjects = Vec::new();
    for (chunk, by_test, by_aic) in report.subjects_best(stimuli) {
        for r in chunk {
            let f = &r.all;
            subjects.push(SubjectLine {
                subject: &r.subject,
                model: f.family.name(),
                best_by_test: u8::from(f.family == by_test),
                best_by_aic: u8::from(f.family == by_aic),
                grid_name: f.family.grid_name(),
                grid: value(f),
                beta_name: f.family.beta_name(),
                beta: f.params.beta,
                lapse: f.params.lapse,
                answers: f.answers,
                log_likelihood: f.log_likelihood,
                aic: r.aic(stimuli),
                train_answers: r.train.answers,
                test_answers: r.test_answers,
                test_log_likelihood: r.test_log_likelihood,
                test_per_answer: r.test_log_likelihood / r.test_answers.max(1) as f64,
            });
        }
    }
    write_csv(&out.join("subjects.csv"), &subjects)?;
    let targets: Vec<TargetLine> = report
        .targets
        .iter()
        .map(|r| TargetLine {
            condition: &r.condition,
            target: r.target,
            model: r.family.name(),
            answers: r.answers,
            log_likelihood_per_answer: r.mean,
        })
        .collect();
    write_csv(&out.join("targets.csv"), &targets)?;
    if let Some(rec) = &report.recovery {
        let lines: Vec<RecoveryLine> = rec
            .subjects
            .iter()
            .map(|(s, t, cv, aic)| RecoveryLine {
                subject: s,
                true_model: t.name(),
                best_by_test: cv.name(),
                best_by_aic: aic.name(),
            })
            .collect();
        write_csv(&out.join("recovery.csv"), &lines)?;
        let (cv, aic) = rec.rates();
        let rates = RatesLine {
            subjects: rec.subjects.len(),
            recovered_by_test: cv,
            recovered_by_aic: aic,
        };
        write_csv(&out.join("recovery-rates.csv"), &[rates])?;
        let parameters: Vec<ParameterLine> = rec
            .parameters
            .iter()
            .map(|r| ParameterLine {
                model: r.family.name(),
                subjects: r.subjects,
                beta_name: r.family.beta_name(),
                beta_r: r.beta_r,
                log_beta_r: r.log_beta_r,
                log_scale_r: r.log_scale_r,
                grid_name: r.family.grid_name(),
                grid_exact: r.grid_exact,
            })
            .collect();
        write_csv(&out.join("parameters.csv"), &parameters)?;
    }
    write_figures(out, stimuli, report)
}

/// A row of `pointwise.csv`: one answer under one model's training fit of its subject.
#[derive(Default, Serialize)]
struct PointwiseLine<'a> {
    subject: &'a str,
    condition: &'a str,
    actor: &'a str,
    target: usize,
    stop: f64,
    response: usize,
    /// Whether the answer was held out of the fit (an even target).
    held_out: bool,
    model: &'static str,
    /// ln P(answer), in full (so that the rows sum to the fits' totals).
    #[serde(serialize_with = "shortest")]
    log_likelihood: f64,
}

/// Writes every table and figure of a fit into `out` (made if missing),
/// `pointwise.csv` among them.
pub fn write_fit(
    out: &Path,
    stimuli: &Stimuli,
    answers: &Observations,
    report: &FitReport,
) -> Result<(), Error> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    write_tables(out, stimuli, report)?;
    let rows = crate::fit::pointwise::pointwise(stimuli, answers, report)?;
    write_pointwise(out, stimuli, answers, &rows)
}

/// Writes `pointwise.csv` (answer-major, then model).
pub fn write_pointwise(
    out: &Path,
    stimuli: &Stimuli,
    answers: &Observations,
    rows: &[Pointwise],
) -> Result<(), Error> {
    let lines: Vec<PointwiseLine> = rows
        .iter()
        .map(|r| {
            let o = &answers.observations[r.answer];
            let s = &stimuli.stimuli[o.stimulus];
            PointwiseLine {
                subject: &answers.subjects[o.subject],
                condition: &s.condition,
                actor: &s.actor,
                target: s.target,
                stop: stimuli.stops[o.stop],
                response: s.shown[o.choice],
                held_out: r.held_out,
                model: r.family.name(),
                log_likelihood: r.log_likelihood,
            }
        })
        .collect();
    write_csv(&out.join("pointwise.csv"), &lines)
}

//! The tables and figures of a fit (`bodygen fit`): `group.csv`,
//! `crossval.csv`, `subjects.csv`, `targets.csv` and, with the truth,
//! `recovery.csv`, `recovery-rates.csv`, `parameters.csv`
//! ([`crate::fit::analysis`] says what each holds); and like the paper's
//! Fig. 4, `subjects.svg` (each subject's test log-likelihood per answer
//! under BodyGen against ParamH), `targets.svg` (the same per target) and
//! `crossval.svg` (the cross-validated log-likelihood per answer against the
//! stop, per condition, with 95 % intervals).

use std::fmt::Write as _;
use std::path::Path;

use super::chart;
use crate::error::Error;
use crate::fit::analysis::FitReport;
use crate::fit::mle::Fit;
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
    let svg = scatter_svg(
        "Subjects: test log-likelihood per answer",
        x.name(),
        y.name(),
        &points,
        &legend,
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
    );
    write_file(&out.join("targets.svg"), svg.as_bytes())
}

/// A square scatter plot with the diagonal; `points` are (x, y, colour index).
fn scatter_svg(
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[(f64, f64, usize)],
    legend: &[String],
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
    let mut s = format!(
        r##"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w} {h}" width="{w}" height="{h}"><rect width="100%" height="100%" fill="white"/><text x="{}" y="20" font-size="13" font-family="sans-serif" text-anchor="middle">{title}</text><rect x="{m}" y="{m}" width="{size}" height="{size}" fill="#fbfbf8" stroke="#999"/><line x1="{m}" y1="{}" x2="{}" y2="{m}" stroke="#777" stroke-dasharray="4 3"/>"##,
        w / 2.0,
        m + size,
        m + size
    );
    let _ = write!(
        s,
        r#"<text x="{}" y="{}" font-size="12" font-family="sans-serif" text-anchor="middle">{x_label}</text><text x="16" y="{}" font-size="12" font-family="sans-serif" text-anchor="middle" transform="rotate(-90 16 {})">{y_label}</text>"#,
        m + size / 2.0,
        m + size + 38.0,
        m + size / 2.0,
        m + size / 2.0
    );
    for k in 0..=4 {
        let v = lo + (hi - lo) * k as f64 / 4.0;
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" font-size="10" font-family="sans-serif" text-anchor="middle">{v:.2}</text><text x="{}" y="{}" font-size="10" font-family="sans-serif" text-anchor="end">{v:.2}</text>"#,
            m + at(v),
            m + size + 14.0,
            m - 4.0,
            m + size - at(v) + 3.0
        );
    }
    for &(x, y, c) in points {
        let _ = write!(
            s,
            r#"<circle cx="{:.1}" cy="{:.1}" r="4" fill="{}" fill-opacity="0.75"/>"#,
            m + at(x),
            m + size - at(y),
            chart::colour(c)
        );
    }
    for (i, l) in legend.iter().enumerate() {
        let y = m + 10.0 + 18.0 * i as f64;
        let _ = write!(
            s,
            r#"<circle cx="{}" cy="{y}" r="4" fill="{}"/><text x="{}" y="{}" font-size="11" font-family="sans-serif">{l}</text>"#,
            m + size + 20.0,
            chart::colour(i),
            m + size + 30.0,
            y + 4.0
        );
    }
    s.push_str("</svg>");
    s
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
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w} {h}" width="{w}" height="{h}"><rect width="100%" height="100%" fill="white"/><text x="{}" y="20" font-size="13" font-family="sans-serif" text-anchor="middle">{}: cross-validated log-likelihood per answer (95 % intervals; dashed: chance)</text>"#,
        w / 2.0,
        stimuli.experiment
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
        chart::panel(
            &mut s,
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
        let _ = write!(
            s,
            r##"<polyline points="{}" fill="none" stroke="#777" stroke-dasharray="4 3"/>"##,
            chance.join(" ")
        );
        for (mi, f) in report.families.iter().enumerate() {
            let colour = chart::colour(mi);
            // Models side by side at each stop, so their intervals do not hide each other.
            let dx = (mi as f64 - (report.families.len() as f64 - 1.0) / 2.0) * 4.0;
            let cells: Vec<_> = here.iter().filter(|c| c.family == *f).collect();
            let pts: Vec<String> = cells
                .iter()
                .map(|c| format!("{:.1},{:.1}", x(c.stop) + dx, y(c.mean)))
                .collect();
            let _ = write!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="2"/>"#,
                pts.join(" ")
            );
            for c in cells {
                let _ = write!(
                    s,
                    r#"<line x1="{0:.1}" y1="{1:.1}" x2="{0:.1}" y2="{2:.1}" stroke="{colour}"/>"#,
                    x(c.stop) + dx,
                    y(c.low),
                    y(c.high)
                );
            }
        }
    }
    let names: Vec<&str> = report.families.iter().map(|f| f.name()).collect();
    chart::legend(&mut s, &names, m, h);
    s.push_str("</svg>");
    s
}

/// Writes the tables and figures of `report` into `out`.
pub fn write_tables(out: &Path, stimuli: &Stimuli, report: &FitReport) -> Result<(), Error> {
    let value = |f: &Fit| stimuli.grid(f.family)[f.params.grid];
    let mut g = String::from(
        "condition,model,grid_name,grid,beta_name,beta,lapse,train_answers,train_log_likelihood,test_answers,test_log_likelihood,test_per_answer\n",
    );
    for r in &report.group {
        let f = &r.fit;
        let _ = writeln!(
            g,
            "{},{},{},{},{},{:.6},{:.6},{},{:.4},{},{:.4},{:.6}",
            r.condition,
            f.family.name(),
            f.family.grid_name(),
            value(f),
            f.family.beta_name(),
            f.params.beta,
            f.params.lapse,
            f.answers,
            f.log_likelihood,
            r.test_answers,
            r.test_log_likelihood,
            r.test_log_likelihood / r.test_answers.max(1) as f64
        );
    }
    write_file(&out.join("group.csv"), g.as_bytes())?;
    let mut c = String::from(
        "condition,stop,model,test_answers,log_likelihood_per_answer,low95,high95,chance\n",
    );
    for r in &report.cells {
        let _ = writeln!(
            c,
            "{},{},{},{},{:.6},{:.6},{:.6},{:.6}",
            r.condition,
            r.stop,
            r.family.name(),
            r.answers,
            r.mean,
            r.low,
            r.high,
            r.chance
        );
    }
    write_file(&out.join("crossval.csv"), c.as_bytes())?;
    let mut s = String::from(
        "subject,model,best_by_test,best_by_aic,grid_name,grid,beta_name,beta,lapse,answers,log_likelihood,aic,train_answers,test_answers,test_log_likelihood,test_per_answer\n",
    );
    for (chunk, by_test, by_aic) in report.subjects_best(stimuli) {
        for r in chunk {
            let f = &r.all;
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{:.6},{:.6},{},{:.4},{:.4},{},{},{:.4},{:.6}",
                r.subject,
                f.family.name(),
                u8::from(f.family == by_test),
                u8::from(f.family == by_aic),
                f.family.grid_name(),
                value(f),
                f.family.beta_name(),
                f.params.beta,
                f.params.lapse,
                f.answers,
                f.log_likelihood,
                r.aic(stimuli),
                r.train.answers,
                r.test_answers,
                r.test_log_likelihood,
                r.test_log_likelihood / r.test_answers.max(1) as f64
            );
        }
    }
    write_file(&out.join("subjects.csv"), s.as_bytes())?;
    let mut t = String::from("condition,target,model,answers,log_likelihood_per_answer\n");
    for r in &report.targets {
        let _ = writeln!(
            t,
            "{},{},{},{},{:.6}",
            r.condition,
            r.target,
            r.family.name(),
            r.answers,
            r.mean
        );
    }
    write_file(&out.join("targets.csv"), t.as_bytes())?;
    if let Some(rec) = &report.recovery {
        let mut r = String::from("subject,true_model,best_by_test,best_by_aic\n");
        for (s, t, cv, aic) in &rec.subjects {
            let _ = writeln!(r, "{s},{},{},{}", t.name(), cv.name(), aic.name());
        }
        write_file(&out.join("recovery.csv"), r.as_bytes())?;
        let (cv, aic) = rec.rates();
        let rates = format!(
            "subjects,recovered_by_test,recovered_by_aic\n{},{cv:.4},{aic:.4}\n",
            rec.subjects.len()
        );
        write_file(&out.join("recovery-rates.csv"), rates.as_bytes())?;
        let mut p = String::from(
            "model,subjects,beta_name,beta_r,log_beta_r,log_scale_r,grid_name,grid_exact\n",
        );
        for r in &rec.parameters {
            let _ = writeln!(
                p,
                "{},{},{},{:.4},{:.4},{:.4},{},{:.4}",
                r.family.name(),
                r.subjects,
                r.family.beta_name(),
                r.beta_r,
                r.log_beta_r,
                r.log_scale_r,
                r.family.grid_name(),
                r.grid_exact
            );
        }
        write_file(&out.join("parameters.csv"), p.as_bytes())?;
    }
    write_figures(out, stimuli, report)
}

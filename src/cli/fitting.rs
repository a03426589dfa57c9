//! `bodygen observers`, `bodygen fit` and `bodygen report`: synthetic
//! observers of a results folder, the models fitted to answers, and the page
//! that gathers a fit.

use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::fit::analysis::{FitOptions, analyse};
use crate::fit::observers::{Mix, read_truth, simulate, write_truth};
use crate::fit::responses;
use crate::fit::stimuli::Stimuli;
use crate::report::fit::write_tables;

/// `bodygen observers`.
pub fn observers(
    results: &Path,
    subjects: usize,
    mix: &str,
    seed: u64,
    out: &Path,
    truth: Option<&Path>,
) -> Result<(), Error> {
    if subjects == 0 {
        return Err(Error::Usage("--subjects must be at least 1".into()));
    }
    let mix = Mix::parse(mix)?;
    let stimuli = Stimuli::load(results)?;
    let (people, answers) = simulate(&stimuli, subjects, &mix, seed)?;
    responses::write(out, &answers)?;
    let truth_path = truth.map_or_else(|| default_truth(out), Path::to_path_buf);
    write_truth(&truth_path, &stimuli, &people)?;
    let counts: Vec<String> = mix
        .apportion(subjects)
        .iter()
        .map(|(f, n)| format!("{n} {}", f.name()))
        .collect();
    eprintln!(
        "{} answers of {subjects} subjects ({}) to {} stimuli: {}; their models and parameters: {}",
        answers.len(),
        counts.join(", "),
        stimuli.stimuli.len(),
        out.display(),
        truth_path.display()
    );
    Ok(())
}

/// Where `observers` writes the truth by default: beside the answers, `<stem>.truth.csv`.
pub fn default_truth(responses: &Path) -> PathBuf {
    responses.with_extension("truth.csv")
}

/// `bodygen fit`.
pub fn fit(
    results: &Path,
    responses_path: &Path,
    truth: Option<&Path>,
    out: &Path,
    options: &FitOptions,
) -> Result<(), Error> {
    let t0 = std::time::Instant::now();
    let stimuli = Stimuli::load(results)?;
    let answers = responses::read(responses_path, &stimuli)?;
    let truth = truth.map(|t| read_truth(t, &stimuli)).transpose()?;
    let report = analyse(&stimuli, &answers, truth.as_deref(), options)?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    write_tables(out, &stimuli, &report)?;
    eprintln!(
        "fitted {} model(s) to {} answers of {} subjects in {:.1} s; tables and figures in {}",
        report.families.len(),
        answers.observations.len(),
        answers.subjects.len(),
        t0.elapsed().as_secs_f64(),
        out.display()
    );
    for g in &report.group {
        eprintln!(
            "  {:<9} {:<8} test log-likelihood per answer {:.3}",
            g.condition,
            g.fit.family.name(),
            g.test_log_likelihood / g.test_answers.max(1) as f64
        );
    }
    if let Some(rec) = &report.recovery {
        let (cv, aic) = rec.rates();
        eprintln!(
            "  model recovery: {:.0} % by test log-likelihood, {:.0} % by AIC ({} subjects)",
            cv * 100.0,
            aic * 100.0,
            rec.subjects.len()
        );
        for r in &rec.parameters {
            eprintln!(
                "  {:<8} {} subjects: r({b} fitted, true) = {:.3}, r(ln {b}) = {:.3}, r(ln {b}·(α+1)) = {:.3}; {} exact {:.0} %",
                r.family.name(),
                r.subjects,
                r.beta_r,
                r.log_beta_r,
                r.log_scale_r,
                r.family.grid_name(),
                r.grid_exact * 100.0,
                b = r.family.beta_name(),
            );
        }
    }
    Ok(())
}

/// `bodygen report`.
pub fn report(fit: &Path, out: &Path) -> Result<(), Error> {
    let index = crate::report::html::write_report(fit, out)?;
    eprintln!("report: {}", index.display());
    Ok(())
}

//! `bodygen observers`, `bodygen fit` and `bodygen report`: synthetic
//! observers of a results folder, the models fitted to answers, and the page
//! that gathers a fit.

use std::path::{Path, PathBuf};

use clap::Args;

use crate::error::Error;
use crate::experiment::Experiment;
use crate::experiment::run::read_settings;
use crate::fit::analysis::{FitOptions, analyse_files};
use crate::fit::observers::{Mix, simulate, write_truth};
use crate::fit::responses;
use crate::fit::stimuli::Stimuli;
use crate::report::fit::write_fit;

/// `bodygen observers`'s flags.
#[derive(Args, Debug)]
pub struct ObserversArgs {
    /// Experiment name or file (checked against the results' experiment).
    #[arg(long)]
    experiment: String,
    /// Results folder of `bodygen run`; several, of runs of one experiment
    /// made apart (one condition each, say), are read as one.
    #[arg(long, num_args = 1.., required = true)]
    results: Vec<PathBuf>,
    /// How many subjects.
    #[arg(long, default_value_t = 30)]
    subjects: usize,
    /// Shares of subjects per model.
    #[arg(long, default_value = "bodygen:0.4,paramh:0.3,linh:0.2,distance:0.1")]
    mix: String,
    /// Seed of the subjects' parameters and answers.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Answers CSV to write.
    #[arg(long)]
    out: PathBuf,
    /// Where to write each subject's model and parameters [default: beside
    /// --out, its extension replaced by .truth.csv].
    #[arg(long)]
    truth: Option<PathBuf>,
}

impl ObserversArgs {
    /// Simulates `--subjects` observers of `--results` and writes their
    /// answers to `--out`, their models and parameters to `--truth`.
    pub fn run(self) -> Result<(), Error> {
        let experiment = Experiment::load(&self.experiment)?;
        // The first folder's name stands for all: `Stimuli::load_all`
        // refuses folders of another experiment than the first's.
        let first = &self.results[0];
        let settings = read_settings(first)?;
        if settings.experiment.name != experiment.name {
            return Err(Error::Usage(format!(
                "{} holds results of experiment {}, not {}",
                first.display(),
                settings.experiment.name,
                experiment.name
            )));
        }
        let (subjects, out) = (self.subjects, self.out.as_path());
        let truth_path = self.truth.clone().unwrap_or_else(|| default_truth(out));
        let inputs = || self.results.iter().map(PathBuf::as_path);
        crate::io::refuse_inside("--out", out, inputs())?;
        crate::io::refuse_inside("--truth", &truth_path, inputs())?;
        if truth_path == out {
            return Err(Error::Usage(format!(
                "--truth and --out are both {}: the answers and the subjects' models need a file each",
                out.display()
            )));
        }
        if subjects == 0 {
            return Err(Error::Usage("--subjects must be at least 1".into()));
        }
        let mix = Mix::parse(&self.mix)?;
        let stimuli = Stimuli::load_all(&self.results)?;
        let (people, answers) = simulate(&stimuli, subjects, &mix, self.seed)?;
        responses::write(out, &answers)?;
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
}

/// Where `observers` writes the truth by default: beside the answers, `<stem>.truth.csv`.
fn default_truth(responses: &Path) -> PathBuf {
    responses.with_extension("truth.csv")
}

/// `bodygen fit`'s flags.
#[derive(Args, Debug)]
pub struct FitArgs {
    /// Results folder of `bodygen run`; several, of runs of one experiment
    /// made apart (one condition each, say), are read as one.
    #[arg(long, num_args = 1.., required = true)]
    results: Vec<PathBuf>,
    /// Answers CSV (subject,experiment,condition,actor,target,stop,response).
    #[arg(long)]
    responses: PathBuf,
    /// The subjects' true models (from `bodygen observers`): measure recovery.
    #[arg(long)]
    truth: Option<PathBuf>,
    /// Folder for the tables and figures.
    #[arg(long)]
    out: PathBuf,
    /// Bootstrap resamples per 95 % interval.
    #[arg(long, default_value_t = 1000)]
    bootstrap: usize,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

impl From<&FitArgs> for FitOptions {
    fn from(args: &FitArgs) -> FitOptions {
        FitOptions {
            bootstrap: args.bootstrap,
            seed: args.seed,
        }
    }
}

impl FitArgs {
    /// Fits every model to `--responses` and writes the tables and figures
    /// to `--out`, the main figures on stderr.
    pub fn run(self) -> Result<(), Error> {
        let out = self.out.as_path();
        crate::io::refuse_inside("--out", out, self.results.iter().map(PathBuf::as_path))?;
        let t0 = std::time::Instant::now();
        let (stimuli, answers, report) = analyse_files(
            &self.results,
            &self.responses,
            self.truth.as_deref(),
            &FitOptions::from(&self),
        )?;
        write_fit(out, &stimuli, &answers, &report)?;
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
}

/// `bodygen report`'s flags.
#[derive(Args, Debug)]
pub struct ReportArgs {
    /// Fit folder of `bodygen fit`.
    #[arg(long)]
    fit: PathBuf,
    /// Folder for index.html.
    #[arg(long)]
    out: PathBuf,
}

impl ReportArgs {
    /// Writes `--out`/index.html from the fit folder.
    pub fn run(self) -> Result<(), Error> {
        let index = crate::report::html::write_report(&self.fit, &self.out)?;
        eprintln!("report: {}", index.display());
        Ok(())
    }
}

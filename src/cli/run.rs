//! `bodygen run`, `bodygen merge`, `bodygen pool` and `bodygen join`: an
//! experiment over a folder of recordings (whole, or one shard of it), the
//! shards' results merged, the BodyGen evidence of runs with distinct seeds
//! pooled, and that of runs with distinct window lengths joined, each
//! followed by the run's tables and figures.

use std::path::PathBuf;

use clap::Args;

use crate::error::Error;
use crate::experiment::Experiment;
use crate::experiment::join::join;
use crate::experiment::pool::pool;
use crate::experiment::run::{RunOptions, RunSettings, Shard, merge, run};
use crate::report::results::{Tables, write_tables};
use crate::report::trend::describe;

/// `bodygen run`'s flags.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Experiment: exp1, exp2, exp3 (built in) or a TOML file.
    #[arg(long)]
    experiment: String,
    /// Folder of recordings (`<environment>-<actor>-t<NN>.csv` or Panoptic folders).
    #[arg(long)]
    recordings: PathBuf,
    /// Results folder.
    #[arg(long)]
    out: PathBuf,
    /// Continue a run: skip the trials already finished in --out.
    #[arg(long)]
    resume: bool,
    /// Run part i of n of the trials (e.g. 2/8); `bodygen merge` joins the parts.
    #[arg(long, default_value = "1/1")]
    shard: String,
    /// Models, comma-separated: bodygen, distance, linh, paramh.
    #[arg(long, value_delimiter = ',', default_values = crate::experiment::run::MODELS)]
    models: Vec<String>,
    /// GPU adapter (substring of its name).
    #[arg(long)]
    adapter: Option<String>,
}

impl TryFrom<&RunArgs> for RunOptions {
    type Error = Error;

    /// The run's options from the flags (a progress bar when stderr is a
    /// terminal); fails on a `--shard` that is not `i/n`.
    fn try_from(args: &RunArgs) -> Result<RunOptions, Error> {
        Ok(RunOptions {
            recordings: args.recordings.clone(),
            out: args.out.clone(),
            resume: args.resume,
            shard: Shard::parse(&args.shard)?,
            adapter: args.adapter.clone(),
            models: args.models.iter().map(|m| m.trim().to_string()).collect(),
            progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
        })
    }
}

impl RunArgs {
    /// Runs the trials not yet done, then writes the tables and figures of
    /// all finished ones.
    pub fn run(self) -> Result<(), Error> {
        let exp = Experiment::load(&self.experiment)?;
        let options = RunOptions::try_from(&self)?;
        let report = run(&exp, &options)?;
        let settings = RunSettings::new(&exp, &options.models);
        let tables = write_tables(&self.out, &settings)?;
        eprintln!(
            "{}: {} trial(s) computed, {} already done{} in {:.1} s; tables and figures in {}",
            exp.name,
            report.computed,
            report.skipped,
            if report.dropped.is_empty() {
                String::new()
            } else {
                format!(
                    ", {} left out (target not shown: {})",
                    report.dropped.len(),
                    report.dropped.join(", ")
                )
            },
            report.seconds,
            self.out.display()
        );
        say(&exp, &tables);
        Ok(())
    }
}

/// `bodygen merge`'s flags.
#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The joined results folder.
    #[arg(long)]
    out: PathBuf,
    /// The shards' results folders.
    #[arg(required = true)]
    shards: Vec<PathBuf>,
}

impl MergeArgs {
    /// Joins the shards into `--out` and writes the tables and figures.
    pub fn run(self) -> Result<(), Error> {
        let (n, settings) = merge(&self.out, &self.shards)?;
        let tables = write_tables(&self.out, &settings)?;
        eprintln!(
            "merged {n} trial(s) from {} shard(s) into {}",
            self.shards.len(),
            self.out.display()
        );
        say(&settings.experiment, &tables);
        Ok(())
    }
}

/// `bodygen pool`'s flags.
#[derive(Args, Debug)]
pub struct PoolArgs {
    /// The pooled results folder.
    #[arg(long)]
    out: PathBuf,
    /// The runs' results folders (whole runs of one experiment and settings,
    /// each with its own `bodygen_seed`).
    #[arg(required = true)]
    runs: Vec<PathBuf>,
}

impl PoolArgs {
    /// Pools the runs into `--out` and writes the tables and figures.
    pub fn run(self) -> Result<(), Error> {
        let (n, settings) = pool(&self.out, &self.runs)?;
        let tables = write_tables(&self.out, &settings)?;
        let seeds: Vec<String> = settings
            .pooled
            .iter()
            .map(|d| format!("{} ({} runs)", d.seed, d.runs))
            .collect();
        eprintln!(
            "pooled {n} from BodyGen seeds {} into {}: {} runs a window and goal",
            seeds.join(", "),
            self.out.display(),
            settings.experiment.models.bodygen_runs
        );
        say(&settings.experiment, &tables);
        Ok(())
    }
}

/// `bodygen join`'s flags.
#[derive(Args, Debug)]
pub struct JoinArgs {
    /// The joined results folder.
    #[arg(long)]
    out: PathBuf,
    /// The runs' results folders (whole runs of one experiment, seed and
    /// settings, each with its own `bodygen_q`).
    #[arg(required = true)]
    runs: Vec<PathBuf>,
}

impl JoinArgs {
    /// Joins the runs into `--out` and writes the tables and figures.
    pub fn run(self) -> Result<(), Error> {
        let (n, settings) = join(&self.out, &self.runs)?;
        let tables = write_tables(&self.out, &settings)?;
        let q: Vec<String> = settings
            .experiment
            .models
            .bodygen_q
            .iter()
            .map(usize::to_string)
            .collect();
        eprintln!(
            "joined {n} from {} run(s) into {}: BodyGen's windows of q {}",
            self.runs.len(),
            self.out.display(),
            q.join(", ")
        );
        say(&settings.experiment, &tables);
        Ok(())
    }
}

/// What the tables say: the steps between stops, then the models at their
/// cross-validated temperatures ([`crate::report::calibration`]).
fn say(experiment: &Experiment, tables: &Tables) {
    eprintln!("{}", describe(experiment, &tables.steps));
    if let Some(c) = &tables.calibration {
        eprint!("{}", crate::report::calibration::describe(c));
    }
}

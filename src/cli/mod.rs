//! The `bodygen` command line: one subcommand per job, each in its own file
//! as a struct of its flags whose `run` turns them into library calls and
//! reports.

mod adapters;
mod agreement;
mod bench;
mod demo;
mod fit;
mod infer;
mod plan;
mod run;
mod scene;
mod simulate;
mod stream;
mod synth;
mod table;
mod train_value;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::Error;

/// Infers which object a person reaches for by simulating their body planning a reach to every target.
#[derive(Parser, Debug)]
#[command(name = "bodygen", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Runs the built-in scenes end to end and writes a small report.
    Demo(demo::DemoArgs),
    /// Draws a scene's top and side views (SVG) to check its layout.
    Scene(scene::SceneArgs),
    /// Steps an MJCF model with given controls on the CPU reference and writes the trajectory.
    Simulate(simulate::SimulateArgs),
    /// Makes synthetic recordings of human-like reaches (Panoptic folders and compact CSVs).
    Synth(synth::SynthArgs),
    /// Target posteriors at stopping points from a recording.
    Infer(infer::InferArgs),
    /// Continuously updated inference: reads frames as JSON lines on stdin
    /// (`{"time": s, "joints": {"r_wrist": [x, y, z, confidence], …}}`, metres)
    /// and after each writes one JSON line with every model's posterior.
    Stream(stream::StreamArgs),
    /// Plans reaches to the targets with MPPI on the device.
    Plan(plan::PlanArgs),
    /// Trains the planner's value ensemble for an actor in a scene (fitted
    /// value iteration with MPPI-improved targets, Adam).
    TrainValue(train_value::TrainValueArgs),
    /// Runs an experiment over a folder of recordings: BodyGen's evidence
    /// and every model's posteriors per trial and stop, then tables and figures.
    Run(run::RunArgs),
    /// Joins the results folders of the shards of one run into one.
    Merge(run::MergeArgs),
    /// Pools BodyGen's evidence of whole runs that differ only in its seed
    /// (and runs) into one results folder, as one run of all their planner runs.
    Pool(run::PoolArgs),
    /// Joins BodyGen's evidence of whole runs that differ only in its window
    /// lengths (`bodygen_q`) into one results folder, as one run of them all.
    Join(run::JoinArgs),
    /// How two runs that differ only in BodyGen's seed agree: per condition ×
    /// stop × model, the same most probable target, r of the log-posteriors,
    /// the mean total-variation distance.
    Agreement(agreement::AgreementArgs),
    /// Simulates observers of a results folder: each follows one model with its
    /// own parameters and lapse rate and answers every stimulus once, at a random stop.
    Observers(fit::ObserversArgs),
    /// Fits every model to observers' answers: cross-validated (odd target ids
    /// train, even test) per condition × stop, per subject and per target.
    Fit(fit::FitArgs),
    /// Gathers a fit's tables and figures into one HTML page.
    Report(fit::ReportArgs),
    /// Lists the GPU adapters wgpu finds, best first (the first is the one used).
    Adapters(adapters::AdaptersArgs),
    /// Measures physics steps per second of noisy rollouts.
    Bench(bench::BenchArgs),
}

impl Command {
    fn run(self) -> Result<(), Error> {
        match self {
            Command::Demo(args) => args.run(),
            Command::Scene(args) => args.run(),
            Command::Simulate(args) => args.run(),
            Command::Synth(args) => args.run(),
            Command::Infer(args) => args.run(),
            Command::Stream(args) => args.run(),
            Command::Plan(args) => args.run(),
            Command::TrainValue(args) => args.run(),
            Command::Run(args) => args.run(),
            Command::Merge(args) => args.run(),
            Command::Pool(args) => args.run(),
            Command::Join(args) => args.run(),
            Command::Agreement(args) => args.run(),
            Command::Observers(args) => args.run(),
            Command::Fit(args) => args.run(),
            Command::Report(args) => args.run(),
            Command::Adapters(args) => args.run(),
            Command::Bench(args) => args.run(),
        }
    }
}

/// Runs the command line `args` (without the program's name) in this
/// process, as `bodygen <args>` would: what the Python package's `cli` calls.
/// `--help` and `--version` print and succeed; a bad flag is a usage error.
pub fn run_args<I, T>(args: I) -> Result<(), Error>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let argv = std::iter::once(std::ffi::OsString::from("bodygen"))
        .chain(args.into_iter().map(Into::into));
    match Cli::try_parse_from(argv) {
        Ok(cli) => cli.command.run(),
        Err(e) if !e.use_stderr() => {
            print!("{e}");
            Ok(())
        }
        Err(e) => Err(Error::Usage(e.to_string().trim_end().to_string())),
    }
}

/// Parses the command line, runs it, and turns errors into a message and exit code 1.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command.run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

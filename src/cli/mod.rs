//! The `bodygen` command line: one subcommand per job.

mod demo;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use crate::dynamics::{Data, step};
use crate::error::Error;
use crate::scene::Scene;
use crate::trajectory::{TrajectoryWriter, read_controls};
use crate::{bench, mjcf, report};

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
    Demo {
        /// Folder for the report.
        #[arg(long, default_value = "demo-out")]
        out: PathBuf,
    },
    /// Draws a scene's top and side views (SVG) to check its layout.
    Scene {
        /// Environment: standing, sitting, obstacle, or an MJCF path.
        #[arg(long, default_value = "standing")]
        scene: String,
        /// Actor: male, female, or an MJCF path.
        #[arg(long, default_value = "male")]
        actor: String,
        /// Where to write the SVG.
        #[arg(long)]
        out: PathBuf,
    },
    /// Steps an MJCF model with given controls on the CPU reference and writes the trajectory.
    Simulate {
        /// The MJCF model.
        #[arg(long)]
        model: PathBuf,
        /// Controls CSV: a header of actuator names, row k = controls during step k.
        #[arg(long)]
        ctrl: PathBuf,
        /// Trajectory CSV to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Measures physics steps per second of noisy rollouts.
    Bench {
        /// Which simulator.
        #[arg(long, value_enum, default_value_t = Backend::Cpu)]
        backend: Backend,
        /// Environment (name or MJCF path).
        #[arg(long, default_value = "standing")]
        scene: String,
        /// Actor (name or MJCF path).
        #[arg(long, default_value = "male")]
        actor: String,
        /// Bench a bare MJCF model instead of a scene.
        #[arg(long, conflicts_with_all = ["scene", "actor"])]
        model: Option<PathBuf>,
        /// Number of rollouts.
        #[arg(long, default_value_t = 256)]
        rollouts: usize,
        /// Steps per rollout.
        #[arg(long, default_value_t = 100)]
        horizon: usize,
        /// Turn contacts off.
        #[arg(long)]
        no_contacts: bool,
        /// CPU threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Seed of the random controls.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Print one JSON line instead of a sentence.
        #[arg(long)]
        json: bool,
    },
}

/// Simulators `bench` can measure.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum Backend {
    /// The f64 CPU reference, one rollout per thread.
    Cpu,
}

/// Parses the command line, runs it, and turns errors into a message and exit code 1.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Demo { out } => demo::run(&out),
        Command::Scene { scene, actor, out } => {
            let scene = Scene::load(&scene, &actor)?;
            let data = Data::new(&scene.model);
            write_file(
                &out,
                report::scene_view::scene_svg(&scene, &data).as_bytes(),
            )?;
            eprintln!(
                "wrote {} ({} in {})",
                out.display(),
                scene.actor,
                scene.environment
            );
            Ok(())
        }
        Command::Simulate { model, ctrl, out } => simulate(&model, &ctrl, &out),
        Command::Bench {
            backend: Backend::Cpu,
            scene,
            actor,
            model,
            rollouts,
            horizon,
            no_contacts,
            threads,
            seed,
            json,
        } => {
            let mut m = match model {
                Some(path) => mjcf::load(&path)?,
                None => Scene::load(&scene, &actor)?.model,
            };
            if no_contacts {
                m.options.contact = false;
            }
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let t = bench::cpu_throughput(&m, rollouts, horizon, threads, seed)?;
            if json {
                let line = serde_json::json!({
                    "adapter": "cpu-reference-f64",
                    "backend": "cpu",
                    "model": m.name,
                    "rollouts": t.rollouts,
                    "horizon": t.horizon,
                    "threads": t.threads,
                    "contacts": t.contacts,
                    "seconds": t.seconds,
                    "steps_per_second": t.steps_per_second,
                });
                println!("{line}");
            } else {
                println!(
                    "cpu reference, {}: {} rollouts × {} steps on {} thread(s), contacts {}: {:.0} steps/s ({:.3} s)",
                    m.name,
                    t.rollouts,
                    t.horizon,
                    t.threads,
                    if t.contacts { "on" } else { "off" },
                    t.steps_per_second,
                    t.seconds
                );
            }
            Ok(())
        }
    }
}

/// Writes a file atomically (a temporary beside it, then a rename).
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

fn simulate(model_path: &Path, ctrl: &Path, out: &Path) -> Result<(), Error> {
    let model = mjcf::load(model_path)?;
    for w in &model.warnings {
        eprintln!("warning: {}: {w}", model_path.display());
    }
    let controls = read_controls(ctrl, &model)?;
    if !controls.missing.is_empty() {
        eprintln!(
            "note: {} has no column for {}; held at zero",
            ctrl.display(),
            controls.missing.join(", ")
        );
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let file = std::fs::File::create(out).map_err(|e| Error::io(out, e))?;
    let csv_err = |e: csv::Error| Error::io(out, std::io::Error::other(e));
    let mut writer =
        TrajectoryWriter::new(std::io::BufWriter::new(file), &model).map_err(csv_err)?;
    let mut d = Data::new(&model);
    writer.row(&d).map_err(csv_err)?;
    for row in &controls.rows {
        d.ctrl.copy_from_slice(row);
        if let Err(e) = step(&model, &mut d) {
            writer.flush().map_err(|e| Error::io(out, e))?;
            return Err(Error::Model(format!(
                "{e}; the {} rows before it are in {}",
                d.steps + 1,
                out.display()
            )));
        }
        writer.row(&d).map_err(csv_err)?;
    }
    writer.flush().map_err(|e| Error::io(out, e))?;
    eprintln!(
        "wrote {} ({} steps of {} s)",
        out.display(),
        controls.rows.len(),
        model.options.timestep
    );
    Ok(())
}

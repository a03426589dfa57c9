//! The `bodygen` command line: one subcommand per job.

mod demo;
mod fitting;
mod observe;
mod planning;
mod streaming;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use crate::dynamics::{Data, step};
use crate::error::Error;
use crate::io::write_file;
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
    /// Makes synthetic recordings of human-like reaches (Panoptic folders and compact CSVs).
    Synth {
        /// Environment (name or MJCF path).
        #[arg(long, default_value = "standing")]
        scene: String,
        /// Actor (name or MJCF path).
        #[arg(long, default_value = "male")]
        actor: String,
        /// Target id, 1–18.
        #[arg(long)]
        target: Option<usize>,
        /// Which hand reaches.
        #[arg(long, value_enum, default_value_t = HandArg::Auto)]
        hand: HandArg,
        /// Seed of the trial's variability and keypoint noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Keypoint noise per axis, m.
        #[arg(long, default_value_t = 0.01)]
        noise: f64,
        /// Make a whole stimulus set instead (exp1: 3 environments × 2 actors × 18 targets).
        #[arg(long, conflicts_with_all = ["target", "scene", "actor", "hand"])]
        experiment: Option<String>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Draw the wrist path over the scene (single reach).
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// Target posteriors at stopping points from a recording.
    Infer {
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
    },
    /// Continuously updated inference: reads frames as JSON lines on stdin
    /// (`{"time": s, "joints": {"r_wrist": [x, y, z, confidence], …}}`, metres)
    /// and after each writes one JSON line with every model's posterior.
    Stream {
        /// Environment (name or MJCF path).
        #[arg(long, default_value = "standing")]
        scene: String,
        /// Actor (name or MJCF path).
        #[arg(long, default_value = "male")]
        actor: String,
        /// Models, comma-separated: bodygen (plans on the GPU), distance, linh, paramh.
        #[arg(long, value_delimiter = ',', default_value = "distance,linh,paramh")]
        models: Vec<String>,
        /// Read the frames of this recording (Panoptic folder or compact CSV) instead of stdin.
        #[arg(long)]
        replay: Option<PathBuf>,
        /// With --replay: send each frame at its recorded time (as a camera would), not at once.
        #[arg(long, requires = "replay")]
        realtime: bool,
        /// Follow a Panoptic folder: take its body3DScene_*.json files as they appear.
        #[arg(long, conflicts_with = "replay")]
        follow: Option<PathBuf>,
        /// With --follow: the Panoptic body id (default: the only one).
        #[arg(long, requires = "follow")]
        body: Option<i64>,
        /// With --follow: end after this many seconds without a new file.
        #[arg(long, default_value_t = 5.0)]
        idle: f64,
        /// Write a frame's line only once its BodyGen windows are planned (every line then equals `bodygen infer`).
        #[arg(long)]
        sync: bool,
        /// GPU adapter (substring of its name).
        #[arg(long)]
        adapter: Option<String>,
        /// Write the latency figures as JSON here.
        #[arg(long)]
        stats: Option<PathBuf>,
    },
    /// Plans reaches to the targets with MPPI on the device.
    Plan {
        /// Environment (name or MJCF path).
        #[arg(long, default_value = "standing")]
        scene: String,
        /// Actor (name or MJCF path).
        #[arg(long, default_value = "male")]
        actor: String,
        /// One target (1–18); all when left out.
        #[arg(long)]
        target: Option<usize>,
        /// Executed controls (each held for --control-skip physics steps).
        #[arg(long, default_value_t = 75)]
        executed: u32,
        /// Noisy rollouts per target and iteration.
        #[arg(long, default_value_t = 256)]
        samples: u32,
        /// Controls per rollout.
        #[arg(long, default_value_t = 15)]
        horizon: u32,
        /// MPPI iterations per executed control (two, with five runs, is the
        /// setting that brought all 108 neutral-start reaches within 5 cm).
        #[arg(long, default_value_t = 2)]
        iterations: u32,
        /// Physics steps per control.
        #[arg(long, default_value_t = 10)]
        control_skip: u32,
        /// Seed of the noise.
        #[arg(long, default_value_t = 1)]
        seed: u32,
        /// Control noise σ of the MPPI samples on the torso's and arms' motors (controls are −1…1).
        #[arg(long, default_value_t = crate::planner::PlanConfig::default().noise)]
        noise: f64,
        /// Control noise σ on the platform's motors (the walk).
        #[arg(long, default_value_t = crate::planner::PlanConfig::default().platform_noise)]
        platform_noise: f64,
        /// Cost weights p1 (wrist distance, per m), p2 (head height, per m),
        /// p3 (effort, per squared control), p4 (contact, per N), per physics step.
        #[arg(long, value_delimiter = ',', default_values_t = crate::planner::PlanConfig::default().weights)]
        weights: Vec<f32>,
        /// Runs per target, each with its own noise: the one whose executed
        /// reach cost least is kept (MPPI is local; which route it commits to
        /// moves with the noise).
        #[arg(long, default_value_t = 5)]
        restarts: u32,
        /// Start state: a trajectory CSV (as `simulate` writes; its last row),
        /// columns <joint> and optionally <joint>.v. Default: standing still
        /// in the scene's start pose.
        #[arg(long)]
        from: Option<PathBuf>,
        /// Value ensemble at the horizon's end: "builtin" (the shipped one
        /// for this actor and scene, if any), "none", or a safetensors file.
        #[arg(long, default_value = "builtin")]
        value: String,
        /// GPU adapter (substring of its name).
        #[arg(long)]
        adapter: Option<String>,
        /// Wrist paths CSV to write.
        #[arg(long)]
        out: PathBuf,
        /// Draw the planned paths over the scene.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// Trains the planner's value ensemble for an actor in a scene (fitted
    /// value iteration with MPPI-improved targets, Adam).
    TrainValue {
        /// Environment (name or MJCF path).
        #[arg(long, default_value = "standing")]
        scene: String,
        /// Actor (name or MJCF path).
        #[arg(long, default_value = "male")]
        actor: String,
        /// (state, goal) samples to fit.
        #[arg(long, default_value_t = 1200)]
        samples: usize,
        /// Further samples held out to measure the error.
        #[arg(long, default_value_t = 200)]
        heldout: usize,
        /// Fitted value iterations (the value covers rounds × horizon controls).
        #[arg(long, default_value_t = 3)]
        rounds: u32,
        /// Adam passes over the samples, per member and round.
        #[arg(long, default_value_t = 150)]
        epochs: usize,
        /// Seed of samples, weights and noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// GPU adapter (substring of its name).
        #[arg(long)]
        adapter: Option<String>,
        /// The safetensors file to write (scenes/values/<actor>-<scene>.safetensors to ship it).
        #[arg(long)]
        out: PathBuf,
    },
    /// Runs an experiment over a folder of recordings: BodyGen's evidence
    /// and every model's posteriors per trial and stop, then tables and figures.
    Run {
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
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "bodygen,distance,linh,paramh"
        )]
        models: Vec<String>,
        /// GPU adapter (substring of its name).
        #[arg(long)]
        adapter: Option<String>,
    },
    /// Joins the results folders of the shards of one run into one.
    Merge {
        /// The joined results folder.
        #[arg(long)]
        out: PathBuf,
        /// The shards' results folders.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
    },
    /// Simulates observers of a results folder: each follows one model with its
    /// own parameters and lapse rate and answers every stimulus once, at a random stop.
    Observers {
        /// Experiment name or file (checked against the results' experiment).
        #[arg(long)]
        experiment: String,
        /// Results folder of `bodygen run`.
        #[arg(long)]
        results: PathBuf,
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
        /// Where to write each subject's model and parameters [default: <out>.truth.csv].
        #[arg(long)]
        truth: Option<PathBuf>,
    },
    /// Fits every model to observers' answers: cross-validated (odd target ids
    /// train, even test) per condition × stop, per subject and per target.
    Fit {
        /// Results folder of `bodygen run`.
        #[arg(long)]
        results: PathBuf,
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
    },
    /// Gathers a fit's tables and figures into one HTML page.
    Report {
        /// Fit folder of `bodygen fit`.
        #[arg(long)]
        fit: PathBuf,
        /// Folder for index.html.
        #[arg(long)]
        out: PathBuf,
    },
    /// Lists the GPU adapters wgpu finds, best first (the first is the one used).
    Adapters,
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
        /// GPU adapter: a substring of its name (default: WGPU_ADAPTER_NAME, else the best).
        #[arg(long)]
        adapter: Option<String>,
        /// Measure over batch sizes (256 × 4ᵏ up to --max-rollouts) and horizons; print the table.
        #[arg(long)]
        sweep: bool,
        /// Largest batch of the sweep (default: 65536 on a software adapter, 1048576 otherwise).
        #[arg(long)]
        max_rollouts: Option<usize>,
        /// With --sweep: draw steps/s against batch size to this SVG.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
}

/// `--hand`.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum HandArg {
    /// The left hand.
    Left,
    /// The right hand.
    Right,
    /// The hand on the target's side.
    Auto,
}

/// Simulators `bench` can measure.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum Backend {
    /// The f64 CPU reference, one rollout per thread.
    Cpu,
    /// The WGSL rollout kernel on a wgpu adapter.
    Gpu,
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
        Command::Synth {
            scene,
            actor,
            target,
            hand,
            seed,
            noise,
            experiment,
            out,
            svg,
        } => {
            let hand = match hand {
                HandArg::Left => crate::synth::Hand::Left,
                HandArg::Right => crate::synth::Hand::Right,
                HandArg::Auto => crate::synth::Hand::Auto,
            };
            observe::synth(
                &scene,
                &actor,
                target,
                hand,
                seed,
                noise,
                experiment.as_deref(),
                &out,
                svg.as_deref(),
            )
        }
        Command::Infer {
            scene,
            actor,
            recording,
            body,
            models,
            stops,
            out,
            svg,
        } => observe::infer(
            &scene,
            &actor,
            &recording,
            body,
            &models,
            &stops,
            &out,
            svg.as_deref(),
        ),
        Command::Stream {
            scene,
            actor,
            models,
            replay,
            realtime,
            follow,
            body,
            idle,
            sync,
            adapter,
            stats,
        } => streaming::stream(
            &scene,
            &actor,
            &models,
            streaming::source(replay, realtime, follow, body, idle)?,
            sync,
            adapter,
            stats.as_deref(),
        ),
        Command::Plan {
            scene,
            actor,
            target,
            executed,
            samples,
            horizon,
            iterations,
            control_skip,
            seed,
            noise,
            platform_noise,
            weights,
            restarts,
            from,
            value,
            adapter,
            out,
            svg,
        } => {
            let weights: [f32; 4] = weights.try_into().map_err(|w: Vec<f32>| {
                Error::Usage(format!(
                    "--weights takes four numbers p1,p2,p3,p4, not {}",
                    w.len()
                ))
            })?;
            let config = crate::planner::PlanConfig {
                weights,
                noise,
                platform_noise,
                executed,
                samples,
                horizon,
                iterations,
                control_skip,
                seed,
                ..Default::default()
            };
            planning::plan(
                &planning::PlanRequest {
                    scene: &scene,
                    actor: &actor,
                    target,
                    from: from.as_deref(),
                    value: &value,
                    restarts,
                },
                &config,
                adapter,
                &out,
                svg.as_deref(),
            )
        }
        Command::TrainValue {
            scene,
            actor,
            samples,
            heldout,
            rounds,
            epochs,
            seed,
            adapter,
            out,
        } => {
            let config = crate::train::TrainConfig {
                samples,
                heldout,
                rounds,
                epochs,
                seed,
                ..Default::default()
            };
            planning::train_value(&scene, &actor, &config, adapter, &out)
        }
        Command::Run {
            experiment,
            recordings,
            out,
            resume,
            shard,
            models,
            adapter,
        } => {
            let exp = crate::experiment::Experiment::load(&experiment)?;
            let options = crate::experiment::run::RunOptions {
                recordings,
                out: out.clone(),
                resume,
                shard: crate::experiment::run::Shard::parse(&shard)?,
                adapter,
                models: models.iter().map(|m| m.trim().to_string()).collect(),
                progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
            };
            let report = crate::experiment::run::run(&exp, &options)?;
            let settings = crate::experiment::run::RunSettings::new(&exp, &options.models);
            let steps = report::results::write_tables(&out, &settings)?;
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
                out.display()
            );
            eprintln!("{}", report::trend::describe(&exp, &steps));
            Ok(())
        }
        Command::Merge { out, shards } => {
            let (n, settings) = crate::experiment::run::merge(&out, &shards)?;
            let steps = report::results::write_tables(&out, &settings)?;
            let trend = report::trend::describe(&settings.experiment, &steps);
            eprintln!(
                "merged {n} trial(s) from {} shard(s) into {}",
                shards.len(),
                out.display()
            );
            eprintln!("{trend}");
            Ok(())
        }
        Command::Observers {
            experiment,
            results,
            subjects,
            mix,
            seed,
            out,
            truth,
        } => {
            let experiment = crate::experiment::Experiment::load(&experiment)?;
            let settings = crate::experiment::run::read_settings(&results)?;
            if settings.experiment.name != experiment.name {
                return Err(Error::Usage(format!(
                    "{} holds results of experiment {}, not {}",
                    results.display(),
                    settings.experiment.name,
                    experiment.name
                )));
            }
            fitting::observers(&results, subjects, &mix, seed, &out, truth.as_deref())
        }
        Command::Fit {
            results,
            responses,
            truth,
            out,
            bootstrap,
            seed,
        } => fitting::fit(
            &results,
            &responses,
            truth.as_deref(),
            &out,
            &crate::fit::analysis::FitOptions { bootstrap, seed },
        ),
        Command::Report { fit, out } => fitting::report(&fit, &out),
        Command::Adapters => {
            let found =
                crate::gpu::context::adapters(&crate::gpu::context::AdapterRequest::default())?;
            if found.is_empty() {
                return Err(Error::Gpu(
                    "no adapters: install mesa-vulkan-drivers (lavapipe) or a GPU driver".into(),
                ));
            }
            for (i, a) in found.iter().enumerate() {
                println!(
                    "{}{}",
                    if i == 0 { "* " } else { "  " },
                    crate::gpu::context::describe(&a.get_info())
                );
            }
            Ok(())
        }
        Command::Bench {
            backend,
            scene,
            actor,
            model,
            rollouts,
            horizon,
            no_contacts,
            threads,
            seed,
            json,
            adapter,
            sweep,
            max_rollouts,
            svg,
        } => {
            let (mut m, goal) = match model {
                Some(path) => (mjcf::load(&path)?, glam::DVec3::new(0.0, 0.0, 1.0)),
                None => {
                    let s = Scene::load(&scene, &actor)?;
                    let goal = s.targets[0];
                    (s.model, goal)
                }
            };
            if no_contacts {
                m.options.contact = false;
            }
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let ctx = match backend {
                Backend::Gpu => {
                    let request = crate::gpu::context::AdapterRequest {
                        name: adapter,
                        backends: None,
                    };
                    let ctx = crate::gpu::context::GpuContext::new(&request)?;
                    eprintln!("adapter: {}", crate::gpu::context::describe(&ctx.info));
                    Some(ctx)
                }
                Backend::Cpu => None,
            };
            let measure = |n: usize, h: usize| match &ctx {
                Some(ctx) => bench::gpu_throughput(ctx, &m, goal, n, h, 3, seed as u32),
                None => bench::cpu_throughput(&m, n, h, threads, seed),
            };
            if sweep {
                let software = ctx
                    .as_ref()
                    .is_none_or(|c| c.info.device_type == wgpu::DeviceType::Cpu);
                let max = max_rollouts.unwrap_or(if software { 65_536 } else { 1 << 20 });
                let mut table = Vec::new();
                let mut n = 256;
                while n <= max {
                    table.push(measure(n, horizon)?);
                    n *= 4;
                }
                let by_batch = table.clone();
                for h in [10, 30, 100] {
                    if h != horizon {
                        table.push(measure(4096.min(max), h)?);
                    }
                }
                println!(
                    "{:>10} {:>8} {:>16} {:>10}",
                    "rollouts", "horizon", "steps/s", "seconds"
                );
                for t in &table {
                    println!(
                        "{:>10} {:>8} {:>16.0} {:>10.4}",
                        t.rollouts, t.horizon, t.steps_per_second, t.seconds
                    );
                }
                if let (Some(path), Some(first)) = (svg, by_batch.first()) {
                    let title = format!("{} — {}, horizon {horizon}", first.adapter, m.name);
                    write_file(
                        &path,
                        report::throughput::sweep_svg(&title, &by_batch).as_bytes(),
                    )?;
                    eprintln!("wrote {}", path.display());
                }
                return Ok(());
            }
            let t = measure(rollouts, horizon)?;
            if json {
                let line = serde_json::json!({
                    "adapter": t.adapter,
                    "backend": t.backend,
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
                    "{} ({}), {}: {} rollouts × {} steps, contacts {}: {:.0} steps/s ({:.3} s)",
                    t.backend,
                    t.adapter,
                    m.name,
                    t.rollouts,
                    t.horizon,
                    if t.contacts { "on" } else { "off" },
                    t.steps_per_second,
                    t.seconds
                );
            }
            Ok(())
        }
    }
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

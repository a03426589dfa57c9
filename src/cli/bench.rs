//! `bodygen bench`: physics steps per second of noisy rollouts on the CPU
//! reference or the GPU kernel, one measurement or a sweep over batch sizes
//! and horizons.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::bench::{cpu_throughput, given_controls_throughput, gpu_throughput};
use crate::error::Error;
use crate::gpu::flops::rollout_step;
use crate::gpu::peak::measure as measure_peak;
use crate::gpu::rollout::RolloutSetup;
use crate::io::write_file;
use crate::mjcf;
use crate::report::throughput::sweep_svg;
use crate::scene::Scene;

/// `bodygen bench`'s flags.
#[derive(Args, Debug)]
pub struct BenchArgs {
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
    /// With --backend gpu: every rollout runs its own given controls, uploaded
    /// with the batch, and its final state and wrist path are read back (what
    /// the Python package's `rollout` does), instead of noise about one nominal.
    #[arg(long)]
    given_controls: bool,
    /// With --backend gpu: also measure the adapter's arithmetic peak (an
    /// FMA-bound kernel) and report the rollouts' share of it.
    #[arg(long)]
    peak: bool,
    /// Print one JSON line instead of a sentence (with --sweep: one per measurement).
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
}

/// Simulators `bench` can measure.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum Backend {
    /// The f64 CPU reference, one rollout per thread.
    Cpu,
    /// The WGSL rollout kernel on a wgpu adapter.
    Gpu,
}

impl BenchArgs {
    /// Measures, and prints a sentence, a JSON line or (with `--sweep`) a table.
    pub fn run(self) -> Result<(), Error> {
        const MAX_ROLLOUTS: usize = 1 << 24;
        const MAX_STEPS: usize = 100_000;
        let rollouts = [self.rollouts, self.max_rollouts.unwrap_or(1)];
        if rollouts.iter().any(|n| !(1..=MAX_ROLLOUTS).contains(n))
            || !(1..=MAX_STEPS).contains(&self.horizon)
            || self.threads.is_some_and(|t| !(1..=1024).contains(&t))
        {
            return Err(Error::Usage(format!(
                "bench: --rollouts and --max-rollouts take 1 to {MAX_ROLLOUTS}, --horizon 1 to {MAX_STEPS} \
                 steps, --threads 1 to 1024 (given {}, {:?}, {}, {:?})",
                self.rollouts, self.max_rollouts, self.horizon, self.threads
            )));
        }
        let (mut m, goal) = match &self.model {
            Some(path) => (mjcf::load(path)?, glam::DVec3::new(0.0, 0.0, 1.0)),
            None => {
                let s = Scene::load(&self.scene, &self.actor)?;
                let goal = s.targets[0];
                (s.model, goal)
            }
        };
        if self.no_contacts {
            m.options.contact = false;
        }
        let threads = self
            .threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        let ctx = match self.backend {
            Backend::Gpu => Some(super::adapters::open(self.adapter)?),
            Backend::Cpu => None,
        };
        let (seed, horizon) = (self.seed, self.horizon);
        if self.given_controls && ctx.is_none() {
            return Err(Error::Usage(
                "bench: --given-controls measures the GPU kernel: give --backend gpu".into(),
            ));
        }
        if self.peak && ctx.is_none() {
            return Err(Error::Usage(
                "bench: --peak measures the GPU adapter: give --backend gpu".into(),
            ));
        }
        // The kernel's operations per step, counted from its code (GPU only).
        let roofline = match &ctx {
            Some(ctx) => {
                let setup = RolloutSetup::new(&m, &vec![0.3; m.nu()], crate::scene::TABLE_HEIGHT)?;
                let step = rollout_step(&setup)?;
                let peak = if self.peak {
                    let p = measure_peak(ctx, 65_536, 3)?;
                    eprintln!(
                        "peak: {:.1} GFLOP/s ({}: {} invocations × {} flops in {:.3} s)",
                        p.gflops, p.entry_point, p.invocations, p.flops_per_invocation, p.seconds
                    );
                    Some(p.gflops)
                } else {
                    None
                };
                Some(Roofline {
                    least: step.least.flops,
                    most: step.most.flops,
                    peak,
                })
            }
            None => None,
        };
        let given = self.given_controls;
        let measure = |n: usize, h: usize| match &ctx {
            Some(ctx) if given => given_controls_throughput(ctx, &m, goal, n, h, 3, seed),
            Some(ctx) => gpu_throughput(ctx, &m, goal, n, h, 3, seed as u32),
            None => cpu_throughput(&m, n, h, threads, seed),
        };
        if self.sweep {
            let software = ctx
                .as_ref()
                .is_none_or(|c| c.info.device_type == wgpu::DeviceType::Cpu);
            let max = self
                .max_rollouts
                .unwrap_or(if software { 65_536 } else { 1 << 20 });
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
            if self.json {
                for t in &table {
                    println!("{}", json_line(t, &m.name, roofline.as_ref()));
                }
            } else {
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
            }
            if let (Some(path), Some(first)) = (&self.svg, by_batch.first()) {
                let title = format!("{} — {}, horizon {horizon}", first.adapter, m.name);
                write_file(path, sweep_svg(&title, &by_batch).as_bytes())?;
                eprintln!("wrote {}", path.display());
            }
            return Ok(());
        }
        let t = measure(self.rollouts, horizon)?;
        if self.json {
            println!("{}", json_line(&t, &m.name, roofline.as_ref()));
        } else {
            println!(
                "{} ({}), {}: {} rollouts × {} steps, contacts {}: {:.0} steps/s ({:.3} s){}",
                t.backend,
                t.adapter,
                m.name,
                t.rollouts,
                t.horizon,
                if t.contacts { "on" } else { "off" },
                t.steps_per_second,
                t.seconds,
                roofline.map_or(String::new(), |r| r.describe(t.steps_per_second))
            );
        }
        Ok(())
    }
}

/// The rollout kernel's operations per physics step (counted from its code:
/// the least and the most a rollout does, which differ by the contacts'
/// early outs and the motors' noise and limits) and the adapter's peak.
#[derive(Clone, Copy, Debug)]
struct Roofline {
    least: u64,
    most: u64,
    peak: Option<f64>,
}

impl Roofline {
    /// GFLOP/s at `steps_per_second`, from the least and the most per step.
    fn gflops(&self, steps_per_second: f64) -> (f64, f64) {
        let g = |f: u64| f as f64 * steps_per_second / 1e9;
        (g(self.least), g(self.most))
    }

    fn describe(&self, steps_per_second: f64) -> String {
        let (lo, hi) = self.gflops(steps_per_second);
        let share = self.peak.map_or(String::new(), |p| {
            format!(
                ", {:.1}–{:.1} % of the {p:.1} GFLOP/s peak",
                100.0 * lo / p,
                100.0 * hi / p
            )
        });
        format!(
            "; {}–{} flops per step: {lo:.2}–{hi:.2} GFLOP/s{share}",
            self.least, self.most
        )
    }
}

/// One measurement as the JSON line `--json` prints.
fn json_line(
    t: &crate::bench::Throughput,
    model: &str,
    roofline: Option<&Roofline>,
) -> serde_json::Value {
    let mut line = serde_json::json!({
        "adapter": t.adapter,
        "backend": t.backend,
        "model": model,
        "rollouts": t.rollouts,
        "horizon": t.horizon,
        "threads": t.threads,
        "contacts": t.contacts,
        "seconds": t.seconds,
        "steps_per_second": t.steps_per_second,
    });
    if let (Some(r), Some(map)) = (roofline, line.as_object_mut()) {
        let (lo, hi) = r.gflops(t.steps_per_second);
        map.insert("flops_per_step_least".into(), r.least.into());
        map.insert("flops_per_step_most".into(), r.most.into());
        map.insert("gflops_least".into(), lo.into());
        map.insert("gflops_most".into(), hi.into());
        if let Some(p) = r.peak {
            map.insert("peak_gflops".into(), p.into());
            map.insert("fraction_of_peak_least".into(), (lo / p).into());
            map.insert("fraction_of_peak_most".into(), (hi / p).into());
        }
    }
    line
}

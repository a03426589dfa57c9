//! Throughput measurement of noisy rollouts (used by `bodygen bench` and the
//! criterion benches): many independent rollouts from one start state, each
//! driven by its own reproducible random controls.

use std::time::Instant;

use rayon::prelude::*;

use crate::dynamics::{Data, step};
use crate::error::Error;
use crate::model::Model;

/// What a throughput run measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Throughput {
    /// The adapter (or `cpu-reference-f64`).
    pub adapter: String,
    /// `cpu` or `gpu`.
    pub backend: String,
    /// Rollouts run.
    pub rollouts: usize,
    /// Steps per rollout.
    pub horizon: usize,
    /// Worker threads.
    pub threads: usize,
    /// Whether contacts were on.
    pub contacts: bool,
    /// Wall-clock seconds for all rollouts.
    pub seconds: f64,
    /// Physics steps per second (rollouts × horizon / seconds).
    pub steps_per_second: f64,
}

/// A uniform number in [-1, 1) from a 64-bit key (SplitMix64 finaliser).
fn uniform(key: u64) -> f64 {
    let mut z = key.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Runs one rollout of `horizon` steps from `start` with controls drawn
/// uniformly from each motor's ctrlrange (or [-1, 1]) by `(seed, rollout, step)`.
pub fn rollout(
    model: &Model,
    start: &Data,
    horizon: usize,
    seed: u64,
    index: u64,
) -> Result<Data, Error> {
    let mut d = start.clone();
    for t in 0..horizon as u64 {
        for (a, u) in d.ctrl.iter_mut().enumerate() {
            *u = random_control(model, seed, index, t, a);
        }
        step(model, &mut d)?;
    }
    Ok(d)
}

/// Rollout `index`'s control of actuator `a` at step `t`: uniform in the
/// motor's ctrlrange (or [-1, 1]), keyed by `(seed, index, t, a)`.
fn random_control(model: &Model, seed: u64, index: u64, t: u64, a: usize) -> f64 {
    let (lo, hi) = model.actuators[a].ctrlrange.unwrap_or((-1.0, 1.0));
    let key = seed ^ (index << 40) ^ (t << 8) ^ a as u64;
    lo + (uniform(key) + 1.0) / 2.0 * (hi - lo)
}

/// Runs `rollouts` rollouts on `threads` threads and times them.
pub fn cpu_throughput(
    model: &Model,
    rollouts: usize,
    horizon: usize,
    threads: usize,
    seed: u64,
) -> Result<Throughput, Error> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| Error::Invalid(format!("cannot start {threads} threads: {e}")))?;
    let start = Data::new(model);
    let t0 = Instant::now();
    pool.install(|| {
        (0..rollouts as u64)
            .into_par_iter()
            .try_for_each(|i| rollout(model, &start, horizon, seed, i).map(|_| ()))
    })?;
    let seconds = t0.elapsed().as_secs_f64();
    Ok(Throughput {
        adapter: "cpu-reference-f64".into(),
        backend: "cpu".into(),
        rollouts,
        horizon,
        threads: threads.max(1),
        contacts: model.options.contact,
        seconds,
        steps_per_second: (rollouts * horizon) as f64 / seconds,
    })
}

/// Runs `rollouts` noisy rollouts of `horizon` steps toward one goal on the
/// device (median of `repeats` timed runs after a warm-up), with costs.
pub fn gpu_throughput(
    ctx: &crate::gpu::context::GpuContext,
    model: &Model,
    goal: glam::DVec3,
    rollouts: usize,
    horizon: usize,
    repeats: usize,
    seed: u32,
) -> Result<Throughput, Error> {
    use crate::gpu::rollout::{RolloutBatch, RolloutKernel, RolloutSetup};
    let setup = RolloutSetup::new(model, &vec![0.3; model.nu()], 0.75)?;
    let kernel = RolloutKernel::new(ctx, &setup)?;
    let start = Data::new(model);
    let batch = RolloutBatch {
        starts: start
            .qpos
            .iter()
            .chain(&start.qvel)
            .map(|&x| x as f32)
            .collect(),
        goals: vec![[goal.x as f32, goal.y as f32, goal.z as f32, 0.0]],
        nominal: vec![0.0; horizon * model.nu()],
        samples: u32::try_from(rollouts)
            .map_err(|_| Error::Invalid(format!("{rollouts} rollouts is too many")))?,
        horizon: horizon as u32,
        seed,
        weights: [1.0, 0.5, 0.01, 0.001],
        speed_weight: 0.02,
        idle_weight: 0.0,
        path_sample: None,
        final_states: false,
        control_skip: 1,
        starts_per_pair: false,
    };
    let run = || -> Result<(), Error> {
        let out = kernel.run(ctx, &setup, &batch, None)?;
        match out.costs.iter().position(|c| !c.is_finite()) {
            Some(i) => Err(Error::Gpu(format!(
                "kernel rollout: rollout {i} has cost {}",
                out.costs[i]
            ))),
            None => Ok(()),
        }
    };
    device_throughput(ctx, model, "gpu", rollouts, horizon, repeats, run)
}

/// Times `run` on the device (median of `repeats` runs after a warm-up) as
/// `rollouts` × `horizon` steps of `model`.
fn device_throughput(
    ctx: &crate::gpu::context::GpuContext,
    model: &Model,
    backend: &str,
    rollouts: usize,
    horizon: usize,
    repeats: usize,
    mut run: impl FnMut() -> Result<(), Error>,
) -> Result<Throughput, Error> {
    run()?;
    let mut times = Vec::new();
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        run()?;
        times.push(t0.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let seconds = times[times.len() / 2];
    Ok(Throughput {
        adapter: crate::gpu::context::describe(&ctx.info),
        backend: backend.into(),
        rollouts,
        horizon,
        threads: 0,
        contacts: model.options.contact,
        seconds,
        steps_per_second: (rollouts * horizon) as f64 / seconds,
    })
}

/// Runs `rollouts` rollouts of `horizon` steps of given controls (each
/// rollout its own, drawn as [`rollout`] draws them) from the model's start
/// on the device, as [`crate::batch`] runs them for the Python package's
/// `rollout`: controls uploaded, final states and wrist paths read back
/// (median of `repeats` timed runs after a warm-up).
pub fn given_controls_throughput(
    ctx: &crate::gpu::context::GpuContext,
    model: &Model,
    goal: glam::DVec3,
    rollouts: usize,
    horizon: usize,
    repeats: usize,
    seed: u64,
) -> Result<Throughput, Error> {
    use crate::batch::{Backend, Controlled, CostWeights, Runner};
    let mut runner = Runner::new(model)?;
    let start = Data::new(model);
    let state: Vec<f64> = start.qpos.iter().chain(&start.qvel).copied().collect();
    let starts = state.repeat(rollouts);
    let nu = model.nu();
    let mut controls = vec![0.0; rollouts * horizon * nu];
    for (i, per) in controls.chunks_mut(horizon * nu).enumerate() {
        for (t, row) in per.chunks_mut(nu).enumerate() {
            for (a, u) in row.iter_mut().enumerate() {
                *u = random_control(model, seed, i as u64, t as u64, a);
            }
        }
    }
    let batch = Controlled {
        starts: &starts,
        controls: &controls,
        rollouts,
        horizon,
        goal,
        weights: CostWeights::default(),
        record_wrists: true,
    };
    let run = || runner.run(Some(ctx), Backend::Gpu, &batch).map(|_| ());
    device_throughput(
        ctx,
        model,
        "gpu-given-controls",
        rollouts,
        horizon,
        repeats,
        run,
    )
}

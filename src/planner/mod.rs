//! The forward planner, `Plan(g, w, s)` of the paper: from start states, MPPI
//! plans a reach to every goal at once and executes it step by step; every
//! rollout of every (start, goal, sample) runs in one dispatch, and the MPPI
//! weights and updates run on the device too (`shaders/mppi.wgsl`); only the
//! executed wrist paths (and the final states) come back.
//!
//! Each executed step: `iterations` × (K noisy rollouts of H controls from the
//! current state of every pair → softmax weights → nominal update), then the
//! first control is executed noise-free for `control_skip` physics steps and the
//! nominal is shifted (warm start). [`Planner::plan_mirror`] runs the same on
//! the CPU mirrors.

mod for_scene;

pub use for_scene::ValueChoice;

use wgpu::util::DeviceExt;

use crate::error::Error;
use crate::gpu::context::GpuContext;
use crate::gpu::layout::{FLAG_STARTS_PER_PAIR, MppiParams, Params};
use crate::gpu::mirror;
use crate::gpu::rollout::{
    RolloutBuffers, RolloutKernel, RolloutSetup, WORKGROUP, bind_buffers, read, storage_entry,
    uniform_entry,
};
use crate::model::Model;
use crate::value::ValueEnsemble;

/// The planner's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanConfig {
    /// K: noisy rollouts per (start, goal) and iteration.
    pub samples: u32,
    /// H: controls per rollout.
    pub horizon: u32,
    /// Physics steps each control is held for (10 × 2 ms = 20 ms).
    pub control_skip: u32,
    /// MPPI temperature λ, in cost units.
    pub lambda: f32,
    /// Control noise σ of the motors of the torso and arms (controls are −1…1).
    pub noise: f64,
    /// Control noise σ of the motors that carry the whole body: those of the
    /// root body's joints (the actor's platform, its walk). A walk needs a push
    /// sustained over many controls, which white noise of σ = 0.5 rarely
    /// draws, so the planner reached with the arms alone (one run from the
    /// neutral start, seed 1: 7 targets missed by over 5 cm in the six scene ×
    /// actor plans at σ = 0.5, 2 at 1.0; 1.5 misses more).
    pub platform_noise: f64,
    /// MPPI iterations per executed step.
    pub iterations: u32,
    /// Cost weights per physics step: p1 wrist distance (per m), p2 head height
    /// (per m), p3 effort (per squared control), p4 contact (per N).
    pub weights: [f32; 4],
    /// q: executed controls.
    pub executed: u32,
    /// Seed of the noise.
    pub seed: u32,
    /// Weight of the value ensemble's terminal cost (when the planner has one).
    pub value_weight: f32,
    /// Pair i of a call draws the noise of pair `noise_offset + i` (0: its
    /// own): a window planned alone (streaming) then gets the numbers it gets
    /// in a call with every window (`bodygen infer`).
    pub noise_offset: u32,
    /// Consecutive pairs (after `noise_offset`) that draw one noise stream
    /// (0 or 1: each its own). The BodyGen likelihood lays a window's pairs
    /// out run by run, every goal of a run together, and shares a run's
    /// noise among its goals (common random numbers): their DTW distances
    /// then differ by the goal, not by the luck of the draw.
    pub noise_share: u32,
}

impl Default for PlanConfig {
    fn default() -> Self {
        PlanConfig {
            samples: 256,
            horizon: 15,
            control_skip: 10,
            // Tuned on the standing scene (18 targets, 1.5 s): mean closest
            // approach of the nearer wrist 7 cm (the hand's sphere meets the table).
            lambda: 0.05,
            noise: 0.5,
            platform_noise: 1.0,
            iterations: 1,
            weights: [5.0, 0.1, 0.001, 0.0005],
            executed: 10,
            seed: 1,
            value_weight: 1.0,
            noise_offset: 0,
            noise_share: 1,
        }
    }
}

impl PlanConfig {
    /// The noise σ of each of `model`'s actuators: `platform_noise` for the
    /// motors of the root body's joints (bodies whose parent is the world),
    /// `noise` for the rest.
    pub fn actuator_noise(&self, model: &Model) -> Vec<f64> {
        model
            .actuators
            .iter()
            .map(|a| {
                if model.bodies[model.joints[a.joint].body].parent == 0 {
                    self.platform_noise
                } else {
                    self.noise
                }
            })
            .collect()
    }
}

/// Whether pair `i` (the first argument) has been planned far enough, given
/// its executed wrists so far ([`Planner::plan_pairs_until`]).
pub type Finished<'a> = dyn FnMut(usize, &[f32]) -> bool + 'a;

/// What a plan produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// (start, goal) pairs: start-major.
    pub pairs: usize,
    /// Executed controls per pair.
    pub executed: usize,
    /// Per pair, the controls it was planned for: `executed`, or fewer where
    /// [`Planner::plan_pairs_until`] finished it early (its later wrists are NaN).
    pub planned: Vec<usize>,
    /// Per pair and executed control: right wrist xyz, left wrist xyz, m.
    pub wrists: Vec<f32>,
    /// Per pair: the final state (positions, velocities).
    pub final_states: Vec<f32>,
    /// Per pair and executed control: the running cost of executing it (its
    /// `control_skip` physics steps, with the weights of [`PlanConfig::weights`];
    /// NaN after the pair's `planned`). Their sum over a pair is the cost the
    /// planner's reach paid, the measure by which [`best_of_restarts`] keeps one.
    pub costs: Vec<f32>,
}

/// One of the two wrists a plan records per control, in its order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrist {
    /// Site `wrist_r`: the first xyz of each control's six numbers.
    Right,
    /// Site `wrist_l`: the last xyz.
    Left,
}

impl Wrist {
    /// Where its xyz starts in each control's six numbers of [`Plan::wrists`].
    pub fn offset(self) -> usize {
        match self {
            Wrist::Right => 0,
            Wrist::Left => 3,
        }
    }
}

impl Plan {
    /// Pair `pair`'s `wrist` after each control it was planned for, m.
    pub fn wrist_path(&self, pair: usize, wrist: Wrist) -> Vec<glam::DVec3> {
        (0..self.planned[pair])
            .map(|step| {
                let p = &self.wrists[(pair * self.executed + step) * 6 + wrist.offset()..][..3];
                glam::DVec3::new(p[0].into(), p[1].into(), p[2].into())
            })
            .collect()
    }
}

/// A model ready to plan on a device.
pub struct Planner {
    /// The rollout setup (model and fixed parameters).
    pub setup: RolloutSetup,
    rollout: RolloutKernel,
    layout: wgpu::BindGroupLayout,
    weights: wgpu::ComputePipeline,
    update: wgpu::ComputePipeline,
    shift: wgpu::ComputePipeline,
    actuators: Vec<[f32; 4]>,
}

/// The device buffers of one plan.
struct PlanBuffers {
    goals: wgpu::Buffer,
    /// Per pair: the current state.
    current: wgpu::Buffer,
    nominal: wgpu::Buffer,
    costs: wgpu::Buffer,
    weights: wgpu::Buffer,
    paths: wgpu::Buffer,
    states: wgpu::Buffer,
    shifted: wgpu::Buffer,
    /// Per pair and executed control: the wrists.
    executed: wgpu::Buffer,
    /// Per executed control and pair (control-major): its running cost.
    executed_costs: wgpu::Buffer,
    actuators: wgpu::Buffer,
}

impl PlanBuffers {
    fn rollout(&self) -> RolloutBuffers<'_> {
        RolloutBuffers {
            goals: &self.goals,
            starts: &self.current,
            nominal: &self.nominal,
            costs: &self.costs,
            paths: &self.paths,
            states: &self.states,
        }
    }
}

fn seed_for(seed: u32, step: u32, iteration: u32) -> u32 {
    mirror::math::hash32(
        seed ^ mirror::math::hash32(
            step.wrapping_mul(0x9e37_79b9) ^ mirror::math::hash32(iteration),
        ),
    )
}

impl Planner {
    /// Compiles the kernels for `model` (an actor in a scene; `table_height` m),
    /// without a value at the horizon's end.
    pub fn new(
        ctx: &GpuContext,
        model: &Model,
        config: &PlanConfig,
        table_height: f64,
    ) -> Result<Planner, Error> {
        Self::with_value(ctx, model, config, table_height, None)
    }

    /// [`Planner::new`] with the value ensemble's estimate of the cost to come
    /// (× `config.value_weight`) added at every rollout's horizon.
    pub fn with_value(
        ctx: &GpuContext,
        model: &Model,
        config: &PlanConfig,
        table_height: f64,
        value: Option<&ValueEnsemble>,
    ) -> Result<Planner, Error> {
        let noise = config.actuator_noise(model);
        let mut setup = RolloutSetup::new(model, &noise, table_height)?;
        if let Some(v) = value {
            setup = setup.with_value(v, config.value_weight)?;
        }
        let rollout = RolloutKernel::new(ctx, &setup)?;
        let source = crate::gpu::shaders::source("mppi")?;
        crate::gpu::shaders::validate("mppi")?;
        let device = &ctx.device;
        let (layout, weights, update, shift) = ctx.checked("mppi", || {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("mppi"),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
            let mut entries = vec![uniform_entry(0)];
            entries.extend([storage_entry(1, true), storage_entry(2, true)]);
            entries.extend((3..=5).map(|b| storage_entry(b, false)));
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("mppi"),
                entries: &entries,
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("mppi"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let make = |entry: &str| {
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(entry),
                    layout: Some(&pipeline_layout),
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    cache: None,
                })
            };
            (
                layout,
                make("mppi_weights"),
                make("mppi_update"),
                make("mppi_shift"),
            )
        })?;
        let actuators = model
            .actuators
            .iter()
            .zip(&noise)
            .map(|(a, &sigma)| {
                let (lo, hi) = a.ctrlrange.unwrap_or((0.0, 0.0));
                [
                    sigma as f32,
                    lo as f32,
                    hi as f32,
                    if a.ctrlrange.is_some() { 1.0 } else { 0.0 },
                ]
            })
            .collect();
        Ok(Planner {
            setup,
            rollout,
            layout,
            weights,
            update,
            shift,
            actuators,
        })
    }

    fn check(
        &self,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
    ) -> Result<usize, Error> {
        let nv = self.setup.sizes.nv;
        if goals.is_empty() || starts.is_empty() || !starts.len().is_multiple_of(2 * nv) {
            return Err(Error::Usage(format!(
                "plan: {} start values for {nv}-dof states and {} goals",
                starts.len(),
                goals.len()
            )));
        }
        if config.samples < 2
            || config.horizon == 0
            || config.executed == 0
            || config.iterations == 0
            || config.lambda <= 0.0
            || !(config.noise >= 0.0 && config.noise.is_finite())
            || !(config.platform_noise >= 0.0 && config.platform_noise.is_finite())
        {
            return Err(Error::Usage(format!(
                "plan: unusable configuration {config:?}"
            )));
        }
        if let Some(i) = starts.iter().position(|x| !x.is_finite()) {
            return Err(Error::Usage(format!("plan: start value {i} is not finite")));
        }
        if let Some(i) = goals.iter().flatten().position(|x| !x.is_finite()) {
            return Err(Error::Usage(format!("plan: goal {} is not finite", i / 4)));
        }
        // The kernel reads w ≠ 0 as a finished pair's mark.
        if let Some(i) = goals.iter().position(|g| g[3] != 0.0) {
            return Err(Error::Usage(format!(
                "plan: goal {i} has w = {}; goals are (x, y, z, 0)",
                goals[i][3]
            )));
        }
        Ok(starts.len() / (2 * nv) * goals.len())
    }

    /// The rollout parameters of one MPPI iteration (or, with `samples` 1, of the execution).
    fn params(&self, goals: usize, config: &PlanConfig, samples: u32, seed: u32) -> Params {
        let mut p = self.setup.base;
        p.horizon = config.horizon;
        p.samples = samples;
        p.goals = goals as u32;
        p.seed = seed;
        p.weights = config.weights;
        p.path_sample = 0;
        p.control_skip = config.control_skip.max(1);
        p.flags |= FLAG_STARTS_PER_PAIR;
        p.noise_pair_offset = config.noise_offset;
        p.noise_share = config.noise_share;
        p
    }

    fn mppi_params(&self, pairs: usize, config: &PlanConfig, seed: u32) -> MppiParams {
        MppiParams {
            pairs: pairs as u32,
            samples: config.samples,
            horizon: config.horizon,
            nu: self.setup.sizes.nu as u32,
            seed,
            noise_free: 0,
            noise_pair_offset: config.noise_offset,
            noise_share: config.noise_share,
            lambda: config.lambda,
            ..MppiParams::default()
        }
    }

    /// Plans from `starts` (per start: positions then velocities) to every
    /// goal; pairs are start-major.
    pub fn plan(
        &self,
        ctx: &GpuContext,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
    ) -> Result<Plan, Error> {
        let (per_pair, pair_goals) = self.pairs_of(starts, goals)?;
        self.plan_pairs(ctx, &per_pair, &pair_goals, config)
    }

    /// Every (start, goal) pair's start state and goal, start-major.
    fn pairs_of(
        &self,
        starts: &[f32],
        goals: &[[f32; 4]],
    ) -> Result<(Vec<f32>, Vec<[f32; 4]>), Error> {
        let nv = self.setup.sizes.nv;
        if goals.is_empty() || starts.is_empty() || !starts.len().is_multiple_of(2 * nv) {
            return Err(Error::Usage(format!(
                "plan: {} start values for {nv}-dof states and {} goals",
                starts.len(),
                goals.len()
            )));
        }
        let per_pair: Vec<f32> = starts
            .chunks(2 * nv)
            .flat_map(|s| std::iter::repeat_n(s, goals.len()).flatten().copied())
            .collect();
        let pair_goals = (0..starts.len() / (2 * nv))
            .flat_map(|_| goals.iter().copied())
            .collect();
        Ok((per_pair, pair_goals))
    }

    /// Plans pair `i` from state `starts[i]` (positions then velocities) to `goals[i]`.
    pub fn plan_pairs(
        &self,
        ctx: &GpuContext,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
    ) -> Result<Plan, Error> {
        self.run_pairs(ctx, starts, goals, config, None)
    }

    /// [`Planner::plan_pairs`], where pair `i` stops being planned as soon as
    /// `finished(i, wrists)` says it has what the caller needs, given its
    /// executed wrists so far (per control: right xyz, left xyz, m); from then
    /// on its rollouts cost nothing. Asked after every executed control (one
    /// readback each). Over each pair's `planned` controls the plan is
    /// [`Planner::plan_pairs`]' bit for bit (later controls and noise never
    /// reach earlier ones); after them its wrists are NaN, and its final state
    /// is the one it had then.
    pub fn plan_pairs_until(
        &self,
        ctx: &GpuContext,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
        finished: &mut Finished<'_>,
    ) -> Result<Plan, Error> {
        self.run_pairs(ctx, starts, goals, config, Some(finished))
    }

    fn run_pairs(
        &self,
        ctx: &GpuContext,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
        mut finished: Option<&mut Finished<'_>>,
    ) -> Result<Plan, Error> {
        let pairs = self.check_pairs(starts, goals, config)?;
        let nv = self.setup.sizes.nv;
        let (h, q) = (config.horizon as usize, config.executed as usize);
        let b = self.buffers(ctx, starts, goals, config, q)?;
        let bufs = b.rollout();
        let max_steps = RolloutKernel::max_steps_per_dispatch(ctx, &self.setup);
        let skip = config.control_skip.max(1);
        let mut keep = Vec::new();
        let new_encoder = || {
            ctx.device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("plan"),
                })
        };
        let mut encoder = new_encoder();
        // Per pair: controls planned, and the state after them once it is finished.
        let mut planned = vec![q; pairs];
        let mut finals: Vec<Option<Vec<f32>>> = vec![None; pairs];
        let mut marked = goals.to_vec();
        for step in 0..config.executed {
            for it in 0..config.iterations {
                let seed = seed_for(config.seed, step, it);
                self.encode_iteration(ctx, &mut encoder, &b, pairs, config, seed, &mut keep)?;
            }
            // Execute the first control, noise-free, from every pair's state.
            let mut p = self.params(pairs, config, 1, 0);
            p.value_members = 0;
            keep.extend(self.rollout.encode(
                ctx,
                &mut encoder,
                &bufs,
                p,
                0,
                pairs as u32,
                skip,
                max_steps,
            )?);
            encoder.copy_buffer_to_buffer(&b.states, 0, &b.current, 0, (pairs * 2 * nv * 4) as u64);
            // One sample per pair: the first `pairs` costs are the executed ones.
            let at = (step as usize * pairs * 4) as u64;
            encoder.copy_buffer_to_buffer(&b.costs, 0, &b.executed_costs, at, (pairs * 4) as u64);
            for pair in 0..pairs {
                let from = (pair * h * 6 * 4) as u64;
                let to = ((pair * q + step as usize) * 6 * 4) as u64;
                encoder.copy_buffer_to_buffer(&b.paths, from, &b.executed, to, 24);
            }
            // Warm start: shift the nominal by one control.
            let mp = self.mppi_params(pairs, config, 0);
            self.encode_mppi(
                ctx,
                &mut encoder,
                &b,
                mp,
                &[(&self.shift, pairs * h * self.setup.sizes.nu)],
                &mut keep,
            )?;
            encoder.copy_buffer_to_buffer(
                &b.shifted,
                0,
                &b.nominal,
                0,
                (pairs * h * self.setup.sizes.nu * 4) as u64,
            );
            let Some(finished) = finished.as_mut() else {
                continue;
            };
            let done = std::mem::replace(&mut encoder, new_encoder());
            ctx.checked("plan", || ctx.queue.submit([done.finish()]))?;
            let wrists = read(ctx, &b.executed, pairs * q * 6)?;
            let steps = step as usize + 1;
            let newly: Vec<usize> = (0..pairs)
                .filter(|&pair| {
                    finals[pair].is_none() && finished(pair, &wrists[pair * q * 6..][..steps * 6])
                })
                .collect();
            if newly.is_empty() {
                continue;
            }
            // The states are read back only at the controls where some pair finishes.
            let current = read(ctx, &b.current, pairs * 2 * nv)?;
            for &pair in &newly {
                planned[pair] = steps;
                finals[pair] = Some(current[pair * 2 * nv..][..2 * nv].to_vec());
                marked[pair][3] = 1.0;
            }
            if finals.iter().all(Option::is_some) {
                break;
            }
            ctx.queue
                .write_buffer(&b.goals, 0, bytemuck::cast_slice(&marked));
        }
        ctx.checked("plan", || ctx.queue.submit([encoder.finish()]))?;
        let mut wrists = read(ctx, &b.executed, pairs * q * 6)?;
        let mut final_states = read(ctx, &b.current, pairs * 2 * nv)?;
        let mut costs = pair_major(&read(ctx, &b.executed_costs, pairs * q)?, pairs, q);
        drop(keep);
        for (pair, state) in finals.into_iter().enumerate() {
            if let Some(state) = state {
                wrists[(pair * q + planned[pair]) * 6..(pair + 1) * q * 6].fill(f32::NAN);
                costs[pair * q + planned[pair]..(pair + 1) * q].fill(f32::NAN);
                final_states[pair * 2 * nv..][..2 * nv].copy_from_slice(&state);
            }
        }
        Ok(Plan {
            pairs,
            executed: q,
            planned,
            wrists,
            final_states,
            costs,
        })
    }

    /// MPPI-improved costs: for pair `i`, from state `starts[i]` toward
    /// `goals[i]`, `config.iterations` MPPI iterations improve a zero nominal
    /// (nothing is executed), and the result is the improved nominal's
    /// noise-free cost over the horizon, the value at its end included. These
    /// are the value ensemble's training targets.
    pub fn improved_costs(
        &self,
        ctx: &GpuContext,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
    ) -> Result<Vec<f32>, Error> {
        let pairs = self.check_pairs(starts, goals, config)?;
        let b = self.buffers(ctx, starts, goals, config, 1)?;
        let max_steps = RolloutKernel::max_steps_per_dispatch(ctx, &self.setup);
        let skip = config.control_skip.max(1);
        let mut keep = Vec::new();
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("improve"),
            });
        for it in 0..config.iterations {
            let seed = seed_for(config.seed, 0, it);
            self.encode_iteration(ctx, &mut encoder, &b, pairs, config, seed, &mut keep)?;
        }
        let p = self.params(pairs, config, 1, 0);
        keep.extend(self.rollout.encode(
            ctx,
            &mut encoder,
            &b.rollout(),
            p,
            0,
            pairs as u32,
            config.horizon * skip,
            max_steps,
        )?);
        ctx.checked("improve", || ctx.queue.submit([encoder.finish()]))?;
        let costs = read(ctx, &b.costs, pairs)?;
        drop(keep);
        Ok(costs)
    }

    fn check_pairs(
        &self,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
    ) -> Result<usize, Error> {
        self.check(starts, goals, config)?;
        let nv = self.setup.sizes.nv;
        if starts.len() != goals.len() * 2 * nv {
            return Err(Error::Usage(format!(
                "plan: {} start states for {} goals; pairs need one of each",
                starts.len() / (2 * nv),
                goals.len()
            )));
        }
        Ok(goals.len())
    }

    /// The device buffers of a plan of `pairs` (start, goal) pairs.
    fn buffers(
        &self,
        ctx: &GpuContext,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
        executed: usize,
    ) -> Result<PlanBuffers, Error> {
        let pairs = goals.len();
        let (nv, nu) = (self.setup.sizes.nv, self.setup.sizes.nu);
        let (k, h) = (config.samples as usize, config.horizon as usize);
        let rollouts = pairs * k;
        if rollouts > RolloutKernel::max_rollouts_per_dispatch(ctx, &self.setup) as usize {
            return Err(Error::Usage(format!(
                "plan: {rollouts} rollouts per iteration exceed this device's buffers; plan fewer pairs at once"
            )));
        }
        let device = &ctx.device;
        let usage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        let init = |label: &str, data: &[f32]| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(data),
                usage,
            })
        };
        let zeros = |n: usize| vec![0.0_f32; n.max(4)];
        let actuators: Vec<f32> = self.actuators.iter().flatten().copied().collect();
        let goals: Vec<f32> = goals.iter().flatten().copied().collect();
        ctx.checked("plan", || PlanBuffers {
            goals: init("goals", &goals),
            current: init("current", starts),
            nominal: init("nominal", &zeros(pairs * h * nu)),
            costs: init("costs", &zeros(rollouts)),
            weights: init("weights", &zeros(rollouts)),
            paths: init("paths", &zeros(pairs * h * 6)),
            states: init("states", &zeros(rollouts * 2 * nv)),
            shifted: init("shifted", &zeros(pairs * h * nu)),
            executed: init("executed", &zeros(pairs * executed * 6)),
            executed_costs: init("executed costs", &zeros(pairs * executed)),
            actuators: init("actuators", &actuators),
        })
    }

    /// One MPPI iteration: K noisy rollouts of every pair, the weights, the update.
    #[allow(
        clippy::too_many_arguments,
        reason = "one iteration's full description"
    )]
    fn encode_iteration(
        &self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        b: &PlanBuffers,
        pairs: usize,
        config: &PlanConfig,
        seed: u32,
        keep: &mut Vec<wgpu::Buffer>,
    ) -> Result<(), Error> {
        let p = self.params(pairs, config, config.samples, seed);
        let max_steps = RolloutKernel::max_steps_per_dispatch(ctx, &self.setup);
        keep.extend(self.rollout.encode(
            ctx,
            encoder,
            &b.rollout(),
            p,
            0,
            (pairs * config.samples as usize) as u32,
            config.horizon * config.control_skip.max(1),
            max_steps,
        )?);
        let mp = self.mppi_params(pairs, config, seed);
        let h = config.horizon as usize;
        let passes = [
            (&self.weights, pairs),
            (&self.update, pairs * h * self.setup.sizes.nu),
        ];
        self.encode_mppi(ctx, encoder, b, mp, &passes, keep)
    }

    /// Dispatches MPPI kernels (pipeline, invocations) with parameters `mp`.
    fn encode_mppi(
        &self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        b: &PlanBuffers,
        mp: MppiParams,
        passes: &[(&wgpu::ComputePipeline, usize)],
        keep: &mut Vec<wgpu::Buffer>,
    ) -> Result<(), Error> {
        let uniform = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mppi params"),
                contents: bytemuck::bytes_of(&mp),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let bind = self.mppi_bind(
            ctx,
            &uniform,
            &b.actuators,
            &b.costs,
            &b.weights,
            &b.nominal,
            &b.shifted,
        )?;
        for &(pipeline, n) in passes {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("mppi"),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups((n as u32).div_ceil(WORKGROUP), 1, 1);
        }
        keep.push(uniform);
        Ok(())
    }

    #[allow(clippy::too_many_arguments, reason = "the kernel's bindings")]
    fn mppi_bind(
        &self,
        ctx: &GpuContext,
        uniform: &wgpu::Buffer,
        actuators: &wgpu::Buffer,
        costs: &wgpu::Buffer,
        weights: &wgpu::Buffer,
        nominal: &wgpu::Buffer,
        shifted: &wgpu::Buffer,
    ) -> Result<wgpu::BindGroup, Error> {
        ctx.checked("mppi", || {
            let buffers = [uniform, actuators, costs, weights, nominal, shifted];
            bind_buffers(&ctx.device, &self.layout, "mppi", &buffers)
        })
    }

    fn mirror_rollout(&self, params: &Params, mut io: mirror::rollout::Buffers) {
        mirror::rollout::rollout(params, &self.setup.gpu_model, &mut io);
    }

    /// [`Planner::plan`] on the CPU mirrors of the kernels.
    pub fn plan_mirror(
        &self,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
    ) -> Result<Plan, Error> {
        let pairs = self.check(starts, goals, config)?;
        let (nv, nu) = (self.setup.sizes.nv, self.setup.sizes.nu);
        let (k, h, q) = (
            config.samples as usize,
            config.horizon as usize,
            config.executed as usize,
        );
        let skip = config.control_skip.max(1);
        let mut current: Vec<f32> = starts
            .chunks(2 * nv)
            .flat_map(|s| std::iter::repeat_n(s, goals.len()).flatten().copied())
            .collect();
        let mut nominal = vec![0.0_f32; pairs * h * nu];
        let mut costs = vec![0.0_f32; pairs * k];
        let mut weights = vec![0.0_f32; pairs * k];
        let mut paths = vec![0.0_f32; pairs * h * 6];
        let mut states = vec![0.0_f32; pairs * k * 2 * nv];
        let mut shifted = vec![0.0_f32; pairs * h * nu];
        let mut executed = vec![0.0_f32; pairs * q * 6];
        let mut executed_costs = vec![0.0_f32; pairs * q];
        for step in 0..config.executed {
            for it in 0..config.iterations {
                let seed = seed_for(config.seed, step, it);
                let p = Params {
                    rollout_offset: 0,
                    rollout_count: (pairs * k) as u32,
                    step_offset: 0,
                    steps: config.horizon * skip,
                    ..self.params(goals.len(), config, config.samples, seed)
                };
                let io = mirror::rollout::Buffers {
                    goals,
                    starts: &current,
                    nominal: &nominal,
                    costs: &mut costs,
                    paths: &mut paths,
                    states: &mut states,
                    value_net: &self.setup.value_net,
                };
                self.mirror_rollout(&p, io);
                let mp = self.mppi_params(pairs, config, seed);
                mirror::mppi::mppi_weights(&mp, &costs, &mut weights);
                mirror::mppi::mppi_update(&mp, &self.actuators, &weights, &mut nominal);
            }
            let p = Params {
                rollout_offset: 0,
                rollout_count: pairs as u32,
                step_offset: 0,
                steps: skip,
                value_members: 0,
                ..self.params(goals.len(), config, 1, 0)
            };
            self.mirror_rollout(
                &p,
                mirror::rollout::Buffers {
                    goals,
                    starts: &current,
                    nominal: &nominal,
                    costs: &mut costs,
                    paths: &mut paths,
                    states: &mut states,
                    value_net: &self.setup.value_net,
                },
            );
            current.copy_from_slice(&states[..pairs * 2 * nv]);
            for pair in 0..pairs {
                executed_costs[pair * q + step as usize] = costs[pair];
                let to = (pair * q + step as usize) * 6;
                executed[to..to + 6].copy_from_slice(&paths[pair * h * 6..pair * h * 6 + 6]);
            }
            let mp = self.mppi_params(pairs, config, 0);
            mirror::mppi::mppi_shift(&mp, &nominal, &mut shifted);
            nominal.copy_from_slice(&shifted);
        }
        Ok(Plan {
            pairs,
            executed: q,
            planned: vec![q; pairs],
            wrists: executed,
            final_states: current,
            costs: executed_costs,
        })
    }
}

/// `values` laid out control-major (per control, every pair) as pair-major.
fn pair_major(values: &[f32], pairs: usize, controls: usize) -> Vec<f32> {
    (0..pairs * controls)
        .map(|i| values[(i % controls) * pairs + i / controls])
        .collect()
}

/// Of a plan whose pairs are `restarts` runs of the same `goals` (run-major:
/// pair `r · goals + g`, each drawing its own noise), the run kept for each
/// goal: the one whose executed reach cost least (the sum of
/// [`Plan::costs`]). MPPI is local: from one start a short horizon can commit
/// to a route that ends short of the goal (seated at the table's end, walking
/// up its side instead of along its edge), and which route it takes moves
/// with the noise; of several runs the cheapest is the planner's best answer.
pub fn best_of_restarts(plan: &Plan, goals: usize) -> Vec<usize> {
    let restarts = plan.pairs / goals.max(1);
    let total = |pair: usize| -> f64 {
        plan.costs[pair * plan.executed..][..plan.planned[pair]]
            .iter()
            .map(|&c| f64::from(c))
            .sum()
    };
    (0..goals)
        .map(|g| {
            (0..restarts)
                .map(|r| r * goals + g)
                .min_by(|&a, &b| total(a).total_cmp(&total(b)))
                .unwrap_or(g)
        })
        .collect()
}

/// How close a planned reach came to its goal.
#[derive(Clone, Debug, PartialEq)]
pub struct Reach {
    /// The nearer wrist's closest approach to the goal, m.
    pub distance: f64,
    /// When, in executed controls (1 = after the first).
    pub at: usize,
    /// The nearer wrist at each executed control (the wrist nearer the goal at that control).
    pub path: Vec<glam::DVec3>,
}

/// Pair `pair`'s reach toward `goal`.
pub fn closest_approach(plan: &Plan, pair: usize, goal: glam::DVec3) -> Reach {
    let mut reach = Reach {
        distance: f64::INFINITY,
        at: 0,
        path: Vec::with_capacity(plan.executed),
    };
    let left = plan.wrist_path(pair, Wrist::Left);
    for (step, (r, l)) in plan
        .wrist_path(pair, Wrist::Right)
        .into_iter()
        .zip(left)
        .enumerate()
    {
        let p = if (r - goal).length() <= (l - goal).length() {
            r
        } else {
            l
        };
        if (p - goal).length() < reach.distance {
            reach.distance = (p - goal).length();
            reach.at = step + 1;
        }
        reach.path.push(p);
    }
    reach
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The platform's three motors (x, y slides and yaw, on the body whose
    /// parent is the world) draw `platform_noise`; the torso's and arms' draw `noise`.
    #[test]
    fn the_platform_motors_draw_their_own_noise() {
        let scene = crate::scene::Scene::load("sitting", "male").expect("scene");
        let config = PlanConfig {
            noise: 0.3,
            platform_noise: 0.9,
            ..PlanConfig::default()
        };
        let noise = config.actuator_noise(&scene.model);
        assert_eq!(noise.len(), scene.model.nu());
        for (a, sigma) in scene.model.actuators.iter().zip(noise) {
            let expected = if a.name.starts_with("platform_") {
                0.9
            } else {
                0.3
            };
            assert_eq!(sigma, expected, "actuator {}", a.name);
        }
        let platform = scene
            .model
            .actuators
            .iter()
            .filter(|a| a.name.starts_with("platform_"));
        assert_eq!(platform.count(), 3);
    }

    /// Two runs of three goals: per goal the run whose executed controls cost
    /// least in all is kept, counting only the controls it was planned for.
    #[test]
    fn the_cheapest_run_of_each_goal_is_kept() {
        let nan = f32::NAN;
        // Pairs run-major: run 0 goals 0–2, then run 1 goals 0–2; 3 controls.
        let costs = vec![
            1.0, 1.0, 1.0, // run 0, goal 0: 3
            5.0, 0.0, 0.0, // run 0, goal 1: 5
            2.0, 2.0, nan, // run 0, goal 2: 4 (finished after 2 controls)
            1.0, 1.0, 2.0, // run 1, goal 0: 4
            1.0, 1.0, 1.0, // run 1, goal 1: 3
            -1.0, 9.0, 0.0, // run 1, goal 2: 8
        ];
        let plan = Plan {
            pairs: 6,
            executed: 3,
            planned: vec![3, 3, 2, 3, 3, 3],
            wrists: vec![0.0; 6 * 3 * 6],
            final_states: Vec::new(),
            costs,
        };
        assert_eq!(best_of_restarts(&plan, 3), vec![0, 4, 2]);
        // One run: every goal keeps it.
        let one = Plan {
            pairs: 3,
            costs: plan.costs[..9].to_vec(),
            planned: vec![3, 3, 2],
            ..plan.clone()
        };
        assert_eq!(best_of_restarts(&one, 3), vec![0, 1, 2]);
    }

    /// Control-major values (per control, every pair) laid out pair by pair.
    #[test]
    fn costs_read_control_major_come_out_pair_major() {
        // 2 pairs × 3 controls: control c of pair p is 10 p + c.
        let control_major = [0.0, 10.0, 1.0, 11.0, 2.0, 12.0];
        assert_eq!(
            pair_major(&control_major, 2, 3),
            vec![0.0, 1.0, 2.0, 10.0, 11.0, 12.0]
        );
    }
}

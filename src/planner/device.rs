//! The MPPI loop's backend on the device: the plan's buffers live there, and
//! every kernel the loop asks for is recorded into one command encoder, which
//! is submitted only when the loop reads something back (after each executed
//! control where it stops pairs early, else once at the end).

use wgpu::util::DeviceExt;

use crate::error::Error;
use crate::gpu::buffers::read;
use crate::gpu::context::GpuContext;
use crate::gpu::mppi::{MppiBuffers, MppiPass};
use crate::gpu::rollout::{Dispatch, RolloutBuffers, RolloutKernel};

use super::Planner;
use super::backend::{Executed, MppiBackend, mppi_params, rollout_params};
use super::config::PlanConfig;
use super::plan::pair_major;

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
    /// Per executed control and pair (control-major): the state after it,
    /// where the plan keeps them.
    executed_states: Option<wgpu::Buffer>,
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

    fn mppi(&self) -> MppiBuffers<'_> {
        MppiBuffers {
            actuators: &self.actuators,
            costs: &self.costs,
            weights: &self.weights,
            nominal: &self.nominal,
            shifted: &self.shifted,
        }
    }
}

/// One plan on the device: its buffers, the encoder its kernels are being
/// recorded into, and the uniform buffers to keep until it is submitted.
pub(super) struct DeviceBackend<'a> {
    ctx: &'a GpuContext,
    planner: &'a Planner,
    config: &'a PlanConfig,
    /// What the plan is called in the device's error messages and labels.
    label: &'static str,
    pairs: usize,
    /// Executed controls per pair.
    executed: usize,
    buffers: PlanBuffers,
    /// Physics steps per rollout dispatch on this device.
    max_steps: u32,
    encoder: wgpu::CommandEncoder,
    /// Whether `encoder` holds work not yet submitted.
    pending: bool,
    keep: Vec<wgpu::Buffer>,
}

impl<'a> DeviceBackend<'a> {
    /// The device buffers of a plan of pair `i` from `starts[i]` to
    /// `goals[i]`, its nominal controls `nominals` (pair-major, horizon × nu
    /// each; zero where `None`), with room for `executed` executed controls
    /// per pair; `label` names it in the device's messages.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        ctx: &'a GpuContext,
        planner: &'a Planner,
        starts: &[f32],
        nominals: Option<&[f32]>,
        goals: &[[f32; 4]],
        config: &'a PlanConfig,
        executed: usize,
        label: &'static str,
    ) -> Result<DeviceBackend<'a>, Error> {
        let setup = &planner.setup;
        let pairs = goals.len();
        let (nv, nu) = (setup.sizes.nv, setup.sizes.nu);
        let (k, h) = (config.samples as usize, config.horizon as usize);
        let rollouts = pairs * k;
        if rollouts > RolloutKernel::max_rollouts_per_dispatch(ctx, setup) as usize {
            return Err(Error::Invalid(format!(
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
        let actuators: Vec<f32> = planner.actuators.iter().flatten().copied().collect();
        let goals: Vec<f32> = goals.iter().flatten().copied().collect();
        let buffers = ctx.checked("plan", || PlanBuffers {
            goals: init("goals", &goals),
            current: init("current", starts),
            nominal: match nominals {
                Some(given) => init("nominal", given),
                None => init("nominal", &zeros(pairs * h * nu)),
            },
            costs: init("costs", &zeros(rollouts)),
            weights: init("weights", &zeros(rollouts)),
            paths: init("paths", &zeros(pairs * h * 6)),
            states: init("states", &zeros(rollouts * 2 * nv)),
            shifted: init("shifted", &zeros(pairs * h * nu)),
            executed: init("executed", &zeros(pairs * executed * 6)),
            executed_costs: init("executed costs", &zeros(pairs * executed)),
            executed_states: None,
            actuators: init("actuators", &actuators),
        })?;
        Ok(DeviceBackend {
            ctx,
            planner,
            config,
            label,
            pairs,
            executed,
            buffers,
            max_steps: RolloutKernel::max_steps_per_dispatch(ctx, setup),
            encoder: new_encoder(ctx, label),
            pending: false,
            keep: Vec::new(),
        })
    }

    /// The same plan, also keeping every pair's state after each executed
    /// control (one more buffer, and one more copy per control).
    pub(super) fn keeping_states(mut self) -> Result<DeviceBackend<'a>, Error> {
        let n = self.pairs * self.executed * 2 * self.planner.setup.sizes.nv;
        let kept = self.ctx.checked(self.label, || {
            self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("executed states"),
                size: (n.max(4) * 4) as u64,
                usage: wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        })?;
        self.buffers.executed_states = Some(kept);
        Ok(self)
    }

    /// Records rollouts `0..rollouts` with parameters `p` over `physics_steps` steps.
    fn encode_rollout(
        &mut self,
        p: crate::gpu::layout::Params,
        rollouts: usize,
        physics_steps: u32,
    ) -> Result<(), Error> {
        let dispatch = Dispatch {
            params: p,
            offset: 0,
            count: rollouts as u32,
            physics_steps,
            max_steps: self.max_steps,
        };
        let uniforms = self.planner.rollout.encode(
            self.ctx,
            &mut self.encoder,
            &self.buffers.rollout(),
            dispatch,
        )?;
        self.keep.extend(uniforms);
        self.pending = true;
        Ok(())
    }

    /// Records the MPPI kernels' `passes` drawing noise `seed`.
    fn encode_mppi(&mut self, seed: u32, passes: &[MppiPass]) -> Result<(), Error> {
        let mp = mppi_params(self.planner.setup.sizes.nu, self.pairs, self.config, seed);
        let uniform = self.planner.mppi.encode(
            self.ctx,
            &mut self.encoder,
            &self.buffers.mppi(),
            mp,
            passes,
        )?;
        self.keep.push(uniform);
        self.pending = true;
        Ok(())
    }

    /// Submits what has been recorded, if anything.
    fn flush(&mut self) -> Result<(), Error> {
        if !self.pending {
            return Ok(());
        }
        let done = std::mem::replace(&mut self.encoder, new_encoder(self.ctx, self.label));
        self.ctx
            .checked(self.label, || self.ctx.queue.submit([done.finish()]))?;
        self.pending = false;
        Ok(())
    }
}

fn new_encoder(ctx: &GpuContext, label: &str) -> wgpu::CommandEncoder {
    ctx.device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) })
}

impl MppiBackend for DeviceBackend<'_> {
    fn iterate(&mut self, seed: u32) -> Result<(), Error> {
        let config = self.config;
        let p = rollout_params(
            &self.planner.setup,
            self.pairs,
            config,
            config.samples,
            seed,
        );
        let rollouts = self.pairs * config.samples as usize;
        self.encode_rollout(p, rollouts, config.horizon * config.control_skip.max(1))?;
        self.encode_mppi(seed, &[MppiPass::Weights, MppiPass::Update])
    }

    fn execute(&mut self, step: u32) -> Result<(), Error> {
        let (pairs, q) = (self.pairs, self.executed);
        let nv = self.planner.setup.sizes.nv;
        let h = self.config.horizon as usize;
        let mut p = rollout_params(&self.planner.setup, pairs, self.config, 1, 0);
        p.value_members = 0;
        self.encode_rollout(p, pairs, self.config.control_skip.max(1))?;
        let b = &self.buffers;
        let encoder = &mut self.encoder;
        encoder.copy_buffer_to_buffer(&b.states, 0, &b.current, 0, (pairs * 2 * nv * 4) as u64);
        // One sample per pair: the first `pairs` costs are the executed ones.
        let at = (step as usize * pairs * 4) as u64;
        encoder.copy_buffer_to_buffer(&b.costs, 0, &b.executed_costs, at, (pairs * 4) as u64);
        if let Some(kept) = &b.executed_states {
            let bytes = (pairs * 2 * nv * 4) as u64;
            encoder.copy_buffer_to_buffer(&b.states, 0, kept, step as u64 * bytes, bytes);
        }
        for pair in 0..pairs {
            let from = (pair * h * 6 * 4) as u64;
            let to = ((pair * q + step as usize) * 6 * 4) as u64;
            encoder.copy_buffer_to_buffer(&b.paths, from, &b.executed, to, 24);
        }
        Ok(())
    }

    fn shift(&mut self) -> Result<(), Error> {
        self.encode_mppi(0, &[MppiPass::Shift])?;
        let nu = self.planner.setup.sizes.nu;
        let bytes = (self.pairs * self.config.horizon as usize * nu * 4) as u64;
        let b = &self.buffers;
        self.encoder
            .copy_buffer_to_buffer(&b.shifted, 0, &b.nominal, 0, bytes);
        Ok(())
    }

    fn executed_wrists(&mut self) -> Result<Vec<f32>, Error> {
        self.flush()?;
        read(
            self.ctx,
            &self.buffers.executed,
            self.pairs * self.executed * 6,
        )
    }

    fn current_states(&mut self) -> Result<Vec<f32>, Error> {
        self.flush()?;
        let nv = self.planner.setup.sizes.nv;
        read(self.ctx, &self.buffers.current, self.pairs * 2 * nv)
    }

    fn nominals(&mut self) -> Result<Vec<f32>, Error> {
        self.flush()?;
        let n = self.pairs * self.config.horizon as usize * self.planner.setup.sizes.nu;
        read(self.ctx, &self.buffers.nominal, n)
    }

    fn set_goals(&mut self, goals: &[[f32; 4]]) -> Result<(), Error> {
        // A queue's writes land before its next submission: what is recorded
        // but not yet submitted must go first, or it would see these goals.
        self.flush()?;
        self.ctx
            .queue
            .write_buffer(&self.buffers.goals, 0, bytemuck::cast_slice(goals));
        Ok(())
    }

    fn nominal_costs(&mut self) -> Result<Vec<f32>, Error> {
        let p = rollout_params(&self.planner.setup, self.pairs, self.config, 1, 0);
        let steps = self.config.horizon * self.config.control_skip.max(1);
        self.encode_rollout(p, self.pairs, steps)?;
        self.flush()?;
        read(self.ctx, &self.buffers.costs, self.pairs)
    }

    fn executed(mut self) -> Result<Executed, Error> {
        self.flush()?;
        let (pairs, q) = (self.pairs, self.executed);
        let nv = self.planner.setup.sizes.nv;
        let b = &self.buffers;
        let wrists = read(self.ctx, &b.executed, pairs * q * 6)?;
        let final_states = read(self.ctx, &b.current, pairs * 2 * nv)?;
        let costs = pair_major(&read(self.ctx, &b.executed_costs, pairs * q)?, pairs, q, 1);
        let states = match &b.executed_states {
            Some(kept) => Some(pair_major(
                &read(self.ctx, kept, pairs * q * 2 * nv)?,
                pairs,
                q,
                2 * nv,
            )),
            None => None,
        };
        Ok(Executed {
            wrists,
            final_states,
            costs,
            states,
        })
    }
}

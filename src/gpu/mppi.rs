//! The MPPI kernels' host: compiles `shaders/mppi.wgsl`'s three entry points
//! (the softmax weights of each pair's rollout costs, the nominal's update
//! from the weighted noise, the warm start's shift), binds their buffers and
//! records their dispatches into a caller's command encoder. The planner's
//! loop runs them after each batch of [`super::rollout`] rollouts; the CPU
//! mirror of the same kernels is [`super::mirror::mppi`].

use wgpu::util::DeviceExt;

use super::buffers::{bind_buffers, storage_entry, uniform_entry};
use super::context::GpuContext;
use super::layout::MppiParams;
use crate::error::Error;
use crate::model::Model;

/// Threads per workgroup (`@workgroup_size` in `shaders/mppi.wgsl`).
const WORKGROUP: u32 = 64;

/// One of the kernels' entry points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MppiPass {
    /// `mppi_weights`: one invocation per pair.
    Weights,
    /// `mppi_update`: one per (pair, control, actuator).
    Update,
    /// `mppi_shift`: one per (pair, control, actuator).
    Shift,
}

impl MppiPass {
    /// Its invocations for parameters `mp`.
    fn invocations(self, mp: &MppiParams) -> u32 {
        match self {
            MppiPass::Weights => mp.pairs,
            MppiPass::Update | MppiPass::Shift => mp.pairs * mp.horizon * mp.nu,
        }
    }
}

/// The device buffers the kernels bind (see `shaders/mppi.wgsl`).
pub struct MppiBuffers<'a> {
    /// Per actuator: noise σ, ctrl lower, ctrl upper, ctrl limited (1 or 0);
    /// [`pack_actuators`].
    pub actuators: &'a wgpu::Buffer,
    /// Per rollout (pairs × samples): its cost.
    pub costs: &'a wgpu::Buffer,
    /// Per rollout: its normalised weight.
    pub weights: &'a wgpu::Buffer,
    /// Nominal controls: per pair, horizon × nu.
    pub nominal: &'a wgpu::Buffer,
    /// The shift's output: per pair, horizon × nu.
    pub shifted: &'a wgpu::Buffer,
}

/// The kernels' per-actuator table: noise σ (the same as the rollouts'),
/// control range and whether it is clamped to it, for `model`'s actuators
/// with noise `noise`.
pub fn pack_actuators(model: &Model, noise: &[f64]) -> Vec<[f32; 4]> {
    model
        .actuators
        .iter()
        .zip(noise)
        .map(|(a, &sigma)| {
            let (lo, hi) = a.ctrlrange.unwrap_or((0.0, 0.0));
            [
                sigma as f32,
                lo as f32,
                hi as f32,
                if a.ctrlrange.is_some() { 1.0 } else { 0.0 },
            ]
        })
        .collect()
}

/// The MPPI kernels compiled on a device.
pub struct MppiKernel {
    layout: wgpu::BindGroupLayout,
    weights: wgpu::ComputePipeline,
    update: wgpu::ComputePipeline,
    shift: wgpu::ComputePipeline,
}

impl MppiKernel {
    /// Compiles the three entry points.
    pub fn new(ctx: &GpuContext) -> Result<MppiKernel, Error> {
        let source = super::shaders::source("mppi")?;
        super::shaders::validate("mppi")?;
        let device = &ctx.device;
        ctx.checked("mppi", || {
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
            MppiKernel {
                layout,
                weights: make("mppi_weights"),
                update: make("mppi_update"),
                shift: make("mppi_shift"),
            }
        })
    }

    fn pipeline(&self, pass: MppiPass) -> &wgpu::ComputePipeline {
        match pass {
            MppiPass::Weights => &self.weights,
            MppiPass::Update => &self.update,
            MppiPass::Shift => &self.shift,
        }
    }

    /// Records `passes`, in order, with parameters `mp` on buffers `bufs`;
    /// returns the parameters' uniform buffer, to be kept until the encoder
    /// is submitted.
    pub fn encode(
        &self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        bufs: &MppiBuffers,
        mp: MppiParams,
        passes: &[MppiPass],
    ) -> Result<wgpu::Buffer, Error> {
        let uniform = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mppi params"),
                contents: bytemuck::bytes_of(&mp),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let bind = ctx.checked("mppi", || {
            let buffers = [
                &uniform,
                bufs.actuators,
                bufs.costs,
                bufs.weights,
                bufs.nominal,
                bufs.shifted,
            ];
            bind_buffers(&ctx.device, &self.layout, "mppi", &buffers)
        })?;
        for &pass in passes {
            let mut compute = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("mppi"),
                timestamp_writes: None,
            });
            compute.set_pipeline(self.pipeline(pass));
            compute.set_bind_group(0, &bind, &[]);
            compute.dispatch_workgroups(pass.invocations(&mp).div_ceil(WORKGROUP), 1, 1);
        }
        Ok(uniform)
    }
}

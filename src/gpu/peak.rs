//! The device's arithmetic peak: `shaders/peak.wgsl` (eight independent
//! vec4 multiply-add chains per invocation, fused with `fma()` in one entry
//! point and written `a * m + c` in the other) timed on the adapter, the
//! faster kept, its operations counted from its code by [`super::flops`],
//! for the roofline `bodygen bench` reports (the rollout kernel's GFLOP/s
//! as a share of this).

use std::time::Instant;

use super::buffers::{bind_buffers, read, storage_entry};
use super::context::GpuContext;
use super::flops::Counter;
use crate::error::Error;

/// Invocations per workgroup (`@workgroup_size` in the kernel).
const WORKGROUP: u32 = 64;

/// The peak kernel's entry points: the same operations, fused and not.
pub const ENTRY_POINTS: [&str; 2] = ["fma_chains", "mul_add_chains"];

/// What a peak measurement gave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    /// The faster entry point.
    pub entry_point: &'static str,
    /// Invocations dispatched.
    pub invocations: u32,
    /// Floating-point operations of one invocation (counted from the kernel).
    pub flops_per_invocation: u64,
    /// Median seconds of the timed dispatches.
    pub seconds: f64,
    /// Floating-point operations per second / 1e9.
    pub gflops: f64,
}

/// The operations of one invocation of the peak kernel's `entry_point`, from its code.
pub fn flops_per_invocation(entry_point: &str) -> Result<u64, Error> {
    let (module, info) = super::shaders::validate("peak")?;
    let count = Counter::new(&module, &info).function(entry_point)?;
    if count.unresolved_loops > 0 {
        return Err(Error::Gpu(
            "the peak kernel's loop has no countable trip count".into(),
        ));
    }
    Ok(count.flops)
}

/// Times `invocations` invocations of each entry point of the peak kernel
/// (median of `repeats` after a warm-up) and keeps the faster.
pub fn measure(ctx: &GpuContext, invocations: u32, repeats: usize) -> Result<Peak, Error> {
    let mut best: Option<Peak> = None;
    for entry_point in ENTRY_POINTS {
        let p = measure_entry(ctx, entry_point, invocations, repeats)?;
        if best.is_none_or(|b| p.gflops > b.gflops) {
            best = Some(p);
        }
    }
    best.ok_or_else(|| Error::Gpu("the peak kernel has no entry point".into()))
}

fn measure_entry(
    ctx: &GpuContext,
    entry_point: &'static str,
    invocations: u32,
    repeats: usize,
) -> Result<Peak, Error> {
    let groups = invocations.div_ceil(WORKGROUP).max(1);
    if groups > ctx.device.limits().max_compute_workgroups_per_dimension {
        return Err(Error::Usage(format!(
            "peak: {invocations} invocations need {groups} workgroups, more than the adapter dispatches at once"
        )));
    }
    let flops = flops_per_invocation(entry_point)?;
    let source = super::shaders::source("peak")?;
    let device = &ctx.device;
    let (pipeline, layout) = ctx.checked("peak", || {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("peak"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("peak"),
            entries: &[storage_entry(0, false)],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("peak"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("peak"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(entry_point),
            compilation_options: Default::default(),
            cache: None,
        });
        (pipeline, layout)
    })?;
    let n = groups * WORKGROUP;
    let sums = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("peak sums"),
        size: u64::from(n) * 16,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let bind = bind_buffers(device, &layout, "peak", &[&sums]);
    let run = || -> Result<f64, Error> {
        let t0 = Instant::now();
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("peak"),
        });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("peak"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(groups, 1, 1);
        }
        ctx.queue.submit([encoder.finish()]);
        // Reading one sum back waits for the dispatch to finish.
        let first = read(ctx, &sums, 4)?;
        if !first.iter().all(|x| x.is_finite()) {
            return Err(Error::Gpu(format!(
                "peak kernel: sums {first:?} are not finite"
            )));
        }
        Ok(t0.elapsed().as_secs_f64())
    };
    run()?;
    let mut times = (0..repeats.max(1))
        .map(|_| run())
        .collect::<Result<Vec<f64>, Error>>()?;
    times.sort_by(f64::total_cmp);
    let seconds = times[times.len() / 2];
    Ok(Peak {
        entry_point,
        invocations: n,
        flops_per_invocation: flops,
        seconds,
        gflops: flops as f64 * f64::from(n) / seconds / 1e9,
    })
}

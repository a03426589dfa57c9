//! The rollout kernel's host: packs a batch of (start state × goal × sample)
//! noisy rollouts, dispatches `shaders/rollout.wgsl` (splitting batches larger
//! than the device's limits across dispatches; the noise is keyed by the
//! global rollout index, so the split changes nothing), and reads back costs,
//! wrist paths and, on request, final states. The same batch runs on the CPU
//! mirror with [`RolloutSetup::mirror`].

use wgpu::util::DeviceExt;

use super::buffers::{bind_resources, read, storage_entry, uniform_entry};
use super::context::GpuContext;
use super::layout::{
    FLAG_CONTACT, FLAG_EULERDAMP, FLAG_LIMIT, FLAG_STARTS_PER_PAIR, GpuModel, NONE, Params, Sizes,
};
use super::mirror;
use super::specialize::Block;
use crate::error::Error;
use crate::model::Model;
use crate::scene::wall::Wall;

/// Threads per workgroup (`@workgroup_size` in the kernel).
pub(crate) const WORKGROUP: u32 = 64;

/// One batch of rollouts: rollout `r = (item · goals + goal) · samples + sample`.
#[derive(Clone, Debug)]
pub struct RolloutBatch {
    /// Start states: per item, nv positions then nv velocities.
    pub starts: Vec<f32>,
    /// Goal positions (xyz), m, and the wrist each is for (w: `GOAL_*` of
    /// [`crate::gpu::layout`]);
    /// w < 0 marks a finished pair, whose rollouts leave every output as it was.
    pub goals: Vec<[f32; 4]>,
    /// Nominal controls: per (item, goal), horizon × nu.
    pub nominal: Vec<f32>,
    /// Rollouts per (item, goal).
    pub samples: u32,
    /// Steps per rollout.
    pub horizon: u32,
    /// Seed of the control noise.
    pub seed: u32,
    /// Cost weights p1 (wrist distance, per m), p2 (head height, per m),
    /// p3 (effort, per squared control), p4 (contact, per N), summed over steps.
    pub weights: [f32; 4],
    /// Cost p5 per physics step of each wrist's squared speed, per (m/s)².
    pub speed_weight: f32,
    /// Cost p6 per physics step of the idle wrist's squared speed relative
    /// to the platform, per (m/s)², for goals that name a wrist.
    pub idle_weight: f32,
    /// The sample that runs noise-free and whose wrist paths are recorded.
    pub path_sample: Option<u32>,
    /// Whether to read back every rollout's final state.
    pub final_states: bool,
    /// Physics steps each nominal control is held for (1: every step).
    pub control_skip: u32,
    /// Whether `starts` holds one state per (item, goal) pair instead of per item.
    pub starts_per_pair: bool,
}

/// What a batch produced.
#[derive(Clone, Debug, PartialEq)]
pub struct RolloutOutput {
    /// Per rollout, the summed cost.
    pub costs: Vec<f32>,
    /// Per (item, goal): horizon × (right wrist xyz, left wrist xyz), m (empty without `path_sample`).
    pub paths: Vec<f32>,
    /// Per rollout: nv positions then nv velocities (empty unless `final_states`).
    pub finals: Vec<f32>,
}

/// A model prepared for the kernel, with the fixed part of its parameters.
#[derive(Clone, Debug)]
pub struct RolloutSetup {
    /// The packed model.
    pub gpu_model: GpuModel,
    /// Its sizes.
    pub sizes: Sizes,
    /// Parameters that do not change between batches.
    pub base: Params,
    /// The value ensemble's packed weights (empty: none; see [`RolloutSetup::with_value`]).
    pub value_net: Vec<[f32; 4]>,
}

impl RolloutSetup {
    /// Prepares `model` (which needs sites `wrist_r`, `wrist_l` and `head`);
    /// `noise` is each actuator's control noise σ; `table_height` in m.
    pub fn new(model: &Model, noise: &[f64], table_height: f64) -> Result<RolloutSetup, Error> {
        let (gpu_model, sizes) = GpuModel::from_model(model, noise)?;
        let site = |name: &str| {
            let s = model.site_id(name).ok_or_else(|| {
                Error::Model(format!(
                    "model {} has no site \"{name}\" for the rollout costs",
                    model.name
                ))
            })?;
            let site = &model.sites[s];
            Ok::<_, Error>((
                site.body as u32,
                [site.pos.x as f32, site.pos.y as f32, site.pos.z as f32, 0.0],
            ))
        };
        let (wrist_r_body, wrist_r_pos) = site("wrist_r")?;
        let (wrist_l_body, wrist_l_pos) = site("wrist_l")?;
        let (head_body, head_pos) = site("head")?;
        // The body the left wrist's chain hangs from: the actor's platform.
        let mut root_body = wrist_l_body as usize;
        while root_body != 0 && model.bodies[root_body].parent != 0 {
            root_body = model.bodies[root_body].parent;
        }
        let o = &model.options;
        let damped = o.euler_damp && model.joints.iter().any(|j| j.damping > 0.0);
        let flags = if o.contact { FLAG_CONTACT } else { 0 }
            | if o.limit { FLAG_LIMIT } else { 0 }
            | if damped { FLAG_EULERDAMP } else { 0 };
        let g = if o.gravity_enabled {
            o.gravity
        } else {
            glam::DVec3::ZERO
        };
        let base = Params {
            nbody: sizes.nbody as u32,
            nv: sizes.nv as u32,
            nu: sizes.nu as u32,
            npair: sizes.npair as u32,
            flags,
            wrist_r_body,
            wrist_l_body,
            head_body,
            root_body: root_body as u32,
            timestep: o.timestep as f32,
            contact_k: o.contact_stiffness as f32,
            contact_c: o.contact_damping as f32,
            limit_k: o.limit_stiffness as f32,
            limit_b: o.limit_damping as f32,
            table_height: table_height as f32,
            gravity: [g.x as f32, g.y as f32, g.z as f32, 0.0],
            wrist_r_pos,
            wrist_l_pos,
            head_pos,
            ..Params::default()
        };
        let base = match Wall::find(model, table_height)? {
            Some(wall) => Params {
                wall_top: [wall.top.x as f32, wall.top.y as f32, wall.top.z as f32, 1.0],
                wall_normal: [wall.normal.x as f32, wall.normal.y as f32, 0.0, 0.0],
                wall_along: [
                    wall.along.x as f32,
                    wall.along.y as f32,
                    0.0,
                    wall.half_length as f32,
                ],
                ..base
            },
            None => base,
        };
        Ok(RolloutSetup {
            gpu_model,
            sizes,
            base,
            value_net: Vec::new(),
        })
    }

    /// Adds `weight` × the value ensemble's estimate of the cost to come to
    /// each rollout's cost at the end of its horizon.
    pub fn with_value(
        mut self,
        value: &crate::value::ValueEnsemble,
        weight: f32,
    ) -> Result<RolloutSetup, Error> {
        value.check("for the rollout kernel")?;
        let want = crate::value::feature_count(self.sizes.nv);
        if value.inputs() != want {
            return Err(Error::Model(format!(
                "value ensemble for {} \"{}\" takes {} features; this model has {} dofs, so {want}",
                value.meta.environment,
                value.meta.actor,
                value.inputs(),
                self.sizes.nv
            )));
        }
        if !weight.is_finite() {
            return Err(Error::Invalid(format!(
                "value weight {weight} is not finite"
            )));
        }
        self.value_net = value.pack();
        self.base.value_members = value.members.len() as u32;
        self.base.value_kappa = value.kappa;
        self.base.value_weight = weight;
        Ok(self)
    }

    /// The batch's parameters (offset and count set per dispatch), after checking its sizes.
    fn params(&self, batch: &RolloutBatch) -> Result<(Params, u32), Error> {
        let (nv, nu) = (self.sizes.nv, self.sizes.nu);
        let bad = |what: String| Error::Invalid(format!("rollout batch: {what}"));
        if batch.goals.is_empty() || batch.samples == 0 || batch.horizon == 0 {
            return Err(bad(
                "needs at least one goal, one sample and one step".into()
            ));
        }
        if nv == 0 || !batch.starts.len().is_multiple_of(2 * nv) || batch.starts.is_empty() {
            return Err(bad(format!(
                "{} start values is not a whole number of {}-value states",
                batch.starts.len(),
                2 * nv
            )));
        }
        let states = batch.starts.len() / (2 * nv);
        let goals = batch.goals.len();
        if batch.starts_per_pair && !states.is_multiple_of(goals) {
            return Err(bad(format!(
                "{states} start states is not a whole number per goal ({goals} goals)"
            )));
        }
        let items = if batch.starts_per_pair {
            states / goals
        } else {
            states
        };
        let expected = items * batch.goals.len() * batch.horizon as usize * nu;
        if batch.nominal.len() != expected {
            return Err(bad(format!(
                "{} nominal controls, expected {expected}",
                batch.nominal.len()
            )));
        }
        if let Some(i) = batch
            .starts
            .iter()
            .chain(&batch.nominal)
            .position(|x| !x.is_finite())
        {
            return Err(bad(format!(
                "value {i} of the start states and controls is not finite"
            )));
        }
        let total = items as u64 * batch.goals.len() as u64 * u64::from(batch.samples);
        let total = u32::try_from(total)
            .map_err(|_| bad(format!("{total} rollouts is more than 2³² − 1")))?;
        let mut p = self.base;
        p.horizon = batch.horizon;
        p.samples = batch.samples;
        p.goals = batch.goals.len() as u32;
        p.seed = batch.seed;
        p.weights = batch.weights;
        p.speed_weight = batch.speed_weight;
        p.idle_weight = batch.idle_weight;
        p.path_sample = batch.path_sample.unwrap_or(NONE);
        p.control_skip = batch.control_skip.max(1);
        if batch.starts_per_pair {
            p.flags |= FLAG_STARTS_PER_PAIR;
        }
        Ok((p, total))
    }

    fn paths_len(&self, batch: &RolloutBatch) -> usize {
        let states = batch.starts.len() / (2 * self.sizes.nv);
        let pairs = if batch.starts_per_pair {
            states
        } else {
            states * batch.goals.len()
        };
        if batch.path_sample.is_some() {
            pairs * batch.horizon as usize * 6
        } else {
            0
        }
    }

    /// Runs `batch` on the CPU mirror, split as the device would be.
    pub fn mirror(&self, batch: &RolloutBatch, split: Split) -> Result<RolloutOutput, Error> {
        let (params, total) = self.params(batch)?;
        let nv = self.sizes.nv;
        let mut out = RolloutOutput {
            costs: vec![f32::NAN; total as usize],
            paths: vec![f32::NAN; self.paths_len(batch)],
            finals: vec![f32::NAN; total as usize * 2 * nv],
        };
        for (offset, count) in chunks(total, split.rollouts) {
            let (o, c) = (offset as usize, count as usize);
            for (step_offset, steps) in
                chunks(batch.horizon * batch.control_skip.max(1), split.steps)
            {
                let p = Params {
                    rollout_offset: offset,
                    rollout_count: count,
                    step_offset,
                    steps,
                    ..params
                };
                let mut io = mirror::rollout::Buffers {
                    goals: &batch.goals,
                    starts: &batch.starts,
                    nominal: &batch.nominal,
                    costs: &mut out.costs[o..o + c],
                    paths: &mut out.paths,
                    states: &mut out.finals[o * 2 * nv..(o + c) * 2 * nv],
                    value_net: &self.value_net,
                };
                mirror::rollout::rollout(&p, &self.gpu_model, &mut io);
            }
        }
        if !batch.final_states {
            out.finals.clear();
        }
        Ok(out)
    }
}

/// How a batch is cut into dispatches: at most `rollouts` rollouts and
/// `steps` steps of the horizon each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Split {
    /// Rollouts per dispatch.
    pub rollouts: u32,
    /// Steps per dispatch.
    pub steps: u32,
}

impl Split {
    /// One dispatch for everything.
    pub const WHOLE: Split = Split {
        rollouts: u32::MAX,
        steps: u32::MAX,
    };
}

/// `(start, length)` pieces of `0..total`, each at most `size` long.
pub(crate) fn chunks(total: u32, size: u32) -> impl Iterator<Item = (u32, u32)> {
    let size = size.max(1);
    (0..total.div_ceil(size)).map(move |i| (i * size, size.min(total - i * size)))
}

/// The rollout kernel on a device, with its model uploaded.
pub struct RolloutKernel {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    model: wgpu::Buffer,
    value_net: wgpu::TextureView,
}

/// Texels per row of the value ensemble's texture (`VALUE_TEXTURE_WIDTH` of
/// `shaders/shared/value.wgsl`).
const VALUE_TEXTURE_WIDTH: usize = 1024;

/// The packed value ensemble as the kernel reads it: an RGBA32 float texture,
/// vec4 `i` at texel (i mod width, i / width), zero-padded; one zero texel
/// for a kernel without a value.
fn value_texture(ctx: &GpuContext, packed: &[[f32; 4]]) -> wgpu::TextureView {
    let (width, rows) = if packed.is_empty() {
        (1, 1)
    } else {
        (
            VALUE_TEXTURE_WIDTH,
            packed.len().div_ceil(VALUE_TEXTURE_WIDTH),
        )
    };
    let mut texels = vec![[0.0_f32; 4]; width * rows];
    texels[..packed.len()].copy_from_slice(packed);
    let size = wgpu::Extent3d {
        width: width as u32,
        height: rows as u32,
        depth_or_array_layers: 1,
    };
    let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("value ensemble"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Float,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    ctx.queue.write_texture(
        texture.as_image_copy(),
        bytemuck::cast_slice(&texels),
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(width as u32 * 16),
            rows_per_image: Some(rows as u32),
        },
        size,
    );
    texture.create_view(&wgpu::TextureViewDescriptor::default())
}

impl RolloutKernel {
    /// Compiles the kernel specialised to `setup`'s model and uploads the model.
    pub fn new(ctx: &GpuContext, setup: &RolloutSetup) -> Result<RolloutKernel, Error> {
        Self::with_specialised_blocks(ctx, setup, &Block::ALL)
    }

    /// Compiles the generic kernel, which walks `setup`'s model from its
    /// buffer, and uploads the model: the reference the specialised kernel
    /// is checked against. On a software adapter its loops count against
    /// the limit [`RolloutKernel::max_steps_per_dispatch`] sizes for the
    /// specialised kernel, so run it with a [`Split`] of one step.
    pub fn generic(ctx: &GpuContext, setup: &RolloutSetup) -> Result<RolloutKernel, Error> {
        Self::with_specialised_blocks(ctx, setup, &[])
    }

    /// Compiles the kernel with only `blocks` specialised to `setup`'s model
    /// (the rest generic) and uploads the model: to find which block's
    /// specialisation departs from the generic kernel.
    pub fn with_specialised_blocks(
        ctx: &GpuContext,
        setup: &RolloutSetup,
        blocks: &[Block],
    ) -> Result<RolloutKernel, Error> {
        super::shaders::validate("rollout")?;
        let source = super::specialize::specialize_blocks(
            &super::shaders::source("rollout")?,
            &setup.gpu_model,
            &setup.sizes,
            &setup.base,
            blocks,
        )?;
        super::shaders::validate_source("rollout (specialised)", &source)?;
        let device = &ctx.device;
        ctx.checked("rollout", || {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("rollout"),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
            let mut entries = vec![uniform_entry(0)];
            for b in 1..=4 {
                entries.push(storage_entry(b, true));
            }
            for b in 5..=7 {
                entries.push(storage_entry(b, false));
            }
            entries.push(wgpu::BindGroupLayoutEntry {
                binding: 8,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            });
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("rollout"),
                entries: &entries,
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("rollout"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("rollout"),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &[
                        ("NBODY", setup.sizes.nbody as f64),
                        ("NV", setup.sizes.nv as f64),
                        ("NU", setup.sizes.nu as f64),
                        ("NPAIR", setup.sizes.npair as f64),
                    ],
                    zero_initialize_workgroup_memory: false,
                },
                cache: None,
            });
            let model = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("rollout model"),
                contents: bytemuck::bytes_of(&setup.gpu_model),
                usage: wgpu::BufferUsages::STORAGE,
            });
            let value_net = value_texture(ctx, &setup.value_net);
            RolloutKernel {
                pipeline,
                layout,
                model,
                value_net,
            }
        })
    }

    /// The most rollouts one dispatch can take on this device.
    pub fn max_rollouts_per_dispatch(ctx: &GpuContext, setup: &RolloutSetup) -> u32 {
        let by_groups = ctx
            .limits
            .max_compute_workgroups_per_dimension
            .saturating_mul(WORKGROUP);
        let binding = ctx
            .limits
            .max_storage_buffer_binding_size
            .min(ctx.limits.max_buffer_size);
        let per_rollout = 4 * 2 * setup.sizes.nv as u64;
        by_groups.min(u32::try_from(binding / per_rollout).unwrap_or(u32::MAX))
    }

    /// Steps per dispatch this adapter can run: llvmpipe stops every loop of
    /// an invocation once all its loops together have iterated 65535 times
    /// (Mesa's `LP_MAX_TGSI_LOOP_ITERATIONS`). Per physics step the
    /// specialised kernel loops at most once for the step, once for its
    /// control interval, and in the contacts once per pair near a box and
    /// once more, each of those passes with up to 25 of the search along a
    /// capsule (a loop runs a first pass even with every lane masked), so
    /// there the horizon is cut to stay well inside that; elsewhere it runs
    /// in one go.
    pub fn max_steps_per_dispatch(ctx: &GpuContext, setup: &RolloutSetup) -> u32 {
        let software = ctx.info.driver.to_lowercase().contains("llvmpipe")
            || ctx.info.name.to_lowercase().contains("llvmpipe");
        let npair = setup.sizes.npair as u32;
        let contacts = if npair > 0 { 26 * (npair + 1) } else { 0 };
        let per_step = 2 + contacts;
        if software {
            (40_000 / per_step).max(1)
        } else {
            u32::MAX
        }
    }

    /// Runs `batch`; `split` caps the rollouts and steps per dispatch below
    /// the device's own caps (the results do not depend on it).
    pub fn run(
        &self,
        ctx: &GpuContext,
        setup: &RolloutSetup,
        batch: &RolloutBatch,
        split: Option<Split>,
    ) -> Result<RolloutOutput, Error> {
        let (params, total) = setup.params(batch)?;
        let nv = setup.sizes.nv;
        let device = &ctx.device;
        let split = split.unwrap_or(Split::WHOLE);
        let per = Self::max_rollouts_per_dispatch(ctx, setup)
            .min(split.rollouts)
            .clamp(1, total);
        let steps = Self::max_steps_per_dispatch(ctx, setup)
            .min(split.steps)
            .max(1);
        let paths_len = setup.paths_len(batch);
        let init = |label: &str, data: &[u8], usage: wgpu::BufferUsages| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: data,
                usage,
            })
        };
        let nan = |n: usize| vec![f32::NAN; n.max(4)];
        let storage = wgpu::BufferUsages::STORAGE;
        let out_usage = storage | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
        let (goals, starts, nominal, costs, paths, states) = ctx.checked("rollout", || {
            (
                init("goals", bytemuck::cast_slice(&batch.goals), storage),
                init("starts", bytemuck::cast_slice(&batch.starts), storage),
                init("nominal", bytemuck::cast_slice(&batch.nominal), storage),
                init("costs", bytemuck::cast_slice(&nan(per as usize)), out_usage),
                init("paths", bytemuck::cast_slice(&nan(paths_len)), out_usage),
                init(
                    "states",
                    bytemuck::cast_slice(&nan(per as usize * 2 * nv)),
                    out_usage,
                ),
            )
        })?;
        let mut out = RolloutOutput {
            costs: Vec::with_capacity(total as usize),
            paths: Vec::new(),
            finals: Vec::with_capacity(if batch.final_states {
                total as usize * 2 * nv
            } else {
                0
            }),
        };
        for (offset, count) in chunks(total, per) {
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("rollout"),
            });
            let bufs = RolloutBuffers {
                goals: &goals,
                starts: &starts,
                nominal: &nominal,
                costs: &costs,
                paths: &paths,
                states: &states,
            };
            let physics_steps = batch.horizon * batch.control_skip.max(1);
            let dispatch = Dispatch {
                params,
                offset,
                count,
                physics_steps,
                max_steps: steps,
            };
            let _uniforms = self.encode(ctx, &mut encoder, &bufs, dispatch)?;
            ctx.checked("rollout", || ctx.queue.submit([encoder.finish()]))?;
            out.costs.extend(read(ctx, &costs, count as usize)?);
            if batch.final_states {
                out.finals
                    .extend(read(ctx, &states, count as usize * 2 * nv)?);
            }
        }
        if paths_len > 0 {
            out.paths = read(ctx, &paths, paths_len)?;
        }
        Ok(out)
    }
}

/// The device buffers one rollout dispatch binds (see `shaders/rollout.wgsl`).
pub struct RolloutBuffers<'a> {
    /// Goal positions.
    pub goals: &'a wgpu::Buffer,
    /// Start states.
    pub starts: &'a wgpu::Buffer,
    /// Nominal controls.
    pub nominal: &'a wgpu::Buffer,
    /// Per-rollout costs (carried between step chunks).
    pub costs: &'a wgpu::Buffer,
    /// Recorded wrist paths.
    pub paths: &'a wgpu::Buffer,
    /// Per-rollout states (carried between step chunks).
    pub states: &'a wgpu::Buffer,
}

/// What one call of [`RolloutKernel::encode`] steps: rollouts
/// `offset..offset + count` over `physics_steps` steps with `params`, at
/// most `max_steps` per dispatch.
#[derive(Clone, Copy, Debug)]
pub struct Dispatch {
    /// The kernel's parameters (its rollout and step ranges are set per dispatch).
    pub params: Params,
    /// The first rollout.
    pub offset: u32,
    /// Rollouts.
    pub count: u32,
    /// Physics steps in all.
    pub physics_steps: u32,
    /// The most physics steps one dispatch takes.
    pub max_steps: u32,
}

impl RolloutKernel {
    /// Records the dispatches of `dispatch`; returns the uniform buffers, to
    /// be kept until the encoder is submitted.
    pub fn encode(
        &self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        bufs: &RolloutBuffers,
        dispatch: Dispatch,
    ) -> Result<Vec<wgpu::Buffer>, Error> {
        let Dispatch {
            params,
            offset,
            count,
            physics_steps,
            max_steps,
        } = dispatch;
        let device = &ctx.device;
        let mut uniforms = Vec::new();
        for (step_offset, n) in chunks(physics_steps, max_steps) {
            let p = Params {
                rollout_offset: offset,
                rollout_count: count,
                step_offset,
                steps: n,
                ..params
            };
            let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("rollout params"),
                contents: bytemuck::bytes_of(&p),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let bind = ctx.checked("rollout", || {
                let buffers = [
                    &uniform,
                    &self.model,
                    bufs.goals,
                    bufs.starts,
                    bufs.nominal,
                    bufs.costs,
                    bufs.paths,
                    bufs.states,
                ];
                let mut resources: Vec<wgpu::BindingResource> =
                    buffers.iter().map(|b| b.as_entire_binding()).collect();
                resources.push(wgpu::BindingResource::TextureView(&self.value_net));
                bind_resources(device, &self.layout, "rollout", resources)
            })?;
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("rollout"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &bind, &[]);
                pass.dispatch_workgroups(count.div_ceil(WORKGROUP), 1, 1);
            }
            uniforms.push(uniform);
        }
        Ok(uniforms)
    }
}

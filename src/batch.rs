//! Rollouts of given controls from given start states, many at once, the
//! way `mujoco.rollout` hands them out: the caller owns the controls (no
//! planner noise, no MPPI), and gets back each rollout's final state, its
//! wrist path and (from the kernel or its mirror) the planner's cost of it.
//!
//! Three backends run the same batch: the WGSL rollout kernel on a device,
//! the kernel's CPU mirror (the same f32 arithmetic, step for step), and the
//! f64 CPU reference of [`crate::dynamics`], which is what the kernel is
//! checked against. The reference has no planner cost: the cost is the
//! kernel's own (reach, head, effort, contact and speed terms in f32), so it
//! comes from the kernel or the mirror only.
//!
//! Layout of every array: rollout-major, C order. A state is nv positions
//! then nv velocities; controls are horizon × nu per rollout; a wrist path
//! is horizon × (right wrist xyz, left wrist xyz), m, after each step. The
//! paths are recorded on request: the kernel's six scattered stores per step
//! cost it about a fifth of its throughput on lavapipe.

use glam::DVec3;
use rayon::prelude::*;

use crate::dynamics::{Data, kinematics, step};
use crate::error::Error;
use crate::gpu::context::GpuContext;
use crate::gpu::rollout::{RolloutBatch, RolloutKernel, RolloutOutput, RolloutSetup, Split};
use crate::model::Model;

/// Which simulator runs a batch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// The rollout kernel on the device.
    Gpu,
    /// The kernel's CPU mirror (f32, one rollout after another).
    Mirror,
    /// The f64 CPU reference, rollouts spread over the cores.
    Reference,
}

impl Backend {
    /// `gpu`, `mirror` or `cpu` (the reference).
    pub fn named(name: &str) -> Result<Backend, Error> {
        match name {
            "gpu" => Ok(Backend::Gpu),
            "mirror" => Ok(Backend::Mirror),
            "cpu" | "reference" => Ok(Backend::Reference),
            other => Err(Error::Usage(format!(
                "backend \"{other}\": give gpu (the rollout kernel), mirror (its CPU mirror) or cpu (the f64 reference)"
            ))),
        }
    }
}

/// The cost's weights, as the planner's: p1 (wrist distance, per m), p2
/// (head height, per m), p3 (effort, per squared control), p4 (contact,
/// per N), and p5 (each wrist's squared speed, per (m/s)²), summed over steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostWeights {
    /// p1–p4.
    pub weights: [f32; 4],
    /// p5.
    pub speed: f32,
}

impl Default for CostWeights {
    fn default() -> CostWeights {
        let plan = crate::planner::PlanConfig::default();
        CostWeights {
            weights: plan.weights,
            speed: plan.speed_weight,
        }
    }
}

/// A batch of given controls.
#[derive(Clone, Debug)]
pub struct Controlled<'a> {
    /// Per rollout, nv positions then nv velocities.
    pub starts: &'a [f64],
    /// Per rollout, horizon × nu controls (held for one step each).
    pub controls: &'a [f64],
    /// Rollouts.
    pub rollouts: usize,
    /// Steps per rollout.
    pub horizon: usize,
    /// The point the cost's reach term measures the wrists against (world, m).
    pub goal: DVec3,
    /// The cost's weights.
    pub weights: CostWeights,
    /// Whether to record the wrist paths (writing them costs the kernel
    /// about a fifth of its throughput on lavapipe).
    pub record_wrists: bool,
}

/// What a batch gave.
#[derive(Clone, Debug, PartialEq)]
pub struct Rollouts {
    /// Per rollout, the final state (nv positions, nv velocities).
    pub finals: Vec<f64>,
    /// Per rollout, the summed cost (None from the reference).
    pub costs: Option<Vec<f64>>,
    /// Per rollout, horizon × 6 wrist coordinates, m (empty unless recorded).
    pub wrists: Vec<f64>,
}

/// A model made ready to run batches on: the kernel's packing (and, once a
/// device is given, its compiled kernel) is made once and reused.
pub struct Runner {
    model: Model,
    setup: RolloutSetup,
    kernel: Option<RolloutKernel>,
    sites: [usize; 2],
}

/// Most rollouts × steps of one batch (what 2 GiB of f32 controls hold for a 40-motor body).
pub const MAX_ROLLOUT_STEPS: usize = 1 << 24;

impl Runner {
    /// Prepares `model` (it needs sites `wrist_r`, `wrist_l` and `head`; see
    /// [`RolloutSetup::new`]); the kernel is compiled on the first GPU batch.
    pub fn new(model: &Model) -> Result<Runner, Error> {
        let noise = vec![0.0; model.nu()];
        let setup = RolloutSetup::new(model, &noise, crate::scene::TABLE_HEIGHT)?;
        let site = |name: &str| {
            model
                .site_id(name)
                .ok_or_else(|| Error::Model(format!("{}: no site \"{name}\"", model.name)))
        };
        Ok(Runner {
            model: model.clone(),
            sites: [site("wrist_r")?, site("wrist_l")?],
            setup,
            kernel: None,
        })
    }

    /// The model the batches run on.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Checks the batch's sizes and values against the model, naming what is wrong.
    fn check(&self, batch: &Controlled) -> Result<(), Error> {
        let (nv, nu) = (self.model.nv(), self.model.nu());
        let (n, h) = (batch.rollouts, batch.horizon);
        if n == 0 || h == 0 || n.saturating_mul(h) > MAX_ROLLOUT_STEPS {
            return Err(Error::Usage(format!(
                "a batch takes 1 or more rollouts of 1 or more steps, at most {MAX_ROLLOUT_STEPS} steps in all (given {n} × {h})"
            )));
        }
        if batch.starts.len() != n * 2 * nv {
            return Err(Error::Usage(format!(
                "initial_state: expected {n} × {} (nv {nv} positions, then nv velocities), given {} numbers",
                2 * nv,
                batch.starts.len()
            )));
        }
        if batch.controls.len() != n * h * nu {
            return Err(Error::Usage(format!(
                "control: expected {n} × {h} × {nu} (rollouts × steps × actuators), given {} numbers",
                batch.controls.len()
            )));
        }
        for (name, values, width) in [
            ("initial_state", batch.starts, 2 * nv),
            ("control", batch.controls, h * nu),
        ] {
            if let Some(i) = values.iter().position(|x| !x.is_finite()) {
                return Err(Error::Usage(format!(
                    "{name}: rollout {}, entry {} is {}",
                    i / width,
                    i % width,
                    values[i]
                )));
            }
        }
        let w = batch.weights;
        if !w.weights.iter().chain([&w.speed]).all(|x| x.is_finite()) || !batch.goal.is_finite() {
            return Err(Error::Usage(format!(
                "the cost's weights {:?}, speed weight {} and goal {} must be finite",
                w.weights, w.speed, batch.goal
            )));
        }
        Ok(())
    }

    /// Runs `batch` on `backend` (`ctx`: the device, needed for [`Backend::Gpu`]).
    pub fn run(
        &mut self,
        ctx: Option<&GpuContext>,
        backend: Backend,
        batch: &Controlled,
    ) -> Result<Rollouts, Error> {
        self.check(batch)?;
        match backend {
            Backend::Reference => self.reference(batch),
            Backend::Mirror => {
                let out = self
                    .setup
                    .mirror(&self.kernel_batch(batch)?, Split::WHOLE)?;
                self.unpack(out, batch.horizon)
            }
            Backend::Gpu => {
                let ctx = ctx.ok_or_else(|| {
                    Error::Gpu("the gpu backend needs a device; none was opened".into())
                })?;
                if self.kernel.is_none() {
                    self.kernel = Some(RolloutKernel::new(ctx, &self.setup)?);
                }
                let kernel_batch = self.kernel_batch(batch)?;
                let kernel = self.kernel.as_ref().expect("compiled just above");
                let out = kernel.run(ctx, &self.setup, &kernel_batch, None)?;
                self.unpack(out, batch.horizon)
            }
        }
    }

    /// The batch as the kernel takes it: one (item, goal) pair per rollout,
    /// one noise-free sample each, its path and final state read back.
    fn kernel_batch(&self, batch: &Controlled) -> Result<RolloutBatch, Error> {
        let f32s = |x: &[f64]| x.iter().map(|&v| v as f32).collect::<Vec<f32>>();
        let g = batch.goal;
        Ok(RolloutBatch {
            starts: f32s(batch.starts),
            goals: vec![[g.x as f32, g.y as f32, g.z as f32, 0.0]],
            nominal: f32s(batch.controls),
            samples: 1,
            horizon: u32::try_from(batch.horizon)
                .map_err(|_| Error::Usage(format!("horizon {} is too long", batch.horizon)))?,
            seed: 0,
            weights: batch.weights.weights,
            speed_weight: batch.weights.speed,
            idle_weight: 0.0,
            path_sample: batch.record_wrists.then_some(0),
            final_states: true,
            control_skip: 1,
            starts_per_pair: false,
        })
    }

    /// The kernel's output as f64, or an error naming the first rollout
    /// whose state or cost is not finite (the kernel carries on through a
    /// divergence where the reference stops).
    fn unpack(&self, out: RolloutOutput, horizon: usize) -> Result<Rollouts, Error> {
        let width = 2 * self.model.nv();
        let bad = out
            .finals
            .iter()
            .position(|x| !x.is_finite())
            .map(|i| i / width)
            .into_iter()
            .chain(out.costs.iter().position(|c| !c.is_finite()))
            .min();
        if let Some(i) = bad {
            return Err(Error::Model(format!(
                "simulation diverged: rollout {i}'s state or cost is not finite after its {horizon} steps on the kernel; lower the timestep or the actuator forces, or check its start state and controls"
            )));
        }
        let f64s = |x: Vec<f32>| x.into_iter().map(f64::from).collect::<Vec<f64>>();
        Ok(Rollouts {
            finals: f64s(out.finals),
            costs: Some(f64s(out.costs)),
            wrists: f64s(out.paths),
        })
    }

    /// The batch on the f64 reference, one rollout per task.
    fn reference(&self, batch: &Controlled) -> Result<Rollouts, Error> {
        let m = &self.model;
        let (nv, nu, h) = (m.nv(), m.nu(), batch.horizon);
        let per: Vec<(Vec<f64>, Vec<f64>)> = (0..batch.rollouts)
            .into_par_iter()
            .map(|i| -> Result<(Vec<f64>, Vec<f64>), Error> {
                let mut d = Data::new(m);
                let start = &batch.starts[i * 2 * nv..(i + 1) * 2 * nv];
                d.qpos.copy_from_slice(&start[..nv]);
                d.qvel.copy_from_slice(&start[nv..]);
                kinematics(m, &mut d);
                let mut wrists = Vec::with_capacity(if batch.record_wrists { h * 6 } else { 0 });
                for t in 0..h {
                    d.ctrl
                        .copy_from_slice(&batch.controls[(i * h + t) * nu..][..nu]);
                    step(m, &mut d)
                        .map_err(|e| Error::Model(format!("rollout {i}, step {t}: {e}")))?;
                    if batch.record_wrists {
                        for &s in &self.sites {
                            wrists.extend(d.site_xpos[s].to_array());
                        }
                    }
                }
                let state = d.qpos.iter().chain(&d.qvel).copied().collect();
                Ok((state, wrists))
            })
            .collect::<Result<_, _>>()?;
        let (finals, wrists): (Vec<Vec<f64>>, Vec<Vec<f64>>) = per.into_iter().unzip();
        Ok(Rollouts {
            finals: finals.concat(),
            costs: None,
            wrists: wrists.concat(),
        })
    }
}

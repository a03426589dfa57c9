//! The forward planner, `Plan(g, w, s)` of the paper: from start states, MPPI
//! plans a reach to every goal at once and executes it step by step; every
//! rollout of every (start, goal, sample) runs in one dispatch, and the MPPI
//! weights and updates run on the device too (`shaders/mppi.wgsl`); only the
//! executed wrist paths (and the final states, or where asked the state after
//! every executed control) come back.
//!
//! [`Planner`] holds the compiled kernels and checks what it is asked; the
//! loop itself is [`mppi_loop`], written once against a backend
//! (`backend`) that runs it on the device (`device`) or on the CPU mirrors
//! (`mirror`: [`Planner::plan_mirror`]). Its parameters are [`config`], its
//! result [`plan`].

mod backend;
pub mod config;
mod device;
mod for_scene;
pub mod goal;
mod mirror;
pub mod mppi_loop;
pub mod plan;
pub mod tempo;

pub use config::PlanConfig;
pub use for_scene::ValueChoice;
pub use mppi_loop::Finished;
pub use plan::{ExecutedStates, Plan, Reach, Wrist, best_of_restarts, closest_approach};
pub use tempo::{Onset, Tempo};

use crate::dynamics::{Data, kinematics};
use crate::error::Error;
use crate::gpu::context::GpuContext;
use crate::gpu::mppi::{MppiKernel, pack_actuators};
use crate::gpu::rollout::{RolloutKernel, RolloutSetup};
use crate::model::Model;
use crate::value::ValueEnsemble;

use device::DeviceBackend;
use mirror::MirrorBackend;
use tempo::References;

/// The pairs of one plan: pair `i` from `starts[i]` (positions then
/// velocities, one state per pair) toward `goals[i]`.
#[derive(Clone, Copy, Debug)]
pub struct Pairs<'a> {
    /// One start state per pair.
    pub starts: &'a [f32],
    /// One goal per pair: reach point xyz, m, and the wrist it is for
    /// ([`goal::goal`]).
    pub goals: &'a [[f32; 4]],
    /// The nominal controls each pair starts from (horizon × nu each,
    /// pair-major): the warm start of a plan that goes on from an earlier
    /// one ([`Plan::nominals`]); zero controls where `None`.
    pub nominals: Option<&'a [f32]>,
    /// Where each pair's reach began, for plans that start with it under
    /// way ([`Onset`]; read only with [`PlanConfig::tempo`]); where `None`,
    /// each reach begins at its start state.
    pub onsets: Option<&'a [Onset]>,
}

impl<'a> Pairs<'a> {
    /// Pairs from zero controls, each reach beginning at its start state.
    pub fn new(starts: &'a [f32], goals: &'a [[f32; 4]]) -> Pairs<'a> {
        Pairs {
            starts,
            goals,
            nominals: None,
            onsets: None,
        }
    }
}

/// A model ready to plan on a device.
pub struct Planner {
    /// The rollout setup (model and fixed parameters).
    pub setup: RolloutSetup,
    /// The model it plans for: what its states are poses of.
    model: Model,
    rollout: RolloutKernel,
    mppi: MppiKernel,
    /// The MPPI kernels' per-actuator table ([`pack_actuators`]).
    actuators: Vec<[f32; 4]>,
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
        config.check()?;
        let noise = config.actuator_noise(model);
        let mut setup = RolloutSetup::new(model, &noise, table_height)?;
        if let Some(v) = value {
            setup = setup.with_value(v, config.value_weight)?;
        }
        let rollout = RolloutKernel::new(ctx, &setup)?;
        let mppi = MppiKernel::new(ctx)?;
        let actuators = pack_actuators(model, &noise);
        Ok(Planner {
            setup,
            model: model.clone(),
            rollout,
            mppi,
            actuators,
        })
    }

    /// The model it plans for (an actor in its scene): its states are this
    /// model's poses and velocities.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Refuses what cannot be planned (`starts` not whole states, no goals,
    /// an unusable `config`, values not finite, a goal whose w names no wrist,
    /// the finished mark included); else the pairs of every start with every goal.
    fn check(
        &self,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
    ) -> Result<usize, Error> {
        let nv = self.setup.sizes.nv;
        if goals.is_empty() || starts.is_empty() || !starts.len().is_multiple_of(2 * nv) {
            return Err(Error::Invalid(format!(
                "plan: {} start values for {nv}-dof states and {} goals",
                starts.len(),
                goals.len()
            )));
        }
        config.check()?;
        if let Some(i) = starts.iter().position(|x| !x.is_finite()) {
            return Err(Error::Invalid(format!(
                "plan: start value {i} is not finite"
            )));
        }
        if let Some(i) = goals.iter().flatten().position(|x| !x.is_finite()) {
            return Err(Error::Invalid(format!(
                "plan: goal {} is not finite",
                i / 4
            )));
        }
        // w names the wrist; the kernel reads w < 0 as a finished pair's mark.
        for (i, g) in goals.iter().enumerate() {
            goal::hand_of(g).map_err(|e| Error::Invalid(format!("plan: goal {i}: {e}")))?;
        }
        Ok(starts.len() / (2 * nv) * goals.len())
    }

    /// [`Planner::check`] for pairs: one start state per goal; the pairs.
    fn check_pairs(
        &self,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
    ) -> Result<usize, Error> {
        self.check(starts, goals, config)?;
        let nv = self.setup.sizes.nv;
        if starts.len() != goals.len() * 2 * nv {
            return Err(Error::Invalid(format!(
                "plan: {} start states for {} goals; pairs need one of each",
                starts.len() / (2 * nv),
                goals.len()
            )));
        }
        Ok(goals.len())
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

    /// [`Planner::plan`], keeping beside the plan every pair's state after
    /// each executed control (the executed reach's poses; one more copy per
    /// control on the device). The plan is [`Planner::plan`]'s bit for bit.
    pub fn plan_with_states(
        &self,
        ctx: &GpuContext,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
    ) -> Result<(Plan, ExecutedStates), Error> {
        let (per_pair, pair_goals) = self.pairs_of(starts, goals)?;
        self.plan_pairs_with_states(ctx, &per_pair, None, &pair_goals, config, None)
    }

    /// Degrees of freedom and actuators.
    fn sizes(&self) -> (usize, usize) {
        (self.setup.sizes.nv, self.setup.sizes.nu)
    }

    /// Where `config.tempo` asks for it, the reference each pair's goal
    /// moves along: from its reach's onset where `onsets` gives it, else
    /// from its wrists at its start state (`starts`, one per pair).
    fn references(
        &self,
        starts: &[f32],
        goals: &[[f32; 4]],
        onsets: Option<&[Onset]>,
        config: &PlanConfig,
    ) -> Option<References> {
        let tempo = config.tempo?;
        let model = &self.model;
        let control_dt = config.control_skip.max(1) as f32 * model.options.timestep as f32;
        if let Some(onsets) = onsets {
            return Some(References::under_way(tempo, onsets, goals, control_dt));
        }
        // The wrists where the kernel's cost takes them: a site's body frame and offset.
        let base = &self.setup.base;
        let site = |d: &Data, body: u32, pos: [f32; 4]| {
            let b = body as usize;
            (d.xpos[b] + d.xmat[b] * glam::Vec3::from_slice(&pos[..3]).as_dvec3()).as_vec3()
        };
        let nv = self.setup.sizes.nv;
        let mut d = Data::new(model);
        let wrists: Vec<[glam::Vec3; 2]> = starts
            .chunks(2 * nv)
            .map(|state| {
                for (q, &x) in d.qpos.iter_mut().zip(&state[..nv]) {
                    *q = x as f64;
                }
                kinematics(model, &mut d);
                [
                    site(&d, base.wrist_r_body, base.wrist_r_pos),
                    site(&d, base.wrist_l_body, base.wrist_l_pos),
                ]
            })
            .collect();
        Some(References::new(tempo, &wrists, goals, control_dt))
    }

    /// The MPPI loop on `backend`, whose pairs are `pairs`, the goals
    /// moving where `config.tempo` asks.
    fn run_loop<B: backend::MppiBackend>(
        &self,
        backend: B,
        pairs: Pairs<'_>,
        config: &PlanConfig,
        finished: Option<&mut Finished<'_>>,
    ) -> Result<(Plan, Option<ExecutedStates>), Error> {
        let references = self.references(pairs.starts, pairs.goals, pairs.onsets, config);
        mppi_loop::plan(
            backend,
            pairs.goals,
            references.as_ref(),
            config,
            self.sizes(),
            finished,
        )
    }

    /// Refuses nominal controls that are not `pairs` × horizon × nu finite numbers.
    fn check_nominals(
        &self,
        nominals: &[f32],
        pairs: usize,
        config: &PlanConfig,
    ) -> Result<(), Error> {
        let (h, nu) = (config.horizon as usize, self.setup.sizes.nu);
        if nominals.len() != pairs * h * nu {
            return Err(Error::Invalid(format!(
                "plan: {} nominal controls for {pairs} pairs of {h} controls × {nu} actuators",
                nominals.len()
            )));
        }
        if let Some(i) = nominals.iter().position(|x| !x.is_finite()) {
            return Err(Error::Invalid(format!(
                "plan: nominal control {} of pair {} (control {}, actuator {}) is not finite",
                i,
                i / (h * nu),
                i / nu % h,
                i % nu
            )));
        }
        Ok(())
    }

    /// [`Planner::check_pairs`], the nominal controls the pairs start from
    /// where there are any ([`Planner::check_nominals`]) and their reaches'
    /// onsets where given: what the device's plan and its mirror both refuse.
    fn check_pairs_from(&self, pairs: Pairs<'_>, config: &PlanConfig) -> Result<usize, Error> {
        let n = self.check_pairs(pairs.starts, pairs.goals, config)?;
        if let Some(nominals) = pairs.nominals {
            self.check_nominals(nominals, n, config)?;
        }
        if let Some(onsets) = pairs.onsets {
            if onsets.len() != n {
                return Err(Error::Invalid(format!(
                    "plan: {} reach onsets for {n} pairs",
                    onsets.len()
                )));
            }
            if let Some((i, o)) = onsets
                .iter()
                .enumerate()
                .find(|(_, o)| !(o.from.is_finite() && o.elapsed >= 0.0 && o.elapsed.is_finite()))
            {
                return Err(Error::Invalid(format!(
                    "plan: pair {i}'s reach began at {:?} m, {} s before its start \
                     (a finite place, a finite time of at least 0 s)",
                    o.from.to_array(),
                    o.elapsed
                )));
            }
        }
        Ok(n)
    }

    /// Every (start, goal) pair's start state and goal, start-major.
    fn pairs_of(
        &self,
        starts: &[f32],
        goals: &[[f32; 4]],
    ) -> Result<(Vec<f32>, Vec<[f32; 4]>), Error> {
        let nv = self.setup.sizes.nv;
        if goals.is_empty() || starts.is_empty() || !starts.len().is_multiple_of(2 * nv) {
            return Err(Error::Invalid(format!(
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
        self.plan_pairs_of(ctx, Pairs::new(starts, goals), config, None, false)
            .map(|(plan, _)| plan)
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
        self.plan_pairs_of(
            ctx,
            Pairs::new(starts, goals),
            config,
            Some(finished),
            false,
        )
        .map(|(plan, _)| plan)
    }

    /// [`Planner::plan_pairs`] (or, with `finished`,
    /// [`Planner::plan_pairs_until`]) where pair `i` starts from the nominal
    /// controls `nominals[i]` (horizon × nu each, pair-major) instead of
    /// zero controls: the warm start of a plan that goes on from where an
    /// earlier one along the same reach left off ([`Plan::nominals`]).
    pub fn plan_pairs_from(
        &self,
        ctx: &GpuContext,
        starts: &[f32],
        nominals: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
        finished: Option<&mut Finished<'_>>,
    ) -> Result<Plan, Error> {
        let pairs = Pairs {
            nominals: Some(nominals),
            ..Pairs::new(starts, goals)
        };
        self.plan_pairs_of(ctx, pairs, config, finished, false)
            .map(|(plan, _)| plan)
    }

    /// [`Planner::plan_pairs_from`] (from zero controls where `nominals` is
    /// `None`), keeping beside the plan every pair's state after each
    /// executed control, as [`Planner::plan_with_states`] does: the plan is
    /// the one without them bit for bit.
    pub fn plan_pairs_with_states(
        &self,
        ctx: &GpuContext,
        starts: &[f32],
        nominals: Option<&[f32]>,
        goals: &[[f32; 4]],
        config: &PlanConfig,
        finished: Option<&mut Finished<'_>>,
    ) -> Result<(Plan, ExecutedStates), Error> {
        let pairs = Pairs {
            nominals,
            ..Pairs::new(starts, goals)
        };
        let (plan, states) = self.plan_pairs_of(ctx, pairs, config, finished, true)?;
        Ok((plan, states.expect("the backend keeps the states")))
    }

    /// Every pair of `pairs` planned on the device (each pair stopping
    /// where `finished` says, as in [`Planner::plan_pairs_until`]); with
    /// `keep_states`, the state after each executed control beside the plan.
    /// The one entry that takes everything a plan of pairs can start from:
    /// nominal controls and reaches already under way ([`Pairs`]).
    pub fn plan_pairs_of(
        &self,
        ctx: &GpuContext,
        pairs: Pairs<'_>,
        config: &PlanConfig,
        finished: Option<&mut Finished<'_>>,
        keep_states: bool,
    ) -> Result<(Plan, Option<ExecutedStates>), Error> {
        self.check_pairs_from(pairs, config)?;
        let q = config.executed as usize;
        let mut backend = DeviceBackend::new(
            ctx,
            self,
            pairs.starts,
            pairs.nominals,
            pairs.goals,
            config,
            q,
            "plan",
        )?;
        if keep_states {
            backend = backend.keeping_states()?;
        }
        self.run_loop(backend, pairs, config, finished)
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
        self.check_pairs(starts, goals, config)?;
        let backend = DeviceBackend::new(ctx, self, starts, None, goals, config, 1, "improve")?;
        mppi_loop::improve(backend, config)
    }

    /// [`Planner::improved_costs`] on the CPU mirrors of the kernels.
    pub fn improved_costs_mirror(
        &self,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
    ) -> Result<Vec<f32>, Error> {
        self.check_pairs(starts, goals, config)?;
        let backend = MirrorBackend::new(self, starts, None, goals, config, 1);
        mppi_loop::improve(backend, config)
    }

    /// [`Planner::plan`] on the CPU mirrors of the kernels.
    pub fn plan_mirror(
        &self,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
    ) -> Result<Plan, Error> {
        Ok(self.run_mirror(starts, goals, config, None, false)?.0)
    }

    /// [`Planner::plan_with_states`] on the CPU mirrors of the kernels.
    pub fn plan_mirror_with_states(
        &self,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
    ) -> Result<(Plan, ExecutedStates), Error> {
        let (plan, states) = self.run_mirror(starts, goals, config, None, true)?;
        Ok((plan, states.expect("the backend keeps the states")))
    }

    /// [`Planner::plan_mirror`] where pair `i` (start-major) stops being
    /// planned as soon as `finished(i, wrists)` says so, as in
    /// [`Planner::plan_pairs_until`]: over each pair's `planned` controls the
    /// plan is [`Planner::plan_mirror`]'s bit for bit; after them its wrists
    /// and costs are NaN, and its final state is the one it had then.
    pub fn plan_mirror_until(
        &self,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
        finished: &mut Finished<'_>,
    ) -> Result<Plan, Error> {
        Ok(self
            .run_mirror(starts, goals, config, Some(finished), false)?
            .0)
    }

    /// [`Planner::plan_pairs_from`] on the CPU mirrors of the kernels: pair
    /// `i` from `starts[i]` and `nominals[i]` to `goals[i]`.
    pub fn plan_mirror_pairs_from(
        &self,
        starts: &[f32],
        nominals: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
        finished: Option<&mut Finished<'_>>,
    ) -> Result<Plan, Error> {
        let pairs = Pairs {
            nominals: Some(nominals),
            ..Pairs::new(starts, goals)
        };
        Ok(self.plan_mirror_pairs_of(pairs, config, finished, false)?.0)
    }

    /// [`Planner::plan_pairs_of`] on the CPU mirrors of the kernels.
    pub fn plan_mirror_pairs_of(
        &self,
        pairs: Pairs<'_>,
        config: &PlanConfig,
        finished: Option<&mut Finished<'_>>,
        keep_states: bool,
    ) -> Result<(Plan, Option<ExecutedStates>), Error> {
        self.check_pairs_from(pairs, config)?;
        let q = config.executed as usize;
        let mut backend =
            MirrorBackend::new(self, pairs.starts, pairs.nominals, pairs.goals, config, q);
        if keep_states {
            backend = backend.keeping_states();
        }
        self.run_loop(backend, pairs, config, finished)
    }

    /// Every start × goal planned on the mirrors; with `keep_states`, the
    /// state after each executed control beside the plan.
    fn run_mirror(
        &self,
        starts: &[f32],
        goals: &[[f32; 4]],
        config: &PlanConfig,
        finished: Option<&mut Finished<'_>>,
        keep_states: bool,
    ) -> Result<(Plan, Option<ExecutedStates>), Error> {
        self.check(starts, goals, config)?;
        let (per_pair, pair_goals) = self.pairs_of(starts, goals)?;
        let pairs = Pairs::new(&per_pair, &pair_goals);
        self.plan_mirror_pairs_of(pairs, config, finished, keep_states)
    }
}

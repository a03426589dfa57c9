//! The MPPI loop's backend on the CPU mirrors of the kernels
//! ([`crate::gpu::mirror`]): the same buffers as the device's, as vectors,
//! and the same kernels in the same order, so that a plan on the mirror can
//! be compared with the device's number by number.

use crate::error::Error;
use crate::gpu::layout::Params;
use crate::gpu::mirror;

use super::Planner;
use super::backend::{Executed, MppiBackend, mppi_params, rollout_params};
use super::config::PlanConfig;

/// One plan's buffers on the host, and the planner whose model it rolls out.
pub(super) struct MirrorBackend<'a> {
    planner: &'a Planner,
    config: &'a PlanConfig,
    pairs: usize,
    /// Executed controls per pair.
    executed: usize,
    /// Per pair: its goal (w < 0: finished).
    goals: Vec<[f32; 4]>,
    /// Per pair: the current state.
    current: Vec<f32>,
    nominal: Vec<f32>,
    costs: Vec<f32>,
    weights: Vec<f32>,
    paths: Vec<f32>,
    states: Vec<f32>,
    shifted: Vec<f32>,
    /// Per pair and executed control: the wrists.
    executed_wrists: Vec<f32>,
    /// Per pair and executed control: its running cost.
    executed_costs: Vec<f32>,
    /// Per pair and executed control: the state after it, where the plan
    /// keeps them (pair-major, as the device's reads back).
    executed_states: Option<Vec<f32>>,
}

impl<'a> MirrorBackend<'a> {
    /// The buffers of a plan of pair `i` from `starts[i]` to `goals[i]`, its
    /// nominal controls `nominals` (zero where `None`), with room for
    /// `executed` executed controls per pair.
    pub(super) fn new(
        planner: &'a Planner,
        starts: &[f32],
        nominals: Option<&[f32]>,
        goals: &[[f32; 4]],
        config: &'a PlanConfig,
        executed: usize,
    ) -> MirrorBackend<'a> {
        let pairs = goals.len();
        let (nv, nu) = (planner.setup.sizes.nv, planner.setup.sizes.nu);
        let (k, h) = (config.samples as usize, config.horizon as usize);
        MirrorBackend {
            planner,
            config,
            pairs,
            executed,
            goals: goals.to_vec(),
            current: starts.to_vec(),
            nominal: nominals.map_or_else(|| vec![0.0; pairs * h * nu], <[f32]>::to_vec),
            costs: vec![0.0; pairs * k],
            weights: vec![0.0; pairs * k],
            paths: vec![0.0; pairs * h * 6],
            states: vec![0.0; pairs * k * 2 * nv],
            shifted: vec![0.0; pairs * h * nu],
            executed_wrists: vec![0.0; pairs * executed * 6],
            executed_costs: vec![0.0; pairs * executed],
            executed_states: None,
        }
    }

    /// The same plan, also keeping every pair's state after each executed
    /// control.
    pub(super) fn keeping_states(mut self) -> MirrorBackend<'a> {
        let nv = self.planner.setup.sizes.nv;
        self.executed_states = Some(vec![0.0; self.pairs * self.executed * 2 * nv]);
        self
    }

    /// Rollouts `0..rollouts` with parameters `p` over `steps` physics steps
    /// from the current states.
    fn rollout(&mut self, p: Params, rollouts: usize, steps: u32) {
        let p = Params {
            rollout_offset: 0,
            rollout_count: rollouts as u32,
            step_offset: 0,
            steps,
            ..p
        };
        let mut io = mirror::rollout::Buffers {
            goals: &self.goals,
            starts: &self.current,
            nominal: &self.nominal,
            costs: &mut self.costs,
            paths: &mut self.paths,
            states: &mut self.states,
            value_net: &self.planner.setup.value_net,
        };
        mirror::rollout::rollout(&p, &self.planner.setup.gpu_model, &mut io);
    }

    fn mppi_params(&self, seed: u32) -> crate::gpu::layout::MppiParams {
        mppi_params(self.planner.setup.sizes.nu, self.pairs, self.config, seed)
    }
}

impl MppiBackend for MirrorBackend<'_> {
    fn iterate(&mut self, seed: u32) -> Result<(), Error> {
        let config = self.config;
        let p = rollout_params(
            &self.planner.setup,
            self.pairs,
            config,
            config.samples,
            seed,
        );
        let skip = config.control_skip.max(1);
        self.rollout(
            p,
            self.pairs * config.samples as usize,
            config.horizon * skip,
        );
        let mp = self.mppi_params(seed);
        mirror::mppi::mppi_weights(&mp, &self.costs, &mut self.weights);
        mirror::mppi::mppi_update(
            &mp,
            &self.planner.actuators,
            &self.weights,
            &mut self.nominal,
        );
        Ok(())
    }

    fn execute(&mut self, step: u32) -> Result<(), Error> {
        let (pairs, q) = (self.pairs, self.executed);
        let nv = self.planner.setup.sizes.nv;
        let h = self.config.horizon as usize;
        let p = Params {
            value_members: 0,
            ..rollout_params(&self.planner.setup, pairs, self.config, 1, 0)
        };
        self.rollout(p, pairs, self.config.control_skip.max(1));
        self.current.copy_from_slice(&self.states[..pairs * 2 * nv]);
        for pair in 0..pairs {
            self.executed_costs[pair * q + step as usize] = self.costs[pair];
            let to = (pair * q + step as usize) * 6;
            self.executed_wrists[to..to + 6]
                .copy_from_slice(&self.paths[pair * h * 6..pair * h * 6 + 6]);
            if let Some(kept) = &mut self.executed_states {
                let to = (pair * q + step as usize) * 2 * nv;
                kept[to..to + 2 * nv].copy_from_slice(&self.current[pair * 2 * nv..][..2 * nv]);
            }
        }
        Ok(())
    }

    fn shift(&mut self) -> Result<(), Error> {
        let mp = self.mppi_params(0);
        mirror::mppi::mppi_shift(&mp, &self.nominal, &mut self.shifted);
        self.nominal.copy_from_slice(&self.shifted);
        Ok(())
    }

    fn executed_wrists(&mut self) -> Result<Vec<f32>, Error> {
        Ok(self.executed_wrists.clone())
    }

    fn current_states(&mut self) -> Result<Vec<f32>, Error> {
        Ok(self.current.clone())
    }

    fn nominals(&mut self) -> Result<Vec<f32>, Error> {
        Ok(self.nominal.clone())
    }

    fn set_goals(&mut self, goals: &[[f32; 4]]) -> Result<(), Error> {
        self.goals.copy_from_slice(goals);
        Ok(())
    }

    fn nominal_costs(&mut self) -> Result<Vec<f32>, Error> {
        let p = rollout_params(&self.planner.setup, self.pairs, self.config, 1, 0);
        let steps = self.config.horizon * self.config.control_skip.max(1);
        self.rollout(p, self.pairs, steps);
        Ok(self.costs[..self.pairs].to_vec())
    }

    fn executed(self) -> Result<Executed, Error> {
        Ok(Executed {
            wrists: self.executed_wrists,
            final_states: self.current,
            costs: self.executed_costs,
            states: self.executed_states,
        })
    }
}

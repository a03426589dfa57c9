//! What the MPPI loop ([`super::mppi_loop`]) asks of whatever runs its
//! kernels: the device ([`super::device`], which records the kernels into
//! command buffers and reads back only what the loop asks for) or the CPU
//! mirrors ([`super::mirror`]). Both hold the same buffers: per pair its
//! current state, its nominal controls, and its executed wrists and costs so
//! far (and, where the plan keeps them, its state after each executed
//! control); the loop decides which seed each iteration draws and when a
//! pair is finished.

use crate::error::Error;
use crate::gpu::layout::{FLAG_STARTS_PER_PAIR, MppiParams, Params};
use crate::gpu::rollout::RolloutSetup;

use super::config::PlanConfig;

/// The kernels of one plan, run on the device or on the CPU mirrors.
pub(super) trait MppiBackend {
    /// One MPPI iteration drawing noise `seed`: K noisy rollouts of every
    /// pair's nominal from its current state, their weights, the nominal's update.
    fn iterate(&mut self, seed: u32) -> Result<(), Error>;
    /// Executes every pair's first nominal control, noise-free, for
    /// `control_skip` physics steps from its current state, which it
    /// replaces; records the wrists after it and its running cost as
    /// executed control `step` (and, where the plan keeps them, the state
    /// after it).
    fn execute(&mut self, step: u32) -> Result<(), Error>;
    /// The warm start: every pair's nominal shifted by one control, the last repeated.
    fn shift(&mut self) -> Result<(), Error>;
    /// Per pair and executed control: the wrists recorded so far (right xyz,
    /// left xyz, m; pair-major, all `executed` controls of each pair).
    fn executed_wrists(&mut self) -> Result<Vec<f32>, Error>;
    /// Per pair: its current state (positions, velocities).
    fn current_states(&mut self) -> Result<Vec<f32>, Error>;
    /// Per pair: its nominal controls (horizon × nu, pair-major).
    fn nominals(&mut self) -> Result<Vec<f32>, Error>;
    /// Replaces the goals with `goals` from the next iteration on, where w < 0
    /// marks a finished pair (its rollouts leave every output as it was).
    fn set_goals(&mut self, goals: &[[f32; 4]]) -> Result<(), Error>;
    /// Per pair: the noise-free cost of its nominal over the whole horizon,
    /// the value at its end included (nothing is executed).
    fn nominal_costs(&mut self) -> Result<Vec<f32>, Error>;
    /// Everything executed: the wrists, the current states, the running
    /// costs and, where the plan keeps them, the states after each executed
    /// control (pair-major).
    fn executed(self) -> Result<Executed, Error>;
}

/// What the loop's executed controls left in a backend's buffers.
pub(super) struct Executed {
    /// Per pair and executed control: right wrist xyz, left wrist xyz, m.
    pub wrists: Vec<f32>,
    /// Per pair: the state after its last executed control.
    pub final_states: Vec<f32>,
    /// Per pair and executed control: its running cost.
    pub costs: Vec<f32>,
    /// Per pair and executed control: the state after it (positions, then
    /// velocities); `None` where the plan does not keep them.
    pub states: Option<Vec<f32>>,
}

/// The rollout parameters of one MPPI iteration over `pairs` pairs (or, with
/// `samples` 1, of the execution), drawing noise `seed`.
pub(super) fn rollout_params(
    setup: &RolloutSetup,
    pairs: usize,
    config: &PlanConfig,
    samples: u32,
    seed: u32,
) -> Params {
    let mut p = setup.base;
    p.horizon = config.horizon;
    p.samples = samples;
    p.goals = pairs as u32;
    p.seed = seed;
    p.weights = config.weights;
    p.speed_weight = config.speed_weight;
    p.idle_weight = config.idle_weight;
    p.path_sample = 0;
    p.control_skip = config.control_skip.max(1);
    p.flags |= FLAG_STARTS_PER_PAIR;
    p.noise_pair_offset = config.noise_offset;
    p.noise_share = config.noise_share;
    p.antithetic = u32::from(config.antithetic);
    p.noise_knots = config.noise_knots;
    p
}

/// The MPPI kernels' parameters over `pairs` pairs of `nu` actuators, drawing noise `seed`.
pub(super) fn mppi_params(nu: usize, pairs: usize, config: &PlanConfig, seed: u32) -> MppiParams {
    MppiParams {
        pairs: pairs as u32,
        samples: config.samples,
        horizon: config.horizon,
        nu: nu as u32,
        seed,
        noise_free: 0,
        noise_pair_offset: config.noise_offset,
        noise_share: config.noise_share,
        lambda: config.lambda,
        relative_lambda: config.relative_lambda.unwrap_or(0.0),
        antithetic: u32::from(config.antithetic),
        noise_knots: config.noise_knots,
    }
}

//! The MPPI loop, written once for the device and the CPU mirrors (its
//! backends, [`super::backend::MppiBackend`]). Each executed step:
//! `iterations` × (K noisy rollouts of H controls from the current state of
//! every pair → softmax weights → nominal update), then the first control is
//! executed noise-free for `control_skip` physics steps and the nominal is
//! shifted (warm start). Where the caller asks, a pair stops being planned
//! as soon as its executed wrists say it is finished. Before each executed
//! step the loop gives up if its job has been interrupted
//! ([`crate::interrupt`]): a plan is seconds of device work.

use crate::error::Error;
use crate::gpu::mirror::math::hash32;

use super::backend::{Executed, MppiBackend};
use super::config::PlanConfig;
use super::goal::FINISHED;
use super::plan::{ExecutedStates, Plan};
use super::tempo::References;

/// Whether pair `i` (the first argument) has been planned far enough, given
/// its executed wrists so far ([`super::Planner::plan_pairs_until`]).
pub type Finished<'a> = dyn FnMut(usize, &[f32]) -> bool + 'a;

/// The noise seed of MPPI iteration `iteration` of executed step `step`.
fn seed_for(seed: u32, step: u32, iteration: u32) -> u32 {
    hash32(seed ^ hash32(step.wrapping_mul(0x9e37_79b9) ^ hash32(iteration)))
}

/// Plans `goals.len()` pairs (the backend's, whose goals are `goals`) for
/// `config.executed` controls, the goals moving along `references` where
/// given ([`PlanConfig::tempo`]); with `finished`, each pair stops being
/// planned once it says so, after an executed control (the executed wrists
/// are read back after each, the states only where some pair finishes). A
/// finished pair's later wrists and costs are NaN and its final state is the
/// one it had when it finished, its nominal the one it had then (`nv`
/// degrees of freedom, `nu` actuators). Beside the plan, the state after each
/// executed control where the backend keeps them (a finished pair's later
/// ones NaN).
pub(super) fn plan<B: MppiBackend>(
    mut backend: B,
    goals: &[[f32; 4]],
    references: Option<&References>,
    config: &PlanConfig,
    (nv, nu): (usize, usize),
    mut finished: Option<&mut Finished<'_>>,
) -> Result<(Plan, Option<ExecutedStates>), Error> {
    let pairs = goals.len();
    let q = config.executed as usize;
    // Per pair: controls planned, and the state after them once it is finished.
    let mut planned = vec![q; pairs];
    let mut finals: Vec<Option<Vec<f32>>> = vec![None; pairs];
    let mut final_nominals: Vec<Option<Vec<f32>>> = vec![None; pairs];
    let per_nominal = config.horizon as usize * nu;
    let mut marked = goals.to_vec();
    for step in 0..config.executed {
        crate::interrupt::check()?;
        if let Some(references) = references {
            backend.set_goals(&references.goals_for(step, &marked))?;
        }
        for it in 0..config.iterations {
            backend.iterate(seed_for(config.seed, step, it))?;
        }
        backend.execute(step)?;
        backend.shift()?;
        let Some(finished) = finished.as_mut() else {
            continue;
        };
        let wrists = backend.executed_wrists()?;
        let steps = step as usize + 1;
        let newly: Vec<usize> = (0..pairs)
            .filter(|&pair| {
                finals[pair].is_none() && finished(pair, &wrists[pair * q * 6..][..steps * 6])
            })
            .collect();
        if newly.is_empty() {
            continue;
        }
        let current = backend.current_states()?;
        let nominals = backend.nominals()?;
        for &pair in &newly {
            planned[pair] = steps;
            finals[pair] = Some(current[pair * 2 * nv..][..2 * nv].to_vec());
            final_nominals[pair] = Some(nominals[pair * per_nominal..][..per_nominal].to_vec());
            marked[pair][3] = FINISHED;
        }
        if finals.iter().all(Option::is_some) {
            break;
        }
        if references.is_none() {
            backend.set_goals(&marked)?;
        }
    }
    // A finished pair's rollouts leave its costs as they were, but the
    // update and the shift still run over it: its nominal is the one read
    // when it finished.
    let mut nominals = backend.nominals()?;
    for (pair, nominal) in final_nominals.into_iter().enumerate() {
        if let Some(nominal) = nominal {
            nominals[pair * per_nominal..][..per_nominal].copy_from_slice(&nominal);
        }
    }
    let Executed {
        mut wrists,
        mut final_states,
        mut costs,
        mut states,
    } = backend.executed()?;
    for (pair, state) in finals.into_iter().enumerate() {
        if let Some(state) = state {
            wrists[(pair * q + planned[pair]) * 6..(pair + 1) * q * 6].fill(f32::NAN);
            costs[pair * q + planned[pair]..(pair + 1) * q].fill(f32::NAN);
            final_states[pair * 2 * nv..][..2 * nv].copy_from_slice(&state);
            if let Some(states) = &mut states {
                states[(pair * q + planned[pair]) * 2 * nv..(pair + 1) * q * 2 * nv].fill(f32::NAN);
            }
        }
    }
    let plan = Plan {
        pairs,
        executed: q,
        planned,
        wrists,
        final_states,
        costs,
        nominals,
    };
    let states = states.map(|values| ExecutedStates {
        nv,
        executed: q,
        values,
    });
    Ok((plan, states))
}

/// `config.iterations` MPPI iterations improve every pair's zero nominal
/// (nothing is executed); per pair, the improved nominal's noise-free cost
/// over the horizon, the value at its end included.
pub(super) fn improve<B: MppiBackend>(
    mut backend: B,
    config: &PlanConfig,
) -> Result<Vec<f32>, Error> {
    for it in 0..config.iterations {
        crate::interrupt::check()?;
        backend.iterate(seed_for(config.seed, 0, it))?;
    }
    backend.nominal_costs()
}

//! Maximum-likelihood fits of one model to a set of answers.
//!
//! # The response model
//! An observer following a model answers target `r` of the `n` shown with
//! probability
//! `P(r) = (1 − ε) · softmax(−β · D)_r + ε / n`,
//! where `D` are the model's costs of the shown targets (see
//! [`super::stimuli`]) at its discrete parameter (α1, α2 or q), `β` its
//! inverse temperature (θ, β1, β2, β3) and `ε` a lapse rate (a guess at
//! random, which keeps one odd answer from ruling a model out).
//!
//! # The fit (the paper's "Model Fitting")
//! - The continuous parameters by **Adam** on the mean negative
//!   log-likelihood, in `ln β` and `logit ε` (both unbounded), from β = 1 /
//!   the mean spread of the costs and ε = 0.05; the step size halves every
//!   100 of the 800 steps so the last steps settle instead of circling the
//!   optimum.
//! - The discrete parameter by **Nelder–Mead** (argmin) over its grid's index
//!   as a continuous variable: the objective is the best continuous fit at
//!   each grid point, linearly interpolated between neighbours (so the simplex
//!   sees slopes, not plateaus), and a grid point's fit is computed once; two
//!   starts (a quarter and three quarters along the grid); the answer is the
//!   best grid point evaluated.

use std::cell::RefCell;
use std::collections::BTreeMap;

use argmin::core::{CostFunction, Executor};
use argmin::solver::neldermead::NelderMead;

use super::responses::Observation;
use super::stimuli::{Family, Stimuli};
use crate::adam::Adam;
use crate::error::Error;

/// A model's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Index into the family's grid of the discrete parameter.
    pub grid: usize,
    /// Inverse temperature, 1/(unit of the costs).
    pub beta: f64,
    /// Lapse rate, 0–1.
    pub lapse: f64,
}

/// A fitted model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    /// The model.
    pub family: Family,
    /// Its maximum-likelihood parameters.
    pub params: Params,
    /// Total log-likelihood of the answers it was fitted to, nats.
    pub log_likelihood: f64,
    /// Answers fitted.
    pub answers: usize,
}

/// The probability of answer `choice` given `costs`.
pub fn answer_probability(costs: &[f64], beta: f64, lapse: f64, choice: usize) -> f64 {
    let p = softmax(costs, beta);
    (1.0 - lapse) * p[choice] + lapse / costs.len() as f64
}

/// `softmax(−β · costs)`.
/// The costs are shifted by their least first, so that for β ≥ 0 the
/// largest log-weight is 0 exactly.
pub fn softmax(costs: &[f64], beta: f64) -> Vec<f64> {
    let min = costs.iter().copied().fold(f64::INFINITY, f64::min);
    let log_weights: Vec<f64> = costs.iter().map(|c| -beta * (c - min)).collect();
    crate::stats::softmax(&log_weights)
}

/// Total log-likelihood of `answers` under `family` with `params`.
pub fn log_likelihood(
    stimuli: &Stimuli,
    family: Family,
    params: &Params,
    answers: &[Observation],
) -> f64 {
    answers
        .iter()
        .map(|o| {
            let costs = stimuli.stimuli[o.stimulus].costs(family, params.grid, o.stop);
            answer_probability(costs, params.beta, params.lapse, o.choice).ln()
        })
        .sum()
}

/// Adam's schedule for the continuous parameters.
const STEPS: usize = 800;
const FIRST_RATE: f64 = 0.2;
const HALVING: usize = 100;

/// The best (β, ε) for answers with these costs, and its total log-likelihood.
///
/// `data`: per answer, the costs of the shown targets and the index chosen.
pub fn fit_continuous(data: &[(&[f64], usize)]) -> (f64, f64, f64) {
    if data.is_empty() {
        return (0.0, 0.0, 0.0);
    }
    // Start from the costs' scale: β · (spread of D) ≈ 1.
    let spread = data
        .iter()
        .map(|(d, _)| {
            let mean = d.iter().sum::<f64>() / d.len() as f64;
            (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt()
        })
        .sum::<f64>()
        / data.len() as f64;
    let mut u = [(1.0 / spread.max(1e-9)).ln(), (0.05_f64 / 0.95).ln()];
    let mut adam = Adam::new(2, FIRST_RATE);
    for step in 0..STEPS {
        adam.learning_rate = FIRST_RATE * 0.5_f64.powi((step / HALVING) as i32);
        let (_, grad) = mean_nll(data, u);
        adam.step(&mut u, &grad, 0.0);
    }
    let (nll, _) = mean_nll(data, u);
    let (beta, lapse) = unpack(u);
    (beta, lapse, -nll * data.len() as f64)
}

fn unpack(u: [f64; 2]) -> (f64, f64) {
    (u[0].exp(), 1.0 / (1.0 + (-u[1]).exp()))
}

/// Mean negative log-likelihood and its gradient in (ln β, logit ε).
pub fn mean_nll(data: &[(&[f64], usize)], u: [f64; 2]) -> (f64, [f64; 2]) {
    let (beta, lapse) = unpack(u);
    let (mut nll, mut g_beta, mut g_lapse) = (0.0, 0.0, 0.0);
    for (costs, choice) in data {
        let p = softmax(costs, beta);
        let n = costs.len() as f64;
        let pr = (1.0 - lapse) * p[*choice] + lapse / n;
        let mean_cost: f64 = p.iter().zip(*costs).map(|(p, c)| p * c).sum();
        // ∂P/∂β = (1 − ε) p_r (E_p[D] − D_r); ∂P/∂ε = 1/n − p_r.
        let d_beta = (1.0 - lapse) * p[*choice] * (mean_cost - costs[*choice]);
        let d_lapse = 1.0 / n - p[*choice];
        nll -= pr.ln();
        g_beta -= d_beta / pr;
        g_lapse -= d_lapse / pr;
    }
    let m = data.len() as f64;
    (
        nll / m,
        [g_beta * beta / m, g_lapse * lapse * (1.0 - lapse) / m],
    )
}

/// Fits `family` to `answers` (see the module docs).
pub fn fit(stimuli: &Stimuli, family: Family, answers: &[Observation]) -> Result<Fit, Error> {
    let grid = stimuli.grid(family).len();
    let at = |g: usize| -> (f64, f64, f64) {
        let data: Vec<(&[f64], usize)> = answers
            .iter()
            .map(|o| {
                (
                    stimuli.stimuli[o.stimulus].costs(family, g, o.stop),
                    o.choice,
                )
            })
            .collect();
        fit_continuous(&data)
    };
    let best_of = |cache: &BTreeMap<usize, (f64, f64, f64)>| {
        let (&g, &(beta, lapse, ll)) = cache
            .iter()
            .max_by(|a, b| a.1.2.total_cmp(&b.1.2))
            .expect("at least one grid point was fitted");
        Fit {
            family,
            params: Params {
                grid: g,
                beta,
                lapse,
            },
            log_likelihood: ll,
            answers: answers.len(),
        }
    };
    if grid == 1 {
        let mut cache = BTreeMap::new();
        cache.insert(0, at(0));
        return Ok(best_of(&cache));
    }
    let cache = RefCell::new(BTreeMap::new());
    let nll_at = |g: usize| -> f64 {
        if let Some(v) = cache.borrow().get(&g) {
            let v: &(f64, f64, f64) = v;
            return -v.2;
        }
        let v = at(g);
        cache.borrow_mut().insert(g, v);
        -v.2
    };
    let top = (grid - 1) as f64;
    let objective = |x: &[f64]| -> f64 {
        let clamped = x[0].clamp(0.0, top);
        let (lo, hi) = (clamped.floor() as usize, clamped.ceil() as usize);
        let w = clamped - lo as f64;
        let inside = (1.0 - w) * nll_at(lo) + w * nll_at(hi);
        // Outside the grid: the edge's value plus a slope back in.
        inside + (x[0] - clamped).abs() * (1.0 + inside.abs())
    };
    // Two starts, in the grid's lower and upper halves: the likelihood over
    // the grid need not be unimodal (α and β partly trade off).
    for start in [top / 4.0, 3.0 * top / 4.0] {
        let step = (top / 4.0).max(0.5);
        nelder_mead(objective, vec![vec![start], vec![start + step]], 1e-6, 60)
            .map_err(|e| Error::Invalid(format!("Nelder–Mead over {}: {e}", family.grid_name())))?;
    }
    Ok(best_of(&cache.into_inner()))
}

/// Minimises `f` by Nelder–Mead (argmin's, with the standard coefficients
/// α 1, γ 2, ρ 0.5, σ 0.5) from `simplex` (n + 1 points of n coordinates)
/// until the sample standard deviation of the simplex's values is below
/// `sd_tolerance` or after `max_iters` iterations; returns the best point and its value.
pub fn nelder_mead<F: Fn(&[f64]) -> f64>(
    f: F,
    simplex: Vec<Vec<f64>>,
    sd_tolerance: f64,
    max_iters: u64,
) -> Result<(Vec<f64>, f64), argmin::core::Error> {
    let solver = NelderMead::new(simplex).with_sd_tolerance(sd_tolerance)?;
    let result = Executor::new(Objective(f), solver)
        .configure(|s| s.max_iters(max_iters))
        .run()?;
    let state = result.state();
    let best = state
        .best_param
        .clone()
        .ok_or_else(|| argmin::core::Error::msg("Nelder–Mead found no point"))?;
    Ok((best, state.best_cost))
}

/// A closure as argmin's cost function.
struct Objective<F>(F);

impl<F: Fn(&[f64]) -> f64> CostFunction for Objective<F> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        Ok((self.0)(x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gradient_matches_finite_differences() {
        let costs = [
            vec![0.1, 0.5, 0.3],
            vec![0.9, 0.2, 0.4, 0.05],
            vec![0.0, 0.0, 1.0],
        ];
        let data: Vec<(&[f64], usize)> = costs.iter().map(Vec::as_slice).zip([1, 3, 2]).collect();
        for u in [[0.5, -2.0], [2.0, 0.3], [-1.0, -4.0]] {
            let (_, g) = mean_nll(&data, u);
            for k in 0..2 {
                let h = 1e-6;
                let (mut up, mut down) = (u, u);
                up[k] += h;
                down[k] -= h;
                let numeric = (mean_nll(&data, up).0 - mean_nll(&data, down).0) / (2.0 * h);
                assert!(
                    (g[k] - numeric).abs() < 1e-7,
                    "u {u:?}, ∂{k}: {} vs {numeric}",
                    g[k]
                );
            }
        }
    }

    #[test]
    fn the_answer_probabilities_sum_to_one() {
        let costs = [0.3, 0.1, 0.7, 0.2];
        let total: f64 = (0..4)
            .map(|r| answer_probability(&costs, 4.0, 0.2, r))
            .sum();
        assert!((total - 1.0).abs() < 1e-12);
        // All lapse: uniform.
        assert!((answer_probability(&costs, 4.0, 1.0, 2) - 0.25).abs() < 1e-12);
    }
}

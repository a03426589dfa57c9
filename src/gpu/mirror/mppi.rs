//! Mirror of `shaders/mppi.wgsl`: the MPPI weights, update and shift.

use super::math::{control_noise, noise_stream};
use crate::gpu::layout::MppiParams;

/// `mppi_weights` for every pair.
pub fn mppi_weights(mp: &MppiParams, costs: &[f32], weights: &mut [f32]) {
    for pair in 0..mp.pairs as usize {
        let base = pair * mp.samples as usize;
        let k_all = base..base + mp.samples as usize;
        let mut lowest = costs[base];
        for k in 1..mp.samples as usize {
            lowest = lowest.min(costs[base + k]);
        }
        let mut lambda = mp.lambda;
        if mp.relative_lambda > 0.0 {
            let mut excess = 0.0_f32;
            let mut finite = 0_u32;
            for k in k_all.clone() {
                let e = costs[k] - lowest;
                if e <= 3.0e38 {
                    excess += e;
                    finite += 1;
                }
            }
            lambda = (mp.relative_lambda * excess / finite.max(1) as f32).max(1.0e-30);
        }
        let mut total = 0.0_f32;
        for k in k_all.clone() {
            let w = (-(costs[k] - lowest) / lambda).exp();
            weights[k] = w;
            total += w;
        }
        for k in k_all {
            weights[k] /= total;
        }
    }
}

/// `mppi_update` for every (pair, control, actuator); `actuators` as in the kernel.
pub fn mppi_update(mp: &MppiParams, actuators: &[[f32; 4]], weights: &[f32], nominal: &mut [f32]) {
    let (nu, h) = (mp.nu as usize, mp.horizon as usize);
    for (i, slot) in nominal
        .iter_mut()
        .enumerate()
        .take(mp.pairs as usize * h * nu)
    {
        let a = i % nu;
        let t = (i / nu) % h;
        let pair = i / (nu * h);
        let act = actuators[a];
        let mut du = 0.0_f32;
        for k in 0..mp.samples {
            if k != mp.noise_free {
                let rollout = pair as u32 * mp.samples + k;
                let stream = noise_stream(
                    pair as u32,
                    k,
                    mp.samples,
                    mp.noise_pair_offset,
                    mp.noise_share,
                );
                du += weights[rollout as usize]
                    * act[0]
                    * control_noise(
                        mp.seed,
                        stream,
                        t as u32,
                        a as u32,
                        mp.antithetic,
                        mp.noise_knots,
                    );
            }
        }
        let mut u = *slot + du;
        if act[3] > 0.5 {
            u = u.clamp(act[1], act[2]);
        }
        *slot = u;
    }
}

/// `mppi_shift`: the warm start, `shifted(t) = nominal(t + 1)`, the last repeated.
pub fn mppi_shift(mp: &MppiParams, nominal: &[f32], shifted: &mut [f32]) {
    let (nu, h) = (mp.nu as usize, mp.horizon as usize);
    for i in 0..mp.pairs as usize * h * nu {
        let t = (i / nu) % h;
        shifted[i] = if t + 1 < h {
            nominal[i + nu]
        } else {
            nominal[i]
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn weights_of(costs: &[f32], lambda: f32, relative_lambda: f32) -> Vec<f32> {
        let mp = MppiParams {
            pairs: 1,
            samples: costs.len() as u32,
            lambda,
            relative_lambda,
            ..MppiParams::default()
        };
        let mut weights = vec![0.0; costs.len()];
        mppi_weights(&mp, costs, &mut weights);
        weights
    }

    /// By hand: costs 1, 2, 3 and one that blew up. In cost units (λ = 0.5)
    /// the weights are e^0 : e^−2 : e^−4 : 0; relative (× 1: the finite
    /// costs' mean excess over the least is 1) they are e^0 : e^−1 : e^−2 : 0,
    /// whatever λ says, and ten times the costs weigh the same.
    #[test]
    fn the_temperature_is_in_cost_units_or_relative_to_their_spread() {
        let costs = [1.0, 2.0, 3.0, f32::INFINITY];
        let expected = |x: [f32; 3]| {
            let total: f32 = x.iter().sum();
            [x[0] / total, x[1] / total, x[2] / total, 0.0]
        };
        let close = |a: &[f32], b: &[f32]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6);
        let absolute = weights_of(&costs, 0.5, 0.0);
        let e = |x: f32| x.exp();
        assert!(
            close(&absolute, &expected([1.0, e(-2.0), e(-4.0)])),
            "{absolute:?}"
        );
        let relative = weights_of(&costs, 0.5, 1.0);
        assert!(
            close(&relative, &expected([1.0, e(-1.0), e(-2.0)])),
            "{relative:?}"
        );
        let scaled = weights_of(&[10.0, 20.0, 30.0, f32::INFINITY], 123.0, 1.0);
        assert!(close(&scaled, &relative), "{scaled:?}");
        // All costs equal: every sample weighs the same.
        assert_eq!(weights_of(&[4.0; 4], 0.5, 1.0), vec![0.25; 4]);
    }
}

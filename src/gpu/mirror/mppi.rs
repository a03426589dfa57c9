//! Mirror of `shaders/mppi.wgsl`: the MPPI weights, update and shift.

use super::math::{gaussian, noise_stream};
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
        let mut total = 0.0_f32;
        for k in k_all.clone() {
            let w = (-(costs[k] - lowest) / mp.lambda).exp();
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
                    * gaussian(mp.seed, stream, t as u32, a as u32);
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

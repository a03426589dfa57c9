// MPPI (Williams et al. 2017) on the device, per (item, goal) pair:
// mppi_weights: w_k = exp(−(S_k − min S)/λ) / Σ, over the K rollout costs
//               (λ relative: relative_lambda × mean of the finite S_k − min S);
// mppi_update:  u(t, a) += Σ_k w_k · σ_a · ε_k(t, a), the noise regenerated from
//               the rollout kernel's counter-based generator, then clamped;
// mppi_shift:   the warm start for the next step, u(t) ← u(t + 1), last repeated.
// CPU mirror: src/gpu/mirror/mppi.rs.

#import shared/types.wgsl
#import shared/math.wgsl

@group(0) @binding(0) var<uniform> mp: MppiParams;
// Per actuator: noise σ, ctrl lower, ctrl upper, ctrl limited (1.0 / 0.0).
@group(0) @binding(1) var<storage, read> actuators: array<vec4<f32>>;
// Per rollout (pairs × samples): its cost.
@group(0) @binding(2) var<storage, read> costs: array<f32>;
// Per rollout: its normalised weight.
@group(0) @binding(3) var<storage, read_write> weights: array<f32>;
// Nominal controls: per pair, horizon × nu.
@group(0) @binding(4) var<storage, read_write> nominal: array<f32>;
// Scratch for the shift: per pair, horizon × nu.
@group(0) @binding(5) var<storage, read_write> shifted: array<f32>;

@compute @workgroup_size(64)
fn mppi_weights(@builtin(global_invocation_id) gid: vec3<u32>) {
    let pair = gid.x;
    if pair >= mp.pairs {
        return;
    }
    let base = pair * mp.samples;
    var lowest = costs[base];
    for (var k = 1u; k < mp.samples; k++) {
        lowest = min(lowest, costs[base + k]);
    }
    var lambda = mp.lambda;
    if mp.relative_lambda > 0.0 {
        var excess = 0.0;
        var finite = 0u;
        for (var k = 0u; k < mp.samples; k++) {
            let e = costs[base + k] - lowest;
            // False for NaN and infinity.
            if e <= 3.0e38 {
                excess += e;
                finite += 1u;
            }
        }
        lambda = max(mp.relative_lambda * excess / f32(max(finite, 1u)), 1.0e-30);
    }
    var total = 0.0;
    for (var k = 0u; k < mp.samples; k++) {
        let w = exp(-(costs[base + k] - lowest) / lambda);
        weights[base + k] = w;
        total += w;
    }
    for (var k = 0u; k < mp.samples; k++) {
        weights[base + k] = weights[base + k] / total;
    }
}

@compute @workgroup_size(64)
fn mppi_update(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= mp.pairs * mp.horizon * mp.nu {
        return;
    }
    let a = i % mp.nu;
    let t = (i / mp.nu) % mp.horizon;
    let pair = i / (mp.nu * mp.horizon);
    let act = actuators[a];
    var du = 0.0;
    for (var k = 0u; k < mp.samples; k++) {
        if k != mp.noise_free {
            let rollout = pair * mp.samples + k;
            let stream = noise_stream(pair, k, mp.samples, mp.noise_pair_offset, mp.noise_share);
            du += weights[rollout] * act.x * control_noise(mp.seed, stream, t, a, mp.antithetic, mp.noise_knots);
        }
    }
    var u = nominal[i] + du;
    if act.w > 0.5 {
        u = clamp(u, act.y, act.z);
    }
    nominal[i] = u;
}

@compute @workgroup_size(64)
fn mppi_shift(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= mp.pairs * mp.horizon * mp.nu {
        return;
    }
    let t = (i / mp.nu) % mp.horizon;
    if t + 1u < mp.horizon {
        shifted[i] = nominal[i + mp.nu];
    } else {
        shifted[i] = nominal[i];
    }
}

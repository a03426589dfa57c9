//! Mirror of `shaders/shared/value.wgsl`: the packed value ensemble, in f32
//! and in the kernel's order of operations.

/// vec4s per member for `nf4` feature vec4s.
pub fn value_member_stride(nf4: usize) -> usize {
    64 * nf4 + 16 + 64 * 16 + 16 + 16 + 1
}

fn dot(a: [f32; 4], b: [f32; 4]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

fn tanh4(a: [f32; 4]) -> [f32; 4] {
    a.map(f32::tanh)
}

fn add4(a: [f32; 4], b: [f32; 4]) -> [f32; 4] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
}

/// One member's output for the features `x` (nf4 vec4s).
pub fn value_member(net: &[[f32; 4]], base: usize, x: &[[f32; 4]]) -> f32 {
    let nf4 = x.len();
    let b1 = base + 64 * nf4;
    let w2 = b1 + 16;
    let b2 = w2 + 64 * 16;
    let w3 = b2 + 16;
    let b3 = w3 + 16;
    let layer = |w: usize, b: usize, input: &[[f32; 4]]| -> [[f32; 4]; 16] {
        let n = input.len();
        let mut h = [[0.0; 4]; 16];
        for (o, slot) in h.iter_mut().enumerate() {
            let row = w + 4 * o * n;
            let mut a = [0.0_f32; 4];
            for (i, &xi) in input.iter().enumerate() {
                a = add4(
                    a,
                    [
                        dot(net[row + i], xi),
                        dot(net[row + n + i], xi),
                        dot(net[row + 2 * n + i], xi),
                        dot(net[row + 3 * n + i], xi),
                    ],
                );
            }
            *slot = tanh4(add4(a, net[b + o]));
        }
        h
    };
    let h1 = layer(base, b1, x);
    let h2 = layer(w2, b2, &h1);
    let mut y = 0.0_f32;
    for (i, &h) in h2.iter().enumerate() {
        y += dot(net[w3 + i], h);
    }
    y + net[b3][0]
}

/// `ensemble_value`: the baseline (per metre × `distance`) plus the members
/// combined (mean, or the soft minimum for kappa > 0), clamped to the
/// training targets' range.
pub fn ensemble_value(
    net: &[[f32; 4]],
    members: usize,
    x: &[[f32; 4]],
    kappa: f32,
    distance: f32,
) -> f32 {
    let stride = value_member_stride(x.len());
    let values: Vec<f32> = (0..members)
        .map(|m| value_member(net, m * stride, x))
        .collect();
    let lowest = values.iter().copied().fold(3.0e38_f32, f32::min);
    let mean = values.iter().sum::<f32>() / members as f32;
    let tail = net[members * stride];
    let base = tail[2] * distance;
    if kappa <= 0.0 {
        return (mean + base).clamp(tail[0], tail[1]);
    }
    let s: f32 = values.iter().map(|v| (-(v - lowest) / kappa).exp()).sum();
    (lowest - kappa * (s / members as f32).ln() + base).clamp(tail[0], tail[1])
}

/// Raw features packed four to a vec4, zero-padded (the kernel's `value_x`).
pub fn pack_features(x: &[f32]) -> Vec<[f32; 4]> {
    x.chunks(4)
        .map(|c| {
            let mut v = [0.0; 4];
            v[..c.len()].copy_from_slice(c);
            v
        })
        .collect()
}

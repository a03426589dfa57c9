// The value ensemble (POLO, Lowrey et al. 2018): MEMBERS MLPs, features →
// 64 tanh → 64 tanh → 1, each an estimate of the cost still to come after a
// rollout's horizon (same units as the rollout's summed cost). The host packs
// the weights as vec4s with the feature and target normalisation folded in
// (src/value/mod.rs, `ValueEnsemble::pack`), member after member:
//   w1: 64 rows × FEATURE_VEC4S, b1: 16, w2: 64 rows × 16, b2: 16, w3: 16, b3: 1 (x),
// and after the last member one vec4: the lowest and highest training target,
// to which the value is clamped, and the baseline's cost per metre of the
// paid wrist's distance to the goal (the one the goal names, else the nearer;
// added to the members' combination).
// The importing kernel binds them as `value_net`, a texture of
// VALUE_TEXTURE_WIDTH texels a row (vec4 i at (i mod width, i / width)), and
// fills `value_x` with the features (zero-padded) before calling
// `ensemble_value`. A texture, not a storage buffer: a software adapter
// (llvmpipe) reads a storage buffer at an index that differs from lane to lane
// (or that it cannot prove the same) one lane at a time in a loop with a
// branch per lane, but fetches texels for all the lanes at once; the
// ensemble's 9,000 vec4s read from a buffer cost more than a rollout's 150
// physics steps.
// CPU mirror: src/gpu/mirror/value.rs.

const VALUE_HIDDEN_VEC4S: u32 = 16u;
// Texels per row of `value_net` (a power of two; src/gpu/rollout.rs packs it).
const VALUE_TEXTURE_WIDTH: u32 = 1024u;

// vec4 `i` of the packed ensemble.
fn value_weight(i: u32) -> vec4<f32> {
    return textureLoad(value_net, vec2<u32>(i % VALUE_TEXTURE_WIDTH, i / VALUE_TEXTURE_WIDTH), 0);
}
// Features of at most 16 dofs: 2 × 16 + 9 = 41, in 11 vec4s.
const VALUE_MAX_FEATURE_VEC4S: u32 = 11u;

var<private> value_x: array<vec4<f32>, VALUE_MAX_FEATURE_VEC4S>;
var<private> value_h1: array<vec4<f32>, VALUE_HIDDEN_VEC4S>;
var<private> value_h2: array<vec4<f32>, VALUE_HIDDEN_VEC4S>;

// vec4s per member for `nf4` feature vec4s.
fn value_member_stride(nf4: u32) -> u32 {
    return 64u * nf4 + 16u + 64u * 16u + 16u + 16u + 1u;
}

// One member's output for the features in value_x.
fn value_member(base: u32, nf4: u32) -> f32 {
    let b1 = base + 64u * nf4;
    let w2 = b1 + 16u;
    let b2 = w2 + 64u * 16u;
    let w3 = b2 + 16u;
    let b3 = w3 + 16u;
    for (var o = 0u; o < VALUE_HIDDEN_VEC4S; o++) {
        let row = base + 4u * o * nf4;
        var a = vec4<f32>(0.0);
        for (var i = 0u; i < nf4; i++) {
            let x = value_x[i];
            a += vec4<f32>(
                dot(value_weight(row + i), x),
                dot(value_weight(row + nf4 + i), x),
                dot(value_weight(row + 2u * nf4 + i), x),
                dot(value_weight(row + 3u * nf4 + i), x),
            );
        }
        value_h1[o] = tanh(a + value_weight(b1 + o));
    }
    for (var o = 0u; o < VALUE_HIDDEN_VEC4S; o++) {
        let row = w2 + 4u * o * 16u;
        var a = vec4<f32>(0.0);
        for (var i = 0u; i < VALUE_HIDDEN_VEC4S; i++) {
            let x = value_h1[i];
            a += vec4<f32>(
                dot(value_weight(row + i), x),
                dot(value_weight(row + 16u + i), x),
                dot(value_weight(row + 32u + i), x),
                dot(value_weight(row + 48u + i), x),
            );
        }
        value_h2[o] = tanh(a + value_weight(b2 + o));
    }
    var y = 0.0;
    for (var i = 0u; i < VALUE_HIDDEN_VEC4S; i++) {
        y += dot(value_weight(w3 + i), value_h2[i]);
    }
    return y + value_weight(b3).x;
}

// The baseline (per metre × `distance`, m) plus the members combined: their mean when kappa ≤ 0, else the optimistic
// soft minimum −κ·log(mean exp(−V_m/κ)) of POLO (for costs), taken about the
// smallest member so that it cannot overflow.
fn ensemble_value(members: u32, nf4: u32, kappa: f32, distance: f32) -> f32 {
    let stride = value_member_stride(nf4);
    var lowest = 3.0e38;
    var mean = 0.0;
    for (var m = 0u; m < members; m++) {
        let v = value_member(m * stride, nf4);
        // Kept for the soft minimum's second pass (members ≤ 8).
        value_members_out[m] = v;
        lowest = min(lowest, v);
        mean += v;
    }
    mean /= f32(members);
    let tail = value_weight(members * stride);
    let base = tail.z * distance;
    if kappa <= 0.0 {
        return clamp(mean + base, tail.x, tail.y);
    }
    var s = 0.0;
    for (var m = 0u; m < members; m++) {
        s += exp(-(value_members_out[m] - lowest) / kappa);
    }
    return clamp(lowest - kappa * log(s / f32(members)) + base, tail.x, tail.y);
}

var<private> value_members_out: array<f32, 8>;

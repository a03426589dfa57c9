// Quaternions (x, y, z, w), rotations and the counter-based noise generator.
// Mirrored in src/gpu/mirror/math.rs.

fn quat_mul(a: vec4<f32>, b: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(
        a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
        a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
        a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
        a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
    );
}

fn quat_rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let u = q.xyz;
    let t = 2.0 * cross(u, v);
    return v + q.w * t + cross(u, t);
}

fn quat_axis_angle(axis: vec3<f32>, angle: f32) -> vec4<f32> {
    let h = 0.5 * angle;
    return vec4<f32>(axis * sin(h), cos(h));
}

fn quat_to_mat(q: vec4<f32>) -> mat3x3<f32> {
    let x = q.x; let y = q.y; let z = q.z; let w = q.w;
    return mat3x3<f32>(
        vec3<f32>(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)),
        vec3<f32>(2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x)),
        vec3<f32>(2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)),
    );
}

// Chris Wellons' lowbias32 integer hash.
fn hash32(v: u32) -> u32 {
    var x = v;
    x ^= x >> 16u;
    x *= 0x7feb352du;
    x ^= x >> 15u;
    x *= 0x846ca68bu;
    x ^= x >> 16u;
    return x;
}

// The noise stream of sample `sample` (of `samples`) of pair `pair`: pair i
// draws the stream of pair offset + i, and `share` consecutive pairs draw the
// same one (0 or 1: each its own).
fn noise_stream(pair: u32, sample: u32, samples: u32, offset: u32, share: u32) -> u32 {
    return ((offset + pair) / max(share, 1u)) * samples + sample;
}

// The control noise of noise stream `stream` at (step, actuator): with
// `antithetic` 1, streams 2j and 2j + 1 draw one standard normal with opposite
// signs (a stream's parity is its sample's: samples are even then), so the
// part of MPPI's weighted mean that is noise alone cancels pair by pair.
//
// With `knots` above 1 the noise is drawn at every knots-th control and
// interpolated linearly between (rescaled to unit variance), so a sample
// varies smoothly over the horizon and has fewer independent numbers.
fn control_noise(seed: u32, stream: u32, step: u32, actuator: u32, antithetic: u32, knots: u32) -> f32 {
    var s = stream;
    var sign = 1.0;
    if antithetic != 0u {
        s = stream & ~1u;
        sign = select(1.0, -1.0, (stream & 1u) == 1u);
    }
    if knots <= 1u {
        return sign * gaussian(seed, s, step, actuator);
    }
    let k = step / knots;
    let f = f32(step % knots) / f32(knots);
    let g = (1.0 - f) * gaussian(seed, s, k, actuator) + f * gaussian(seed, s, k + 1u, actuator);
    return sign * g / sqrt((1.0 - f) * (1.0 - f) + f * f);
}

// A standard normal sample keyed by (seed, rollout, step, actuator): Box–Muller
// on two hashed uniforms in (0, 1).
fn gaussian(seed: u32, rollout: u32, step: u32, actuator: u32) -> f32 {
    let key = hash32(seed ^ hash32(rollout ^ hash32(step ^ hash32(actuator))));
    let u1 = (f32(key >> 8u) + 0.5) / 16777216.0;
    let u2 = (f32(hash32(key ^ 0x9e3779b9u) >> 8u) + 0.5) / 16777216.0;
    return sqrt(-2.0 * log(u1)) * cos(6.28318530717958647692 * u2);
}

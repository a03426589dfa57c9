//! Mirror of `shaders/shared/math.wgsl`.

use glam::{Mat3, Vec3, Vec4};

/// Hamilton product of quaternions (x, y, z, w).
pub fn quat_mul(a: Vec4, b: Vec4) -> Vec4 {
    Vec4::new(
        a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
        a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
        a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
        a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
    )
}

/// Rotates `v` by the unit quaternion `q`.
pub fn quat_rotate(q: Vec4, v: Vec3) -> Vec3 {
    let u = q.truncate();
    let t = 2.0 * u.cross(v);
    v + q.w * t + u.cross(t)
}

/// Rotation by `angle` radians about the unit `axis`.
pub fn quat_axis_angle(axis: Vec3, angle: f32) -> Vec4 {
    let h = 0.5 * angle;
    (axis * h.sin()).extend(h.cos())
}

/// Rotation matrix of a unit quaternion.
pub fn quat_to_mat(q: Vec4) -> Mat3 {
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    Mat3::from_cols(
        Vec3::new(
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y + w * z),
            2.0 * (x * z - w * y),
        ),
        Vec3::new(
            2.0 * (x * y - w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z + w * x),
        ),
        Vec3::new(
            2.0 * (x * z + w * y),
            2.0 * (y * z - w * x),
            1.0 - 2.0 * (x * x + y * y),
        ),
    )
}

/// Chris Wellons' lowbias32 integer hash.
pub fn hash32(v: u32) -> u32 {
    let mut x = v;
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}

/// The noise stream of sample `sample` (of `samples`) of pair `pair`: pair
/// i draws the stream of pair `offset + i`, and `share` consecutive pairs
/// draw the same one (0 or 1: each its own). WGSL `noise_stream`.
pub fn noise_stream(pair: u32, sample: u32, samples: u32, offset: u32, share: u32) -> u32 {
    (offset.wrapping_add(pair) / share.max(1))
        .wrapping_mul(samples)
        .wrapping_add(sample)
}

/// The control noise of noise stream `stream` at (step, actuator): with
/// `antithetic` 1, streams 2j and 2j + 1 draw one standard normal with
/// opposite signs. WGSL `control_noise`.
///
/// With `knots` above 1 the noise is drawn at every `knots`-th control and
/// interpolated linearly between, rescaled to unit variance.
pub fn control_noise(
    seed: u32,
    stream: u32,
    step: u32,
    actuator: u32,
    antithetic: u32,
    knots: u32,
) -> f32 {
    let (s, sign) = if antithetic == 0 {
        (stream, 1.0)
    } else if stream & 1 == 1 {
        (stream & !1, -1.0)
    } else {
        (stream, 1.0)
    };
    if knots <= 1 {
        return sign * gaussian(seed, s, step, actuator);
    }
    let k = step / knots;
    let f = (step % knots) as f32 / knots as f32;
    let g = (1.0 - f) * gaussian(seed, s, k, actuator) + f * gaussian(seed, s, k + 1, actuator);
    sign * g / ((1.0 - f) * (1.0 - f) + f * f).sqrt()
}

/// A standard normal sample keyed by (seed, rollout, step, actuator).
pub fn gaussian(seed: u32, rollout: u32, step: u32, actuator: u32) -> f32 {
    let key = hash32(seed ^ hash32(rollout ^ hash32(step ^ hash32(actuator))));
    let u1 = ((key >> 8) as f32 + 0.5) / 16_777_216.0;
    let u2 = ((hash32(key ^ 0x9e37_79b9) >> 8) as f32 + 0.5) / 16_777_216.0;
    (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_samples_have_unit_variance_and_no_repeats() {
        let n = 200_000u32;
        let xs: Vec<f32> = (0..n).map(|i| gaussian(7, i / 13, i % 13, 3)).collect();
        let mean = xs.iter().sum::<f32>() / n as f32;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f32>() / n as f32;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.02,
            "mean {mean}, variance {var}"
        );
        assert_ne!(gaussian(7, 1, 2, 3), gaussian(7, 2, 1, 3));
        assert_ne!(gaussian(7, 1, 2, 3), gaussian(8, 1, 2, 3));
    }

    /// Antithetic streams 2j and 2j + 1 draw one number with opposite signs
    /// (stream 2j's own, so turning it on leaves the even samples as they were);
    /// off, every stream draws its own.
    #[test]
    fn antithetic_streams_pair_up_with_opposite_signs() {
        for stream in [0u32, 2, 64, 130] {
            for (step, actuator) in [(0, 0), (3, 7), (14, 20)] {
                let even = control_noise(5, stream, step, actuator, 1, 1);
                assert_eq!(even, gaussian(5, stream, step, actuator));
                assert_eq!(control_noise(5, stream + 1, step, actuator, 1, 1), -even);
                assert_eq!(
                    control_noise(5, stream + 1, step, actuator, 0, 1),
                    gaussian(5, stream + 1, step, actuator)
                );
                assert_ne!(control_noise(5, stream + 1, step, actuator, 0, 1), -even);
                let knotted = control_noise(5, stream, step, actuator, 0, 3);
                assert_eq!(control_noise(5, stream + 1, step, actuator, 1, 3), -knotted);
            }
        }
    }

    /// Knotted noise is the knot's own draw at every `knots`-th control and
    /// the straight line between two knots' draws in between, scaled to unit
    /// variance: at a third of the way, (2/3·a + 1/3·b)/√(5/9).
    #[test]
    fn knotted_noise_interpolates_between_knots_at_unit_variance() {
        let (a, b) = (gaussian(9, 4, 2, 1), gaussian(9, 4, 3, 1));
        assert_eq!(control_noise(9, 4, 6, 1, 0, 3), a);
        assert_eq!(control_noise(9, 4, 9, 1, 0, 3), b);
        let third = (2.0 / 3.0 * a + 1.0 / 3.0 * b) / (5.0_f32 / 9.0).sqrt();
        assert!((control_noise(9, 4, 7, 1, 0, 3) - third).abs() < 1e-6);
        let n = 60_000u32;
        let xs: Vec<f32> = (0..n).map(|i| control_noise(3, i, 7, 2, 0, 3)).collect();
        let var = xs.iter().map(|x| x * x).sum::<f32>() / n as f32;
        assert!((var - 1.0).abs() < 0.03, "variance {var}");
    }

    #[test]
    fn quaternion_helpers_agree_with_glam() {
        let q = glam::Quat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
        let v = Vec3::new(0.2, -0.5, 0.9);
        let qv = Vec4::from(q);
        assert!((quat_rotate(qv, v) - q * v).length() < 1e-6);
        assert!((quat_to_mat(qv) * v - q * v).length() < 1e-6);
        let r = glam::Quat::from_axis_angle(Vec3::Y, 0.4);
        assert!((quat_mul(qv, Vec4::from(r)) - Vec4::from(q * r)).length() < 1e-6);
    }
}

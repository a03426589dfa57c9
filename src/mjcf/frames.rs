//! MJCF orientation forms and geom mass properties, computed exactly as
//! MuJoCo's compiler computes them (so that a model compiles to the same
//! masses, inertias and frames in bodygen and in MuJoCo).

use glam::{DMat3, DQuat, DVec3};

use crate::dynamics::spatial::outer;
use crate::model::GeomShape;

/// Quaternion from MuJoCo's `w x y z` order, normalised.
pub fn quat_wxyz(v: [f64; 4]) -> Option<DQuat> {
    let q = DQuat::from_xyzw(v[1], v[2], v[3], v[0]);
    let n = q.length();
    (n > 1e-12).then(|| q / n)
}

/// Rotation by `angle` radians about `axis` (any length > 0).
pub fn axis_angle(axis: DVec3, angle: f64) -> Option<DQuat> {
    let n = axis.length();
    (n > 1e-12).then(|| DQuat::from_axis_angle(axis / n, angle))
}

/// Euler angles (radians) composed in MuJoCo's `eulerseq` convention:
/// lower-case letters rotate about the moving (intrinsic) axes and
/// post-multiply, upper-case about the fixed axes and pre-multiply.
pub fn euler(angles: [f64; 3], seq: [u8; 3]) -> DQuat {
    let mut q = DQuat::IDENTITY;
    for (angle, axis) in angles.into_iter().zip(seq) {
        let unit = match axis.to_ascii_lowercase() {
            b'x' => DVec3::X,
            b'y' => DVec3::Y,
            _ => DVec3::Z,
        };
        let r = DQuat::from_axis_angle(unit, angle);
        q = if axis.is_ascii_lowercase() {
            q * r
        } else {
            r * q
        };
    }
    q
}

/// MuJoCo's `zaxis`: the minimal rotation taking +z to `z`.
pub fn z_axis(z: DVec3) -> Option<DQuat> {
    let n = z.length();
    if n < 1e-12 {
        return None;
    }
    let z = z / n;
    let cross = DVec3::Z.cross(z);
    let s = cross.length();
    if s < 1e-10 {
        // Parallel or anti-parallel to +z.
        return Some(if z.z < 0.0 {
            DQuat::from_xyzw(1.0, 0.0, 0.0, 0.0)
        } else {
            DQuat::IDENTITY
        });
    }
    let angle = s.atan2(z.z);
    Some(DQuat::from_axis_angle(cross / s, angle))
}

/// MuJoCo's `xyaxes`: x, then y made orthogonal to x, z = x × y.
pub fn xy_axes(x: DVec3, y: DVec3) -> Option<DQuat> {
    let nx = x.length();
    if nx < 1e-12 {
        return None;
    }
    let x = x / nx;
    let y = y - x * x.dot(y);
    let ny = y.length();
    if ny < 1e-12 {
        return None;
    }
    let y = y / ny;
    let z = x.cross(y);
    Some(DQuat::from_mat3(&DMat3::from_cols(x, y, z)).normalize())
}

/// Volume of a shape in m³.
pub fn volume(shape: &GeomShape) -> f64 {
    use std::f64::consts::PI;
    match *shape {
        GeomShape::Sphere { radius } => 4.0 / 3.0 * PI * radius.powi(3),
        GeomShape::Capsule {
            radius,
            half_length,
        } => PI * radius * radius * 2.0 * half_length + 4.0 / 3.0 * PI * radius.powi(3),
        GeomShape::Box { half_size } => 8.0 * half_size.x * half_size.y * half_size.z,
        GeomShape::Cylinder {
            radius,
            half_length,
        } => PI * radius * radius * 2.0 * half_length,
    }
}

/// Principal moments of inertia (about the centre, in the geom frame) of a
/// solid shape of mass `mass`, kg·m².
pub fn principal_inertia(shape: &GeomShape, mass: f64) -> DVec3 {
    match *shape {
        GeomShape::Sphere { radius } => DVec3::splat(0.4 * mass * radius * radius),
        GeomShape::Capsule {
            radius,
            half_length,
        } => {
            // A cylinder plus two hemispheres, each hemisphere's inertia moved
            // from its own centre of mass (3r/8 from its base) to the capsule's.
            let r = radius;
            let h = 2.0 * half_length;
            let v_cyl = h;
            let v_sph = 4.0 / 3.0 * r;
            let m_cyl = mass * v_cyl / (v_cyl + v_sph);
            let m_sph = mass - m_cyl;
            let axial = m_cyl * r * r / 2.0 + m_sph * 0.4 * r * r;
            let transverse = m_cyl * (3.0 * r * r + h * h) / 12.0
                + m_sph * (0.4 * r * r + h * h / 4.0 + 3.0 * h * r / 8.0);
            DVec3::new(transverse, transverse, axial)
        }
        GeomShape::Box { half_size: s } => DVec3::new(
            mass / 3.0 * (s.y * s.y + s.z * s.z),
            mass / 3.0 * (s.x * s.x + s.z * s.z),
            mass / 3.0 * (s.x * s.x + s.y * s.y),
        ),
        GeomShape::Cylinder {
            radius,
            half_length,
        } => {
            let h = 2.0 * half_length;
            let transverse = mass * (3.0 * radius * radius + h * h) / 12.0;
            DVec3::new(transverse, transverse, mass * radius * radius / 2.0)
        }
    }
}

/// A point mass distribution summarised: mass, centre and inertia about the centre.
#[derive(Clone, Copy, Debug)]
pub struct MassProperties {
    /// kg.
    pub mass: f64,
    /// Centre of mass, m.
    pub com: DVec3,
    /// Inertia about `com`, kg·m².
    pub inertia: DMat3,
}

impl Default for MassProperties {
    /// Nothing: zero mass and zero inertia (glam's `DMat3::default()` is the identity).
    fn default() -> Self {
        MassProperties {
            mass: 0.0,
            com: DVec3::ZERO,
            inertia: DMat3::ZERO,
        }
    }
}

impl MassProperties {
    /// A part of mass `mass` at `com` with principal moments `principal`
    /// along the axes of `frame`.
    pub fn from_principal(mass: f64, com: DVec3, frame: DQuat, principal: DVec3) -> Self {
        let r = DMat3::from_quat(frame);
        MassProperties {
            mass,
            com,
            inertia: r * DMat3::from_diagonal(principal) * r.transpose(),
        }
    }

    /// The combined mass properties of `self` and `other` (parallel-axis theorem).
    pub fn combine(self, other: MassProperties) -> MassProperties {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return MassProperties::default();
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |p: &MassProperties| {
            let d = p.com - com;
            p.inertia + (DMat3::from_diagonal(DVec3::splat(d.dot(d))) - outer(d, d)) * p.mass
        };
        MassProperties {
            mass,
            com,
            inertia: shift(&self) + shift(&other),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capsule_inertia_matches_mujoco_compiler() {
        // Values printed by MuJoCo 4.0.1 for size="0.05 0.2", density 1000.
        let shape = GeomShape::Capsule {
            radius: 0.05,
            half_length: 0.2,
        };
        let mass = 1000.0 * volume(&shape);
        assert!((mass - 3.665_191_429_188_092).abs() < 1e-12);
        let i = principal_inertia(&shape, mass);
        assert!((i.x - 0.069_245_938_072_875_05).abs() < 1e-12);
        assert!((i.z - 0.004_450_589_592_585_542).abs() < 1e-12);
    }

    #[test]
    fn euler_sequences_compose_like_mujoco() {
        let a = [0.3, -0.2, 0.5];
        let intrinsic = euler(a, *b"xyz");
        let by_hand = DQuat::from_rotation_x(0.3)
            * DQuat::from_rotation_y(-0.2)
            * DQuat::from_rotation_z(0.5);
        assert!(intrinsic.abs_diff_eq(by_hand, 1e-14));
        let extrinsic = euler(a, *b"XYZ");
        let by_hand = DQuat::from_rotation_z(0.5)
            * DQuat::from_rotation_y(-0.2)
            * DQuat::from_rotation_x(0.3);
        assert!(extrinsic.abs_diff_eq(by_hand, 1e-14));
    }

    #[test]
    fn z_axis_takes_z_to_the_given_direction() {
        let d = DVec3::new(0.3, -0.4, 0.5).normalize();
        assert!((z_axis(d).unwrap_or_default() * DVec3::Z - d).length() < 1e-14);
        assert!((z_axis(-DVec3::Z).unwrap_or_default() * DVec3::Z + DVec3::Z).length() < 1e-14);
    }

    #[test]
    fn combining_two_point_masses_gives_the_dumbbell_inertia() {
        let a = MassProperties {
            mass: 1.0,
            com: DVec3::new(-1.0, 0.0, 0.0),
            inertia: DMat3::ZERO,
        };
        let b = MassProperties {
            mass: 1.0,
            com: DVec3::new(1.0, 0.0, 0.0),
            inertia: DMat3::ZERO,
        };
        let c = a.combine(b);
        assert_eq!(c.com, DVec3::ZERO);
        assert!((c.inertia.y_axis.y - 2.0).abs() < 1e-15 && c.inertia.x_axis.x.abs() < 1e-15);
    }
}

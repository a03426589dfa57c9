//! Mechanical energy, for checking the integrator: kinetic `½ q̇ᵀ M q̇`
//! (armature included), gravitational and spring potential. Joules.

use super::{Data, kinematics, mass_matrix};
use crate::model::Model;

/// Kinetic energy, J (needs kinematics at the current qpos).
pub fn kinetic(model: &Model, d: &Data) -> f64 {
    let m = mass_matrix(model, d);
    let v = nalgebra::DVector::from_column_slice(&d.qvel);
    0.5 * v.dot(&(&m * &v))
}

/// Gravitational plus spring potential energy, J (zero at the world origin and
/// at the springs' rest positions).
pub fn potential(model: &Model, d: &Data) -> f64 {
    let g = if model.options.gravity_enabled {
        model.options.gravity
    } else {
        glam::DVec3::ZERO
    };
    let gravity: f64 = model
        .bodies
        .iter()
        .enumerate()
        .map(|(b, body)| -body.mass * g.dot(d.xipos[b]))
        .sum();
    let springs: f64 = model
        .joints
        .iter()
        .enumerate()
        .map(|(j, joint)| 0.5 * joint.stiffness * (d.qpos[j] - joint.springref).powi(2))
        .sum();
    gravity + springs
}

/// Total mechanical energy at the current state, J.
pub fn total(model: &Model, d: &mut Data) -> f64 {
    kinematics(model, d);
    kinetic(model, d) + potential(model, d)
}

//! Joint-limit penalties: past a bound by `r`, `τ = −M_jj·(k·r + b·q̇)`, never
//! pulling the joint further out. `k` (1/s²) and `b` (1/s) scale with the
//! joint's own inertia `M_jj`, so every joint comes back with the same time
//! constant, as MuJoCo's `solref` does.

use nalgebra::DMatrix;

use super::Data;
use crate::model::Model;

/// Limit torques into `d.qfrc_limit`, given the mass matrix `m` (armature included).
pub fn limit_forces(model: &Model, d: &mut Data, m: &DMatrix<f64>) {
    let (k, b) = (model.options.limit_stiffness, model.options.limit_damping);
    for (j, joint) in model.joints.iter().enumerate() {
        let Some((lo, hi)) = joint.range else {
            continue;
        };
        let q = d.qpos[j];
        let push = |r: f64| -m[(j, j)] * (k * r + b * d.qvel[j]);
        d.qfrc_limit[j] = if q < lo {
            push(q - lo).max(0.0)
        } else if q > hi {
            push(q - hi).min(0.0)
        } else {
            0.0
        };
    }
}

//! The joint-space mass matrix (CRBA) and bias forces (RNEA), in world-frame
//! spatial vectors (Featherstone 2008, ch. 5–6).

use nalgebra::DMatrix;

use super::Data;
use super::spatial::{Force, Motion, SpatialInertia};
use crate::model::Model;

/// Each body's spatial inertia about the world origin.
fn body_inertias(model: &Model, d: &Data) -> Vec<SpatialInertia> {
    model
        .bodies
        .iter()
        .enumerate()
        .map(|(b, body)| {
            let r = d.xmat[b];
            SpatialInertia::from_body(body.mass, d.xipos[b], r * body.inertia * r.transpose())
        })
        .collect()
}

/// The mass matrix `M(q)` with armature on its diagonal (needs kinematics).
pub fn mass_matrix(model: &Model, d: &Data) -> DMatrix<f64> {
    let nv = model.nv();
    let mut composite = body_inertias(model, d);
    for b in (1..model.bodies.len()).rev() {
        let c = composite[b];
        composite[model.bodies[b].parent] += c;
    }
    let mut m = DMatrix::zeros(nv, nv);
    for i in 0..nv {
        let f = composite[model.joints[i].body].apply(d.cdof[i]);
        m[(i, i)] = d.cdof[i].dot(f) + model.joints[i].armature;
        let mut j = model.dof_parent[i];
        while let Some(k) = j {
            let mij = d.cdof[k].dot(f);
            m[(i, k)] = mij;
            m[(k, i)] = mij;
            j = model.dof_parent[k];
        }
    }
    m
}

/// Coriolis, centrifugal and gravity forces into `d.qfrc_bias` (needs
/// kinematics and velocities).
pub fn bias_forces(model: &Model, d: &mut Data) {
    let o = &model.options;
    let g = if o.gravity_enabled {
        o.gravity
    } else {
        glam::DVec3::ZERO
    };
    let inertias = body_inertias(model, d);
    let nb = model.bodies.len();
    // Gravity as an upward acceleration of the world.
    let mut acc = vec![
        Motion {
            w: glam::DVec3::ZERO,
            v: -g
        };
        nb
    ];
    let mut force = vec![Force::ZERO; nb];
    for b in 1..nb {
        let body = &model.bodies[b];
        let mut a = acc[body.parent];
        for j in body.joints.clone() {
            a = a.add_scaled(d.cdof_dot[j], d.qvel[j]);
        }
        acc[b] = a;
        let v = d.cvel[b];
        force[b] = inertias[b].apply(a) + v.cross_force(inertias[b].apply(v));
    }
    for b in (1..nb).rev() {
        let f = force[b];
        force[model.bodies[b].parent] += f;
    }
    for (j, joint) in model.joints.iter().enumerate() {
        d.qfrc_bias[j] = d.cdof[j].dot(force[joint.body]);
    }
}

//! Forward kinematics and velocities, following MuJoCo's `mj_kinematics`
//! operation for operation so that frames agree to rounding.

use glam::{DMat3, DQuat};

use super::Data;
use super::spatial::Motion;
use crate::model::{JointKind, Model};

/// Body, joint, site and geom frames from `d.qpos`, and each dof's motion subspace.
pub fn kinematics(model: &Model, d: &mut Data) {
    for b in 1..model.bodies.len() {
        let body = &model.bodies[b];
        let p = body.parent;
        let mut xpos = d.xpos[p] + d.xmat[p] * body.pos;
        let mut xquat = d.xquat[p] * body.quat;
        for j in body.joints.clone() {
            let joint = &model.joints[j];
            let xaxis = xquat * joint.axis;
            let xanchor = xquat * joint.pos + xpos;
            let offset = d.qpos[j] - joint.qpos0;
            match joint.kind {
                JointKind::Slide => xpos += xaxis * offset,
                JointKind::Hinge => {
                    xquat *= DQuat::from_axis_angle(joint.axis, offset);
                    // Rotate about the anchor, not the body origin.
                    xpos = xanchor - xquat * joint.pos;
                }
            }
            d.xanchor[j] = xanchor;
            d.xaxis[j] = xaxis;
            d.cdof[j] = match joint.kind {
                JointKind::Slide => Motion {
                    w: glam::DVec3::ZERO,
                    v: xaxis,
                },
                JointKind::Hinge => Motion {
                    w: xaxis,
                    v: xanchor.cross(xaxis),
                },
            };
        }
        let xquat = xquat.normalize();
        d.xpos[b] = xpos;
        d.xquat[b] = xquat;
        d.xmat[b] = DMat3::from_quat(xquat);
        d.xipos[b] = xpos + d.xmat[b] * body.com;
    }
    for (s, site) in model.sites.iter().enumerate() {
        d.site_xpos[s] = d.xpos[site.body] + d.xmat[site.body] * site.pos;
    }
    for (g, geom) in model.geoms.iter().enumerate() {
        d.geom_xpos[g] = d.xpos[geom.body] + d.xmat[geom.body] * geom.pos;
        d.geom_xmat[g] = d.xmat[geom.body] * DMat3::from_quat(geom.quat);
    }
}

/// Body spatial velocities and `d(cdof)/dt` from `d.qvel` (needs [`kinematics`]).
pub fn velocities(model: &Model, d: &mut Data) {
    d.cvel[0] = Motion::ZERO;
    for b in 1..model.bodies.len() {
        let body = &model.bodies[b];
        let mut v = d.cvel[body.parent];
        for j in body.joints.clone() {
            // The axis of joint j is carried by the frame before j moves.
            d.cdof_dot[j] = v.cross_motion(d.cdof[j]);
            v = v.add_scaled(d.cdof[j], d.qvel[j]);
        }
        d.cvel[b] = v;
    }
}

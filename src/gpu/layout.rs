//! Host mirrors of the WGSL structs in `shaders/shared/types.wgsl` (keep in
//! sync; a test compares every field offset with naga's layout), and their
//! construction from a [`Model`], which stays the source of truth.

use bytemuck::{Pod, Zeroable};

use crate::error::Error;
use crate::model::{GeomShape, JointKind, Model};

/// Largest model the kernels hold (bodies including the world).
pub const MAX_BODY: usize = 16;
/// Largest number of dofs (and of actuators).
pub const MAX_DOF: usize = 16;
/// Largest number of contact pairs.
pub const MAX_PAIR: usize = 32;
/// "None" in index fields.
pub const NONE: u32 = u32::MAX;

/// `Params.flags`: contacts on.
pub const FLAG_CONTACT: u32 = 1;
/// `Params.flags`: limits on.
pub const FLAG_LIMIT: u32 = 2;
/// `Params.flags`: implicit joint damping.
pub const FLAG_EULERDAMP: u32 = 4;
/// `Params.flags`: start states per (item, goal) pair.
pub const FLAG_STARTS_PER_PAIR: u32 = 8;

/// A goal's w (the rollout kernel's `goals[i].w`) where its cost pays
/// whichever wrist is nearer it, step by step.
pub const GOAL_EITHER: f32 = 0.0;
/// A goal's w where its cost pays the right wrist (site `wrist_r`) and
/// charges the left one's speed (p6).
pub const GOAL_RIGHT: f32 = 1.0;
/// A goal's w where its cost pays the left wrist (site `wrist_l`) and
/// charges the right one's speed (p6).
pub const GOAL_LEFT: f32 = 2.0;
/// A finished pair's goal's w (the kernel reads any negative w so): its
/// rollouts leave every output as it was.
pub const GOAL_FINISHED: f32 = -1.0;

/// Per-dispatch parameters (WGSL `Params`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
#[allow(
    missing_docs,
    reason = "each field is documented in shaders/shared/types.wgsl"
)]
pub struct Params {
    pub rollout_offset: u32,
    pub rollout_count: u32,
    pub horizon: u32,
    pub samples: u32,
    pub goals: u32,
    pub nbody: u32,
    pub nv: u32,
    pub nu: u32,
    pub npair: u32,
    pub flags: u32,
    pub path_sample: u32,
    pub seed: u32,
    pub wrist_r_body: u32,
    pub wrist_l_body: u32,
    pub head_body: u32,
    pub step_offset: u32,
    pub steps: u32,
    pub control_skip: u32,
    pub value_members: u32,
    /// Pair i draws the noise of pair `noise_pair_offset + i` (0: its own).
    pub noise_pair_offset: u32,
    /// Consecutive pairs drawing one noise stream (0 or 1: each its own).
    pub noise_share: u32,
    /// 1: samples 2j and 2j + 1 draw opposite noise (antithetic pairs).
    pub antithetic: u32,
    /// Controls between the noise's knots (0 or 1: white).
    pub noise_knots: u32,
    /// Cost per physics step of each wrist's squared speed, per (m/s)² (p5).
    pub speed_weight: f32,
    pub timestep: f32,
    pub contact_k: f32,
    pub contact_c: f32,
    pub limit_k: f32,
    pub limit_b: f32,
    pub table_height: f32,
    pub value_kappa: f32,
    pub value_weight: f32,
    pub idle_weight: f32,
    pub root_body: u32,
    pub pad0: u32,
    pub pad1: u32,
    pub gravity: [f32; 4],
    pub weights: [f32; 4],
    pub wrist_r_pos: [f32; 4],
    pub wrist_l_pos: [f32; 4],
    pub head_pos: [f32; 4],
    pub wall_top: [f32; 4],
    pub wall_normal: [f32; 4],
    pub wall_along: [f32; 4],
}

/// Parameters of the MPPI update (WGSL `MppiParams`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
#[allow(
    missing_docs,
    reason = "each field is documented in shaders/shared/types.wgsl"
)]
pub struct MppiParams {
    pub pairs: u32,
    pub samples: u32,
    pub horizon: u32,
    pub nu: u32,
    pub seed: u32,
    pub noise_free: u32,
    /// As in `Params`.
    pub noise_pair_offset: u32,
    /// As in `Params`.
    pub noise_share: u32,
    pub lambda: f32,
    pub relative_lambda: f32,
    /// As in `Params`.
    pub antithetic: u32,
    /// As in `Params`.
    pub noise_knots: u32,
}

/// A body (WGSL `GpuBody`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
#[allow(
    missing_docs,
    reason = "each field is documented in shaders/shared/types.wgsl"
)]
pub struct GpuBody {
    pub pos_mass: [f32; 4],
    pub quat: [f32; 4],
    pub com: [f32; 4],
    pub inertia0: [f32; 4],
    pub inertia1: [f32; 4],
    pub inertia2: [f32; 4],
    pub topo: [u32; 4],
}

/// A joint (WGSL `GpuJoint`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
#[allow(
    missing_docs,
    reason = "each field is documented in shaders/shared/types.wgsl"
)]
pub struct GpuJoint {
    pub pos: [f32; 4],
    pub axis: [f32; 4],
    pub limits: [f32; 4],
    pub params: [f32; 4],
    pub topo: [u32; 4],
}

/// A motor (WGSL `GpuActuator`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
#[allow(
    missing_docs,
    reason = "each field is documented in shaders/shared/types.wgsl"
)]
pub struct GpuActuator {
    pub gear_ctrl: [f32; 4],
    pub force: [f32; 4],
    pub topo: [u32; 4],
}

/// A contact pair (WGSL `GpuContactPair`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
#[allow(
    missing_docs,
    reason = "each field is documented in shaders/shared/types.wgsl"
)]
pub struct GpuContactPair {
    pub prim_pos: [f32; 4],
    pub prim_axis: [f32; 4],
    pub box_pos: [f32; 4],
    pub box_rot0: [f32; 4],
    pub box_rot1: [f32; 4],
    pub box_rot2: [f32; 4],
    pub box_half: [f32; 4],
    pub topo: [u32; 4],
}

/// The whole model (WGSL `GpuModel`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
#[allow(
    missing_docs,
    reason = "each field is documented in shaders/shared/types.wgsl"
)]
pub struct GpuModel {
    pub bodies: [GpuBody; MAX_BODY],
    pub joints: [GpuJoint; MAX_DOF],
    pub actuators: [GpuActuator; MAX_DOF],
    pub pairs: [GpuContactPair; MAX_PAIR],
}

fn v4(v: glam::DVec3, w: f64) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w as f32]
}

/// The model's sizes for the kernel: bodies, dofs, actuators, contact pairs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sizes {
    /// Bodies including the world.
    pub nbody: usize,
    /// Degrees of freedom.
    pub nv: usize,
    /// Actuators.
    pub nu: usize,
    /// Contact pairs.
    pub npair: usize,
}

impl GpuModel {
    /// Packs `model` (f64) into the kernel's f32 layout; `noise` is each
    /// actuator's control noise standard deviation.
    pub fn from_model(model: &Model, noise: &[f64]) -> Result<(GpuModel, Sizes), Error> {
        let sizes = Sizes {
            nbody: model.bodies.len(),
            nv: model.nv(),
            nu: model.nu(),
            npair: model.contact_pairs.len(),
        };
        let too_big = |what: &str, n: usize, max: usize| {
            Error::Gpu(format!(
                "model {} has {n} {what}; the GPU kernels hold at most {max}",
                model.name
            ))
        };
        if sizes.nbody > MAX_BODY {
            return Err(too_big("bodies (with the world)", sizes.nbody, MAX_BODY));
        }
        if sizes.nv > MAX_DOF {
            return Err(too_big("degrees of freedom", sizes.nv, MAX_DOF));
        }
        if sizes.nu > MAX_DOF {
            return Err(too_big("actuators", sizes.nu, MAX_DOF));
        }
        if sizes.npair > MAX_PAIR {
            return Err(too_big("contact pairs", sizes.npair, MAX_PAIR));
        }
        if noise.len() != sizes.nu {
            return Err(Error::Invalid(format!(
                "{} noise levels for {} actuators",
                noise.len(),
                sizes.nu
            )));
        }
        let mut g = GpuModel::zeroed();
        for (b, body) in model.bodies.iter().enumerate() {
            let i = body.inertia;
            g.bodies[b] = GpuBody {
                pos_mass: v4(body.pos, body.mass),
                quat: [
                    body.quat.x as f32,
                    body.quat.y as f32,
                    body.quat.z as f32,
                    body.quat.w as f32,
                ],
                com: v4(body.com, 0.0),
                inertia0: v4(i.x_axis, 0.0),
                inertia1: v4(i.y_axis, 0.0),
                inertia2: v4(i.z_axis, 0.0),
                topo: [
                    body.parent as u32,
                    body.joints.start as u32,
                    body.joints.len() as u32,
                    model.body_last_dof[b].map_or(NONE, |j| j as u32),
                ],
            };
        }
        for (j, joint) in model.joints.iter().enumerate() {
            let (lo, hi) = joint.range.unwrap_or((0.0, 0.0));
            g.joints[j] = GpuJoint {
                pos: v4(joint.pos, 0.0),
                axis: v4(joint.axis, 0.0),
                limits: [
                    lo as f32,
                    hi as f32,
                    joint.damping as f32,
                    joint.stiffness as f32,
                ],
                params: [
                    joint.springref as f32,
                    joint.armature as f32,
                    joint.qpos0 as f32,
                    0.0,
                ],
                topo: [
                    u32::from(joint.kind == JointKind::Slide),
                    joint.body as u32,
                    model.dof_parent[j].map_or(NONE, |k| k as u32),
                    u32::from(joint.range.is_some()),
                ],
            };
        }
        for (a, act) in model.actuators.iter().enumerate() {
            let (clo, chi) = act.ctrlrange.unwrap_or((0.0, 0.0));
            let (flo, fhi) = act.forcerange.unwrap_or((0.0, 0.0));
            g.actuators[a] = GpuActuator {
                gear_ctrl: [act.gear as f32, clo as f32, chi as f32, noise[a] as f32],
                force: [flo as f32, fhi as f32, 0.0, 0.0],
                topo: [
                    act.joint as u32,
                    u32::from(act.ctrlrange.is_some()),
                    u32::from(act.forcerange.is_some()),
                    0,
                ],
            };
        }
        for (p, &(gp, gb)) in model.contact_pairs.iter().enumerate() {
            let (prim, boxg) = (&model.geoms[gp], &model.geoms[gb]);
            let (radius, half_length) = match prim.shape {
                GeomShape::Sphere { radius } => (radius, 0.0),
                GeomShape::Capsule {
                    radius,
                    half_length,
                } => (radius, half_length),
                _ => {
                    return Err(Error::Gpu(format!(
                        "contact pair {p}: {} is not a sphere or capsule",
                        prim.name
                    )));
                }
            };
            let GeomShape::Box { half_size } = boxg.shape else {
                return Err(Error::Gpu(format!(
                    "contact pair {p}: {} is not a box",
                    boxg.name
                )));
            };
            let rot = glam::DMat3::from_quat(boxg.quat);
            g.pairs[p] = GpuContactPair {
                prim_pos: v4(prim.pos, radius),
                prim_axis: v4(prim.quat * glam::DVec3::Z, half_length),
                box_pos: v4(boxg.pos, 0.0),
                box_rot0: v4(rot.x_axis, 0.0),
                box_rot1: v4(rot.y_axis, 0.0),
                box_rot2: v4(rot.z_axis, 0.0),
                box_half: v4(half_size, 0.0),
                topo: [prim.body as u32, boxg.body as u32, 0, 0],
            };
        }
        Ok((g, sizes))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use naga::proc::Layouter;

    /// Every field of every host struct sits where naga puts the WGSL field.
    #[test]
    fn host_structs_match_naga_layout() {
        let (module, _) =
            crate::gpu::shaders::validate("rollout").unwrap_or_else(|e| panic!("{e}"));
        let mut layouter = Layouter::default();
        layouter.update(module.to_ctx()).expect("layout");
        macro_rules! fields {
            ($t:ty; $($f:ident),*) => {
                (stringify!($t), size_of::<$t>(), vec![$((stringify!($f), std::mem::offset_of!($t, $f))),*])
            };
        }
        let host = [
            fields!(Params; rollout_offset, rollout_count, horizon, samples, goals, nbody, nv, nu, npair, flags,
                path_sample, seed, wrist_r_body, wrist_l_body, head_body, step_offset, steps, control_skip, value_members, noise_pair_offset, noise_share, antithetic, noise_knots, speed_weight, timestep, contact_k, contact_c,
                limit_k, limit_b, table_height, value_kappa, value_weight, idle_weight, root_body, pad0, pad1, gravity, weights, wrist_r_pos, wrist_l_pos, head_pos, wall_top, wall_normal, wall_along),
            fields!(GpuBody; pos_mass, quat, com, inertia0, inertia1, inertia2, topo),
            fields!(GpuJoint; pos, axis, limits, params, topo),
            fields!(GpuActuator; gear_ctrl, force, topo),
            fields!(GpuContactPair; prim_pos, prim_axis, box_pos, box_rot0, box_rot1, box_rot2, box_half, topo),
            fields!(GpuModel; bodies, joints, actuators, pairs),
            fields!(MppiParams; pairs, samples, horizon, nu, seed, noise_free, noise_pair_offset, noise_share, lambda, relative_lambda, antithetic, noise_knots),
        ];
        for (name, size, fields) in host {
            let fields: Vec<(&str, usize)> = fields;
            let (handle, ty) = module
                .types
                .iter()
                .find(|(_, t)| t.name.as_deref() == Some(name))
                .unwrap_or_else(|| panic!("no WGSL struct {name}"));
            let naga::TypeInner::Struct { members, span } = &ty.inner else {
                panic!("{name} is not a struct")
            };
            assert_eq!(*span as usize, size, "{name}: size");
            assert_eq!(layouter[handle].size as usize, size, "{name}: size");
            for &(field, offset) in &fields {
                let m = members
                    .iter()
                    .find(|m| m.name.as_deref() == Some(field))
                    .unwrap_or_else(|| panic!("{name}.{field}"));
                assert_eq!(m.offset as usize, offset, "{name}.{field}: offset");
            }
            assert_eq!(
                members.len(),
                fields.len(),
                "{name}: the host lists every WGSL field"
            );
        }
    }

    /// Every constant of `shaders/shared/types.wgsl` holds the host's value:
    /// the sizes, the flag bits and the goal's w encoding are written on both
    /// sides, and a change to one alone would misread every buffer.
    #[test]
    fn shader_constants_match_the_host() {
        use naga::{Expression, Literal};
        let (module, _) =
            crate::gpu::shaders::validate("rollout").unwrap_or_else(|e| panic!("{e}"));
        let wgsl = |name: &str| {
            let (_, c) = module
                .constants
                .iter()
                .find(|(_, c)| c.name.as_deref() == Some(name))
                .unwrap_or_else(|| panic!("no WGSL constant {name}"));
            match module.global_expressions[c.init] {
                Expression::Literal(Literal::U32(v)) => f64::from(v),
                Expression::Literal(Literal::F32(v)) => f64::from(v),
                ref e => panic!("{name} is {e:?}, not a u32 or f32 literal"),
            }
        };
        let host = [
            ("MAX_BODY", MAX_BODY as f64),
            ("MAX_DOF", MAX_DOF as f64),
            ("MAX_PAIR", MAX_PAIR as f64),
            ("NONE", f64::from(NONE)),
            ("FLAG_CONTACT", f64::from(FLAG_CONTACT)),
            ("FLAG_LIMIT", f64::from(FLAG_LIMIT)),
            ("FLAG_EULERDAMP", f64::from(FLAG_EULERDAMP)),
            ("FLAG_STARTS_PER_PAIR", f64::from(FLAG_STARTS_PER_PAIR)),
            ("GOAL_EITHER", f64::from(GOAL_EITHER)),
            ("GOAL_RIGHT", f64::from(GOAL_RIGHT)),
            ("GOAL_LEFT", f64::from(GOAL_LEFT)),
            ("GOAL_FINISHED", f64::from(GOAL_FINISHED)),
        ];
        for (name, value) in host {
            assert_eq!(wgsl(name), value, "{name}");
        }
        let declared: Vec<&str> = include_str!("../../shaders/shared/types.wgsl")
            .lines()
            .filter_map(|l| l.strip_prefix("const ")?.split(':').next())
            .collect();
        let listed: Vec<&str> = host.iter().map(|(n, _)| *n).collect();
        assert_eq!(
            declared, listed,
            "the host lists every constant of types.wgsl"
        );
    }
}

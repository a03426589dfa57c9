//! One emitter per specialisable block of `shaders/rollout.wgsl`, each named
//! after the WGSL function it writes: the generic body's operations in its
//! order, with the model's loops unrolled, its indices constant and its
//! numbers literal. Each returns the function's whole text (signature to
//! closing brace, newline-terminated).

use super::Target;
use super::wgsl::{Writer, f, m3, v3, v4};
use crate::gpu::layout::{FLAG_CONTACT, FLAG_EULERDAMP, FLAG_LIMIT, MAX_DOF};

/// Index of entry (r, c) in the row-major `mass` array.
fn mi(r: usize, c: usize) -> usize {
    r * MAX_DOF + c
}

/// `fn signature { body }` as text.
fn function(signature: &str, body: impl FnOnce(&mut Writer)) -> String {
    let mut w = Writer::default();
    w.block(signature, body);
    w.finish()
}

/// Body poses, joint motion axes (`cdof_*`) and centres of mass from `qpos`.
pub(super) fn kinematics(t: &Target) -> String {
    let g = t.model;
    function("fn kinematics()", |w| {
        w.line("xpos[0] = vec3<f32>(0.0);");
        w.line("xquat[0] = vec4<f32>(0.0, 0.0, 0.0, 1.0);");
        w.line("xmat[0] = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));");
        for b in 1..t.sizes.nbody {
            let body = &g.bodies[b];
            let p = t.parent(b);
            w.scope(|w| {
                w.line(format!(
                    "var pos = xpos[{p}] + xmat[{p}] * {};",
                    v3(body.pos_mass)
                ));
                w.line(format!(
                    "var quat = quat_mul(xquat[{p}], {});",
                    v4(body.quat)
                ));
                for j in t.joints_of(b) {
                    let joint = &g.joints[j];
                    let (a, jp) = (v3(joint.axis), v3(joint.pos));
                    w.scope(|w| {
                        w.line(format!("let axis = quat_rotate(quat, {a});"));
                        w.line(format!("let anchor = quat_rotate(quat, {jp}) + pos;"));
                        w.line(format!("let offset = qpos[{j}] - {};", f(joint.params[2])));
                        if joint.topo[0] == 1 {
                            w.line("pos += axis * offset;");
                            w.line(format!("cdof_w[{j}] = vec3<f32>(0.0);"));
                            w.line(format!("cdof_v[{j}] = axis;"));
                        } else {
                            w.line(format!(
                                "quat = quat_mul(quat, quat_axis_angle({a}, offset));"
                            ));
                            w.line(format!("pos = anchor - quat_rotate(quat, {jp});"));
                            w.line(format!("cdof_w[{j}] = axis;"));
                            w.line(format!("cdof_v[{j}] = cross(anchor, axis);"));
                        }
                    });
                }
                w.line("quat = normalize(quat);");
                w.line(format!("xpos[{b}] = pos;"));
                w.line(format!("xquat[{b}] = quat;"));
                w.line(format!("xmat[{b}] = quat_to_mat(quat);"));
                w.line(format!("xipos[{b}] = pos + xmat[{b}] * {};", v3(body.com)));
            });
        }
    })
}

/// Body velocities (`cvel_*`) and the axes' rates of change (`cdot_*`) from `qvel`.
pub(super) fn velocities(t: &Target) -> String {
    function("fn velocities()", |w| {
        w.line("cvel_w[0] = vec3<f32>(0.0);");
        w.line("cvel_v[0] = vec3<f32>(0.0);");
        for b in 1..t.sizes.nbody {
            let p = t.parent(b);
            w.scope(|w| {
                w.line(format!("var w = cvel_w[{p}];"));
                w.line(format!("var v = cvel_v[{p}];"));
                for j in t.joints_of(b) {
                    w.line(format!("cdot_w[{j}] = cross(w, cdof_w[{j}]);"));
                    w.line(format!(
                        "cdot_v[{j}] = cross(w, cdof_v[{j}]) + cross(v, cdof_w[{j}]);"
                    ));
                    w.line(format!("w += cdof_w[{j}] * qvel[{j}];"));
                    w.line(format!("v += cdof_v[{j}] * qvel[{j}];"));
                }
                w.line(format!("cvel_w[{b}] = w;"));
                w.line(format!("cvel_v[{b}] = v;"));
            });
        }
    })
}

/// `qfrc = −bias` by Newton–Euler, leaving each body's own inertia in `in_*`.
pub(super) fn bias_forces(t: &Target) -> String {
    let g = t.model;
    function("fn bias_forces()", |w| {
        w.line("acc_w[0] = vec3<f32>(0.0);");
        w.line("acc_v[0] = -params.gravity.xyz;");
        for b in 1..t.sizes.nbody {
            let body = &g.bodies[b];
            let p = t.parent(b);
            w.scope(|w| {
                w.line(format!("var aw = acc_w[{p}];"));
                w.line(format!("var av = acc_v[{p}];"));
                for j in t.joints_of(b) {
                    w.line(format!("aw += cdot_w[{j}] * qvel[{j}];"));
                    w.line(format!("av += cdot_v[{j}] * qvel[{j}];"));
                }
                w.line(format!("acc_w[{b}] = aw;"));
                w.line(format!("acc_v[{b}] = av;"));
                w.line(format!("let m = {};", f(body.pos_mass[3])));
                w.line(format!("let r = xmat[{b}];"));
                w.line(format!("let c = xipos[{b}];"));
                w.line("let shift = mat3x3<f32>(vec3<f32>(dot(c, c), 0.0, 0.0), vec3<f32>(0.0, dot(c, c), 0.0), vec3<f32>(0.0, 0.0, dot(c, c))) - outer(c, c);");
                w.line(format!("in_m[{b}] = m;"));
                w.line(format!("in_h[{b}] = c * m;"));
                w.line(format!(
                    "in_i[{b}] = r * {} * transpose(r) + shift * m;",
                    m3(body.inertia0, body.inertia1, body.inertia2)
                ));
                w.line(format!("let w = cvel_w[{b}];"));
                w.line(format!("let v = cvel_v[{b}];"));
                w.line(format!("let ia_n = in_i[{b}] * aw + cross(in_h[{b}], av);"));
                w.line(format!("let ia_f = av * in_m[{b}] - cross(in_h[{b}], aw);"));
                w.line(format!("let iv_n = in_i[{b}] * w + cross(in_h[{b}], v);"));
                w.line(format!("let iv_f = v * in_m[{b}] - cross(in_h[{b}], w);"));
                w.line(format!(
                    "frc_n[{b}] = ia_n + cross(w, iv_n) + cross(v, iv_f);"
                ));
                w.line(format!("frc_f[{b}] = ia_f + cross(w, iv_f);"));
            });
        }
        for b in (1..t.sizes.nbody).rev() {
            let p = t.parent(b);
            if p != 0 {
                w.line(format!("frc_n[{p}] += frc_n[{b}];"));
                w.line(format!("frc_f[{p}] += frc_f[{b}];"));
            }
        }
        for j in 0..t.sizes.nv {
            let b = g.joints[j].topo[1];
            w.line(format!(
                "qfrc[{j}] = -(dot(cdof_w[{j}], frc_n[{b}]) + dot(cdof_v[{j}], frc_f[{b}]));"
            ));
        }
    })
}

/// The joint-space mass matrix by composite rigid bodies (armature on the diagonal).
pub(super) fn mass_matrix(t: &Target) -> String {
    let (g, nv) = (t.model, t.sizes.nv);
    function("fn mass_matrix()", |w| {
        for r in 0..nv {
            for c in 0..nv {
                w.line(format!("mass[{}] = 0.0;", mi(r, c)));
            }
        }
        for b in (1..t.sizes.nbody).rev() {
            let p = t.parent(b);
            if p != 0 {
                w.line(format!("in_m[{p}] += in_m[{b}];"));
                w.line(format!("in_h[{p}] += in_h[{b}];"));
                w.line(format!("in_i[{p}] += in_i[{b}];"));
            }
        }
        for i in 0..nv {
            let b = g.joints[i].topo[1];
            w.scope(|w| {
                w.line(format!(
                    "let f_n = in_i[{b}] * cdof_w[{i}] + cross(in_h[{b}], cdof_v[{i}]);"
                ));
                w.line(format!(
                    "let ff = cdof_v[{i}] * in_m[{b}] - cross(in_h[{b}], cdof_w[{i}]);"
                ));
                w.line(format!(
                    "mass[{}] = dot(cdof_w[{i}], f_n) + dot(cdof_v[{i}], ff) + {};",
                    mi(i, i),
                    f(g.joints[i].params[1])
                ));
                for q in t.chain_above(i) {
                    w.line(format!(
                        "let m{q} = dot(cdof_w[{q}], f_n) + dot(cdof_v[{q}], ff);"
                    ));
                    w.line(format!("mass[{}] = m{q};", mi(i, q)));
                    w.line(format!("mass[{}] = m{q};", mi(q, i)));
                }
            });
        }
    })
}

/// The motors' controls of one control interval: nominal plus noise,
/// clamped to the control range, into `ctrl`; the WGSL function returns
/// their effort Σu².
pub(super) fn controls(t: &Target) -> String {
    let (g, nu) = (t.model, t.sizes.nu);
    function(
        "fn controls(rollout: u32, pair_index: u32, t: u32, noisy: bool) -> f32",
        |w| {
            w.line("var effort = 0.0;");
            w.line(format!(
                "let base = (pair_index * params.horizon + t) * {nu}u;"
            ));
            w.line("let noise_rollout = noise_stream(pair_index, rollout % params.samples, params.samples, params.noise_pair_offset, params.noise_share);");
            for a in 0..nu {
                let act = &g.actuators[a];
                w.scope(|w| {
                    w.line(format!("var u = nominal[base + {a}u];"));
                    w.block("if noisy", |w| {
                        w.line(format!(
                            "u += {} * control_noise(params.seed, noise_rollout, t, {a}u, params.antithetic, params.noise_knots);",
                            f(act.gear_ctrl[3])
                        ));
                    });
                    if act.topo[1] == 1 {
                        w.line(format!(
                            "u = clamp(u, {}, {});",
                            f(act.gear_ctrl[1]),
                            f(act.gear_ctrl[2])
                        ));
                    }
                    w.line("effort += u * u;");
                    w.line(format!("ctrl[{a}] = u;"));
                });
            }
            w.line("return effort;");
        },
    )
}

/// Springs, dampers, motors (the controls in `ctrl`, clamped to the force
/// range), limits and the implicit damping's diagonal.
pub(super) fn forces(t: &Target) -> String {
    let (g, nv, nu) = (t.model, t.sizes.nv, t.sizes.nu);
    function("fn forces()", |w| {
        w.line("let h = params.timestep;");
        for j in 0..nv {
            let (l, pr) = (g.joints[j].limits, g.joints[j].params);
            w.line(format!(
                "qfrc[{j}] += -{} * (qpos[{j}] - {}) - {} * qvel[{j}];",
                f(l[3]),
                f(pr[0]),
                f(l[2])
            ));
        }
        for a in 0..nu {
            let act = &g.actuators[a];
            w.scope(|w| {
                w.line(format!("var u = ctrl[{a}];"));
                if act.topo[2] == 1 {
                    w.line(format!(
                        "u = clamp(u, {}, {});",
                        f(act.force[0]),
                        f(act.force[1])
                    ));
                }
                w.line(format!(
                    "qfrc[{}] += {} * u;",
                    act.topo[0],
                    f(act.gear_ctrl[0])
                ));
            });
        }
        if t.has(FLAG_LIMIT) {
            for j in (0..nv).filter(|&j| g.joints[j].topo[3] == 1) {
                let (lo, hi) = (f(g.joints[j].limits[0]), f(g.joints[j].limits[1]));
                let d = mi(j, j);
                w.if_else(
                        format!("qpos[{j}] < {lo}"),
                        |w| {
                            w.line(format!("qfrc[{j}] += max(-mass[{d}] * (params.limit_k * (qpos[{j}] - {lo}) + params.limit_b * qvel[{j}]), 0.0);"));
                        },
                        format!("else if qpos[{j}] > {hi}"),
                        |w| {
                            w.line(format!("qfrc[{j}] += min(-mass[{d}] * (params.limit_k * (qpos[{j}] - {hi}) + params.limit_b * qvel[{j}]), 0.0);"));
                        },
                    );
            }
        }
        if t.has(FLAG_EULERDAMP) {
            for j in 0..nv {
                w.line(format!(
                    "mass[{}] += h * {};",
                    mi(j, j),
                    f(g.joints[j].limits[2])
                ));
            }
        }
    })
}

/// The penalty contacts: a cheap bound for every pair in straight-line
/// code, then one loop over the pairs it leaves (`near`, a bit per pair, in
/// pair order), whose body is one pair's generic code on data gathered by
/// pair. Why not one block per pair: a software adapter (lavapipe in Mesa
/// 22) runs every instruction of an `if` under a lane mask, taken or not,
/// so the blocks cost their whole code at every step; a loop whose lanes
/// have all left it stops, so the body costs one pass when nothing is near
/// and one per pair near in the busiest lane. The forces and the implicit
/// terms into the mass matrix are the per-pair code's, pair by pair in
/// order; a dof off the pair's chains adds an exact zero. The WGSL function
/// returns the summed normal force, N.
pub(super) fn contacts(t: &Target) -> String {
    function("fn contacts() -> f32", |w| {
        w.line("let h = params.timestep;");
        w.line("let k = params.contact_k;");
        w.line("let c = params.contact_c;");
        w.line("var total = 0.0;");
        if t.has(FLAG_CONTACT) && t.sizes.npair > 0 {
            let shapes = Shapes::of(t);
            near_pairs(w, t, &shapes);
            // A `for` over the pair count (not a bare `loop`) so that the
            // operation count reads its most passes from the code.
            w.block(
                format!("for (var round = 0u; round < {}u; round++)", t.sizes.npair),
                |w| {
                    w.block("if near == 0u", |w| w.line("break;"));
                    w.line("let i = firstTrailingBit(near);");
                    w.line("near = near & (near - 1u);");
                    gather_pair(w, t, &shapes);
                    contact_pair(w, &shapes);
                },
            );
        }
        w.line("return total;");
    })
}

/// The distinct primitives (sphere or capsule on a body) and boxes of a
/// model's contact pairs, and each pair's index into both.
struct Shapes {
    /// Index into `t.model.pairs` of a pair with each primitive.
    prims: Vec<usize>,
    /// Index into `t.model.pairs` of a pair with each box.
    boxes: Vec<usize>,
    /// Per pair: (primitive, box).
    of_pair: Vec<(usize, usize)>,
    /// Whether any box moves with a body (then its velocity and chain count).
    moving_boxes: bool,
    /// The dofs on any pair's chains, ascending.
    dofs: Vec<usize>,
}

impl Shapes {
    fn of(t: &Target) -> Shapes {
        let pairs = &t.model.pairs[..t.sizes.npair];
        let prim_key =
            |p: &crate::gpu::layout::GpuContactPair| (p.topo[0], p.prim_pos, p.prim_axis);
        let box_key = |p: &crate::gpu::layout::GpuContactPair| {
            (
                p.topo[1], p.box_pos, p.box_rot0, p.box_rot1, p.box_rot2, p.box_half,
            )
        };
        let (mut prims, mut boxes, mut of_pair) = (Vec::new(), Vec::new(), Vec::new());
        // Where in `firsts` the first pair `alike` pair i is, adding i if none is.
        fn first_alike(firsts: &mut Vec<usize>, i: usize, alike: impl Fn(usize) -> bool) -> usize {
            match firsts.iter().position(|&j| alike(j)) {
                Some(k) => k,
                None => {
                    firsts.push(i);
                    firsts.len() - 1
                }
            }
        }
        for (i, pair) in pairs.iter().enumerate() {
            let g = first_alike(&mut prims, i, |j| prim_key(&pairs[j]) == prim_key(pair));
            let b = first_alike(&mut boxes, i, |j| box_key(&pairs[j]) == box_key(pair));
            of_pair.push((g, b));
        }
        let moving_boxes = pairs.iter().any(|p| p.topo[1] != 0);
        let mut dofs: Vec<usize> = pairs
            .iter()
            .flat_map(|p| {
                let mut d = t.chain(p.topo[0] as usize);
                d.extend(t.chain(p.topo[1] as usize));
                d
            })
            .collect();
        dofs.sort_unstable();
        dofs.dedup();
        Shapes {
            prims,
            boxes,
            of_pair,
            moving_boxes,
            dofs,
        }
    }
}

/// A bit per dof of `dofs`, as a WGSL `u32` literal.
fn dof_mask(dofs: &[usize]) -> String {
    format!("{}u", dofs.iter().fold(0u32, |m, &j| m | 1 << j))
}

/// `var near`: a bit per pair whose primitive can reach its box: for a box
/// of the world, the two world axis-aligned bounding boxes overlap; for a
/// box on a body, the primitive's bounding sphere (centre, radius plus
/// half-length) reaches the box's. Both hold wherever the two touch, so a
/// pair left out has no force; the loop's body tests the pair itself.
fn near_pairs(w: &mut Writer, t: &Target, shapes: &Shapes) {
    for (g, &i) in shapes.prims.iter().enumerate() {
        let pair = &t.model.pairs[i];
        let pb = pair.topo[0] as usize;
        w.line(format!(
            "let center_p{g} = xpos[{pb}] + xmat[{pb}] * {};",
            v3(pair.prim_pos)
        ));
        // Half-extent of the primitive's world AABB (a capsule's core
        // segment ± its radius; the radius is added with the slack below).
        if pair.prim_axis[3] > 0.0 {
            w.line(format!(
                "let axis_p{g} = xmat[{pb}] * {} * {};",
                v3(pair.prim_axis),
                f(pair.prim_axis[3])
            ));
            w.line(format!("let span_p{g} = abs(axis_p{g});"));
        } else {
            w.line(format!("let axis_p{g} = vec3<f32>(0.0);"));
            w.line(format!("let span_p{g} = vec3<f32>(0.0);"));
        }
    }
    for (b, &i) in shapes.boxes.iter().enumerate() {
        let pair = &t.model.pairs[i];
        let bb = pair.topo[1] as usize;
        if bb == 0 {
            let rows = [pair.box_rot0, pair.box_rot1, pair.box_rot2];
            // Half-extent of the world AABB: |R| · half, row by row (the
            // matrix's columns are the box's axes in the world frame).
            let extent: Vec<f32> = (0..3)
                .map(|r| {
                    (0..3)
                        .map(|a| (rows[a][r] * pair.box_half[a]).abs())
                        .sum::<f32>()
                })
                .collect();
            w.line(format!("let center_b{b} = {};", v3(pair.box_pos)));
            w.line(format!(
                "let extent_b{b} = {};",
                v3([extent[0], extent[1], extent[2], 0.0])
            ));
        } else {
            w.line(format!(
                "let center_b{b} = xpos[{bb}] + xmat[{bb}] * {};",
                v3(pair.box_pos)
            ));
        }
    }
    w.line("var near = 0u;");
    for (i, &(g, b)) in shapes.of_pair.iter().enumerate() {
        let pair = &t.model.pairs[i];
        // 10 µm of slack for the rounding of the bounds in f32.
        let bound = pair.prim_pos[3] + pair.prim_axis[3] + 1e-5;
        let reaches = if pair.topo[1] == 0 {
            // The two AABBs overlap.
            format!(
                "all(abs(center_p{g} - center_b{b}) <= extent_b{b} + span_p{g} + vec3<f32>({}))",
                f(pair.prim_pos[3] + 1e-5)
            )
        } else {
            let half = pair.box_half;
            let box_radius = (half[0] * half[0] + half[1] * half[1] + half[2] * half[2]).sqrt();
            format!(
                "distance(center_p{g}, center_b{b}) <= {}",
                f(bound + box_radius)
            )
        };
        w.line(format!(
            "near = near | select(0u, {}u, {reaches});",
            1u32 << i
        ));
    }
}

/// The loop body's data for pair `i`: its primitive's (body pose, axis,
/// radius, velocity, chain) and its box's (centre, rotation, half-extents,
/// and for a box on a body its velocity and chain), each chosen by index.
fn gather_pair(w: &mut Writer, t: &Target, shapes: &Shapes) {
    w.line("var g = 0u;");
    w.line("var bx = 0u;");
    for (i, &(g, b)) in shapes.of_pair.iter().enumerate() {
        if g != 0 {
            w.line(format!("g = select(g, {g}u, i == {i}u);"));
        }
        if b != 0 {
            w.line(format!("bx = select(bx, {b}u, i == {i}u);"));
        }
    }
    // The first primitive and box declare the variables, the others assign
    // them under their index.
    let set = |w: &mut Writer, first: bool, name: &str, value: String| {
        let head = if first { "var " } else { "" };
        w.line(format!("{head}{name} = {value};"));
    };
    let prim = |w: &mut Writer, g: usize| {
        let first = g == 0;
        let pair = &t.model.pairs[shapes.prims[g]];
        let pb = pair.topo[0] as usize;
        set(w, first, "center_p", format!("center_p{g}"));
        set(w, first, "axis", format!("axis_p{g}"));
        set(w, first, "radius", f(pair.prim_pos[3]));
        set(w, first, "reach", f(pair.prim_axis[3]));
        set(w, first, "vel_pw", format!("cvel_w[{pb}]"));
        set(w, first, "vel_pv", format!("cvel_v[{pb}]"));
        set(w, first, "chain_p", dof_mask(&t.chain(pb)));
    };
    prim(w, 0);
    for g in 1..shapes.prims.len() {
        w.block(format!("if g == {g}u"), |w| prim(w, g));
    }
    let boxed = |w: &mut Writer, b: usize| {
        let first = b == 0;
        let pair = &t.model.pairs[shapes.boxes[b]];
        let bb = pair.topo[1] as usize;
        let rot = m3(pair.box_rot0, pair.box_rot1, pair.box_rot2);
        set(w, first, "center", format!("center_b{b}"));
        if bb == 0 {
            set(w, first, "rot", rot);
        } else {
            set(w, first, "rot", format!("xmat[{bb}] * {rot}"));
        }
        set(w, first, "half", v3(pair.box_half));
        if shapes.moving_boxes {
            if bb == 0 {
                set(w, first, "vel_bw", "vec3<f32>(0.0)".into());
                set(w, first, "vel_bv", "vec3<f32>(0.0)".into());
            } else {
                set(w, first, "vel_bw", format!("cvel_w[{bb}]"));
                set(w, first, "vel_bv", format!("cvel_v[{bb}]"));
            }
            set(w, first, "chain_b", dof_mask(&t.chain(bb)));
        }
    };
    boxed(w, 0);
    for b in 1..shapes.boxes.len() {
        w.block(format!("if bx == {b}u"), |w| boxed(w, b));
    }
}

/// One pair's code in the loop of [`contacts`] on the gathered data, each
/// early out a `continue`.
fn contact_pair(w: &mut Writer, shapes: &Shapes) {
    let early_out = |w: &mut Writer, condition: &str| {
        w.block(format!("if {condition}"), |w| w.line("continue;"))
    };
    w.line("let a = center_p - axis;");
    w.line("let e = center_p + axis;");
    w.line("let to_box = transpose(rot);");
    w.line("let fm = local_box_distance(to_box * (center_p - center), half);");
    early_out(w, "fm > radius + reach");
    w.line("let local_a = to_box * (a - center);");
    w.line("let local_e = to_box * (e - center);");
    w.line("let fa = local_box_distance(local_a, half);");
    w.line("let fe = local_box_distance(local_e, half);");
    early_out(w, "min(fa, fe) + fm - reach > 2.0 * radius");
    w.line("let t = deepest_t(local_a, local_e, fa, fe, half);");
    w.line("let p = a + (e - a) * t;");
    w.line("let dn = box_distance(p, center, rot, half);");
    w.line("let depth = radius - dn.w;");
    early_out(w, "depth <= 0.0");
    w.line("let normal = dn.xyz;");
    w.line("let point = p - normal * (radius + dn.w) * 0.5;");
    w.line("let v_prim = vel_pv + cross(vel_pw, point);");
    if shapes.moving_boxes {
        w.line("let v_box = vel_bv + cross(vel_bw, point);");
    } else {
        w.line("let v_box = vec3<f32>(0.0);");
    }
    w.line("let force = max(k * depth - c * dot(normal, v_prim - v_box), 0.0);");
    early_out(w, "force == 0.0");
    w.line("total += force;");
    w.line("let moment = cross(point, normal);");
    // The normal Jacobian row: + along the primitive's chain, − along the box's.
    // `0.0 + row` is the old per-pair code's `var jac = 0.0; jac += row`
    // written as one select, so that its rounding (and the plans) stay the same.
    for &j in &shapes.dofs {
        let row = format!("dot(cdof_w[{j}], moment) + dot(cdof_v[{j}], normal)");
        w.line(format!(
            "var jac{j} = select(0.0, 0.0 + {row}, (chain_p & {}u) != 0u);",
            1u32 << j
        ));
        if shapes.moving_boxes {
            w.line(format!(
                "jac{j} = select(jac{j}, jac{j} - ({row}), (chain_b & {}u) != 0u);",
                1u32 << j
            ));
        }
    }
    w.line("var separating = 0.0;");
    for &j in &shapes.dofs {
        w.line(format!("separating += jac{j} * qvel[{j}];"));
    }
    w.line("let explicit_force = force - k * h * separating;");
    w.line("let stiff = k * h * h + c * h;");
    for &r in &shapes.dofs {
        w.line(format!("qfrc[{r}] += jac{r} * explicit_force;"));
        // The solve reads the lower triangle only.
        for &s in shapes.dofs.iter().filter(|&&s| s <= r) {
            w.line(format!("mass[{}] += stiff * jac{r} * jac{s};", mi(r, s)));
        }
    }
}

/// `first - a * b - …` over the `(a, b)` pairs of `products`.
fn minus_products(first: String, products: impl Iterator<Item = (String, String)>) -> String {
    products.fold(first, |s, (a, b)| format!("{s} - {a} * {b}"))
}

/// `mass · x = qfrc` solved in place (x into `qfrc`) by a dense Cholesky factorisation.
pub(super) fn solve(t: &Target) -> String {
    let nv = t.sizes.nv;
    let m = |r: usize, c: usize| format!("mass[{}]", mi(r, c));
    function("fn solve()", |w| {
        for j in 0..nv {
            let d = minus_products(m(j, j), (0..j).map(|q| (m(j, q), m(j, q))));
            w.line(format!("let l{j} = sqrt({d});"));
            w.line(format!("mass[{}] = l{j};", mi(j, j)));
            for i in j + 1..nv {
                let s = minus_products(m(i, j), (0..j).map(|q| (m(i, q), m(j, q))));
                w.line(format!("mass[{}] = ({s}) / l{j};", mi(i, j)));
            }
        }
        for i in 0..nv {
            let s = minus_products(
                format!("qfrc[{i}]"),
                (0..i).map(|q| (m(i, q), format!("qfrc[{q}]"))),
            );
            w.line(format!("qfrc[{i}] = ({s}) / mass[{}];", mi(i, i)));
        }
        for i in (0..nv).rev() {
            let s = minus_products(
                format!("qfrc[{i}]"),
                (i + 1..nv).map(|q| (m(q, i), format!("qfrc[{q}]"))),
            );
            w.line(format!("qfrc[{i}] = ({s}) / mass[{}];", mi(i, i)));
        }
    })
}

/// Semi-implicit Euler with the accelerations in `qfrc`, which it clears.
pub(super) fn integrate(t: &Target) -> String {
    function("fn integrate()", |w| {
        w.line("let h = params.timestep;");
        for j in 0..t.sizes.nv {
            w.line(format!("qvel[{j}] += h * qfrc[{j}];"));
            w.line(format!("qpos[{j}] += h * qvel[{j}];"));
            w.line(format!("qfrc[{j}] = 0.0;"));
        }
    })
}

/// The state at `at` of the start states or of the carried states.
pub(super) fn load_state(t: &Target) -> String {
    let nv = t.sizes.nv;
    let load = |w: &mut Writer, from: &str| {
        for j in 0..nv {
            w.line(format!("qpos[{j}] = {from}[at + {j}u];"));
            w.line(format!("qvel[{j}] = {from}[at + {}u];", nv + j));
        }
    };
    function("fn load_state(at: u32, from_starts: bool)", |w| {
        w.if_else(
            "from_starts",
            |w| load(w, "starts"),
            "else",
            |w| load(w, "states"),
        );
    })
}

/// The state into the carried states at `at`.
pub(super) fn store_state(t: &Target) -> String {
    let nv = t.sizes.nv;
    function("fn store_state(at: u32)", |w| {
        for j in 0..nv {
            w.line(format!("states[at + {j}u] = qpos[{j}];"));
            w.line(format!("states[at + {}u] = qvel[{j}];", nv + j));
        }
    })
}

/// The cost sites (right wrist, left wrist, head) in world coordinates.
pub(super) fn site_positions(t: &Target) -> String {
    let p = t.params;
    let site = |body: u32, pos: [f32; 4]| format!("xpos[{body}] + xmat[{body}] * {},", v3(pos));
    function("fn site_positions() -> mat3x3<f32>", |w| {
        w.line("return mat3x3<f32>(");
        w.indented(|w| {
            w.line(site(p.wrist_r_body, p.wrist_r_pos));
            w.line(site(p.wrist_l_body, p.wrist_l_pos));
            w.line(site(p.head_body, p.head_pos));
        });
        w.line(");");
    })
}

/// The value's features, four to a vec4 (see `shaders/shared/value.wgsl`):
/// positions, velocities, each wrist less the goal (m), the goal (m),
/// zero-padded; the WGSL function returns how many vec4s they fill.
pub(super) fn value_features(t: &Target) -> String {
    let nv = t.sizes.nv;
    let mut features: Vec<String> = (0..nv)
        .map(|j| format!("qpos[{j}]"))
        .chain((0..nv).map(|j| format!("qvel[{j}]")))
        .collect();
    for wrist in ["wr", "wl"] {
        features.extend(["x", "y", "z"].map(|c| format!("{wrist}.{c} - goal.{c}")));
    }
    features.extend(["goal.x", "goal.y", "goal.z"].map(String::from));
    let nf4 = features.len().div_ceil(4);
    features.resize(nf4 * 4, "0.0".into());
    function(
        "fn value_features(goal: vec3<f32>, wr: vec3<f32>, wl: vec3<f32>) -> u32",
        |w| {
            for (i, four) in features.chunks(4).enumerate() {
                w.line(format!("value_x[{i}] = vec4<f32>({});", four.join(", ")));
            }
            w.line(format!("return {nf4}u;"));
        },
    )
}

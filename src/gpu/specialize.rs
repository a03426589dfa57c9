//! Specialises the rollout kernel to one model: each `// specialize: NAME` …
//! `// end specialize` function of `shaders/rollout.wgsl` is replaced by
//! straight-line code for this model's tree, with its numbers as literals.
//!
//! Why: the generic kernel walks the tree with loops whose bounds and indices
//! come from the model buffer. On a software adapter every loop iteration costs
//! mask and limiter bookkeeping and every dynamically indexed private array
//! lives in memory; with the tree unrolled and every index a constant, the
//! compiler keeps the state in registers and folds zeros and unit axes. The
//! operations and their order are the generic kernel's, so the CPU mirror of
//! the generic kernel checks the specialised one (`kernels-tests/rollout.rs`).

use std::fmt::Write as _;

use super::layout::{FLAG_CONTACT, FLAG_EULERDAMP, FLAG_LIMIT, MAX_DOF};
use super::rollout::RolloutSetup;
use crate::error::Error;

/// A WGSL f32 literal (abstract-float text that rounds to exactly `x`).
fn f(x: f32) -> String {
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

fn v3(v: [f32; 4]) -> String {
    format!("vec3<f32>({}, {}, {})", f(v[0]), f(v[1]), f(v[2]))
}

fn v4(v: [f32; 4]) -> String {
    format!(
        "vec4<f32>({}, {}, {}, {})",
        f(v[0]),
        f(v[1]),
        f(v[2]),
        f(v[3])
    )
}

fn m3(a: [f32; 4], b: [f32; 4], c: [f32; 4]) -> String {
    format!("mat3x3<f32>({}, {}, {})", v3(a), v3(b), v3(c))
}

/// Index of entry (r, c) in the `mass` array.
fn mi(r: usize, c: usize) -> usize {
    r * MAX_DOF + c
}

/// The kernel source specialised to `setup`'s model.
pub fn specialize(template: &str, setup: &RolloutSetup) -> Result<String, Error> {
    let g = &setup.gpu_model;
    let (nbody, nv, nu, npair) = (
        setup.sizes.nbody,
        setup.sizes.nv,
        setup.sizes.nu,
        setup.sizes.npair,
    );
    let flags = setup.base.flags;
    let parent = |b: usize| g.bodies[b].topo[0] as usize;
    let joints_of = |b: usize| {
        let t = g.bodies[b].topo;
        t[1] as usize..(t[1] + t[2]) as usize
    };
    // The dofs on the path from body b to the root, nearest first.
    let chain = |b: usize| {
        let mut out = Vec::new();
        let mut j = g.bodies[b].topo[3];
        while j != u32::MAX {
            out.push(j as usize);
            j = g.joints[j as usize].topo[2];
        }
        out
    };
    let mut parts: Vec<(&str, String)> = Vec::new();

    // kinematics
    let mut k = String::from(
        "fn kinematics() {\n    xpos[0] = vec3<f32>(0.0);\n    xquat[0] = vec4<f32>(0.0, 0.0, 0.0, 1.0);\n    xmat[0] = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));\n",
    );
    for b in 1..nbody {
        let body = &g.bodies[b];
        let p = parent(b);
        let _ = writeln!(
            k,
            "    {{\n        var pos = xpos[{p}] + xmat[{p}] * {};",
            v3(body.pos_mass)
        );
        let _ = writeln!(
            k,
            "        var quat = quat_mul(xquat[{p}], {});",
            v4(body.quat)
        );
        for j in joints_of(b) {
            let joint = &g.joints[j];
            let (a, jp) = (v3(joint.axis), v3(joint.pos));
            let _ = writeln!(
                k,
                "        {{\n            let axis = quat_rotate(quat, {a});"
            );
            let _ = writeln!(k, "            let anchor = quat_rotate(quat, {jp}) + pos;");
            let _ = writeln!(
                k,
                "            let offset = qpos[{j}] - {};",
                f(joint.params[2])
            );
            if joint.topo[0] == 1 {
                let _ = writeln!(
                    k,
                    "            pos += axis * offset;\n            cdof_w[{j}] = vec3<f32>(0.0);\n            cdof_v[{j}] = axis;"
                );
            } else {
                let _ = writeln!(
                    k,
                    "            quat = quat_mul(quat, quat_axis_angle({a}, offset));"
                );
                let _ = writeln!(k, "            pos = anchor - quat_rotate(quat, {jp});");
                let _ = writeln!(
                    k,
                    "            cdof_w[{j}] = axis;\n            cdof_v[{j}] = cross(anchor, axis);"
                );
            }
            k.push_str("        }\n");
        }
        let _ = writeln!(
            k,
            "        quat = normalize(quat);\n        xpos[{b}] = pos;\n        xquat[{b}] = quat;\n        xmat[{b}] = quat_to_mat(quat);"
        );
        let _ = writeln!(
            k,
            "        xipos[{b}] = pos + xmat[{b}] * {};\n    }}",
            v3(body.com)
        );
    }
    k.push_str("}\n");
    parts.push(("kinematics", k));

    // velocities
    let mut v = String::from(
        "fn velocities() {\n    cvel_w[0] = vec3<f32>(0.0);\n    cvel_v[0] = vec3<f32>(0.0);\n",
    );
    for b in 1..nbody {
        let p = parent(b);
        let _ = writeln!(
            v,
            "    {{\n        var w = cvel_w[{p}];\n        var v = cvel_v[{p}];"
        );
        for j in joints_of(b) {
            let _ = writeln!(
                v,
                "        cdot_w[{j}] = cross(w, cdof_w[{j}]);\n        cdot_v[{j}] = cross(w, cdof_v[{j}]) + cross(v, cdof_w[{j}]);"
            );
            let _ = writeln!(
                v,
                "        w += cdof_w[{j}] * qvel[{j}];\n        v += cdof_v[{j}] * qvel[{j}];"
            );
        }
        let _ = writeln!(
            v,
            "        cvel_w[{b}] = w;\n        cvel_v[{b}] = v;\n    }}"
        );
    }
    v.push_str("}\n");
    parts.push(("velocities", v));

    // bias forces (with each body's own inertia)
    let mut bf = String::from(
        "fn bias_forces() {\n    acc_w[0] = vec3<f32>(0.0);\n    acc_v[0] = -params.gravity.xyz;\n",
    );
    for b in 1..nbody {
        let body = &g.bodies[b];
        let p = parent(b);
        let _ = writeln!(
            bf,
            "    {{\n        var aw = acc_w[{p}];\n        var av = acc_v[{p}];"
        );
        for j in joints_of(b) {
            let _ = writeln!(
                bf,
                "        aw += cdot_w[{j}] * qvel[{j}];\n        av += cdot_v[{j}] * qvel[{j}];"
            );
        }
        let _ = writeln!(bf, "        acc_w[{b}] = aw;\n        acc_v[{b}] = av;");
        let _ = writeln!(
            bf,
            "        let m = {};\n        let r = xmat[{b}];\n        let c = xipos[{b}];",
            f(body.pos_mass[3])
        );
        let _ = writeln!(
            bf,
            "        let shift = mat3x3<f32>(vec3<f32>(dot(c, c), 0.0, 0.0), vec3<f32>(0.0, dot(c, c), 0.0), vec3<f32>(0.0, 0.0, dot(c, c))) - outer(c, c);"
        );
        let _ = writeln!(
            bf,
            "        in_m[{b}] = m;\n        in_h[{b}] = c * m;\n        in_i[{b}] = r * {} * transpose(r) + shift * m;",
            m3(body.inertia0, body.inertia1, body.inertia2)
        );
        let _ = writeln!(
            bf,
            "        let w = cvel_w[{b}];\n        let v = cvel_v[{b}];"
        );
        let _ = writeln!(
            bf,
            "        let ia_n = in_i[{b}] * aw + cross(in_h[{b}], av);\n        let ia_f = av * in_m[{b}] - cross(in_h[{b}], aw);"
        );
        let _ = writeln!(
            bf,
            "        let iv_n = in_i[{b}] * w + cross(in_h[{b}], v);\n        let iv_f = v * in_m[{b}] - cross(in_h[{b}], w);"
        );
        let _ = writeln!(
            bf,
            "        frc_n[{b}] = ia_n + cross(w, iv_n) + cross(v, iv_f);\n        frc_f[{b}] = ia_f + cross(w, iv_f);\n    }}"
        );
    }
    for b in (1..nbody).rev() {
        let p = parent(b);
        if p != 0 {
            let _ = writeln!(
                bf,
                "    frc_n[{p}] += frc_n[{b}];\n    frc_f[{p}] += frc_f[{b}];"
            );
        }
    }
    for j in 0..nv {
        let b = g.joints[j].topo[1];
        let _ = writeln!(
            bf,
            "    qfrc[{j}] = -(dot(cdof_w[{j}], frc_n[{b}]) + dot(cdof_v[{j}], frc_f[{b}]));"
        );
    }
    bf.push_str("}\n");
    parts.push(("bias_forces", bf));

    // mass matrix
    let mut mm = String::from("fn mass_matrix() {\n");
    for r in 0..nv {
        for c in 0..nv {
            let _ = writeln!(mm, "    mass[{}] = 0.0;", mi(r, c));
        }
    }
    for b in (1..nbody).rev() {
        let p = parent(b);
        if p != 0 {
            let _ = writeln!(
                mm,
                "    in_m[{p}] += in_m[{b}];\n    in_h[{p}] += in_h[{b}];\n    in_i[{p}] += in_i[{b}];"
            );
        }
    }
    for i in 0..nv {
        let b = g.joints[i].topo[1];
        let _ = writeln!(
            mm,
            "    {{\n        let f_n = in_i[{b}] * cdof_w[{i}] + cross(in_h[{b}], cdof_v[{i}]);"
        );
        let _ = writeln!(
            mm,
            "        let ff = cdof_v[{i}] * in_m[{b}] - cross(in_h[{b}], cdof_w[{i}]);"
        );
        let _ = writeln!(
            mm,
            "        mass[{}] = dot(cdof_w[{i}], f_n) + dot(cdof_v[{i}], ff) + {};",
            mi(i, i),
            f(g.joints[i].params[1])
        );
        let mut kk = g.joints[i].topo[2];
        while kk != u32::MAX {
            let q = kk as usize;
            let _ = writeln!(
                mm,
                "        let m{q} = dot(cdof_w[{q}], f_n) + dot(cdof_v[{q}], ff);\n        mass[{}] = m{q};\n        mass[{}] = m{q};",
                mi(i, q),
                mi(q, i)
            );
            kk = g.joints[q].topo[2];
        }
        mm.push_str("    }\n");
    }
    mm.push_str("}\n");
    parts.push(("mass_matrix", mm));

    // forces: springs, dampers, motors, limits, implicit damping
    let mut fo = String::from(
        "fn forces(rollout: u32, pair_index: u32, t: u32, noisy: bool) -> f32 {\n    let h = params.timestep;\n",
    );
    for j in 0..nv {
        let l = g.joints[j].limits;
        let pr = g.joints[j].params;
        let _ = writeln!(
            fo,
            "    qfrc[{j}] += -{} * (qpos[{j}] - {}) - {} * qvel[{j}];",
            f(l[3]),
            f(pr[0]),
            f(l[2])
        );
    }
    let _ = writeln!(
        fo,
        "    var effort = 0.0;\n    let base = (pair_index * params.horizon + t) * {nu}u;\n    let noise_rollout = noise_stream(pair_index, rollout % params.samples, params.samples, params.noise_pair_offset, params.noise_share);"
    );
    for a in 0..nu {
        let act = &g.actuators[a];
        let _ = writeln!(fo, "    {{\n        var u = nominal[base + {a}u];");
        let _ = writeln!(
            fo,
            "        if noisy {{\n            u += {} * gaussian(params.seed, noise_rollout, t, {a}u);\n        }}",
            f(act.gear_ctrl[3])
        );
        if act.topo[1] == 1 {
            let _ = writeln!(
                fo,
                "        u = clamp(u, {}, {});",
                f(act.gear_ctrl[1]),
                f(act.gear_ctrl[2])
            );
        }
        fo.push_str("        effort += u * u;\n");
        if act.topo[2] == 1 {
            let _ = writeln!(
                fo,
                "        u = clamp(u, {}, {});",
                f(act.force[0]),
                f(act.force[1])
            );
        }
        let _ = writeln!(
            fo,
            "        qfrc[{}] += {} * u;\n    }}",
            act.topo[0],
            f(act.gear_ctrl[0])
        );
    }
    if flags & FLAG_LIMIT != 0 {
        for j in 0..nv {
            let joint = &g.joints[j];
            if joint.topo[3] == 1 {
                let (lo, hi) = (f(joint.limits[0]), f(joint.limits[1]));
                let d = mi(j, j);
                let _ = writeln!(
                    fo,
                    "    if qpos[{j}] < {lo} {{\n        qfrc[{j}] += max(-mass[{d}] * (params.limit_k * (qpos[{j}] - {lo}) + params.limit_b * qvel[{j}]), 0.0);"
                );
                let _ = writeln!(
                    fo,
                    "    }} else if qpos[{j}] > {hi} {{\n        qfrc[{j}] += min(-mass[{d}] * (params.limit_k * (qpos[{j}] - {hi}) + params.limit_b * qvel[{j}]), 0.0);\n    }}"
                );
            }
        }
    }
    if flags & FLAG_EULERDAMP != 0 {
        for j in 0..nv {
            let _ = writeln!(
                fo,
                "    mass[{}] += h * {};",
                mi(j, j),
                f(g.joints[j].limits[2])
            );
        }
    }
    fo.push_str("    return effort;\n}\n");
    parts.push(("forces", fo));

    // contacts
    let mut co = String::from(
        "fn contacts() -> f32 {\n    let h = params.timestep;\n    let k = params.contact_k;\n    let c = params.contact_c;\n    var total = 0.0;\n",
    );
    if flags & FLAG_CONTACT != 0 {
        for i in 0..npair {
            let pair = &g.pairs[i];
            let (pb, bb) = (pair.topo[0] as usize, pair.topo[1] as usize);
            let _ = writeln!(co, "    loop {{");
            let _ = writeln!(
                co,
                "        let center_p = xpos[{pb}] + xmat[{pb}] * {};",
                v3(pair.prim_pos)
            );
            let _ = writeln!(
                co,
                "        let axis = xmat[{pb}] * {} * {};",
                v3(pair.prim_axis),
                f(pair.prim_axis[3])
            );
            let _ = writeln!(
                co,
                "        let a = center_p - axis;\n        let e = center_p + axis;"
            );
            let rot = m3(pair.box_rot0, pair.box_rot1, pair.box_rot2);
            if bb == 0 {
                // A world box: the world frame is the identity, so its centre and
                // axes are the literals themselves (exactly what the products give).
                let _ = writeln!(co, "        let center = {};", v3(pair.box_pos));
                let _ = writeln!(co, "        let rot = {rot};");
            } else {
                let _ = writeln!(
                    co,
                    "        let center = xpos[{bb}] + xmat[{bb}] * {};",
                    v3(pair.box_pos)
                );
                let _ = writeln!(co, "        let rot = xmat[{bb}] * {rot};");
            }
            let _ = writeln!(co, "        let half = {};", v3(pair.box_half));
            let _ = writeln!(
                co,
                "        let radius = {};\n        let reach = {};\n        let to_box = transpose(rot);\n        let fm = local_box_distance(to_box * (center_p - center), half);\n        if fm > radius + reach {{\n            break;\n        }}",
                f(pair.prim_pos[3]),
                f(pair.prim_axis[3])
            );
            let _ = writeln!(
                co,
                "        let local_a = to_box * (a - center);\n        let local_e = to_box * (e - center);\n        let fa = local_box_distance(local_a, half);\n        let fe = local_box_distance(local_e, half);\n        if min(fa, fe) + fm - reach > 2.0 * radius {{\n            break;\n        }}\n        let t = deepest_t(local_a, local_e, fa, fe, half);\n        let p = a + (e - a) * t;\n        let dn = box_distance(p, center, rot, half);"
            );
            let _ = writeln!(
                co,
                "        let depth = radius - dn.w;\n        if depth <= 0.0 {{\n            break;\n        }}"
            );
            let _ = writeln!(
                co,
                "        let normal = dn.xyz;\n        let point = p - normal * (radius + dn.w) * 0.5;"
            );
            let _ = writeln!(
                co,
                "        let v_prim = cvel_v[{pb}] + cross(cvel_w[{pb}], point);"
            );
            if bb == 0 {
                co.push_str("        let v_box = vec3<f32>(0.0);\n");
            } else {
                let _ = writeln!(
                    co,
                    "        let v_box = cvel_v[{bb}] + cross(cvel_w[{bb}], point);"
                );
            }
            let _ = writeln!(
                co,
                "        let force = max(k * depth - c * dot(normal, v_prim - v_box), 0.0);\n        if force == 0.0 {{\n            break;\n        }}\n        total += force;"
            );
            let _ = writeln!(co, "        let moment = cross(point, normal);");
            let mut dofs: Vec<(usize, f32)> = chain(pb).into_iter().map(|j| (j, 1.0)).collect();
            for j in chain(bb) {
                dofs.push((j, -1.0));
            }
            let mut touched: Vec<usize> = Vec::new();
            for &(j, _) in &dofs {
                if !touched.contains(&j) {
                    touched.push(j);
                }
            }
            touched.sort_unstable();
            for &j in &touched {
                let _ = writeln!(co, "        var jac{j} = 0.0;");
            }
            for &(j, sign) in &dofs {
                let op = if sign > 0.0 { "+=" } else { "-=" };
                let _ = writeln!(
                    co,
                    "        jac{j} {op} dot(cdof_w[{j}], moment) + dot(cdof_v[{j}], normal);"
                );
            }
            co.push_str("        var separating = 0.0;\n");
            for &j in &touched {
                let _ = writeln!(co, "        separating += jac{j} * qvel[{j}];");
            }
            co.push_str("        let explicit_force = force - k * h * separating;\n        let stiff = k * h * h + c * h;\n");
            for &r in &touched {
                let _ = writeln!(co, "        qfrc[{r}] += jac{r} * explicit_force;");
                for &s in &touched {
                    let _ = writeln!(co, "        mass[{}] += stiff * jac{r} * jac{s};", mi(r, s));
                }
            }
            co.push_str("        break;\n    }\n");
        }
    }
    co.push_str("    return total;\n}\n");
    parts.push(("contacts", co));

    // solve: dense Cholesky, unrolled
    let mut so = String::from("fn solve() {\n");
    for j in 0..nv {
        let mut d = format!("mass[{}]", mi(j, j));
        for q in 0..j {
            let _ = write!(d, " - mass[{}] * mass[{}]", mi(j, q), mi(j, q));
        }
        let _ = writeln!(
            so,
            "    let l{j} = sqrt({d});\n    mass[{}] = l{j};",
            mi(j, j)
        );
        for i in j + 1..nv {
            let mut s = format!("mass[{}]", mi(i, j));
            for q in 0..j {
                let _ = write!(s, " - mass[{}] * mass[{}]", mi(i, q), mi(j, q));
            }
            let _ = writeln!(so, "    mass[{}] = ({s}) / l{j};", mi(i, j));
        }
    }
    for i in 0..nv {
        let mut s = format!("qfrc[{i}]");
        for q in 0..i {
            let _ = write!(s, " - mass[{}] * qfrc[{q}]", mi(i, q));
        }
        let _ = writeln!(so, "    qfrc[{i}] = ({s}) / mass[{}];", mi(i, i));
    }
    for i in (0..nv).rev() {
        let mut s = format!("qfrc[{i}]");
        for q in i + 1..nv {
            let _ = write!(s, " - mass[{}] * qfrc[{q}]", mi(q, i));
        }
        let _ = writeln!(so, "    qfrc[{i}] = ({s}) / mass[{}];", mi(i, i));
    }
    so.push_str("}\n");
    parts.push(("solve", so));

    // integrate, state, sites
    let mut it = String::from("fn integrate() {\n    let h = params.timestep;\n");
    for j in 0..nv {
        let _ = writeln!(
            it,
            "    qvel[{j}] += h * qfrc[{j}];\n    qpos[{j}] += h * qvel[{j}];\n    qfrc[{j}] = 0.0;"
        );
    }
    it.push_str("}\n");
    parts.push(("integrate", it));
    let mut ls =
        String::from("fn load_state(at: u32, from_starts: bool) {\n    if from_starts {\n");
    for j in 0..nv {
        let _ = writeln!(
            ls,
            "        qpos[{j}] = starts[at + {j}u];\n        qvel[{j}] = starts[at + {}u];",
            nv + j
        );
    }
    ls.push_str("    } else {\n");
    for j in 0..nv {
        let _ = writeln!(
            ls,
            "        qpos[{j}] = states[at + {j}u];\n        qvel[{j}] = states[at + {}u];",
            nv + j
        );
    }
    ls.push_str("    }\n}\n");
    parts.push(("load_state", ls));
    let mut ss = String::from("fn store_state(at: u32) {\n");
    for j in 0..nv {
        let _ = writeln!(
            ss,
            "    states[at + {j}u] = qpos[{j}];\n    states[at + {}u] = qvel[{j}];",
            nv + j
        );
    }
    ss.push_str("}\n");
    parts.push(("store_state", ss));
    let b = &setup.base;
    let site = |body: u32, pos: [f32; 4]| format!("xpos[{body}] + xmat[{body}] * {}", v3(pos));
    parts.push((
        "site_positions",
        format!(
            "fn site_positions() -> mat3x3<f32> {{\n    return mat3x3<f32>(\n        {},\n        {},\n        {},\n    );\n}}\n",
            site(b.wrist_r_body, b.wrist_r_pos),
            site(b.wrist_l_body, b.wrist_l_pos),
            site(b.head_body, b.head_pos)
        ),
    ));
    // The value's features, four to a vec4 (see shared/value.wgsl).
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
    let mut vf =
        String::from("fn value_features(goal: vec3<f32>, wr: vec3<f32>, wl: vec3<f32>) -> u32 {\n");
    for (i, four) in features.chunks(4).enumerate() {
        let _ = writeln!(vf, "    value_x[{i}] = vec4<f32>({});", four.join(", "));
    }
    let _ = writeln!(vf, "    return {nf4}u;\n}}");
    parts.push(("value_features", vf));

    replace_marked(template, &parts)
}

/// Replaces each `// specialize: NAME` … `// end specialize` block of `template`.
fn replace_marked(template: &str, parts: &[(&str, String)]) -> Result<String, Error> {
    let mut out = String::with_capacity(template.len() * 4);
    let mut lines = template.lines();
    let mut used = Vec::new();
    while let Some(line) = lines.next() {
        if let Some(name) = line.trim().strip_prefix("// specialize: ") {
            let (_, code) = parts
                .iter()
                .find(|(n, _)| *n == name.trim())
                .ok_or_else(|| {
                    Error::Gpu(format!("rollout kernel: no specialisation for {name}"))
                })?;
            for l in lines.by_ref() {
                if l.trim() == "// end specialize" {
                    break;
                }
            }
            let _ = writeln!(out, "// specialised: {name}");
            out.push_str(code);
            used.push(name.trim().to_string());
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    if let Some((missing, _)) = parts.iter().find(|(n, _)| !used.iter().any(|u| u == n)) {
        return Err(Error::Gpu(format!(
            "rollout kernel: the template has no block for {missing}"
        )));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{ACTORS, ENVIRONMENTS, Scene};

    /// Every built-in scene's specialised kernel parses and validates (no device needed).
    #[test]
    fn specialised_kernels_validate_for_every_scene() {
        for (env, _) in ENVIRONMENTS {
            for (actor, _) in ACTORS {
                let scene = Scene::load(env, actor).expect("scene");
                let setup = RolloutSetup::new(&scene.model, &vec![0.3; scene.model.nu()], 0.75)
                    .expect("setup");
                let template = crate::gpu::shaders::source("rollout").expect("source");
                let text = specialize(&template, &setup).expect("specialise");
                if let Err(e) = crate::gpu::shaders::validate_source("rollout (specialised)", &text)
                {
                    panic!("{env}/{actor}: {e}");
                }
            }
        }
    }

    #[test]
    fn literals_round_trip_exactly() {
        for x in [0.1f32, -2.5, 1e-7, 3.0e8, 0.0, -0.0, 1.0 / 3.0] {
            let text = f(x);
            assert_eq!(text.parse::<f32>().ok(), Some(x), "{text}");
            assert!(
                text.contains('.') || text.contains('e'),
                "{text} must read as a float in WGSL"
            );
        }
    }
}

//! Mirror of `shaders/rollout.wgsl`: the same functions in the same order, in
//! f32. [`rollout`] runs every invocation of one dispatch.

use glam::{Mat3, Vec3, Vec4};

use super::math::{
    control_noise, noise_stream, quat_axis_angle, quat_mul, quat_rotate, quat_to_mat,
};
use super::value;
use crate::gpu::layout::{
    FLAG_CONTACT, FLAG_EULERDAMP, FLAG_LIMIT, FLAG_STARTS_PER_PAIR, GOAL_LEFT, GOAL_RIGHT,
    GpuModel, MAX_BODY, MAX_DOF, NONE, Params,
};

/// The kernel's `var<private>` state of one invocation.
struct Private {
    qpos: [f32; MAX_DOF],
    qvel: [f32; MAX_DOF],
    qfrc: [f32; MAX_DOF],
    ctrl: [f32; MAX_DOF],
    jac: [f32; MAX_DOF],
    mass: [f32; MAX_DOF * MAX_DOF],
    xpos: [Vec3; MAX_BODY],
    xquat: [Vec4; MAX_BODY],
    xmat: [Mat3; MAX_BODY],
    xipos: [Vec3; MAX_BODY],
    cdof_w: [Vec3; MAX_DOF],
    cdof_v: [Vec3; MAX_DOF],
    cdot_w: [Vec3; MAX_DOF],
    cdot_v: [Vec3; MAX_DOF],
    cvel_w: [Vec3; MAX_BODY],
    cvel_v: [Vec3; MAX_BODY],
    in_m: [f32; MAX_BODY],
    in_h: [Vec3; MAX_BODY],
    in_i: [Mat3; MAX_BODY],
    acc_w: [Vec3; MAX_BODY],
    acc_v: [Vec3; MAX_BODY],
    frc_n: [Vec3; MAX_BODY],
    frc_f: [Vec3; MAX_BODY],
}

impl Private {
    fn new() -> Self {
        Private {
            qpos: [0.0; MAX_DOF],
            qvel: [0.0; MAX_DOF],
            qfrc: [0.0; MAX_DOF],
            ctrl: [0.0; MAX_DOF],
            jac: [0.0; MAX_DOF],
            mass: [0.0; MAX_DOF * MAX_DOF],
            xpos: [Vec3::ZERO; MAX_BODY],
            xquat: [Vec4::W; MAX_BODY],
            xmat: [Mat3::IDENTITY; MAX_BODY],
            xipos: [Vec3::ZERO; MAX_BODY],
            cdof_w: [Vec3::ZERO; MAX_DOF],
            cdof_v: [Vec3::ZERO; MAX_DOF],
            cdot_w: [Vec3::ZERO; MAX_DOF],
            cdot_v: [Vec3::ZERO; MAX_DOF],
            cvel_w: [Vec3::ZERO; MAX_BODY],
            cvel_v: [Vec3::ZERO; MAX_BODY],
            in_m: [0.0; MAX_BODY],
            in_h: [Vec3::ZERO; MAX_BODY],
            in_i: [Mat3::ZERO; MAX_BODY],
            acc_w: [Vec3::ZERO; MAX_BODY],
            acc_v: [Vec3::ZERO; MAX_BODY],
            frc_n: [Vec3::ZERO; MAX_BODY],
            frc_f: [Vec3::ZERO; MAX_BODY],
        }
    }
}

/// The read-only bindings.
struct Bindings<'a> {
    params: &'a Params,
    model: &'a GpuModel,
}

fn xyz(v: [f32; 4]) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

fn outer(a: Vec3, b: Vec3) -> Mat3 {
    Mat3::from_cols(a * b.x, a * b.y, a * b.z)
}

fn kinematics(k: &Bindings, s: &mut Private) {
    s.xpos[0] = Vec3::ZERO;
    s.xquat[0] = Vec4::new(0.0, 0.0, 0.0, 1.0);
    s.xmat[0] = Mat3::IDENTITY;
    for b in 1..k.params.nbody as usize {
        let body = &k.model.bodies[b];
        let p = body.topo[0] as usize;
        let mut pos = s.xpos[p] + s.xmat[p] * xyz(body.pos_mass);
        let mut quat = quat_mul(s.xquat[p], Vec4::from_array(body.quat));
        for j in body.topo[1] as usize..(body.topo[1] + body.topo[2]) as usize {
            let joint = &k.model.joints[j];
            let axis = quat_rotate(quat, xyz(joint.axis));
            let anchor = quat_rotate(quat, xyz(joint.pos)) + pos;
            let offset = s.qpos[j] - joint.params[2];
            if joint.topo[0] == 1 {
                pos += axis * offset;
                s.cdof_w[j] = Vec3::ZERO;
                s.cdof_v[j] = axis;
            } else {
                quat = quat_mul(quat, quat_axis_angle(xyz(joint.axis), offset));
                pos = anchor - quat_rotate(quat, xyz(joint.pos));
                s.cdof_w[j] = axis;
                s.cdof_v[j] = anchor.cross(axis);
            }
        }
        let quat = quat / quat.length();
        s.xpos[b] = pos;
        s.xquat[b] = quat;
        s.xmat[b] = quat_to_mat(quat);
        s.xipos[b] = pos + s.xmat[b] * xyz(body.com);
    }
}

fn velocities(k: &Bindings, s: &mut Private) {
    s.cvel_w[0] = Vec3::ZERO;
    s.cvel_v[0] = Vec3::ZERO;
    for b in 1..k.params.nbody as usize {
        let body = &k.model.bodies[b];
        let mut w = s.cvel_w[body.topo[0] as usize];
        let mut v = s.cvel_v[body.topo[0] as usize];
        for j in body.topo[1] as usize..(body.topo[1] + body.topo[2]) as usize {
            s.cdot_w[j] = w.cross(s.cdof_w[j]);
            s.cdot_v[j] = w.cross(s.cdof_v[j]) + v.cross(s.cdof_w[j]);
            w += s.cdof_w[j] * s.qvel[j];
            v += s.cdof_v[j] * s.qvel[j];
        }
        s.cvel_w[b] = w;
        s.cvel_v[b] = v;
    }
}

fn body_inertia(k: &Bindings, s: &mut Private, b: usize) {
    let body = &k.model.bodies[b];
    let m = body.pos_mass[3];
    let r = s.xmat[b];
    let local = Mat3::from_cols(xyz(body.inertia0), xyz(body.inertia1), xyz(body.inertia2));
    let c = s.xipos[b];
    let shift = Mat3::from_diagonal(Vec3::splat(c.dot(c))) - outer(c, c);
    s.in_m[b] = m;
    s.in_h[b] = c * m;
    s.in_i[b] = r * local * r.transpose() + shift * m;
}

/// Needs the bodies' own inertias in `in_*` (left by [`bias_forces`]); makes them composite.
fn mass_matrix(k: &Bindings, s: &mut Private) {
    let nv = k.params.nv as usize;
    for r in 0..nv {
        for c in 0..nv {
            s.mass[r * MAX_DOF + c] = 0.0;
        }
    }
    for b in (1..k.params.nbody as usize).rev() {
        let p = k.model.bodies[b].topo[0] as usize;
        if p != 0 {
            s.in_m[p] += s.in_m[b];
            let h = s.in_h[b];
            s.in_h[p] += h;
            let i = s.in_i[b];
            s.in_i[p] += i;
        }
    }
    for i in 0..nv {
        let b = k.model.joints[i].topo[1] as usize;
        let f_n = s.in_i[b] * s.cdof_w[i] + s.in_h[b].cross(s.cdof_v[i]);
        let ff = s.cdof_v[i] * s.in_m[b] - s.in_h[b].cross(s.cdof_w[i]);
        s.mass[i * MAX_DOF + i] =
            s.cdof_w[i].dot(f_n) + s.cdof_v[i].dot(ff) + k.model.joints[i].params[1];
        let mut kk = k.model.joints[i].topo[2];
        while kk != NONE {
            let q = kk as usize;
            let mik = s.cdof_w[q].dot(f_n) + s.cdof_v[q].dot(ff);
            s.mass[i * MAX_DOF + q] = mik;
            s.mass[q * MAX_DOF + i] = mik;
            kk = k.model.joints[q].topo[2];
        }
    }
}

fn bias_forces(k: &Bindings, s: &mut Private) {
    s.acc_w[0] = Vec3::ZERO;
    s.acc_v[0] = -xyz(k.params.gravity);
    for b in 1..k.params.nbody as usize {
        let body = &k.model.bodies[b];
        let mut aw = s.acc_w[body.topo[0] as usize];
        let mut av = s.acc_v[body.topo[0] as usize];
        for j in body.topo[1] as usize..(body.topo[1] + body.topo[2]) as usize {
            aw += s.cdot_w[j] * s.qvel[j];
            av += s.cdot_v[j] * s.qvel[j];
        }
        s.acc_w[b] = aw;
        s.acc_v[b] = av;
        body_inertia(k, s, b);
        let (w, v) = (s.cvel_w[b], s.cvel_v[b]);
        let ia_n = s.in_i[b] * aw + s.in_h[b].cross(av);
        let ia_f = av * s.in_m[b] - s.in_h[b].cross(aw);
        let iv_n = s.in_i[b] * w + s.in_h[b].cross(v);
        let iv_f = v * s.in_m[b] - s.in_h[b].cross(w);
        s.frc_n[b] = ia_n + w.cross(iv_n) + v.cross(iv_f);
        s.frc_f[b] = ia_f + w.cross(iv_f);
    }
    for b in (1..k.params.nbody as usize).rev() {
        let p = k.model.bodies[b].topo[0] as usize;
        if p != 0 {
            let (n, f) = (s.frc_n[b], s.frc_f[b]);
            s.frc_n[p] += n;
            s.frc_f[p] += f;
        }
    }
    for j in 0..k.params.nv as usize {
        let b = k.model.joints[j].topo[1] as usize;
        s.qfrc[j] = -(s.cdof_w[j].dot(s.frc_n[b]) + s.cdof_v[j].dot(s.frc_f[b]));
    }
}

fn sign(x: f32) -> f32 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

fn box_distance(p: Vec3, center: Vec3, rot: Mat3, half: Vec3) -> Vec4 {
    let local = rot.transpose() * (p - center);
    let q = local.abs() - half;
    let outside = q.max(Vec3::ZERO);
    let len = outside.length();
    if len > 0.0 {
        let s = Vec3::new(sign(local.x), sign(local.y), sign(local.z));
        return (rot * (outside * s / len)).extend(len);
    }
    let mut n = Vec3::ZERO;
    let mut d = q.x;
    if q.x >= q.y && q.x >= q.z {
        n.x = if local.x >= 0.0 { 1.0 } else { -1.0 };
    } else if q.y >= q.z {
        n.y = if local.y >= 0.0 { 1.0 } else { -1.0 };
        d = q.y;
    } else {
        n.z = if local.z >= 0.0 { 1.0 } else { -1.0 };
        d = q.z;
    }
    (rot * n).extend(d)
}

/// `local_box_distance` of the kernel.
fn local_box_distance(local: Vec3, half: Vec3) -> f32 {
    let q = local.abs() - half;
    let outside = q.max(Vec3::ZERO).length();
    if outside > 0.0 {
        outside
    } else {
        q.x.max(q.y.max(q.z))
    }
}

fn deepest_t(a: Vec3, b: Vec3, fa: f32, fb: f32, half: Vec3) -> f32 {
    let ab = b - a;
    if ab.dot(ab) == 0.0 {
        return 0.0;
    }
    let inv_phi = 0.618_034_f32;
    let (mut lo, mut hi) = (0.0_f32, 1.0_f32);
    let mut x1 = hi - inv_phi * (hi - lo);
    let mut x2 = lo + inv_phi * (hi - lo);
    let mut f1 = local_box_distance(a + ab * x1, half);
    let mut f2 = local_box_distance(a + ab * x2, half);
    for _ in 0..24 {
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - inv_phi * (hi - lo);
            f1 = local_box_distance(a + ab * x1, half);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + inv_phi * (hi - lo);
            f2 = local_box_distance(a + ab * x2, half);
        }
    }
    let mut best = 0.5 * (lo + hi);
    let mut fbest = local_box_distance(a + ab * best, half);
    if fa < fbest {
        best = 0.0;
        fbest = fa;
    }
    if fb < fbest {
        best = 1.0;
    }
    best
}

fn contacts(k: &Bindings, s: &mut Private) -> f32 {
    let (h, ck, cc) = (k.params.timestep, k.params.contact_k, k.params.contact_c);
    let nv = k.params.nv as usize;
    let mut total = 0.0;
    for i in 0..k.params.npair as usize {
        let pair = &k.model.pairs[i];
        let (pb, bb) = (pair.topo[0] as usize, pair.topo[1] as usize);
        let center_p = s.xpos[pb] + s.xmat[pb] * xyz(pair.prim_pos);
        let axis = s.xmat[pb] * xyz(pair.prim_axis) * pair.prim_axis[3];
        let (a, e) = (center_p - axis, center_p + axis);
        let center = s.xpos[bb] + s.xmat[bb] * xyz(pair.box_pos);
        let rot = s.xmat[bb]
            * Mat3::from_cols(xyz(pair.box_rot0), xyz(pair.box_rot1), xyz(pair.box_rot2));
        let half = xyz(pair.box_half);
        let (radius, reach) = (pair.prim_pos[3], pair.prim_axis[3]);
        let to_box = rot.transpose();
        let fm = local_box_distance(to_box * (center_p - center), half);
        if fm > radius + reach {
            continue;
        }
        let (local_a, local_e) = (to_box * (a - center), to_box * (e - center));
        let (fa, fe) = (
            local_box_distance(local_a, half),
            local_box_distance(local_e, half),
        );
        if fa.min(fe) + fm - reach > 2.0 * radius {
            continue;
        }
        let t = deepest_t(local_a, local_e, fa, fe, half);
        let p = a + (e - a) * t;
        let dn = box_distance(p, center, rot, half);
        let depth = radius - dn.w;
        if depth <= 0.0 {
            continue;
        }
        let normal = dn.truncate();
        let point = p - normal * (radius + dn.w) * 0.5;
        let v_prim = s.cvel_v[pb] + s.cvel_w[pb].cross(point);
        let v_box = s.cvel_v[bb] + s.cvel_w[bb].cross(point);
        let force = (ck * depth - cc * normal.dot(v_prim - v_box)).max(0.0);
        if force == 0.0 {
            continue;
        }
        total += force;
        for j in 0..nv {
            s.jac[j] = 0.0;
        }
        let moment = point.cross(normal);
        let mut j = k.model.bodies[pb].topo[3];
        while j != NONE {
            let q = j as usize;
            s.jac[q] += s.cdof_w[q].dot(moment) + s.cdof_v[q].dot(normal);
            j = k.model.joints[q].topo[2];
        }
        j = k.model.bodies[bb].topo[3];
        while j != NONE {
            let q = j as usize;
            s.jac[q] -= s.cdof_w[q].dot(moment) + s.cdof_v[q].dot(normal);
            j = k.model.joints[q].topo[2];
        }
        let mut separating = 0.0;
        for r in 0..nv {
            separating += s.jac[r] * s.qvel[r];
        }
        let explicit_force = force - ck * h * separating;
        let stiff = ck * h * h + cc * h;
        for r in 0..nv {
            s.qfrc[r] += s.jac[r] * explicit_force;
            for c in 0..nv {
                s.mass[r * MAX_DOF + c] += stiff * s.jac[r] * s.jac[c];
            }
        }
    }
    total
}

fn solve(k: &Bindings, s: &mut Private) {
    let n = k.params.nv as usize;
    let m = &mut s.mass;
    for j in 0..n {
        let mut d = m[j * MAX_DOF + j];
        for q in 0..j {
            d -= m[j * MAX_DOF + q] * m[j * MAX_DOF + q];
        }
        let l = d.sqrt();
        m[j * MAX_DOF + j] = l;
        for i in j + 1..n {
            let mut acc = m[i * MAX_DOF + j];
            for q in 0..j {
                acc -= m[i * MAX_DOF + q] * m[j * MAX_DOF + q];
            }
            m[i * MAX_DOF + j] = acc / l;
        }
    }
    for i in 0..n {
        let mut acc = s.qfrc[i];
        for q in 0..i {
            acc -= m[i * MAX_DOF + q] * s.qfrc[q];
        }
        s.qfrc[i] = acc / m[i * MAX_DOF + i];
    }
    for ii in 0..n {
        let i = n - 1 - ii;
        let mut acc = s.qfrc[i];
        for q in i + 1..n {
            acc -= m[q * MAX_DOF + i] * s.qfrc[q];
        }
        s.qfrc[i] = acc / m[i * MAX_DOF + i];
    }
}

/// `paid_distance` of the kernel: for a goal whose w is `w`, from the right
/// and left wrists' distances to it (m), the named wrist's, else the nearer's.
fn paid_distance(w: f32, right: f32, left: f32) -> f32 {
    if w == GOAL_RIGHT {
        right
    } else if w == GOAL_LEFT {
        left
    } else {
        right.min(left)
    }
}

/// `idle_offset` of the kernel: the wrist a goal with w `w` leaves idle (the
/// left where w names the right, else the right) less the platform's origin.
fn idle_offset(s: &Private, params: &Params, w: f32, [wr, wl]: [Vec3; 2]) -> Vec3 {
    (if w == GOAL_RIGHT { wl } else { wr }) - s.xpos[params.root_body as usize]
}

fn site(s: &Private, body: u32, pos: [f32; 4]) -> Vec3 {
    s.xpos[body as usize] + s.xmat[body as usize] * xyz(pos)
}

/// The buffers of one dispatch, as the kernel binds them.
pub struct Buffers<'a> {
    /// Goal positions (xyz) and the wrist each is for (w: `GOAL_*` of
    /// [`crate::gpu::layout`]);
    /// w < 0 marks a finished pair, whose rollouts leave every output as it was.
    pub goals: &'a [[f32; 4]],
    /// Start states: per item, nv positions then nv velocities.
    pub starts: &'a [f32],
    /// Nominal controls: per (item, goal), horizon × nu.
    pub nominal: &'a [f32],
    /// In and out: per rollout of the dispatch, the cost summed so far.
    pub costs: &'a mut [f32],
    /// Out: per (item, goal), horizon × 6 wrist coordinates of sample `path_sample`.
    pub paths: &'a mut [f32],
    /// In and out: per rollout of the dispatch, the state reached so far.
    pub states: &'a mut [f32],
    /// The value ensemble's packed weights (unused when `params.value_members` is 0).
    pub value_net: &'a [[f32; 4]],
}

/// Runs every invocation `0..params.rollout_count` of the rollout kernel.
pub fn rollout(params: &Params, model: &GpuModel, io: &mut Buffers) {
    let k = Bindings { params, model };
    let mut s = Private::new();
    for local in 0..params.rollout_count {
        main(&k, &mut s, io, local);
    }
}

/// The motors' controls of control interval `t` (nominal plus noise, clamped
/// to the control range) into `s.ctrl`; returns their effort Σu².
fn controls(
    k: &Bindings,
    s: &mut Private,
    nominal: &[f32],
    rollout: u32,
    pair_index: u32,
    t: u32,
    noisy: bool,
) -> f32 {
    let params = k.params;
    let nu = params.nu as usize;
    let mut effort = 0.0_f32;
    let base = ((pair_index * params.horizon + t) as usize) * nu;
    for a in 0..nu {
        let act = &k.model.actuators[a];
        let mut u = nominal[base + a];
        if noisy {
            let stream = noise_stream(
                pair_index,
                rollout % params.samples,
                params.samples,
                params.noise_pair_offset,
                params.noise_share,
            );
            u += act.gear_ctrl[3]
                * control_noise(
                    params.seed,
                    stream,
                    t,
                    a as u32,
                    params.antithetic,
                    params.noise_knots,
                );
        }
        if act.topo[1] == 1 {
            u = u.clamp(act.gear_ctrl[1], act.gear_ctrl[2]);
        }
        effort += u * u;
        s.ctrl[a] = u;
    }
    effort
}

/// Springs, dampers, motors (the controls in `s.ctrl`, clamped to the force
/// range), limits and the implicit damping's diagonal.
fn forces(k: &Bindings, s: &mut Private) {
    let params = k.params;
    let (nv, nu) = (params.nv as usize, params.nu as usize);
    let h = params.timestep;
    for j in 0..nv {
        let joint = &k.model.joints[j];
        s.qfrc[j] += -joint.limits[3] * (s.qpos[j] - joint.params[0]) - joint.limits[2] * s.qvel[j];
    }
    for a in 0..nu {
        let act = &k.model.actuators[a];
        let mut u = s.ctrl[a];
        if act.topo[2] == 1 {
            u = u.clamp(act.force[0], act.force[1]);
        }
        s.qfrc[act.topo[0] as usize] += act.gear_ctrl[0] * u;
    }
    if params.flags & FLAG_LIMIT != 0 {
        for j in 0..nv {
            let joint = &k.model.joints[j];
            if joint.topo[3] == 1 {
                let m = s.mass[j * MAX_DOF + j];
                let push = |r: f32| -m * (params.limit_k * r + params.limit_b * s.qvel[j]);
                if s.qpos[j] < joint.limits[0] {
                    s.qfrc[j] += push(s.qpos[j] - joint.limits[0]).max(0.0);
                } else if s.qpos[j] > joint.limits[1] {
                    s.qfrc[j] += push(s.qpos[j] - joint.limits[1]).min(0.0);
                }
            }
        }
    }
    if params.flags & FLAG_EULERDAMP != 0 {
        for j in 0..nv {
            s.mass[j * MAX_DOF + j] += h * k.model.joints[j].limits[2];
        }
    }
}

/// Right wrist, left wrist and head, world coordinates.
fn site_positions(k: &Bindings, s: &Private) -> [Vec3; 3] {
    let p = k.params;
    [
        site(s, p.wrist_r_body, p.wrist_r_pos),
        site(s, p.wrist_l_body, p.wrist_l_pos),
        site(s, p.head_body, p.head_pos),
    ]
}

/// `reach_distance` of the kernel: the wrist's distance to the goal along the
/// shortest path over the wall's top edge where the straight one would pass
/// through the wall, m.
pub fn reach_distance(params: &Params, wrist: Vec3, goal: Vec3) -> f32 {
    let straight = wrist.distance(goal);
    if params.wall_top[3] == 0.0 {
        return straight;
    }
    let top = xyz(params.wall_top);
    let n = xyz(params.wall_normal);
    let side_w = (wrist - top).dot(n);
    let side_g = (goal - top).dot(n);
    if side_w * side_g >= 0.0 {
        return straight;
    }
    let crossing = wrist + (goal - wrist) * (side_w / (side_w - side_g));
    let e = xyz(params.wall_along);
    if crossing.z >= top.z || (crossing - top).dot(e).abs() > params.wall_along[3] {
        return straight;
    }
    let along_w = (wrist - top).dot(e);
    let along_g = (goal - top).dot(e);
    let off_w = (wrist - top - e * along_w).length();
    let off_g = (goal - top - e * along_g).length();
    let along = along_g - along_w;
    let off = off_w + off_g;
    (along * along + off * off).sqrt()
}

/// Semi-implicit Euler with the accelerations in qfrc; clears qfrc for the next step.
fn integrate(k: &Bindings, s: &mut Private) {
    let h = k.params.timestep;
    for j in 0..k.params.nv as usize {
        s.qvel[j] += h * s.qfrc[j];
        s.qpos[j] += h * s.qvel[j];
        s.qfrc[j] = 0.0;
    }
}

/// The state at `at` of `from` (start states or carried states).
fn load_state(k: &Bindings, s: &mut Private, from: &[f32], at: usize) {
    let nv = k.params.nv as usize;
    s.qpos[..nv].copy_from_slice(&from[at..at + nv]);
    s.qvel[..nv].copy_from_slice(&from[at + nv..at + 2 * nv]);
}

fn store_state(k: &Bindings, s: &Private, to: &mut [f32], at: usize) {
    let nv = k.params.nv as usize;
    to[at..at + nv].copy_from_slice(&s.qpos[..nv]);
    to[at + nv..at + 2 * nv].copy_from_slice(&s.qvel[..nv]);
}

fn main(k: &Bindings, s: &mut Private, io: &mut Buffers, local: u32) {
    let params = k.params;
    let rollout = params.rollout_offset + local;
    let nv = params.nv as usize;
    let sample = rollout % params.samples;
    let pair_index = rollout / params.samples;
    let goal_entry = io.goals[(pair_index % params.goals) as usize];
    // A finished pair's rollouts (w < 0) leave every output as it was.
    if goal_entry[3] < 0.0 {
        return;
    }
    let goal = xyz(goal_entry);
    let item = (pair_index / params.goals) as usize;
    let l = local as usize;
    let mut cost = 0.0_f32;
    if params.step_offset == 0 {
        let start = if params.flags & FLAG_STARTS_PER_PAIR != 0 {
            pair_index as usize
        } else {
            item
        };
        load_state(k, s, io.starts, start * 2 * nv);
    } else {
        load_state(k, s, io.states, l * 2 * nv);
        cost = io.costs[l];
    }
    let noisy = sample != params.path_sample;
    let record = sample == params.path_sample;
    // Each step ends with the kinematics of its new state, which the next step starts from.
    kinematics(k, s);
    // The wrists where the step before ended, for their speed (m/s).
    let [mut last_r, mut last_l, _] = site_positions(k, s);
    // The idle wrist relative to the platform (none where the goal names neither).
    let idle_on = if goal_entry[3] > 0.0 { 1.0 } else { 0.0 };
    let mut last_idle = idle_offset(s, params, goal_entry[3], [last_r, last_l]);
    let skip = params.control_skip.max(1);
    let mut effort = 0.0;
    for t in params.step_offset..params.step_offset + params.steps {
        let control = t / skip;
        if t == params.step_offset || t % skip == 0 {
            effort = controls(k, s, io.nominal, rollout, pair_index, control, noisy);
        }
        velocities(k, s);
        bias_forces(k, s);
        mass_matrix(k, s);
        forces(k, s);
        let mut contact = 0.0;
        if params.flags & FLAG_CONTACT != 0 {
            contact = contacts(k, s);
        }
        solve(k, s);
        integrate(k, s);
        kinematics(k, s);
        let [wr, wl, head] = site_positions(k, s);
        let d = paid_distance(
            goal_entry[3],
            reach_distance(params, wr, goal),
            reach_distance(params, wl, goal),
        );
        let vr = (wr - last_r) / params.timestep;
        let vl = (wl - last_l) / params.timestep;
        (last_r, last_l) = (wr, wl);
        let idle = idle_offset(s, params, goal_entry[3], [wr, wl]);
        let vi = (idle - last_idle) / params.timestep;
        last_idle = idle;
        let w = params.weights;
        cost += w[0] * d - w[1] * (head.z - params.table_height)
            + w[2] * effort
            + w[3] * contact
            + params.speed_weight * (vr.dot(vr) + vl.dot(vl))
            + params.idle_weight * idle_on * vi.dot(vi);
        if record && (t + 1) % skip == 0 {
            let at = ((pair_index * params.horizon + control) * 6) as usize;
            io.paths[at..at + 6].copy_from_slice(&[wr.x, wr.y, wr.z, wl.x, wl.y, wl.z]);
        }
    }
    // The cost still to come after the horizon, once its last step is done.
    if params.value_members > 0 && params.step_offset + params.steps == params.horizon * skip {
        let [wr, wl, _] = site_positions(k, s);
        let x = value_features(k, s, goal, wr, wl);
        let d = paid_distance(goal_entry[3], wr.distance(goal), wl.distance(goal));
        cost += params.value_weight
            * value::ensemble_value(
                io.value_net,
                params.value_members as usize,
                &x,
                params.value_kappa,
                d,
            );
    }
    io.costs[l] = cost;
    store_state(k, s, io.states, l * 2 * nv);
}

/// The value's features, packed four to a vec4: positions, velocities, each
/// wrist less the goal, the goal.
fn value_features(k: &Bindings, s: &Private, goal: Vec3, wr: Vec3, wl: Vec3) -> Vec<[f32; 4]> {
    let nv = k.params.nv as usize;
    let mut x: Vec<f32> = s.qpos[..nv].iter().chain(&s.qvel[..nv]).copied().collect();
    for p in [wr - goal, wl - goal, goal] {
        x.extend([p.x, p.y, p.z]);
    }
    value::pack_features(&x)
}

#[cfg(test)]
mod tests {
    use glam::{DMat3, DVec3, Vec3};
    use rand::{Rng, SeedableRng};

    use crate::dynamics::contact::{box_signed_distance, deepest_t as exact};

    /// The kernel's golden-section search along a segment (in f32, 24 steps)
    /// finds the least distance to the box that the f64 reference's exact
    /// query finds, to a hundredth of a millimetre (segments and boxes of the
    /// scenes' sizes, metres).
    #[test]
    fn the_kernels_segment_search_finds_the_exact_minimum() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        for case in 0..5000 {
            let mut v = |lo: f64, hi: f64| {
                DVec3::new(
                    rng.random_range(lo..hi),
                    rng.random_range(lo..hi),
                    rng.random_range(lo..hi),
                )
            };
            let half = v(0.005, 0.8);
            let a = v(-1.0, 1.0);
            let b = if case % 3 == 0 {
                DVec3::new(a.x + 0.3, a.y, a.z)
            } else {
                v(-1.0, 1.0)
            };
            let at =
                |t: f64| box_signed_distance(a + (b - a) * t, DVec3::ZERO, DMat3::IDENTITY, half).0;
            let f32v = |p: DVec3| Vec3::new(p.x as f32, p.y as f32, p.z as f32);
            let (fa, fb) = (at(0.0) as f32, at(1.0) as f32);
            let t = super::deepest_t(f32v(a), f32v(b), fa, fb, f32v(half)) as f64;
            let (mirror, reference) = (at(t), at(exact(a, b, half)));
            assert!(
                (mirror - reference).abs() < 1e-5,
                "case {case}: a {a}, b {b}, half {half}: {mirror} against {reference}"
            );
        }
    }
}

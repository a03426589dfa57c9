// Noisy rollouts of the actor's articulated dynamics with cost accumulation:
// one invocation steps one rollout (start state × goal × sample) through the
// whole horizon. The dynamics follow the f64 CPU reference (src/dynamics) in
// f32: MuJoCo's kinematics, CRBA mass matrix, RNEA bias forces, springs,
// implicit joint damping, clamped motors, limit penalties, linearly implicit
// penalty contacts, Cholesky solve, semi-implicit Euler.
// CPU mirror: src/gpu/mirror/rollout.rs (same structure, same names).

#import shared/types.wgsl
#import shared/math.wgsl
#import shared/value.wgsl

// The model's sizes, fixed when the pipeline is made (equal to NBODY, …)
// so that every loop has a trip count the shader compiler knows.
override NBODY: u32 = MAX_BODY;
override NV: u32 = MAX_DOF;
override NU: u32 = MAX_DOF;
override NPAIR: u32 = MAX_PAIR;

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> model: GpuModel;
// Goal positions (xyz, m), one per goal; w names the wrist the cost measures
// (GOAL_EITHER, GOAL_RIGHT, GOAL_LEFT), and w < 0 (GOAL_FINISHED) marks a
// finished pair (its rollouts do nothing).
@group(0) @binding(2) var<storage, read> goals: array<vec4<f32>>;
// Start states: per item, nv positions then nv velocities.
@group(0) @binding(3) var<storage, read> starts: array<f32>;
// Nominal controls: per (item, goal), horizon × nu.
@group(0) @binding(4) var<storage, read> nominal: array<f32>;
// Per rollout of this dispatch: the cost summed so far.
@group(0) @binding(5) var<storage, read_write> costs: array<f32>;
// Per (item, goal): horizon × (right wrist xyz, left wrist xyz) of sample `path_sample`.
@group(0) @binding(6) var<storage, read_write> paths: array<f32>;
// Per rollout of this dispatch: the state reached so far, nv positions then nv velocities.
@group(0) @binding(7) var<storage, read_write> states: array<f32>;
// The value ensemble's packed weights (shared/value.wgsl); unused when
// params.value_members is 0.
@group(0) @binding(8) var value_net: texture_2d<f32>;

var<private> qpos: array<f32, MAX_DOF>;
var<private> qvel: array<f32, MAX_DOF>;
var<private> qfrc: array<f32, MAX_DOF>;
// The motors' controls of the current control interval (see `controls`).
var<private> ctrl: array<f32, MAX_DOF>;
var<private> jac: array<f32, MAX_DOF>;
var<private> mass: array<f32, 256>; // MAX_DOF², row-major
var<private> xpos: array<vec3<f32>, MAX_BODY>;
var<private> xquat: array<vec4<f32>, MAX_BODY>;
var<private> xmat: array<mat3x3<f32>, MAX_BODY>;
var<private> xipos: array<vec3<f32>, MAX_BODY>;
var<private> cdof_w: array<vec3<f32>, MAX_DOF>;
var<private> cdof_v: array<vec3<f32>, MAX_DOF>;
var<private> cdot_w: array<vec3<f32>, MAX_DOF>;
var<private> cdot_v: array<vec3<f32>, MAX_DOF>;
var<private> cvel_w: array<vec3<f32>, MAX_BODY>;
var<private> cvel_v: array<vec3<f32>, MAX_BODY>;
// Spatial inertias about the origin (composite in the mass matrix pass).
var<private> in_m: array<f32, MAX_BODY>;
var<private> in_h: array<vec3<f32>, MAX_BODY>;
var<private> in_i: array<mat3x3<f32>, MAX_BODY>;
// Body accelerations and forces of the Newton–Euler pass.
var<private> acc_w: array<vec3<f32>, MAX_BODY>;
var<private> acc_v: array<vec3<f32>, MAX_BODY>;
var<private> frc_n: array<vec3<f32>, MAX_BODY>;
var<private> frc_f: array<vec3<f32>, MAX_BODY>;

fn outer(a: vec3<f32>, b: vec3<f32>) -> mat3x3<f32> {
    return mat3x3<f32>(a * b.x, a * b.y, a * b.z);
}

// specialize: kinematics
fn kinematics() {
    xpos[0] = vec3<f32>(0.0);
    xquat[0] = vec4<f32>(0.0, 0.0, 0.0, 1.0);
    xmat[0] = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
    for (var b = 1u; b < NBODY; b++) {
        let body = model.bodies[b];
        let p = body.topo.x;
        var pos = xpos[p] + xmat[p] * body.pos_mass.xyz;
        var quat = quat_mul(xquat[p], body.quat);
        for (var j = body.topo.y; j < body.topo.y + body.topo.z; j++) {
            let joint = model.joints[j];
            let axis = quat_rotate(quat, joint.axis.xyz);
            let anchor = quat_rotate(quat, joint.pos.xyz) + pos;
            let offset = qpos[j] - joint.params.z;
            if joint.topo.x == 1u {
                pos += axis * offset;
                cdof_w[j] = vec3<f32>(0.0);
                cdof_v[j] = axis;
            } else {
                quat = quat_mul(quat, quat_axis_angle(joint.axis.xyz, offset));
                pos = anchor - quat_rotate(quat, joint.pos.xyz);
                cdof_w[j] = axis;
                cdof_v[j] = cross(anchor, axis);
            }
        }
        quat = normalize(quat);
        xpos[b] = pos;
        xquat[b] = quat;
        xmat[b] = quat_to_mat(quat);
        xipos[b] = pos + xmat[b] * body.com.xyz;
    }
}
// end specialize

// specialize: velocities
fn velocities() {
    cvel_w[0] = vec3<f32>(0.0);
    cvel_v[0] = vec3<f32>(0.0);
    for (var b = 1u; b < NBODY; b++) {
        let body = model.bodies[b];
        var w = cvel_w[body.topo.x];
        var v = cvel_v[body.topo.x];
        for (var j = body.topo.y; j < body.topo.y + body.topo.z; j++) {
            // d(cdof)/dt = v ×ₘ cdof, with v the frame before joint j moves.
            cdot_w[j] = cross(w, cdof_w[j]);
            cdot_v[j] = cross(w, cdof_v[j]) + cross(v, cdof_w[j]);
            w += cdof_w[j] * qvel[j];
            v += cdof_v[j] * qvel[j];
        }
        cvel_w[b] = w;
        cvel_v[b] = v;
    }
}
// end specialize

// Body b's own spatial inertia about the origin into slot b.
fn body_inertia(b: u32) {
    let body = model.bodies[b];
    let m = body.pos_mass.w;
    let r = xmat[b];
    let local = mat3x3<f32>(body.inertia0.xyz, body.inertia1.xyz, body.inertia2.xyz);
    let c = xipos[b];
    let shift = mat3x3<f32>(vec3<f32>(dot(c, c), 0.0, 0.0), vec3<f32>(0.0, dot(c, c), 0.0), vec3<f32>(0.0, 0.0, dot(c, c))) - outer(c, c);
    in_m[b] = m;
    in_h[b] = c * m;
    in_i[b] = r * local * transpose(r) + shift * m;
}

// specialize: mass_matrix
// Needs the bodies' own inertias in slots in_* (left there by bias_forces);
// turns them into composite inertias.
fn mass_matrix() {
    let nv = NV;
    for (var r = 0u; r < nv; r++) {
        for (var s = 0u; s < nv; s++) {
            mass[r * MAX_DOF + s] = 0.0;
        }
    }
    for (var b = NBODY - 1u; b >= 1u; b--) {
        let p = model.bodies[b].topo.x;
        if p != 0u {
            in_m[p] += in_m[b];
            in_h[p] += in_h[b];
            in_i[p] += in_i[b];
        }
    }
    for (var i = 0u; i < nv; i++) {
        let b = model.joints[i].topo.y;
        // F = I·cdof_i
        let f_n = in_i[b] * cdof_w[i] + cross(in_h[b], cdof_v[i]);
        let ff = cdof_v[i] * in_m[b] - cross(in_h[b], cdof_w[i]);
        mass[i * MAX_DOF + i] = dot(cdof_w[i], f_n) + dot(cdof_v[i], ff) + model.joints[i].params.y;
        var k = model.joints[i].topo.z;
        while k != NONE {
            let mik = dot(cdof_w[k], f_n) + dot(cdof_v[k], ff);
            mass[i * MAX_DOF + k] = mik;
            mass[k * MAX_DOF + i] = mik;
            k = model.joints[k].topo.z;
        }
    }
}
// end specialize

// specialize: bias_forces
// qfrc = −bias (Coriolis, centrifugal, gravity); leaves each body's own inertia in in_*.
fn bias_forces() {
    acc_w[0] = vec3<f32>(0.0);
    acc_v[0] = -params.gravity.xyz;
    for (var b = 1u; b < NBODY; b++) {
        let body = model.bodies[b];
        var aw = acc_w[body.topo.x];
        var av = acc_v[body.topo.x];
        for (var j = body.topo.y; j < body.topo.y + body.topo.z; j++) {
            aw += cdot_w[j] * qvel[j];
            av += cdot_v[j] * qvel[j];
        }
        acc_w[b] = aw;
        acc_v[b] = av;
        body_inertia(b);
        let w = cvel_w[b];
        let v = cvel_v[b];
        // I·a + v ×f (I·v)
        let ia_n = in_i[b] * aw + cross(in_h[b], av);
        let ia_f = av * in_m[b] - cross(in_h[b], aw);
        let iv_n = in_i[b] * w + cross(in_h[b], v);
        let iv_f = v * in_m[b] - cross(in_h[b], w);
        frc_n[b] = ia_n + cross(w, iv_n) + cross(v, iv_f);
        frc_f[b] = ia_f + cross(w, iv_f);
    }
    for (var b = NBODY - 1u; b >= 1u; b--) {
        let p = model.bodies[b].topo.x;
        if p != 0u {
            frc_n[p] += frc_n[b];
            frc_f[p] += frc_f[b];
        }
    }
    for (var j = 0u; j < NV; j++) {
        let b = model.joints[j].topo.y;
        qfrc[j] = -(dot(cdof_w[j], frc_n[b]) + dot(cdof_v[j], frc_f[b]));
    }
}
// end specialize

// specialize: controls
// The motors' controls of control interval `t` (nominal plus noise, clamped
// to the control range) into ctrl; returns their effort Σu². The controls
// hold for the interval's `control_skip` physics steps, so the kernel draws
// them once per interval: each is a read of the nominal (on a software
// adapter a loop over the lanes, its index differing from pair to pair) and
// a Gaussian draw (four hashes, a log, a cosine).
fn controls(rollout: u32, pair_index: u32, t: u32, noisy: bool) -> f32 {
    let nu = NU;
    var effort = 0.0;
    let base = (pair_index * params.horizon + t) * NU;
    // The noise of pair noise_pair_offset + pair_index (see Params).
    let noise_rollout = noise_stream(pair_index, rollout % params.samples, params.samples, params.noise_pair_offset, params.noise_share);
    for (var a = 0u; a < nu; a++) {
        let act = model.actuators[a];
        var u = nominal[base + a];
        if noisy {
            u += act.gear_ctrl.w * control_noise(params.seed, noise_rollout, t, a, params.antithetic, params.noise_knots);
        }
        if act.topo.y == 1u {
            u = clamp(u, act.gear_ctrl.y, act.gear_ctrl.z);
        }
        effort += u * u;
        ctrl[a] = u;
    }
    return effort;
}
// end specialize

// specialize: forces
// Springs, dampers, motors (the controls in ctrl, clamped to the force
// range), limits and the implicit damping's diagonal.
fn forces() {
    let nv = NV;
    let nu = NU;
    let h = params.timestep;
    // Springs and dampers.
    for (var j = 0u; j < nv; j++) {
        let joint = model.joints[j];
        qfrc[j] += -joint.limits.w * (qpos[j] - joint.params.x) - joint.limits.z * qvel[j];
    }
    // Motors.
    for (var a = 0u; a < nu; a++) {
        let act = model.actuators[a];
        var u = ctrl[a];
        if act.topo.z == 1u {
            u = clamp(u, act.force.x, act.force.y);
        }
        qfrc[act.topo.x] += act.gear_ctrl.x * u;
    }
    // Limit penalties, scaled by the joint's own inertia.
    if (params.flags & FLAG_LIMIT) != 0u {
        for (var j = 0u; j < nv; j++) {
            let joint = model.joints[j];
            if joint.topo.w == 1u {
                let m = mass[j * MAX_DOF + j];
                if qpos[j] < joint.limits.x {
                    qfrc[j] += max(-m * (params.limit_k * (qpos[j] - joint.limits.x) + params.limit_b * qvel[j]), 0.0);
                } else if qpos[j] > joint.limits.y {
                    qfrc[j] += min(-m * (params.limit_k * (qpos[j] - joint.limits.y) + params.limit_b * qvel[j]), 0.0);
                }
            }
        }
    }
    if (params.flags & FLAG_EULERDAMP) != 0u {
        for (var j = 0u; j < nv; j++) {
            mass[j * MAX_DOF + j] += h * model.joints[j].limits.z;
        }
    }
}
// end specialize

// Signed distance from p to a box and the outward normal; in xyzw.
fn box_distance(p: vec3<f32>, center: vec3<f32>, rot: mat3x3<f32>, half: vec3<f32>) -> vec4<f32> {
    let local = transpose(rot) * (p - center);
    let q = abs(local) - half;
    let outside = max(q, vec3<f32>(0.0));
    let len = length(outside);
    if len > 0.0 {
        return vec4<f32>(rot * (outside * sign(local) / len), len);
    }
    var n = vec3<f32>(0.0);
    var d = q.x;
    if q.x >= q.y && q.x >= q.z {
        n.x = select(-1.0, 1.0, local.x >= 0.0);
    } else if q.y >= q.z {
        n.y = select(-1.0, 1.0, local.y >= 0.0);
        d = q.y;
    } else {
        n.z = select(-1.0, 1.0, local.z >= 0.0);
        d = q.z;
    }
    return vec4<f32>(rot * n, d);
}

// Signed distance from a point in a box's frame (`local`, from its centre) to
// the box, m: box_distance's w without the normal.
fn local_box_distance(local: vec3<f32>, half: vec3<f32>) -> f32 {
    let q = abs(local) - half;
    let outside = length(max(q, vec3<f32>(0.0)));
    return select(max(q.x, max(q.y, q.z)), outside, outside > 0.0);
}

// Golden-section search for the deepest point of segment a–b, both in the
// box's frame, whose ends are fa and fb from it (24 iterations: 1e-5 of the
// length). The distance along a line is convex (the box is), so this finds
// the minimum.
fn deepest_t(a: vec3<f32>, b: vec3<f32>, fa: f32, fb: f32, half: vec3<f32>) -> f32 {
    let ab = b - a;
    if dot(ab, ab) == 0.0 {
        return 0.0;
    }
    let inv_phi = 0.618034;
    var lo = 0.0;
    var hi = 1.0;
    var x1 = hi - inv_phi * (hi - lo);
    var x2 = lo + inv_phi * (hi - lo);
    var f1 = local_box_distance(a + ab * x1, half);
    var f2 = local_box_distance(a + ab * x2, half);
    for (var i = 0; i < 24; i++) {
        if f1 <= f2 {
            hi = x2; x2 = x1; f2 = f1;
            x1 = hi - inv_phi * (hi - lo);
            f1 = local_box_distance(a + ab * x1, half);
        } else {
            lo = x1; x1 = x2; f1 = f2;
            x2 = lo + inv_phi * (hi - lo);
            f2 = local_box_distance(a + ab * x2, half);
        }
    }
    var best = 0.5 * (lo + hi);
    var fbest = local_box_distance(a + ab * best, half);
    if fa < fbest { best = 0.0; fbest = fa; }
    if fb < fbest { best = 1.0; }
    return best;
}

// specialize: contacts
// Adds the contact forces (and their implicit terms, into the mass matrix);
// returns the summed normal force, N.
fn contacts() -> f32 {
    let h = params.timestep;
    let k = params.contact_k;
    let c = params.contact_c;
    var total = 0.0;
    for (var i = 0u; i < NPAIR; i++) {
        let pair = model.pairs[i];
        let pb = pair.topo.x;
        let bb = pair.topo.y;
        let center_p = xpos[pb] + xmat[pb] * pair.prim_pos.xyz;
        let axis = xmat[pb] * pair.prim_axis.xyz * pair.prim_axis.w;
        let a = center_p - axis;
        let e = center_p + axis;
        let center = xpos[bb] + xmat[bb] * pair.box_pos.xyz;
        let rot = xmat[bb] * mat3x3<f32>(pair.box_rot0.xyz, pair.box_rot1.xyz, pair.box_rot2.xyz);
        let half = pair.box_half.xyz;
        let radius = pair.prim_pos.w;
        let reach = pair.prim_axis.w;
        let to_box = transpose(rot);
        let local_m = to_box * (center_p - center);
        let fm = local_box_distance(local_m, half);
        // The distance to a box changes no faster than the point moves: a
        // segment whose centre is farther than radius + half length cannot touch.
        if fm > radius + reach {
            continue;
        }
        // Nor can one whose halves are each (f(end) + f(centre) − half length) / 2
        // or more away (a standing actor's legs beside the table, most steps).
        let local_a = to_box * (a - center);
        let local_e = to_box * (e - center);
        let fa = local_box_distance(local_a, half);
        let fe = local_box_distance(local_e, half);
        if min(fa, fe) + fm - reach > 2.0 * radius {
            continue;
        }
        let t = deepest_t(local_a, local_e, fa, fe, half);
        let p = a + (e - a) * t;
        let dn = box_distance(p, center, rot, half);
        let depth = radius - dn.w;
        if depth <= 0.0 {
            continue;
        }
        let normal = dn.xyz;
        let point = p - normal * (radius + dn.w) * 0.5;
        let v_prim = cvel_v[pb] + cross(cvel_w[pb], point);
        let v_box = cvel_v[bb] + cross(cvel_w[bb], point);
        let force = max(k * depth - c * dot(normal, v_prim - v_box), 0.0);
        if force == 0.0 {
            continue;
        }
        total += force;
        // The normal Jacobian row: unit force along the normal at the point.
        for (var j = 0u; j < NV; j++) {
            jac[j] = 0.0;
        }
        let moment = cross(point, normal);
        var j = model.bodies[pb].topo.w;
        while j != NONE {
            jac[j] += dot(cdof_w[j], moment) + dot(cdof_v[j], normal);
            j = model.joints[j].topo.z;
        }
        j = model.bodies[bb].topo.w;
        while j != NONE {
            jac[j] -= dot(cdof_w[j], moment) + dot(cdof_v[j], normal);
            j = model.joints[j].topo.z;
        }
        var separating = 0.0;
        for (var r = 0u; r < NV; r++) {
            separating += jac[r] * qvel[r];
        }
        let explicit_force = force - k * h * separating;
        let stiff = k * h * h + c * h;
        for (var r = 0u; r < NV; r++) {
            qfrc[r] += jac[r] * explicit_force;
            for (var s = 0u; s < NV; s++) {
                mass[r * MAX_DOF + s] += stiff * jac[r] * jac[s];
            }
        }
    }
    return total;
}
// end specialize

// specialize: solve
// Solves mass · x = qfrc in place (x into qfrc) by Cholesky.
fn solve() {
    let n = NV;
    for (var j = 0u; j < n; j++) {
        var d = mass[j * MAX_DOF + j];
        for (var k = 0u; k < j; k++) {
            d -= mass[j * MAX_DOF + k] * mass[j * MAX_DOF + k];
        }
        let l = sqrt(d);
        mass[j * MAX_DOF + j] = l;
        for (var i = j + 1u; i < n; i++) {
            var s = mass[i * MAX_DOF + j];
            for (var k = 0u; k < j; k++) {
                s -= mass[i * MAX_DOF + k] * mass[j * MAX_DOF + k];
            }
            mass[i * MAX_DOF + j] = s / l;
        }
    }
    for (var i = 0u; i < n; i++) {
        var s = qfrc[i];
        for (var k = 0u; k < i; k++) {
            s -= mass[i * MAX_DOF + k] * qfrc[k];
        }
        qfrc[i] = s / mass[i * MAX_DOF + i];
    }
    for (var ii = 0u; ii < n; ii++) {
        let i = n - 1u - ii;
        var s = qfrc[i];
        for (var k = i + 1u; k < n; k++) {
            s -= mass[k * MAX_DOF + i] * qfrc[k];
        }
        qfrc[i] = s / mass[i * MAX_DOF + i];
    }
}
// end specialize

fn site(body: u32, pos: vec4<f32>) -> vec3<f32> {
    return xpos[body] + xmat[body] * pos.xyz;
}

// specialize: site_positions
// Right wrist, left wrist and head, world coordinates.
fn site_positions() -> mat3x3<f32> {
    return mat3x3<f32>(
        site(params.wrist_r_body, params.wrist_r_pos),
        site(params.wrist_l_body, params.wrist_l_pos),
        site(params.head_body, params.head_pos),
    );
}
// end specialize

// specialize: integrate
// Semi-implicit Euler with the accelerations in qfrc; clears qfrc for the next step.
fn integrate() {
    let h = params.timestep;
    for (var j = 0u; j < NV; j++) {
        qvel[j] += h * qfrc[j];
        qpos[j] += h * qvel[j];
        qfrc[j] = 0.0;
    }
}
// end specialize

// specialize: load_state
// The state at `at` in the start states (from_starts) or the carried states.
fn load_state(at: u32, from_starts: bool) {
    for (var j = 0u; j < NV; j++) {
        if from_starts {
            qpos[j] = starts[at + j];
            qvel[j] = starts[at + NV + j];
        } else {
            qpos[j] = states[at + j];
            qvel[j] = states[at + NV + j];
        }
    }
}
// end specialize

// specialize: store_state
fn store_state(at: u32) {
    for (var j = 0u; j < NV; j++) {
        states[at + j] = qpos[j];
        states[at + NV + j] = qvel[j];
    }
}
// end specialize

// specialize: value_features
// The value's features into value_x (zero-padded): positions, velocities, each
// wrist less the goal (m), the goal (m); returns how many vec4s they fill.
fn value_features(goal: vec3<f32>, wr: vec3<f32>, wl: vec3<f32>) -> u32 {
    for (var i = 0u; i < VALUE_MAX_FEATURE_VEC4S; i++) {
        value_x[i] = vec4<f32>(0.0);
    }
    for (var j = 0u; j < NV; j++) {
        value_x[j / 4u][j % 4u] = qpos[j];
        value_x[(NV + j) / 4u][(NV + j) % 4u] = qvel[j];
    }
    var rest = array<f32, 9>(wr.x - goal.x, wr.y - goal.y, wr.z - goal.z, wl.x - goal.x, wl.y - goal.y, wl.z - goal.z, goal.x, goal.y, goal.z);
    for (var i = 0u; i < 9u; i++) {
        let f = 2u * NV + i;
        value_x[f / 4u][f % 4u] = rest[i];
    }
    return (2u * NV + 9u + 3u) / 4u;
}
// end specialize

// The distance the cost pays for a goal whose w is `w`, from the right and
// left wrists' distances to it (m): the wrist w names, else the nearer.
fn paid_distance(w: f32, right: f32, left: f32) -> f32 {
    return select(select(min(right, left), left, w == GOAL_LEFT), right, w == GOAL_RIGHT);
}

// The idle wrist of a goal whose w is `w` (the left where w names the right,
// else the right), less the platform's origin (m): what the idle cost holds
// still, so that the walk carries the idle hand without paying for it.
fn idle_offset(w: f32, sites: mat3x3<f32>) -> vec3<f32> {
    return select(sites[0], sites[1], w == GOAL_RIGHT) - xpos[params.root_body];
}

// The wrist's distance to the goal, m, along the shortest path that clears
// the wall (params.wall_*) over its top edge: where the straight path would
// pass through the wall, the path over the edge, unfolded about it; else the
// straight distance. Both agree where the straight path grazes the edge, so
// the cost stays continuous; it tells the planner that a target behind the
// panel is reached by lifting the hand, not by pressing it against the panel.
fn reach_distance(wrist: vec3<f32>, goal: vec3<f32>) -> f32 {
    let straight = distance(wrist, goal);
    if params.wall_top.w == 0.0 {
        return straight;
    }
    let top = params.wall_top.xyz;
    let n = params.wall_normal.xyz;
    let side_w = dot(wrist - top, n);
    let side_g = dot(goal - top, n);
    if side_w * side_g >= 0.0 {
        return straight;
    }
    let crossing = wrist + (goal - wrist) * (side_w / (side_w - side_g));
    let e = params.wall_along.xyz;
    if crossing.z >= top.z || abs(dot(crossing - top, e)) > params.wall_along.w {
        return straight;
    }
    let along_w = dot(wrist - top, e);
    let along_g = dot(goal - top, e);
    let off_w = length(wrist - top - e * along_w);
    let off_g = length(goal - top - e * along_g);
    let along = along_g - along_w;
    let off = off_w + off_g;
    return sqrt(along * along + off * off);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let local = gid.x;
    if local >= params.rollout_count {
        return;
    }
    let rollout = params.rollout_offset + local;
    let nv = NV;
    let nu = NU;
    let sample = rollout % params.samples;
    let pair_index = rollout / params.samples;
    let goal_entry = goals[pair_index % params.goals];
    // A goal with w < 0 belongs to a finished pair (the planner stops
    // planning a pair once it has what its caller needs): its rollouts leave
    // every output as it was, and cost nothing but this test.
    if goal_entry.w < 0.0 {
        return;
    }
    let goal = goal_entry.xyz;
    let item = pair_index / params.goals;
    let h = params.timestep;
    var cost = 0.0;
    if params.step_offset == 0u {
        let start = select(item, pair_index, (params.flags & FLAG_STARTS_PER_PAIR) != 0u);
        load_state(start * 2u * nv, true);
    } else {
        load_state(local * 2u * nv, false);
        cost = costs[local];
    }
    let noisy = sample != params.path_sample;
    let record = sample == params.path_sample;
    // Each step ends with the kinematics of its new state, which the next step starts from.
    kinematics();
    // The wrists where the step before ended, for their speed (m/s).
    var last = site_positions();
    // The idle wrist (the one the goal does not name; none where it names
    // neither) relative to the platform, where the step before ended.
    let idle_on = select(0.0, 1.0, goal_entry.w > 0.0);
    var last_idle = idle_offset(goal_entry.w, last);
    let skip = max(params.control_skip, 1u);
    let end = params.step_offset + params.steps;
    // One pass per control interval (or the part of it in this dispatch):
    // the nominal control and its noise are drawn once, where the interval
    // starts (or the dispatch does), then held for its physics steps. Not
    // an `if` at each step: a software adapter runs an `if`'s code under a
    // lane mask even where no lane takes it.
    var t = params.step_offset;
    loop {
        if t >= end {
            break;
        }
        let control = t / skip;
        let effort = controls(rollout, pair_index, control, noisy);
        let interval_end = min((control + 1u) * skip, end);
        for (; t < interval_end; t++) {
            velocities();
            bias_forces();
            mass_matrix();
            forces();
            var contact = 0.0;
            if (params.flags & FLAG_CONTACT) != 0u {
                contact = contacts();
            }
            solve();
            integrate();
            kinematics();
            let sites = site_positions();
            let wr = sites[0];
            let wl = sites[1];
            let head = sites[2];
            let d = paid_distance(goal_entry.w, reach_distance(wr, goal), reach_distance(wl, goal));
            let vr = (wr - last[0]) / h;
            let vl = (wl - last[1]) / h;
            last = sites;
            let idle = idle_offset(goal_entry.w, sites);
            let vi = (idle - last_idle) / h;
            last_idle = idle;
            let w = params.weights;
            cost += w.x * d - w.y * (head.z - params.table_height) + w.z * effort + w.w * contact
                + params.speed_weight * (dot(vr, vr) + dot(vl, vl))
                + params.idle_weight * idle_on * dot(vi, vi);
            if record && (t + 1u) % skip == 0u {
                let at = (pair_index * params.horizon + control) * 6u;
                paths[at] = wr.x; paths[at + 1u] = wr.y; paths[at + 2u] = wr.z;
                paths[at + 3u] = wl.x; paths[at + 4u] = wl.y; paths[at + 5u] = wl.z;
            }
        }
    }
    // The cost still to come after the horizon, once its last step is done.
    if params.value_members > 0u && params.step_offset + params.steps == params.horizon * skip {
        let sites = site_positions();
        let nf4 = value_features(goal, sites[0], sites[1]);
        let d = paid_distance(goal_entry.w, distance(sites[0], goal), distance(sites[1], goal));
        cost += params.value_weight * ensemble_value(params.value_members, nf4, params.value_kappa, d);
    }
    costs[local] = cost;
    store_state(local * 2u * nv);
}

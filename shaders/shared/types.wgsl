// Structs shared by the kernels and the host.
// Keep in sync with src/gpu/layout.rs (its tests check the structs against
// naga's layout and every constant here against the host's).

const MAX_BODY: u32 = 16u;
const MAX_DOF: u32 = 16u;
const MAX_PAIR: u32 = 32u;
const NONE: u32 = 0xffffffffu;

// Bits of Params.flags.
const FLAG_CONTACT: u32 = 1u;
const FLAG_LIMIT: u32 = 2u;
const FLAG_EULERDAMP: u32 = 4u;
// Start states are per (item, goal) pair rather than per item.
const FLAG_STARTS_PER_PAIR: u32 = 8u;

// A goal's w: the wrist its cost pays (the nearer, the right or the left);
// any negative w marks a finished pair, whose rollouts do nothing.
const GOAL_EITHER: f32 = 0.0;
const GOAL_RIGHT: f32 = 1.0;
const GOAL_LEFT: f32 = 2.0;
const GOAL_FINISHED: f32 = -1.0;

struct Params {
    // First global rollout index of this dispatch, and how many it runs.
    rollout_offset: u32,
    rollout_count: u32,
    horizon: u32,
    // K: rollouts per (start state, goal); rollout r = (item * goals + goal) * samples + sample.
    samples: u32,
    goals: u32,
    nbody: u32,
    nv: u32,
    nu: u32,
    npair: u32,
    flags: u32,
    // The sample whose wrist path is recorded (NONE: none); the same sample is noise-free.
    path_sample: u32,
    seed: u32,
    // Bodies of the right wrist, left wrist and head sites.
    wrist_r_body: u32,
    wrist_l_body: u32,
    head_body: u32,
    // This dispatch runs steps [step_offset, step_offset + steps) of the horizon:
    // a software adapter caps the loop iterations of one invocation (llvmpipe:
    // 65535 in all), so long horizons run in chunks; state and cost carry over.
    step_offset: u32,
    steps: u32,
    // Physics steps each nominal control is held for (0 or 1: every step); the
    // horizon counts controls, a rollout runs horizon × control_skip steps.
    control_skip: u32,
    // Members of the value ensemble added at the horizon's end (0: none).
    value_members: u32,
    // The first pair's noise stream: pair i draws the noise of pair
    // noise_pair_offset + i (0: its own), so a pair planned in a smaller call
    // can draw what it would in a bigger one.
    noise_pair_offset: u32,
    // Pairs noise_pair_offset + i that share one noise stream, consecutive
    // (0 or 1: each its own; see noise_stream): the goals of one planner run
    // drawing the same noise make their costs differ by the goal alone.
    noise_share: u32,
    // 1: antithetic pairs, samples 2j and 2j + 1 draw one draw with opposite
    // signs (see control_noise); 0: each sample its own.
    antithetic: u32,
    // Controls between the noise's knots (0 or 1: white noise, one draw per
    // control; see control_noise).
    noise_knots: u32,
    // Cost per physics step of each wrist's squared speed, per (m/s)²
    // (p5): what a movement pays for its speed, so the planner's reach takes
    // as long as a person's instead of as little as the distance cost allows.
    speed_weight: f32,
    // Seconds; contact N/m and N·s/m; limit 1/s² and 1/s.
    timestep: f32,
    contact_k: f32,
    contact_c: f32,
    limit_k: f32,
    limit_b: f32,
    // Height of the table top, m (for the head-height term).
    table_height: f32,
    // The ensemble's soft-minimum temperature (≤ 0: the members' mean), cost units,
    // and the weight of the terminal value in the rollout's cost.
    value_kappa: f32,
    value_weight: f32,
    // Cost per physics step of the idle wrist's squared speed relative to
    // root_body's origin, per (m/s)² (p6), where a goal names the reaching
    // wrist (GOAL_RIGHT, GOAL_LEFT): the hand that does not reach stays where
    // the walk carries it, as people's does, instead of wandering with the
    // noise that no other term of the cost holds back.
    idle_weight: f32,
    // The body the actor hangs from (its parent is the world): the platform,
    // whose origin moves with the walk.
    root_body: u32,
    pad0: u32,
    pad1: u32,
    gravity: vec4<f32>,
    // Cost weights: p1 wrist distance, p2 head height, p3 effort, p4 contact force.
    weights: vec4<f32>,
    // Site positions in their bodies' frames (w unused).
    wrist_r_pos: vec4<f32>,
    wrist_l_pos: vec4<f32>,
    head_pos: vec4<f32>,
    // A wall standing on the table (the Obstacle panel), for the wrist's
    // distance to the goal (see reach_distance): the centre of its top edge
    // raised by the clearance the hand needs, m (w: 1 with a wall, 0 without);
    // its horizontal unit normal; the unit direction of its top edge (w: half
    // its length, m).
    wall_top: vec4<f32>,
    wall_normal: vec4<f32>,
    wall_along: vec4<f32>,
}

struct GpuBody {
    // Position in the parent frame (xyz), mass (w).
    pos_mass: vec4<f32>,
    // Orientation in the parent frame, quaternion (x, y, z, w).
    quat: vec4<f32>,
    // Centre of mass in the body frame (xyz).
    com: vec4<f32>,
    // Inertia about the centre of mass, body axes, columns (xyz).
    inertia0: vec4<f32>,
    inertia1: vec4<f32>,
    inertia2: vec4<f32>,
    // parent, first joint, joint count, last dof on the path to the root (NONE).
    topo: vec4<u32>,
}

struct GpuJoint {
    // Anchor in the body frame (xyz).
    pos: vec4<f32>,
    // Unit axis in the body frame (xyz).
    axis: vec4<f32>,
    // range lower, range upper, damping, stiffness.
    limits: vec4<f32>,
    // springref, armature, qpos0 (ref), unused.
    params: vec4<f32>,
    // kind (0 hinge, 1 slide), body, dof parent (NONE), limited (0/1).
    topo: vec4<u32>,
}

struct GpuActuator {
    // gear, ctrl lower, ctrl upper, noise sigma.
    gear_ctrl: vec4<f32>,
    // force lower, force upper, unused, unused.
    force: vec4<f32>,
    // joint, ctrl limited, force limited, unused.
    topo: vec4<u32>,
}

struct GpuContactPair {
    // Primitive: centre in its body frame (xyz), radius (w).
    prim_pos: vec4<f32>,
    // Primitive: segment axis in its body frame (xyz), half length (w).
    prim_axis: vec4<f32>,
    // Box: centre in its body frame (xyz).
    box_pos: vec4<f32>,
    // Box: rotation in its body frame, columns (xyz).
    box_rot0: vec4<f32>,
    box_rot1: vec4<f32>,
    box_rot2: vec4<f32>,
    // Box half sizes (xyz).
    box_half: vec4<f32>,
    // primitive body, box body, unused, unused.
    topo: vec4<u32>,
}

struct GpuModel {
    bodies: array<GpuBody, MAX_BODY>,
    joints: array<GpuJoint, MAX_DOF>,
    actuators: array<GpuActuator, MAX_DOF>,
    pairs: array<GpuContactPair, MAX_PAIR>,
}

// Parameters of the MPPI update (shaders/mppi.wgsl).
struct MppiParams {
    // (item, goal) pairs, samples K per pair, controls H per pair, actuators.
    pairs: u32,
    samples: u32,
    horizon: u32,
    nu: u32,
    // Seed of the rollouts being weighed (their noise is regenerated, not stored).
    seed: u32,
    // The noise-free sample (NONE: none).
    noise_free: u32,
    // As in Params: pair i regenerates the noise of pair noise_pair_offset + i,
    // noise_share pairs to a stream.
    noise_pair_offset: u32,
    noise_share: u32,
    // Temperature λ of the softmax over costs.
    lambda: f32,
    // Above 0: λ is this × the mean excess of the pair's finite costs over
    // their least (λ above is then unused).
    relative_lambda: f32,
    // As in Params.
    antithetic: u32,
    noise_knots: u32,
}

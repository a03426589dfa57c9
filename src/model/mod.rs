//! The compiled body model: what the MJCF loader produces and every simulator
//! (the f64 CPU reference, later the GPU kernels) consumes.
//!
//! Conventions, as in MuJoCo: lengths in metres, angles in radians (the loader
//! converts degrees), masses in kilograms, time in seconds. Bodies are stored in
//! depth-first pre-order of the MJCF, so a parent always precedes its children;
//! body 0 is the world. Every joint here has exactly one degree of freedom
//! (hinge or slide), so joint index == dof index == qpos index.

use glam::{DMat3, DQuat, DVec3};

/// Simulation options from `<option>` and the bodygen-specific contact and
/// limit parameters (from `<custom><numeric name="bodygen_…">`).
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Integration step in seconds (MuJoCo's default 0.002).
    pub timestep: f64,
    /// Gravitational acceleration in m/s² (MuJoCo's default (0, 0, -9.81)).
    pub gravity: DVec3,
    /// `flag contact`: penalty contacts between actor geoms and world boxes.
    pub contact: bool,
    /// `flag limit`: joint-limit penalty torques.
    pub limit: bool,
    /// `flag gravity`.
    pub gravity_enabled: bool,
    /// `flag eulerdamp`: joint damping integrated implicitly, `(M + h·D)·qacc = f`.
    pub euler_damp: bool,
    /// Contact normal stiffness in N/m of penetration.
    pub contact_stiffness: f64,
    /// Contact normal damping in N·s/m of penetration rate.
    pub contact_damping: f64,
    /// Joint-limit stiffness in 1/s², scaled by the joint's own inertia
    /// (the diagonal of the mass matrix), like MuJoCo's `solref` time constant.
    pub limit_stiffness: f64,
    /// Joint-limit damping in 1/s, scaled like [`Options::limit_stiffness`].
    pub limit_damping: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            timestep: 0.002,
            gravity: DVec3::new(0.0, 0.0, -9.81),
            contact: true,
            limit: true,
            gravity_enabled: true,
            euler_damp: true,
            contact_stiffness: 2.0e5,
            contact_damping: 1500.0,
            // MuJoCo's default solref (timeconst 0.02 s, damping ratio 1):
            // k = 1/timeconst², b = 2/timeconst.
            limit_stiffness: 2500.0,
            limit_damping: 100.0,
        }
    }
}

/// A rigid body of the kinematic tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// MJCF name (or `body<i>` when unnamed).
    pub name: String,
    /// Index of the parent body; the world (0) is its own parent.
    pub parent: usize,
    /// Position of the body frame in the parent frame, metres.
    pub pos: DVec3,
    /// Orientation of the body frame in the parent frame.
    pub quat: DQuat,
    /// Mass in kg.
    pub mass: f64,
    /// Centre of mass in the body frame, metres.
    pub com: DVec3,
    /// Rotational inertia about the centre of mass, in body-frame axes, kg·m².
    pub inertia: DMat3,
    /// The body's joints, in MJCF order (indices into [`Model::joints`]).
    pub joints: std::ops::Range<usize>,
}

/// Hinge (rotation about an axis) or slide (translation along an axis).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// One rotational degree of freedom; q in radians.
    Hinge,
    /// One translational degree of freedom; q in metres.
    Slide,
}

/// A one-dof joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// MJCF name (or `joint<i>` when unnamed).
    pub name: String,
    /// Hinge or slide.
    pub kind: JointKind,
    /// The body this joint moves (with its subtree).
    pub body: usize,
    /// Anchor in the body frame, metres (only matters for hinges).
    pub pos: DVec3,
    /// Unit axis in the body frame.
    pub axis: DVec3,
    /// `(lower, upper)` when the joint is limited (rad or m).
    pub range: Option<(f64, f64)>,
    /// Viscous damping, N·m·s/rad or N·s/m.
    pub damping: f64,
    /// Spring stiffness, N·m/rad or N/m.
    pub stiffness: f64,
    /// Spring rest position (rad or m).
    pub springref: f64,
    /// Armature inertia added to the mass matrix diagonal, kg·m² or kg.
    pub armature: f64,
    /// `ref`: the joint value at which the body has its MJCF pose; the
    /// initial qpos.
    pub qpos0: f64,
}

/// Collision and inertia shapes, with their MJCF size parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GeomShape {
    /// A ball.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// A segment along the geom's z axis swept by a ball.
    Capsule {
        /// Radius, m.
        radius: f64,
        /// Half the length of the segment, m.
        half_length: f64,
    },
    /// A cuboid.
    Box {
        /// Half the side lengths along the geom's x, y, z, m.
        half_size: DVec3,
    },
    /// A cylinder along the geom's z axis.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Half the height, m.
        half_length: f64,
    },
}

impl GeomShape {
    /// The MJCF `type` name.
    pub fn type_name(&self) -> &'static str {
        match self {
            GeomShape::Sphere { .. } => "sphere",
            GeomShape::Capsule { .. } => "capsule",
            GeomShape::Box { .. } => "box",
            GeomShape::Cylinder { .. } => "cylinder",
        }
    }

    /// Half the vertical extent of the shape turned by `rot` (its world
    /// orientation), m.
    pub fn vertical_half_extent(&self, rot: &DMat3) -> f64 {
        match *self {
            GeomShape::Sphere { radius } => radius,
            GeomShape::Capsule {
                radius,
                half_length,
            } => radius + (rot.z_axis.z * half_length).abs(),
            GeomShape::Cylinder {
                radius,
                half_length,
            } => {
                (rot.z_axis.z * half_length).abs()
                    + radius * (1.0 - rot.z_axis.z * rot.z_axis.z).max(0.0).sqrt()
            }
            GeomShape::Box { half_size } => {
                (rot.x_axis.z * half_size.x).abs()
                    + (rot.y_axis.z * half_size.y).abs()
                    + (rot.z_axis.z * half_size.z).abs()
            }
        }
    }
}

/// A geom: a shape attached to a body, used for inertia and contacts.
#[derive(Clone, Debug, PartialEq)]
pub struct Geom {
    /// MJCF name (or `geom<i>` when unnamed).
    pub name: String,
    /// The body it is attached to.
    pub body: usize,
    /// The shape and its size.
    pub shape: GeomShape,
    /// Position in the body frame, m.
    pub pos: DVec3,
    /// Orientation in the body frame.
    pub quat: DQuat,
    /// Contact type bits (MuJoCo's `contype`).
    pub contype: u32,
    /// Contact affinity bits (MuJoCo's `conaffinity`).
    pub conaffinity: u32,
    /// Display colour (RGBA, 0–1); not simulated.
    pub rgba: [f32; 4],
}

/// A site: a named point (and frame) attached to a body.
#[derive(Clone, Debug, PartialEq)]
pub struct Site {
    /// MJCF name (or `site<i>` when unnamed).
    pub name: String,
    /// The body it is attached to.
    pub body: usize,
    /// Position in the body frame, m.
    pub pos: DVec3,
    /// Orientation in the body frame.
    pub quat: DQuat,
}

/// A motor: joint torque (or force) = gear × clamp(clamp(ctrl, ctrlrange), forcerange).
#[derive(Clone, Debug, PartialEq)]
pub struct Actuator {
    /// MJCF name (or `actuator<i>` when unnamed).
    pub name: String,
    /// The joint it drives.
    pub joint: usize,
    /// Transmission ratio.
    pub gear: f64,
    /// Control clamp when ctrl-limited.
    pub ctrlrange: Option<(f64, f64)>,
    /// Force clamp (before the gear) when force-limited.
    pub forcerange: Option<(f64, f64)>,
}

impl Actuator {
    /// The generalized force this motor applies for control `ctrl`
    /// (MuJoCo: clamp the control, gain 1, clamp the force, times the gear).
    pub fn joint_force(&self, ctrl: f64, clamp_ctrl: bool) -> f64 {
        let mut u = ctrl;
        if clamp_ctrl && let Some((lo, hi)) = self.ctrlrange {
            u = u.clamp(lo, hi);
        }
        if let Some((lo, hi)) = self.forcerange {
            u = u.clamp(lo, hi);
        }
        self.gear * u
    }
}

/// A compiled model: the kinematic tree, its shapes, sites and motors.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// `<mujoco model="…">`.
    pub name: String,
    /// Simulation options.
    pub options: Options,
    /// Bodies in depth-first pre-order; 0 is the world.
    pub bodies: Vec<Body>,
    /// One-dof joints in tree order (== dof order).
    pub joints: Vec<Joint>,
    /// All geoms, in body order.
    pub geoms: Vec<Geom>,
    /// All sites, in body order.
    pub sites: Vec<Site>,
    /// Motors, in MJCF order.
    pub actuators: Vec<Actuator>,
    /// For each dof, the previous dof on the path to the root (`None` at a root).
    pub dof_parent: Vec<Option<usize>>,
    /// For each body, the last dof on the path from it to the root (`None` if
    /// nothing above it moves): the start of its Jacobian walk.
    pub body_last_dof: Vec<Option<usize>>,
    /// Geom pairs that touch through penalty contacts: (primitive, box).
    pub contact_pairs: Vec<(usize, usize)>,
    /// Things the compiler noticed that do not stop the model from running
    /// (e.g. geom pairs whose masks collide but whose shapes bodygen does not collide).
    pub warnings: Vec<String>,
}

impl Model {
    /// Number of degrees of freedom (== number of joints).
    pub fn nv(&self) -> usize {
        self.joints.len()
    }

    /// Number of actuators (controls).
    pub fn nu(&self) -> usize {
        self.actuators.len()
    }

    /// Index of the joint called `name`.
    pub fn joint_id(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Index of the body called `name`.
    pub fn body_id(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Index of the geom called `name`.
    pub fn geom_id(&self, name: &str) -> Option<usize> {
        self.geoms.iter().position(|g| g.name == name)
    }

    /// Index of the site called `name`.
    pub fn site_id(&self, name: &str) -> Option<usize> {
        self.sites.iter().position(|s| s.name == name)
    }

    /// Index of the actuator called `name`.
    pub fn actuator_id(&self, name: &str) -> Option<usize> {
        self.actuators.iter().position(|a| a.name == name)
    }

    /// Initial joint positions: every joint at its `ref`.
    pub fn qpos0(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.qpos0).collect()
    }

    /// Whether `descendant` is `ancestor` or lies in its subtree.
    pub fn is_in_subtree(&self, descendant: usize, ancestor: usize) -> bool {
        let mut b = descendant;
        loop {
            if b == ancestor {
                return true;
            }
            if b == 0 {
                return false;
            }
            b = self.bodies[b].parent;
        }
    }

    /// The dofs that move `body`, from the nearest up to the root.
    pub fn dof_chain(&self, body: usize) -> impl Iterator<Item = usize> + '_ {
        std::iter::successors(self.body_last_dof[body], |&j| self.dof_parent[j])
    }

    /// Total mass of all bodies, kg.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }

    /// Recomputes the contact pairs: (sphere or capsule, box) pairs whose contact masks match:
    /// MuJoCo's rule `(contype1 & conaffinity2) || (contype2 & conaffinity1)`,
    /// different bodies, and not parent and child. Pairs of other shapes whose
    /// masks match are not collided by bodygen; they are listed in the warnings.
    pub fn refresh_contact_pairs(&mut self) {
        let model = self;
        let geoms = &model.geoms;
        let mut pairs = Vec::new();
        let mut skipped = Vec::new();
        for i in 0..geoms.len() {
            for j in i + 1..geoms.len() {
                let (a, b) = (&geoms[i], &geoms[j]);
                let masks = (a.contype & b.conaffinity) != 0 || (b.contype & a.conaffinity) != 0;
                let (ba, bb) = (a.body, b.body);
                let related = ba == bb
                    || (model.bodies[ba].parent == bb && bb != 0)
                    || (model.bodies[bb].parent == ba && ba != 0);
                let both_static = ba == 0 && bb == 0;
                if !masks || related || both_static {
                    continue;
                }
                let is_primitive = |g: &Geom| {
                    matches!(
                        g.shape,
                        GeomShape::Sphere { .. } | GeomShape::Capsule { .. }
                    )
                };
                let is_box = |g: &Geom| matches!(g.shape, GeomShape::Box { .. });
                if is_primitive(a) && is_box(b) {
                    pairs.push((i, j));
                } else if is_primitive(b) && is_box(a) {
                    pairs.push((j, i));
                } else {
                    skipped.push(format!(
                        "{}–{} ({}–{})",
                        a.name,
                        b.name,
                        a.shape.type_name(),
                        b.shape.type_name()
                    ));
                }
            }
        }
        if !skipped.is_empty() {
            model.warnings.retain(|w| !w.contains("geom pair(s)"));
            model.warnings.push(format!(
            "{} geom pair(s) have matching contact masks but bodygen only collides spheres and capsules with boxes; \
             they will pass through each other: {}",
            skipped.len(),
            skipped.iter().take(8).cloned().collect::<Vec<_>>().join(", ")
        ));
        }
        model.contact_pairs = pairs;
    }
}

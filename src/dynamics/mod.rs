//! The CPU reference dynamics, in f64: the trustworthy baseline that the WGSL
//! kernels are checked against, itself checked against MuJoCo.
//!
//! Data flow: [`Model`] → [`step`] (kinematics → mass matrix → bias forces →
//! passive, actuator, limit and contact forces → implicit-damping Euler) → the
//! next [`Data`].
//!
//! # Method
//! - Kinematics follow MuJoCo's `mj_kinematics` exactly: a body's frame is its
//!   parent's composed with `pos`/`quat`, then each of its joints in order
//!   (a slide translates along its axis, a hinge rotates about its anchor), by
//!   `q − ref`.
//! - The joint-space mass matrix comes from the composite-rigid-body algorithm
//!   (CRBA) and the bias forces (Coriolis, centrifugal, gravity) from the
//!   recursive Newton–Euler algorithm (RNEA), both in world-frame spatial
//!   vectors ([`spatial`]). Armature is added to the mass matrix diagonal.
//! - MuJoCo's Euler step: `qacc = (M + h·D)⁻¹ f` with `D` the joint damping
//!   (implicit in damping, when `eulerdamp` is on and some joint is damped),
//!   `f = spring + damper + actuator + limit + contact − bias` (contacts add
//!   their own implicit terms, see [`contact`]); then
//!   `qvel += h·qacc`, `qpos += h·qvel`.
//! - Motors: ctrl clamped to ctrlrange, force clamped to forcerange, times gear.
//!
//! # Where bodygen differs from MuJoCo: limits and contacts
//! MuJoCo solves limits and contacts as soft constraints with a convex
//! optimiser. bodygen uses explicit penalties, cheap and identical on the GPU:
//! - **Limits** ([`limits`]): past a bound by `r`, the joint gets
//!   `τ = −M_jj·(k·r + b·q̇)` (never pulling outwards), with `k` and `b` in
//!   1/s² and 1/s (defaults 2500 and 100: MuJoCo's default `solref` time
//!   constant 0.02 s, critically damped) scaled by the joint's own inertia
//!   `M_jj`.
//! - **Contacts** ([`contact`]): frictionless normal springs between a sphere
//!   or capsule and a box, `F = max(0, k·depth + c·depth_rate)` (defaults
//!   k = 2·10⁵ N/m, c = 1500 N·s/m), applied at the middle of the overlap along
//!   the box's outward normal; one contact point per pair; spring and damper
//!   integrated linearly implicitly. With contacts and limits untouched, the
//!   trajectory is MuJoCo's to rounding.

pub mod contact;
pub mod energy;
mod inertia;
mod kinematics;
pub mod limits;
pub mod spatial;

use glam::{DMat3, DQuat, DVec3};
use nalgebra::{DMatrix, DVector};

use crate::error::Error;
use crate::model::Model;
pub use contact::Contact;
pub use inertia::{bias_forces, mass_matrix};
pub use kinematics::{kinematics, velocities};
use spatial::Motion;

/// The simulation state and everything computed from it in one step.
#[derive(Clone, Debug)]
pub struct Data {
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Joint positions (rad or m).
    pub qpos: Vec<f64>,
    /// Joint velocities (rad/s or m/s).
    pub qvel: Vec<f64>,
    /// Controls, one per actuator (applied during the next step).
    pub ctrl: Vec<f64>,
    /// Joint accelerations of the last step.
    pub qacc: Vec<f64>,
    /// Body frame origins in world coordinates, m.
    pub xpos: Vec<DVec3>,
    /// Body orientations in world coordinates.
    pub xquat: Vec<DQuat>,
    /// Body rotation matrices.
    pub xmat: Vec<DMat3>,
    /// Body centres of mass in world coordinates, m.
    pub xipos: Vec<DVec3>,
    /// Joint anchors in world coordinates, m.
    pub xanchor: Vec<DVec3>,
    /// Joint axes in world coordinates (unit).
    pub xaxis: Vec<DVec3>,
    /// Each dof's motion subspace (world frame, about the origin).
    pub cdof: Vec<Motion>,
    /// Each body's spatial velocity.
    pub cvel: Vec<Motion>,
    /// Each dof's `d(cdof)/dt`.
    pub cdof_dot: Vec<Motion>,
    /// Site positions in world coordinates, m.
    pub site_xpos: Vec<DVec3>,
    /// Geom centres in world coordinates, m.
    pub geom_xpos: Vec<DVec3>,
    /// Geom orientations in world coordinates.
    pub geom_xmat: Vec<DMat3>,
    /// Spring and damper forces of the last step.
    pub qfrc_passive: Vec<f64>,
    /// Motor forces of the last step.
    pub qfrc_actuator: Vec<f64>,
    /// Joint-limit penalty forces of the last step.
    pub qfrc_limit: Vec<f64>,
    /// Contact forces of the last step, in joint space.
    pub qfrc_contact: Vec<f64>,
    /// Coriolis, centrifugal and gravity forces of the last step.
    pub qfrc_bias: Vec<f64>,
    /// Active contacts of the last step.
    pub contacts: Vec<Contact>,
}

impl Data {
    /// The initial state: every joint at its `ref`, at rest, controls zero;
    /// positions of bodies and sites computed.
    pub fn new(model: &Model) -> Self {
        let nb = model.bodies.len();
        let nv = model.nv();
        let mut d = Data {
            time: 0.0,
            steps: 0,
            qpos: model.qpos0(),
            qvel: vec![0.0; nv],
            ctrl: vec![0.0; model.nu()],
            qacc: vec![0.0; nv],
            xpos: vec![DVec3::ZERO; nb],
            xquat: vec![DQuat::IDENTITY; nb],
            xmat: vec![DMat3::IDENTITY; nb],
            xipos: vec![DVec3::ZERO; nb],
            xanchor: vec![DVec3::ZERO; nv],
            xaxis: vec![DVec3::ZERO; nv],
            cdof: vec![Motion::ZERO; nv],
            cvel: vec![Motion::ZERO; nb],
            cdof_dot: vec![Motion::ZERO; nv],
            site_xpos: vec![DVec3::ZERO; model.sites.len()],
            geom_xpos: vec![DVec3::ZERO; model.geoms.len()],
            geom_xmat: vec![DMat3::IDENTITY; model.geoms.len()],
            qfrc_passive: vec![0.0; nv],
            qfrc_actuator: vec![0.0; nv],
            qfrc_limit: vec![0.0; nv],
            qfrc_contact: vec![0.0; nv],
            qfrc_bias: vec![0.0; nv],
            contacts: Vec::new(),
        };
        kinematics(model, &mut d);
        d
    }

    /// Total normal contact force of the last step, N.
    pub fn contact_force(&self) -> f64 {
        self.contacts.iter().map(|c| c.force).sum()
    }
}

/// Computes everything the step needs from (qpos, qvel, ctrl) and returns the
/// mass matrix (armature included) and the total generalized force.
pub fn forward(model: &Model, d: &mut Data) -> (DMatrix<f64>, DVector<f64>) {
    let o = &model.options;
    kinematics(model, d);
    velocities(model, d);
    let m = mass_matrix(model, d);
    bias_forces(model, d);
    for (j, joint) in model.joints.iter().enumerate() {
        d.qfrc_passive[j] =
            -joint.stiffness * (d.qpos[j] - joint.springref) - joint.damping * d.qvel[j];
        d.qfrc_actuator[j] = 0.0;
        d.qfrc_limit[j] = 0.0;
        d.qfrc_contact[j] = 0.0;
    }
    for (a, act) in model.actuators.iter().enumerate() {
        d.qfrc_actuator[act.joint] += act.joint_force(d.ctrl[a], true);
    }
    if o.limit {
        limits::limit_forces(model, d, &m);
    }
    d.contacts.clear();
    if o.contact {
        contact::contact_forces(model, d);
    }
    let nv = model.nv();
    let f = DVector::from_fn(nv, |j, _| {
        d.qfrc_passive[j] + d.qfrc_actuator[j] + d.qfrc_limit[j] + d.qfrc_contact[j]
            - d.qfrc_bias[j]
    });
    (m, f)
}

/// Advances the state by one timestep with MuJoCo's Euler integrator, using
/// `d.ctrl` as the controls during the step.
pub fn step(model: &Model, d: &mut Data) -> Result<(), Error> {
    if let Some(a) = d.ctrl.iter().position(|u| !u.is_finite()) {
        return Err(Error::Diverged {
            step: d.steps,
            time: d.time,
            what: format!(
                "control of actuator \"{}\" is {}",
                model.actuators[a].name, d.ctrl[a]
            ),
        });
    }
    let h = model.options.timestep;
    let (mut m, mut f) = forward(model, d);
    let implicit = model.options.euler_damp && model.joints.iter().any(|j| j.damping > 0.0);
    if implicit {
        for (j, joint) in model.joints.iter().enumerate() {
            m[(j, j)] += h * joint.damping;
        }
    }
    // Contact springs and dampers, linearly implicit (see [`contact`]).
    let (k, c) = (
        model.options.contact_stiffness,
        model.options.contact_damping,
    );
    for contact in &d.contacts {
        let jac = nalgebra::DVector::from_column_slice(&contact.jacobian);
        let separating_speed: f64 = jac.iter().zip(&d.qvel).map(|(a, v)| a * v).sum();
        m.ger(k * h * h + c * h, &jac, &jac, 1.0);
        f.axpy(-k * h * separating_speed, &jac, 1.0);
    }
    let qacc = match m.cholesky() {
        Some(c) => c.solve(&f),
        None => {
            return Err(Error::Diverged {
                step: d.steps,
                time: d.time,
                what: "the mass matrix is not positive definite".into(),
            });
        }
    };
    // Report each contact's force at the end of the step, as the implicit step applied it.
    for contact in &mut d.contacts {
        let jv: f64 = contact
            .jacobian
            .iter()
            .zip(&d.qvel)
            .map(|(a, v)| a * v)
            .sum();
        let ja: f64 = contact
            .jacobian
            .iter()
            .zip(qacc.iter())
            .map(|(a, v)| a * v)
            .sum();
        contact.force = (contact.force - k * h * jv - (k * h * h + c * h) * ja).max(0.0);
    }
    for j in 0..model.nv() {
        d.qacc[j] = qacc[j];
        d.qvel[j] += h * qacc[j];
        d.qpos[j] += h * d.qvel[j];
    }
    d.time += h;
    d.steps += 1;
    if let Some(j) = (0..model.nv()).find(|&j| !d.qpos[j].is_finite() || !d.qvel[j].is_finite()) {
        return Err(Error::Diverged {
            step: d.steps - 1,
            time: d.time,
            what: format!(
                "joint \"{}\" has qpos {} and qvel {}",
                model.joints[j].name, d.qpos[j], d.qvel[j]
            ),
        });
    }
    kinematics(model, d);
    Ok(())
}

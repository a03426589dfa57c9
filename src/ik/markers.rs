//! Where the actor model puts each of Panoptic's 19 keypoints: the link
//! between a body model's state and what a camera rig observes. Used to make
//! synthetic recordings and, inverted, by inverse kinematics.
//!
//! Shoulders and elbows are the upper-arm and forearm body origins, wrists
//! the `wrist_*` sites, the body centre the `torso` origin, the neck the
//! midpoint of the shoulders, the face points (nose, eyes, ears) the `head`
//! site offset along the torso's axes by the head's radius, the hips beside
//! the torso origin, knees and ankles on the `legs` capsule of the platform.

use glam::DVec3;

use crate::dynamics::Data;
use crate::error::Error;
use crate::model::{GeomShape, Model};
use crate::recording::joint;

/// Indices into the model that the markers need.
#[derive(Clone, Debug)]
pub struct Markers {
    torso: usize,
    upper_arm: [usize; 2],
    forearm: [usize; 2],
    wrist: [usize; 2],
    head: usize,
    head_radius: f64,
    hip_half_width: f64,
    /// The legs capsule: (geom, half length).
    legs: Option<(usize, f64)>,
}

/// The keypoints inverse kinematics fits (the rest are drawn but not fitted):
/// neck, nose, body centre, both shoulders, elbows and wrists, eyes and ears.
pub const FITTED: [usize; 13] = [
    joint::NECK,
    joint::NOSE,
    joint::BODY_CENTER,
    joint::L_SHOULDER,
    joint::L_ELBOW,
    joint::L_WRIST,
    joint::R_SHOULDER,
    joint::R_ELBOW,
    joint::R_WRIST,
    joint::L_EYE,
    joint::L_EAR,
    joint::R_EYE,
    joint::R_EAR,
];

impl Markers {
    /// Finds the bodies, sites and geoms of an actor model.
    pub fn new(model: &Model) -> Result<Markers, Error> {
        let body = |n: &str| {
            model.body_id(n).ok_or_else(|| {
                Error::Model(format!(
                    "the actor model has no body \"{n}\" for the keypoints"
                ))
            })
        };
        let site = |n: &str| {
            model.site_id(n).ok_or_else(|| {
                Error::Model(format!(
                    "the actor model has no site \"{n}\" for the keypoints"
                ))
            })
        };
        let torso = body("torso")?;
        let head_radius = model
            .geoms
            .iter()
            .find(|g| g.name == "head")
            .and_then(|g| {
                if let GeomShape::Sphere { radius } = g.shape {
                    Some(radius)
                } else {
                    None
                }
            })
            .unwrap_or(0.1);
        let hip_half_width = model
            .geoms
            .iter()
            .find(|g| g.name == "pelvis")
            .and_then(|g| {
                if let GeomShape::Capsule { half_length, .. } = g.shape {
                    Some(half_length)
                } else {
                    None
                }
            })
            .unwrap_or(0.09);
        let legs = model
            .geoms
            .iter()
            .position(|g| g.name == "legs")
            .and_then(|i| match model.geoms[i].shape {
                GeomShape::Capsule { half_length, .. } => Some((i, half_length)),
                _ => None,
            });
        Ok(Markers {
            torso,
            upper_arm: [body("upper_arm_l")?, body("upper_arm_r")?],
            forearm: [body("forearm_l")?, body("forearm_r")?],
            wrist: [site("wrist_l")?, site("wrist_r")?],
            head: site("head")?,
            head_radius,
            hip_half_width,
            legs,
        })
    }

    /// The 19 keypoints of the state in `d` (kinematics computed), world frame, m.
    pub fn keypoints(&self, d: &Data) -> [Option<DVec3>; 19] {
        let mut k = [None; 19];
        let r = d.xmat[self.torso];
        let (right, forward, up) = (r.x_axis, r.y_axis, r.z_axis);
        let head = d.site_xpos[self.head];
        let hr = self.head_radius;
        let (l_sh, r_sh) = (d.xpos[self.upper_arm[0]], d.xpos[self.upper_arm[1]]);
        k[joint::NECK] = Some((l_sh + r_sh) / 2.0);
        k[joint::NOSE] = Some(head + forward * hr);
        k[joint::BODY_CENTER] = Some(d.xpos[self.torso]);
        k[joint::L_SHOULDER] = Some(l_sh);
        k[joint::R_SHOULDER] = Some(r_sh);
        k[joint::L_ELBOW] = Some(d.xpos[self.forearm[0]]);
        k[joint::R_ELBOW] = Some(d.xpos[self.forearm[1]]);
        k[joint::L_WRIST] = Some(d.site_xpos[self.wrist[0]]);
        k[joint::R_WRIST] = Some(d.site_xpos[self.wrist[1]]);
        k[joint::L_EYE] = Some(head + forward * 0.8 * hr + up * 0.3 * hr - right * 0.35 * hr);
        k[joint::R_EYE] = Some(head + forward * 0.8 * hr + up * 0.3 * hr + right * 0.35 * hr);
        k[joint::L_EAR] = Some(head - right * hr);
        k[joint::R_EAR] = Some(head + right * hr);
        let pelvis = d.xpos[self.torso];
        k[joint::L_HIP] = Some(pelvis - right * self.hip_half_width);
        k[joint::R_HIP] = Some(pelvis + right * self.hip_half_width);
        if let Some((g, half)) = self.legs {
            let axis = d.geom_xmat[g].z_axis;
            let (c, side) = (d.geom_xpos[g], d.geom_xmat[g].x_axis * self.hip_half_width);
            // Knees halfway down the legs, ankles at their foot.
            k[7] = Some(c - side);
            k[13] = Some(c + side);
            k[8] = Some(c - axis * half - side);
            k[14] = Some(c - axis * half + side);
        }
        k
    }

    /// The bodies the wrist sites are on (left, right): the hands' geoms.
    pub fn wrist_bodies(&self, model: &Model) -> [usize; 2] {
        self.wrist.map(|s| model.sites[s].body)
    }

    /// The wrists (left, right), world frame, m.
    pub fn wrists(&self, d: &Data) -> [DVec3; 2] {
        [d.site_xpos[self.wrist[0]], d.site_xpos[self.wrist[1]]]
    }
}

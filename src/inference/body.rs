//! Body points BodyGen compares beside the active wrist: where the rest of
//! the body is, read off a pose by the markers that IK fits
//! ([`crate::ik::Markers`]), for the observed frames (IK's poses) and the
//! planned controls (the planner's states) alike.
//!
//! The paper compares the wrist alone "to reduce the number of free
//! parameters" and names the refinement: other state, such as the body's
//! centre. It matters where the wrist cannot tell two goals apart: under
//! matched timing the plans to a near target and to the one behind it head
//! the same way, and differ in how far the torso leans or the platform
//! steps; a seated reach starts by rising and turning, which moves the
//! shoulders before the wrist heads anywhere.

use glam::DVec3;

use crate::dynamics::{Data, kinematics};
use crate::error::Error;
use crate::ik::Markers;
use crate::model::Model;
use crate::recording::joint;

/// A body point, by its Panoptic keypoint; the arm's on the active side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BodyPoint {
    /// The active arm's elbow (its forearm's origin).
    Elbow,
    /// The active arm's shoulder (its upper arm's origin): the lean, the
    /// walk and the turn.
    Shoulder,
    /// Midway between the shoulders.
    Neck,
    /// The face's front (the head, offset forward by its radius).
    Nose,
    /// The torso's origin (Panoptic's body centre): the lean's pivot, the
    /// walk.
    BodyCentre,
}

impl BodyPoint {
    /// Its name in settings (`elbow`, …, `body-centre`).
    pub fn name(self) -> &'static str {
        match self {
            BodyPoint::Elbow => "elbow",
            BodyPoint::Shoulder => "shoulder",
            BodyPoint::Neck => "neck",
            BodyPoint::Nose => "nose",
            BodyPoint::BodyCentre => "body-centre",
        }
    }

    /// Its Panoptic keypoint, the active wrist being IK's `wrist` (0 left,
    /// 1 right).
    fn keypoint(self, wrist: usize) -> usize {
        let left = wrist == 0;
        match self {
            BodyPoint::Elbow if left => joint::L_ELBOW,
            BodyPoint::Elbow => joint::R_ELBOW,
            BodyPoint::Shoulder if left => joint::L_SHOULDER,
            BodyPoint::Shoulder => joint::R_SHOULDER,
            BodyPoint::Neck => joint::NECK,
            BodyPoint::Nose => joint::NOSE,
            BodyPoint::BodyCentre => joint::BODY_CENTER,
        }
    }
}

/// Reads body points off poses of one model.
pub struct BodyPoints<'m> {
    model: &'m Model,
    markers: Markers,
    points: Vec<BodyPoint>,
}

impl<'m> BodyPoints<'m> {
    /// `points` of poses of `model` (an actor in its scene, as IK and the
    /// planner use it).
    pub fn new(model: &'m Model, points: &[BodyPoint]) -> Result<BodyPoints<'m>, Error> {
        Ok(BodyPoints {
            model,
            markers: Markers::new(model)?,
            points: points.to_vec(),
        })
    }

    /// The points it reads, in order.
    pub fn points(&self) -> &[BodyPoint] {
        &self.points
    }

    /// The points of the pose `qpos` (joint positions, m or rad), the arm's
    /// on the side of IK's `wrist` (0 left, 1 right): xyz after xyz, m.
    pub fn of_pose(&self, qpos: &[f64], wrist: usize) -> Vec<f64> {
        if self.points.is_empty() {
            return Vec::new();
        }
        let mut data = Data::new(self.model);
        data.qpos.copy_from_slice(qpos);
        kinematics(self.model, &mut data);
        let keypoints = self.markers.keypoints(&data);
        self.points
            .iter()
            .flat_map(|p| {
                keypoints[p.keypoint(wrist)]
                    .unwrap_or(DVec3::NAN)
                    .to_array()
            })
            .collect()
    }

    /// [`BodyPoints::of_pose`] of a pose in single precision (a planner's state).
    pub fn of_state(&self, qpos: &[f32], wrist: usize) -> Vec<f64> {
        let q: Vec<f64> = qpos.iter().map(|&x| x.into()).collect();
        self.of_pose(&q, wrist)
    }
}

/// Poses' points (each xyz after xyz, `points` of them) laid out per point:
/// for each, its positions over the poses, m.
pub fn by_point(poses: &[Vec<f64>], points: usize) -> Vec<Vec<DVec3>> {
    (0..points)
        .map(|k| {
            poses
                .iter()
                .map(|p| DVec3::from_slice(&p[3 * k..3 * k + 3]))
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_name_each_point_as_it_names_itself() {
        #[derive(serde::Deserialize)]
        struct One {
            p: BodyPoint,
        }
        for p in [
            BodyPoint::Elbow,
            BodyPoint::Shoulder,
            BodyPoint::Neck,
            BodyPoint::Nose,
            BodyPoint::BodyCentre,
        ] {
            let toml = format!("p = \"{}\"", p.name());
            assert_eq!(toml::from_str::<One>(&toml).map(|o| o.p).ok(), Some(p));
        }
        let e = toml::from_str::<One>("p = \"knee\"").map(|o| o.p);
        assert!(e.is_err_and(|e| e.to_string().contains("body-centre")));
    }

    #[test]
    fn the_arm_points_follow_the_active_side() {
        assert_eq!(BodyPoint::Elbow.keypoint(0), joint::L_ELBOW);
        assert_eq!(BodyPoint::Shoulder.keypoint(1), joint::R_SHOULDER);
        assert_eq!(BodyPoint::Nose.keypoint(0), BodyPoint::Nose.keypoint(1));
    }
}

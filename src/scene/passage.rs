//! Where a wrist path passes through the scene's fixed boxes (the table, the
//! Obstacle panel, the chair): a planned or recorded reach should go over or
//! around them, never through.
//!
//! A path is the wrist's positions at successive instants (m, world frame);
//! between two of them the wrist is taken to move in a straight line, so a
//! box thinner than one step's travel is still caught.

use glam::DVec3;

use crate::model::{GeomShape, Model};

/// A path's first passage through one world box.
#[derive(Clone, Debug, PartialEq)]
pub struct Passage {
    /// The box geom's name.
    pub geom: String,
    /// Index into the path of the point ending the first segment that enters
    /// the box (0 when the path starts inside it).
    pub at: usize,
}

/// The world boxes (geoms of the world body) that `path` enters, each with
/// where it first does, in the model's geom order. A path that touches a
/// box's face from outside enters it.
pub fn passages_through_boxes(model: &Model, path: &[DVec3]) -> Vec<Passage> {
    model
        .geoms
        .iter()
        .filter(|g| g.body == 0)
        .filter_map(|g| {
            let GeomShape::Box { half_size } = g.shape else {
                return None;
            };
            // Into the box's frame, where it spans −half_size…half_size.
            let local = |p: DVec3| g.quat.inverse() * (p - g.pos);
            let first = path.first().map(|&p| local(p))?;
            if inside(first, half_size) {
                return Some(Passage {
                    geom: g.name.clone(),
                    at: 0,
                });
            }
            path.windows(2)
                .position(|w| segment_meets_box(local(w[0]), local(w[1]), half_size))
                .map(|i| Passage {
                    geom: g.name.clone(),
                    at: i + 1,
                })
        })
        .collect()
}

fn inside(p: DVec3, half: DVec3) -> bool {
    p.abs().cmple(half).all()
}

/// Whether the segment a → b meets the axis-aligned box −half…half (the slab
/// method: the segment's parameter interval inside each pair of faces, the
/// three intersected).
pub fn segment_meets_box(a: DVec3, b: DVec3, half: DVec3) -> bool {
    let (mut enter, mut leave) = (0.0_f64, 1.0_f64);
    for axis in 0..3 {
        let (from, step, h) = (a[axis], b[axis] - a[axis], half[axis]);
        if step == 0.0 {
            if from.abs() > h {
                return false;
            }
            continue;
        }
        let (t0, t1) = ((-h - from) / step, (h - from) / step);
        enter = enter.max(t0.min(t1));
        leave = leave.min(t0.max(t1));
        if enter > leave {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    fn obstacle() -> Model {
        Scene::load("obstacle", "male")
            .expect("obstacle scene")
            .model
    }

    #[test]
    fn a_reach_over_the_panel_passes_through_nothing() {
        // The panel: centre (0, 0.1, 0.85), half sizes 0.7 × 0.005 × 0.1, so
        // its top is at z = 0.95. Up from in front of it, over, down behind.
        let path = [
            DVec3::new(0.2, -0.1, 0.9),
            DVec3::new(0.2, 0.0, 1.0),
            DVec3::new(0.2, 0.2, 1.0),
            DVec3::new(0.2, 0.3, 0.85),
        ];
        assert_eq!(passages_through_boxes(&obstacle(), &path), vec![]);
    }

    #[test]
    fn a_step_across_the_panel_below_its_top_passes_through_it() {
        // One step spans the 1 cm panel (neither end is inside it); a second
        // passage back through is not reported again.
        let path = [
            DVec3::new(0.2, -0.1, 0.9),
            DVec3::new(0.2, 0.05, 0.9),
            DVec3::new(0.2, 0.15, 0.9),
            DVec3::new(0.2, 0.05, 0.9),
        ];
        assert_eq!(
            passages_through_boxes(&obstacle(), &path),
            vec![Passage {
                geom: "panel".into(),
                at: 2
            }]
        );
    }

    #[test]
    fn past_the_panel_beyond_its_end_or_above_its_top_is_not_through_it() {
        let around = [DVec3::new(0.75, 0.0, 0.9), DVec3::new(0.75, 0.2, 0.9)];
        let grazing_over = [DVec3::new(0.0, 0.0, 0.951), DVec3::new(0.0, 0.2, 0.951)];
        assert_eq!(passages_through_boxes(&obstacle(), &around), vec![]);
        assert_eq!(passages_through_boxes(&obstacle(), &grazing_over), vec![]);
    }

    #[test]
    fn a_path_starting_under_the_table_top_is_inside_the_table() {
        let model = obstacle();
        let table = model
            .geoms
            .iter()
            .find(|g| g.body == 0 && g.name == "table_top")
            .expect("a world box named table_top");
        let GeomShape::Box { half_size } = table.shape else {
            panic!("the table is a box");
        };
        let path = [
            table.pos + DVec3::Z * (half_size.z * 0.5),
            DVec3::new(0.0, -1.0, 1.2),
        ];
        let passages = passages_through_boxes(&model, &path);
        assert!(
            passages.contains(&Passage {
                geom: "table_top".into(),
                at: 0
            }),
            "{passages:?}"
        );
    }

    #[test]
    fn a_tilted_box_is_tested_in_its_own_frame() {
        // A box turned 45° about z: a point inside its axis-aligned bounds
        // but outside the box itself is not inside it.
        let half = DVec3::new(0.5, 0.05, 0.5);
        let quat = glam::DQuat::from_rotation_z(std::f64::consts::FRAC_PI_4);
        let local = |p: DVec3| quat.inverse() * p;
        assert!(!inside(local(DVec3::new(0.3, -0.3, 0.0)), half));
        assert!(inside(local(DVec3::new(0.3, 0.3, 0.0)), half));
        assert!(segment_meets_box(
            local(DVec3::new(0.3, 0.2, 0.0)),
            local(DVec3::new(0.2, 0.3, 0.0)),
            half
        ));
    }
}

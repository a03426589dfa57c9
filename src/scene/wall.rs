//! The model's wall on the table (the Obstacle panel): a thin world box
//! standing on the table top. The planner's reach distance leads a wrist over
//! its top edge toward a goal behind it, so the rollout kernel's host
//! ([`crate::gpu::rollout::RolloutSetup`]) finds it here and packs it into the
//! kernel's parameters.

use glam::{DVec2, DVec3};

use crate::error::Error;
use crate::model::{GeomShape, Model};

/// The hand's clearance over a wall's top edge in the wrist's distance to a
/// goal behind it, m: the wrist leads the hand's sphere (4.45 cm radius, its
/// centre 6.7 cm beyond the wrist) over the edge with the forearm level.
pub const WALL_CLEARANCE: f64 = 0.08;

/// Widest a world box may be across (half its smallest horizontal size, m) to
/// count as a wall: the Obstacle panel is 1 cm thick.
const WALL_HALF_THICKNESS: f64 = 0.02;

/// A wall standing on the table, in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    /// The middle of its top edge raised by [`WALL_CLEARANCE`], m.
    pub top: DVec3,
    /// The horizontal (x, y) part of its faces' normal: its box axis across.
    pub normal: DVec2,
    /// The horizontal (x, y) part of its box axis along the top edge.
    pub along: DVec2,
    /// Half its length along the top edge, m.
    pub half_length: f64,
}

impl Wall {
    /// The model's wall: a world box whose bottom rests on the table top
    /// (within 1 cm of `table_height`, m) and that is at most 4 cm thick across
    /// a horizontal axis. More than one is refused: the kernel's parameters
    /// hold one.
    pub fn find(model: &Model, table_height: f64) -> Result<Option<Wall>, Error> {
        let mut walls = model.geoms.iter().filter_map(|g| {
            let GeomShape::Box { half_size } = g.shape else {
                return None;
            };
            if g.body != 0 {
                return None;
            }
            let axes = glam::DMat3::from_quat(g.quat);
            let half = [half_size.x, half_size.y, half_size.z];
            let up = (0..3).max_by(|&a, &b| axes.col(a).z.abs().total_cmp(&axes.col(b).z.abs()))?;
            let bottom = g.pos.z - half[up];
            let across = (0..3)
                .filter(|&a| a != up)
                .min_by(|&a, &b| half[a].total_cmp(&half[b]))?;
            let along = (0..3).find(|&a| a != up && a != across)?;
            let level = axes.col(up).z.abs() > 0.999;
            ((bottom - table_height).abs() < 0.01 && level && half[across] <= WALL_HALF_THICKNESS)
                .then(|| {
                    let top = g.pos + DVec3::Z * (half[up] + WALL_CLEARANCE);
                    let (n, e) = (axes.col(across), axes.col(along));
                    (
                        g.name.clone(),
                        Wall {
                            top,
                            normal: DVec2::new(n.x, n.y),
                            along: DVec2::new(e.x, e.y),
                            half_length: half[along],
                        },
                    )
                })
        });
        let first = walls.next();
        if let Some((second, _)) = walls.next() {
            return Err(Error::Model(format!(
                "model {} has two walls on the table (\"{}\" and \"{second}\"); the planner's reach distance handles one",
                model.name,
                first.map(|f| f.0).unwrap_or_default()
            )));
        }
        Ok(first.map(|f| f.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_wall_on_the_table_is_refused_by_name() {
        let scene = crate::scene::Scene::load("obstacle", "male").expect("scene");
        let mut model = scene.model;
        let panel = model
            .geoms
            .iter()
            .position(|g| g.name == "panel")
            .expect("panel");
        let mut second = model.geoms[panel].clone();
        second.name = "second_panel".into();
        second.pos.y = -0.1;
        model.geoms.insert(panel + 1, second);
        model.refresh_contact_pairs();
        let err = Wall::find(&model, 0.75)
            .expect_err("two walls are refused")
            .to_string();
        assert!(
            err.contains("\"panel\"") && err.contains("\"second_panel\""),
            "{err}"
        );
        // Lifted off the table it is no wall.
        model.geoms[panel + 1].pos.z += 0.1;
        assert!(Wall::find(&model, 0.75).is_ok());
    }
}

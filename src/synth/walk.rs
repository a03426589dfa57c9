//! The walk round a box: where the body reaches its goal clear only from
//! another side of the box the goal lies on, it walks round the box's
//! corners to that side, turning to face it, as a person gets up and walks
//! round a table rather than lean through it.
//!
//! Seated at the table's right end, beside its near edge, the body slides
//! along the near edge for the left targets; for the far left corner its
//! chest meets the edge before the wrist is there, 12–13 cm into the table.
//! From the table's left end the same target is 15 cm past the edge.
//!
//! The platform's slides and its turn stand for the legs: the walk moves
//! the platform's turning point along a polyline round the box, facing as
//! it started until the last leg, over which it turns ([`at`]). Every point
//! of the walk keeps the body, in its start posture, off the boxes, but for
//! the arms and what the body rests on at the start, since each frame's
//! pose places the arms ([`walked_pairs`]).

use glam::{DVec2, DVec3};

use super::{CLEAR_ENOUGH, REACHED, Reacher, STEP_LONGEST, STEP_SCAN, STEPPED_CLOSE};
use crate::dynamics::{Data, kinematics};
use crate::ik::Markers;
use crate::model::{GeomShape, JointKind, Model};

/// The end pose of a reach and the walk there.
#[derive(Clone, Debug)]
pub(super) struct EndPose {
    /// Joint positions.
    pub q: Vec<f64>,
    /// How far the reaching wrist misses its goal, m.
    pub miss: f64,
    /// Whether the pose keeps the body's clearance.
    pub clear: bool,
    /// Where the platform's turning point walks round a box (world x, y,
    /// m, from the start pose's to the end pose's, by the box's corners);
    /// none for a straight walk.
    pub walk: Option<Vec<DVec2>>,
}

impl EndPose {
    /// The end pose of a straight walk, as [`super::pose_reaching`] solves it.
    pub fn straight((q, miss, clear): super::Solved) -> EndPose {
        EndPose {
            q,
            miss,
            clear,
            walk: None,
        }
    }
}

/// Points along a walk at which the body is checked clear, at most this far
/// apart, m.
const WALK_SPACING: f64 = 0.05;

/// The platform's joints: two level slides at right angles and its turn
/// about z. The slides' axes are taken as the world's, as the built-in
/// actors' are.
#[derive(Clone, Copy, Debug)]
pub(super) struct Platform {
    slides: [usize; 2],
    axes: [DVec3; 2],
    yaw: usize,
    /// The yaw joint's sense about world +z (±1).
    sense: f64,
}

impl Platform {
    /// The actor's `platform_x`, `platform_y` and `platform_yaw`; none
    /// where one is missing or is not a slide or a hinge about z.
    pub fn of(model: &Model) -> Option<Platform> {
        let joint = |name: &str, kind: JointKind| {
            model
                .joint_id(name)
                .filter(|&j| model.joints[j].kind == kind)
        };
        let (x, y) = (
            joint("platform_x", JointKind::Slide)?,
            joint("platform_y", JointKind::Slide)?,
        );
        let yaw = joint("platform_yaw", JointKind::Hinge)?;
        let axis = model.joints[yaw].axis;
        let axes = [model.joints[x].axis, model.joints[y].axis];
        let level = |a: DVec3| a.z.abs() < 1e-9 && (a.length() - 1.0).abs() < 1e-9;
        if axis.truncate().length() > 1e-9
            || !level(axes[0])
            || !level(axes[1])
            || axes[0].dot(axes[1]).abs() > 1e-9
        {
            return None;
        }
        Some(Platform {
            slides: [x, y],
            axes,
            yaw,
            sense: axis.z.signum(),
        })
    }

    /// The joints other than the platform's.
    fn body(&self, nv: usize) -> Vec<bool> {
        (0..nv)
            .map(|j| !self.slides.contains(&j) && j != self.yaw)
            .collect()
    }

    /// `q` with the slides moved so that the platform moves by `world` (m,
    /// horizontal) and turned by `turn` about world +z, rad.
    fn moved(&self, q: &[f64], world: DVec2, turn: f64) -> Vec<f64> {
        let mut q = q.to_vec();
        for (j, axis) in self.slides.iter().zip(self.axes) {
            q[*j] += world.dot(axis.truncate());
        }
        q[self.yaw] += turn * self.sense;
        q
    }
}

/// The platform's joints at share `share` (0…1) of a walk from `from` to
/// `to` whose turning point goes by `path` (world x, y, m, from where it is
/// in `from`): there at that share of the polyline's length, and turned as
/// far through the turn as it is along the last leg (the body walks round
/// facing as it started, and turns to face the box as it comes up to it);
/// the other joints as in `from`.
pub(super) fn at(
    platform: &Platform,
    from: &[f64],
    to: &[f64],
    path: &[DVec2],
    share: f64,
) -> Vec<f64> {
    let mut q = platform.moved(from, along(path, share) - path[0], 0.0);
    let total = length(path);
    let last = length(&path[path.len().saturating_sub(2)..]);
    let turned = if last > 0.0 {
        ((share * total - (total - last)) / last).clamp(0.0, 1.0)
    } else {
        share
    };
    let yaw = platform.yaw;
    q[yaw] = from[yaw] + (to[yaw] - from[yaw]) * turned;
    q
}

/// The length of a polyline, m.
pub(super) fn length(path: &[DVec2]) -> f64 {
    path.windows(2).map(|s| (s[1] - s[0]).length()).sum()
}

/// The point at share `share` (0…1) of a polyline's length.
fn along(path: &[DVec2], share: f64) -> DVec2 {
    let mut left = length(path) * share.clamp(0.0, 1.0);
    for s in path.windows(2) {
        let l = (s[1] - s[0]).length();
        if left <= l && l > 0.0 {
            return s[0] + (s[1] - s[0]) * (left / l);
        }
        left -= l;
    }
    *path.last().expect("a path has points")
}

/// The horizontal footprint of an upright box of the world.
#[derive(Clone, Copy, Debug)]
struct Footprint {
    centre: DVec2,
    axes: [DVec2; 2],
    half: [f64; 2],
}

impl Footprint {
    /// The world box under `point` (the table under a goal): of those whose
    /// footprint holds it, the one whose top is highest below it.
    fn under(model: &Model, d: &Data, point: DVec3) -> Option<Footprint> {
        let mut best: Option<(f64, Footprint)> = None;
        for (g, geom) in model.geoms.iter().enumerate() {
            let GeomShape::Box { half_size } = geom.shape else {
                continue;
            };
            if geom.body != 0 {
                continue;
            }
            let l = d.geom_xmat[g].transpose() * (point - d.geom_xpos[g]);
            let top = d.geom_xpos[g].z + half_size.z;
            if l.x.abs() > half_size.x || l.y.abs() > half_size.y || top > point.z {
                continue;
            }
            if best.as_ref().is_none_or(|(t, _)| top > *t) {
                let m = d.geom_xmat[g];
                let footprint = Footprint {
                    centre: d.geom_xpos[g].truncate(),
                    axes: [
                        m.x_axis.truncate().normalize(),
                        m.y_axis.truncate().normalize(),
                    ],
                    half: [half_size.x, half_size.y],
                };
                best = Some((top, footprint));
            }
        }
        best.map(|(_, f)| f)
    }

    /// Its four sides: outward normal, centre, direction along it.
    fn sides(&self) -> [(DVec2, DVec2, DVec2); 4] {
        let side = |a: usize, sign: f64| {
            let normal = self.axes[a] * sign;
            (
                normal,
                self.centre + normal * self.half[a],
                self.axes[1 - a],
            )
        };
        [side(0, 1.0), side(0, -1.0), side(1, 1.0), side(1, -1.0)]
    }

    /// Corner `(sx, sy)` (signs along its axes), moved out along both axes
    /// by `widen`, m.
    fn corner(&self, (sx, sy): (f64, f64), widen: f64) -> DVec2 {
        self.centre
            + self.axes[0] * sx * (self.half[0] + widen)
            + self.axes[1] * sy * (self.half[1] + widen)
    }
}

/// The pairs of [`Model::contact_pairs`] a walk keeps clear, with the body
/// in its start posture (by pair index): all but those of an arm with a box
/// the body rests on at the start. Each frame's pose places the arms (the
/// reaching one towards its goal, the idle one lifted over what it is
/// carried over): the seated hands hang beside the chair's seat, lower than
/// its top, and a walk off the seat carries them over it. An arm is what
/// hangs from the torso and holds a wrist; `d` holds the start pose
/// (kinematics computed).
fn walked_pairs(model: &Model, markers: &Markers, d: &Data, torso: usize) -> Vec<bool> {
    let chain = |mut b: usize| {
        let mut up = vec![b];
        while b != 0 {
            b = model.bodies[b].parent;
            up.push(b);
        }
        up
    };
    // The torso's children that hold a wrist: the arms' roots.
    let arms: Vec<usize> = markers
        .wrist_bodies(model)
        .iter()
        .filter_map(|&w| {
            let up = chain(w);
            let i = up.iter().position(|&b| b == torso)?;
            i.checked_sub(1).map(|i| up[i])
        })
        .collect();
    let in_arm = |g: usize| chain(model.geoms[g].body).iter().any(|b| arms.contains(b));
    let rested_on: Vec<usize> = model
        .contact_pairs
        .iter()
        .filter(|&&(gp, gb)| {
            crate::dynamics::contact::separation(model, d, gp, gb, RESTING)
                .is_some_and(|s| s <= RESTING)
        })
        .map(|&(_, gb)| gb)
        .collect();
    model
        .contact_pairs
        .iter()
        .map(|&(gp, gb)| !(in_arm(gp) && rested_on.contains(&gb)))
        .collect()
}

/// How close a part of the body is to a box it rests on at the start, m.
const RESTING: f64 = 0.001;

/// The corners of a box as signs along its axes, in order round it.
const CORNERS: [(f64, f64); 4] = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)];

/// The pose from which `reacher`'s wrist reaches its goal from beside a
/// side of the box under the goal, facing it, and the walk there from the
/// pose `from` round the box, keeping the reacher's clearance; of the box's
/// sides, the one with the shortest walk.
///
/// Per side, the body in its start posture is turned to face the side and
/// set so that its wrist is in line with the goal, at the nearest distance
/// from the side, in [`STEP_SCAN`] increments, where it stands clear and
/// from which the arm reaches the goal clear (within [`STEPPED_CLOSE`]).
/// The walk there goes straight or by one or two of the box's corners, each
/// moved out by the same distance in [`STEP_SCAN`] increments: the shortest
/// whose every point keeps the body clear ([`walked_pairs`]). None where no
/// box is under the goal, the platform cannot turn, or no side serves.
pub(super) fn round_the_box(reacher: &mut Reacher, from: &[f64]) -> Option<EndPose> {
    let (model, markers, clearance) = (reacher.model, reacher.markers, reacher.clearance);
    let (wrist, goal) = (reacher.start, reacher.goal);
    let platform = Platform::of(model)?;
    let mut d = Data::new(model);
    d.qpos.copy_from_slice(from);
    kinematics(model, &mut d);
    let footprint = Footprint::under(model, &d, goal)?;
    let pivot = {
        let j = &model.joints[platform.yaw];
        (d.xpos[j.body] + d.xmat[j.body] * j.pos).truncate()
    };
    let torso = model.body_id("torso")?;
    let forward = DVec3::Z
        .cross(d.xmat[torso].x_axis)
        .truncate()
        .normalize_or_zero();
    let range = model.joints[platform.yaw].range;
    let body = platform.body(model.nv());
    let pairs = walked_pairs(model, markers, &d, torso);
    let mut walking = Data::new(model);
    let mut stands_clear = |q: &[f64]| {
        walking.qpos.copy_from_slice(q);
        kinematics(model, &mut walking);
        clearance.lacking_of(model, &walking, &pairs) <= CLEAR_ENOUGH
    };
    let scans = (STEP_LONGEST / STEP_SCAN).ceil() as usize;
    let mut best: Option<(f64, EndPose)> = None;
    for (normal, centre, tangent) in footprint.sides() {
        let turn = forward.perp_dot(-normal).atan2(forward.dot(-normal));
        let yaw = from[platform.yaw] + turn * platform.sense;
        if range.is_some_and(|(lo, hi)| !(lo..=hi).contains(&yaw)) {
            continue;
        }
        // The wrist's place about the turning point once turned.
        let arm = DVec2::from_angle(turn).rotate(wrist.truncate() - pivot);
        let in_line = (goal.truncate() - arm - centre).dot(tangent);
        let mut found = None;
        for k in 1..=scans {
            let there = centre + tangent * in_line + normal * (k as f64 * STEP_SCAN);
            let q = platform.moved(from, there - pivot, turn);
            if !stands_clear(&q) {
                continue;
            }
            let (q, miss, clear) = reacher.solve(&q, &body, &[Some(clearance)]);
            if miss > REACHED {
                break;
            }
            if miss <= STEPPED_CLOSE && clear {
                found = Some((q, miss, there));
                break;
            }
        }
        let Some((q, miss, there)) = found else {
            continue;
        };
        let Some(path) = shortest_clear_path(&footprint, pivot, there, scans, |path| {
            walk_is_clear(&platform, from, &q, path, &mut stands_clear)
        }) else {
            continue;
        };
        let walked = length(&path);
        if best.as_ref().is_none_or(|(l, _)| walked < *l) {
            let walk = Some(path);
            best = Some((
                walked,
                EndPose {
                    q,
                    miss,
                    clear: true,
                    walk,
                },
            ));
        }
    }
    best.map(|(_, pose)| pose)
}

/// Whether the body in its start posture `from` stays clear at every point
/// of the walk to `to` by `path`, [`WALK_SPACING`] apart at most.
fn walk_is_clear(
    platform: &Platform,
    from: &[f64],
    to: &[f64],
    path: &[DVec2],
    stands_clear: &mut impl FnMut(&[f64]) -> bool,
) -> bool {
    let checks = ((length(path) / WALK_SPACING).ceil() as usize).max(1);
    (1..=checks).all(|k| {
        let share = k as f64 / checks as f64;
        stands_clear(&at(platform, from, to, path, share))
    })
}

/// The shortest walk from `start` to `end` (world x, y, m) that `clear`
/// accepts: straight, or by one corner of `footprint` or two neighbouring
/// ones, each moved out by `k` [`STEP_SCAN`] for `k` up to `scans`. The
/// polyline with its ends, or none.
fn shortest_clear_path(
    footprint: &Footprint,
    start: DVec2,
    end: DVec2,
    scans: usize,
    mut clear: impl FnMut(&[DVec2]) -> bool,
) -> Option<Vec<DVec2>> {
    let mut paths = vec![vec![start, end]];
    for k in 1..=scans {
        let widen = k as f64 * STEP_SCAN;
        for (i, &c) in CORNERS.iter().enumerate() {
            let corner = footprint.corner(c, widen);
            paths.push(vec![start, corner, end]);
            for next in [(i + 1) % 4, (i + 3) % 4] {
                paths.push(vec![
                    start,
                    corner,
                    footprint.corner(CORNERS[next], widen),
                    end,
                ]);
            }
        }
    }
    paths.sort_by(|a, b| length(a).total_cmp(&length(b)));
    paths.into_iter().find(|p| clear(p))
}

//! Soft penalty contacts between the actor's spheres and capsules and boxes
//! (table top, obstacle panel, chair): frictionless normal springs with damping.
//!
//! For each pair the deepest point of the capsule's core segment is found by
//! minimising the box's signed distance along the segment (a convex function
//! of the segment parameter, so golden-section search converges to it); the
//! overlap is `radius − signed distance`. The force
//! `F = max(0, k·depth + c·d(depth)/dt)` acts along the box's outward normal
//! at the middle of the overlap, pushing the two bodies apart.
//!
//! The spring and damper are integrated *linearly implicitly* (as MuJoCo
//! treats joint damping): with `J` the contact's normal Jacobian row, the step
//! solves `(M + h·D + (k·h² + c·h)·JᵀJ)·qacc = f + Jᵀ·(F − k·h·J·q̇)`, the
//! first-order prediction of the force at the end of the step. That keeps stiff
//! contacts stable at MuJoCo's 2 ms timestep, so a hand driven by the whole
//! body's strength sinks millimetres, not centimetres, and cannot tunnel
//! through a 1 cm panel.

use glam::{DMat3, DVec3};

use super::Data;
use super::spatial::Force;
use crate::model::{GeomShape, Model};

/// Iterations of the golden-section search along a capsule's segment: the
/// bracket shrinks to 0.618⁴⁰ ≈ 4·10⁻⁹ of the segment length.
const SEGMENT_SEARCH_ITERATIONS: usize = 40;

/// One active contact.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// The sphere or capsule.
    pub geom: usize,
    /// The box.
    pub box_geom: usize,
    /// Where the force acts, world coordinates, m.
    pub point: DVec3,
    /// Unit normal out of the box, towards the primitive.
    pub normal: DVec3,
    /// Overlap, m (positive).
    pub depth: f64,
    /// Normal force magnitude, N (non-negative).
    pub force: f64,
    /// The normal Jacobian row: `J·q̇` is the primitive's separating speed
    /// from the box along `normal`, m/s.
    pub jacobian: Vec<f64>,
}

/// Signed distance from `p` to a box (negative inside) and the outward unit
/// normal at the nearest surface point.
pub fn box_signed_distance(p: DVec3, center: DVec3, rot: DMat3, half: DVec3) -> (f64, DVec3) {
    let local = rot.transpose() * (p - center);
    let q = local.abs() - half;
    let outside = q.max(DVec3::ZERO);
    let out_len = outside.length();
    if out_len > 0.0 {
        let n_local = outside * local.signum() / out_len;
        (out_len, rot * n_local)
    } else {
        // Inside: the nearest face is the one with the largest (least negative) q.
        let (axis, dist) = if q.x >= q.y && q.x >= q.z {
            (0, q.x)
        } else if q.y >= q.z {
            (1, q.y)
        } else {
            (2, q.z)
        };
        let mut n_local = DVec3::ZERO;
        n_local[axis] = if local[axis] >= 0.0 { 1.0 } else { -1.0 };
        (dist, rot * n_local)
    }
}

/// The point of segment `a`–`b` with the smallest signed distance to the box.
pub fn deepest_point_on_segment(
    a: DVec3,
    b: DVec3,
    center: DVec3,
    rot: DMat3,
    half: DVec3,
) -> DVec3 {
    if (b - a).length_squared() == 0.0 {
        return a;
    }
    let f = |t: f64| box_signed_distance(a + (b - a) * t, center, rot, half).0;
    let inv_phi = (5f64.sqrt() - 1.0) / 2.0;
    let (mut lo, mut hi) = (0.0, 1.0);
    let mut x1 = hi - inv_phi * (hi - lo);
    let mut x2 = lo + inv_phi * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..SEGMENT_SEARCH_ITERATIONS {
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - inv_phi * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + inv_phi * (hi - lo);
            f2 = f(x2);
        }
    }
    // The ends are candidates too: the minimum may sit exactly on one.
    let t = [0.0, 1.0, (lo + hi) / 2.0]
        .into_iter()
        .min_by(|&s, &t| f(s).total_cmp(&f(t)))
        .unwrap_or(0.5);
    a + (b - a) * t
}

/// Where a sphere's or capsule's core comes nearest a box.
struct Approach {
    /// The core's point deepest in (or nearest to) the box, world, m.
    core: DVec3,
    /// The box's signed distance at `core`, m (negative inside).
    distance: f64,
    /// The box's outward unit normal there.
    normal: DVec3,
    /// The primitive's radius, m.
    radius: f64,
}

/// The nearest approach of primitive `gp` to box `gb` (needs kinematics);
/// `None` for other shapes, or where the primitive's centre is so far that
/// its surface stays more than `beyond` m from the box.
fn approach(model: &Model, d: &Data, gp: usize, gb: usize, beyond: f64) -> Option<Approach> {
    let GeomShape::Box { half_size } = model.geoms[gb].shape else {
        return None;
    };
    let (radius, half_length) = match model.geoms[gp].shape {
        GeomShape::Sphere { radius } => (radius, 0.0),
        GeomShape::Capsule {
            radius,
            half_length,
        } => (radius, half_length),
        _ => return None,
    };
    let axis = d.geom_xmat[gp].z_axis * half_length;
    let (a, b) = (d.geom_xpos[gp] - axis, d.geom_xpos[gp] + axis);
    let (center, rot) = (d.geom_xpos[gb], d.geom_xmat[gb]);
    // The box's signed distance changes no faster than the point moves:
    // a segment whose centre is farther than radius + half length cannot touch.
    if box_signed_distance(d.geom_xpos[gp], center, rot, half_size).0
        > radius + half_length + beyond
    {
        return None;
    }
    let core = deepest_point_on_segment(a, b, center, rot, half_size);
    let (distance, normal) = box_signed_distance(core, center, rot, half_size);
    Some(Approach {
        core,
        distance,
        normal,
        radius,
    })
}

/// How far primitive `gp`'s surface is from box `gb` (needs kinematics), m:
/// negative by the overlap where they meet; `None` where it is more than
/// `beyond` m (or either is not a sphere, capsule or box).
pub fn separation(model: &Model, d: &Data, gp: usize, gb: usize, beyond: f64) -> Option<f64> {
    approach(model, d, gp, gb, beyond).map(|a| a.distance - a.radius)
}

/// Computes the active contacts into `d.contacts` and their joint-space
/// forces into `d.qfrc_contact` (needs kinematics and velocities).
pub fn contact_forces(model: &Model, d: &mut Data) {
    let o = &model.options;
    for &(gp, gb) in &model.contact_pairs {
        let Some(Approach {
            core: p,
            distance: dist,
            normal,
            radius,
        }) = approach(model, d, gp, gb, 0.0)
        else {
            continue;
        };
        let boxg = &model.geoms[gb];
        let prim = &model.geoms[gp];
        let depth = radius - dist;
        if depth <= 0.0 {
            continue;
        }
        let point = p - normal * (radius + dist) / 2.0;
        let v_prim = d.cvel[prim.body].point_velocity(point);
        let v_box = d.cvel[boxg.body].point_velocity(point);
        let depth_rate = -normal.dot(v_prim - v_box);
        let force = (o.contact_stiffness * depth + o.contact_damping * depth_rate).max(0.0);
        if force == 0.0 {
            continue;
        }
        let unit = Force::at_point(normal, point);
        let mut jacobian = vec![0.0; model.nv()];
        for j in model.dof_chain(prim.body) {
            jacobian[j] += d.cdof[j].dot(unit);
        }
        for j in model.dof_chain(boxg.body) {
            jacobian[j] -= d.cdof[j].dot(unit);
        }
        for (f, jj) in d.qfrc_contact.iter_mut().zip(&jacobian) {
            *f += jj * force;
        }
        d.contacts.push(Contact {
            geom: gp,
            box_geom: gb,
            point,
            normal,
            depth,
            force,
            jacobian,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_distance_to_a_unit_box() {
        let (c, r, h) = (DVec3::ZERO, DMat3::IDENTITY, DVec3::ONE);
        let (d, n) = box_signed_distance(DVec3::new(0.0, 0.0, 3.0), c, r, h);
        assert!((d - 2.0).abs() < 1e-15 && n == DVec3::Z);
        let (d, n) = box_signed_distance(DVec3::new(2.0, 2.0, 0.0), c, r, h);
        assert!(
            (d - 2f64.sqrt()).abs() < 1e-15
                && (n - DVec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-15
        );
        let (d, n) = box_signed_distance(DVec3::new(0.2, -0.9, 0.0), c, r, h);
        assert!((d + 0.1).abs() < 1e-15 && n == -DVec3::Y);
    }

    #[test]
    fn deepest_point_of_a_tilted_segment_over_a_box() {
        // Segment from (−1, 0, 2) to (1, 0, 1.5) above a unit box: lowest end is deepest.
        let p = deepest_point_on_segment(
            DVec3::new(-1.0, 0.0, 2.0),
            DVec3::new(1.0, 0.0, 1.5),
            DVec3::ZERO,
            DMat3::IDENTITY,
            DVec3::ONE,
        );
        assert!((p - DVec3::new(1.0, 0.0, 1.5)).length() < 1e-12);
        // A segment crossing a thin panel: the crossing point is deepest.
        let p = deepest_point_on_segment(
            DVec3::new(0.0, -1.0, 0.5),
            DVec3::new(0.0, 3.0, 0.5),
            DVec3::ZERO,
            DMat3::IDENTITY,
            DVec3::new(2.0, 0.01, 2.0),
        );
        assert!(p.y.abs() < 1e-6, "{p}");
    }
}

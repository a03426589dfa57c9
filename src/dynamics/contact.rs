//! Soft penalty contacts between the actor's spheres and capsules and boxes
//! (table top, obstacle panel, chair): frictionless normal springs with damping.
//!
//! For each pair the deepest point of the capsule's core segment is the exact
//! minimiser of the box's signed distance along the segment ([`deepest_t`]);
//! the overlap is `radius − signed distance`. The force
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
    let to_box = |p: DVec3| rot.transpose() * (p - center);
    a + (b - a) * deepest_t(to_box(a), to_box(b), half)
}

/// The parameter `t ∈ [0, 1]` of the point of segment `a + t·(b − a)` deepest
/// in, or nearest to, the box centred at the origin with half-sizes `half`
/// along the axes (`a`, `b` in the box's frame), exactly: the box's signed
/// distance is convex along the segment, so
/// - where the segment misses the box, the squared distance
///   `g(t) = Σₖ max(|lₖ(t)| − hₖ, 0)²` is convex and piecewise quadratic, its
///   derivative continuous, monotone and linear between the six points where
///   the segment crosses a face's plane; the two of those (or the ends) that
///   bracket the derivative's zero bound one quadratic piece, whose minimum
///   is where its linear derivative vanishes;
/// - where it enters the box, the distance inside is the largest of six
///   linear functions `±lₖ(t) − hₖ`, least at an end of the stretch inside or
///   where two of them cross (an `lₖ = 0`, or two axes' at equal depth).
///
/// The kernel (`deepest_t` in `shaders/rollout.wgsl`) searches by golden
/// section instead, and its mirror with it: this query written out in WGSL
/// made the contacts slower on lavapipe (its branches part the SIMD lanes),
/// and the search finds the same least distance to 1e-5 m (tested on the
/// mirror).
pub fn deepest_t(a: DVec3, b: DVec3, half: DVec3) -> f64 {
    let u = b - a;
    if u.length_squared() == 0.0 {
        return 0.0;
    }
    let line = |t: f64| a + u * t;
    // The stretch of the segment inside the box (slabs).
    let (mut t_in, mut t_out) = (0.0_f64, 1.0_f64);
    for k in 0..3 {
        if u[k] == 0.0 {
            if a[k].abs() > half[k] {
                t_in = f64::INFINITY;
            }
            continue;
        }
        let (t1, t2) = ((-half[k] - a[k]) / u[k], (half[k] - a[k]) / u[k]);
        t_in = t_in.max(t1.min(t2));
        t_out = t_out.min(t1.max(t2));
    }
    if t_in <= t_out {
        let inside = |t: f64| {
            let l = line(t);
            (0..3)
                .map(|k| l[k].abs() - half[k])
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let mut best = (inside(t_in), t_in);
        let mut consider = |t: f64| {
            if (t_in..=t_out).contains(&t) {
                let f = inside(t);
                if f < best.0 {
                    best = (f, t);
                }
            }
        };
        consider(t_out);
        // Where l_k = 0 (+l_k − h_k and −l_k − h_k cross), and where
        // s_i·l_i − h_i = s_j·l_j − h_j, for the axes i < j and signs.
        for k in 0..3 {
            if u[k] != 0.0 {
                consider(-a[k] / u[k]);
            }
        }
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            for (si, sj) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let slope = si * u[i] - sj * u[j];
                if slope != 0.0 {
                    consider((half[i] - half[j] - si * a[i] + sj * a[j]) / slope);
                }
            }
        }
        return best.1;
    }
    // Half of g's derivative at t.
    let slope = |t: f64| {
        let l = line(t);
        (0..3)
            .map(|k| (l[k].abs() - half[k]).max(0.0) * l[k].signum() * u[k])
            .sum::<f64>()
    };
    let (mut lo, mut hi) = ((0.0, slope(0.0)), (1.0, slope(1.0)));
    if lo.1 >= 0.0 {
        return 0.0;
    }
    if hi.1 <= 0.0 {
        return 1.0;
    }
    for k in 0..3 {
        if u[k] == 0.0 {
            continue;
        }
        for plane in [-half[k], half[k]] {
            let t = (plane - a[k]) / u[k];
            if t > lo.0 && t < hi.0 {
                let d = slope(t);
                if d <= 0.0 {
                    lo = (t, d);
                }
                if d >= 0.0 {
                    hi = (t, d);
                }
            }
        }
    }
    if hi.1 <= lo.1 {
        return lo.0;
    }
    lo.0 - lo.1 * (hi.0 - lo.0) / (hi.1 - lo.1)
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

    /// The box's least signed distance along the segment by brute force: a
    /// grid of 20 001 points, then a golden-section search (convex) over the
    /// grid cells either side of the best, to 1e-13 of the length.
    fn brute_force_least(a: DVec3, b: DVec3, half: DVec3) -> f64 {
        let f = |t: f64| box_signed_distance(a + (b - a) * t, DVec3::ZERO, DMat3::IDENTITY, half).0;
        let n = 20_000;
        let best =
            (0..=n).min_by(|&i, &j| f(i as f64 / n as f64).total_cmp(&f(j as f64 / n as f64)));
        let i = best.expect("grid") as f64;
        let (mut lo, mut hi) = (
            ((i - 1.0) / n as f64).max(0.0),
            ((i + 1.0) / n as f64).min(1.0),
        );
        let inv_phi = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..80 {
            let (x1, x2) = (hi - inv_phi * (hi - lo), lo + inv_phi * (hi - lo));
            if f(x1) <= f(x2) {
                hi = x2;
            } else {
                lo = x1;
            }
        }
        [0.0, 1.0, i / n as f64, (lo + hi) / 2.0]
            .into_iter()
            .map(f)
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn deepest_t_is_the_least_distance_of_a_brute_force_search() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let mut inside = 0;
        for case in 0..2000 {
            let half = DVec3::new(
                rng.random_range(0.005..1.0),
                rng.random_range(0.005..1.0),
                rng.random_range(0.005..1.0),
            );
            let mut point = || {
                DVec3::new(
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                )
            };
            let a = point();
            // Some segments parallel to a face, some short, some long.
            let b = match case % 4 {
                0 => DVec3::new(point().x, a.y, point().z),
                1 => a + (point() - a) * 0.05,
                _ => point(),
            };
            let exact = box_signed_distance(
                a + (b - a) * deepest_t(a, b, half),
                DVec3::ZERO,
                DMat3::IDENTITY,
                half,
            )
            .0;
            let brute = brute_force_least(a, b, half);
            inside += usize::from(brute < 0.0);
            assert!(
                exact <= brute + 1e-9 && exact >= brute - 1e-9,
                "case {case}: a {a}, b {b}, half {half}: exact {exact}, brute force {brute}"
            );
        }
        // Both branches were tried.
        assert!(
            inside > 100 && inside < 1900,
            "{inside} segments enter their box"
        );
    }
}

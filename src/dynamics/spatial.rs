//! Spatial (6-D) motion and force vectors in world coordinates about the world
//! origin, after Featherstone's *Rigid Body Dynamics Algorithms* (2008), ch. 2.
//!
//! A motion `(w, v)` is a body's angular velocity `w` (rad/s) and the velocity
//! `v` (m/s) of the body-fixed point that is momentarily at the origin; a force
//! `(n, f)` is a moment `n` about the origin (N·m) and a force `f` (N).

use glam::{DMat3, DVec3};

/// The outer product a bᵀ (the parallel-axis term of an inertia; the MJCF
/// compiler uses it too).
pub fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// A spatial motion vector (velocity, acceleration or joint axis).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Angular part.
    pub w: DVec3,
    /// Linear part at the origin.
    pub v: DVec3,
}

/// A spatial force vector.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Moment about the origin.
    pub n: DVec3,
    /// Linear force.
    pub f: DVec3,
}

impl Motion {
    /// The zero motion.
    pub const ZERO: Motion = Motion {
        w: DVec3::ZERO,
        v: DVec3::ZERO,
    };

    /// `self + s·other`.
    pub fn add_scaled(self, other: Motion, s: f64) -> Motion {
        Motion {
            w: self.w + other.w * s,
            v: self.v + other.v * s,
        }
    }

    /// Motion cross product `self ×ₘ m` (the rate of change of `m` carried by `self`).
    pub fn cross_motion(self, m: Motion) -> Motion {
        Motion {
            w: self.w.cross(m.w),
            v: self.w.cross(m.v) + self.v.cross(m.w),
        }
    }

    /// Force cross product `self ×f f`.
    pub fn cross_force(self, f: Force) -> Force {
        Force {
            n: self.w.cross(f.n) + self.v.cross(f.f),
            f: self.w.cross(f.f),
        }
    }

    /// Power pairing `self · f`.
    pub fn dot(self, f: Force) -> f64 {
        self.w.dot(f.n) + self.v.dot(f.f)
    }

    /// Velocity of the body-fixed point at `p`.
    pub fn point_velocity(self, p: DVec3) -> DVec3 {
        self.v + self.w.cross(p)
    }
}

impl Force {
    /// The zero force.
    pub const ZERO: Force = Force {
        n: DVec3::ZERO,
        f: DVec3::ZERO,
    };

    /// A pure force `f` acting at the point `p`.
    pub fn at_point(f: DVec3, p: DVec3) -> Force {
        Force { n: p.cross(f), f }
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    fn add(self, o: Force) -> Force {
        Force {
            n: self.n + o.n,
            f: self.f + o.f,
        }
    }
}

impl std::ops::AddAssign for Force {
    fn add_assign(&mut self, o: Force) {
        self.n += o.n;
        self.f += o.f;
    }
}

/// A rigid body's spatial inertia about the origin: mass `m`, first moment
/// `h = m·c` and rotational inertia about the origin `i`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpatialInertia {
    /// kg.
    pub m: f64,
    /// kg·m.
    pub h: DVec3,
    /// kg·m², about the origin.
    pub i: DMat3,
}

impl SpatialInertia {
    /// From mass, world centre of mass and world-axes inertia about the centre.
    pub fn from_body(mass: f64, com: DVec3, inertia_com: DMat3) -> Self {
        let shift = DMat3::from_diagonal(DVec3::splat(com.dot(com))) - outer(com, com);
        SpatialInertia {
            m: mass,
            h: com * mass,
            i: inertia_com + shift * mass,
        }
    }

    /// The momentum `I·m` of motion `m`.
    pub fn apply(&self, m: Motion) -> Force {
        Force {
            n: self.i * m.w + self.h.cross(m.v),
            f: m.v * self.m - self.h.cross(m.w),
        }
    }
}

impl std::ops::AddAssign for SpatialInertia {
    fn add_assign(&mut self, o: SpatialInertia) {
        self.m += o.m;
        self.h += o.h;
        self.i += o.i;
    }
}

//! A reach at people's pace: the goal the planner's cost pulls the wrist
//! toward moves from where the wrist starts to the target on a minimum-jerk
//! profile, instead of standing at the target from the first control.
//!
//! Why: the cost pays the wrist's distance to the goal at every physics
//! step, seen 0.3 s ahead, which makes a reach a race at any strength or
//! effort weight; the planner reached three times faster than people and
//! peaked three to four times higher (docs/results.md, human speed). A cost
//! on speed slowed it but stalled it short of the targets: it charges the
//! exploration noise's own motion, so the samples that move least win
//! (docs/results.md, a cost on speed; a hinge above 0.5–0.9 m/s stalls the
//! same way). A goal that moves as a person's hand does (Flash & Hogan
//! 1985: a straight line on `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`; the equilibrium
//! trajectory of Flash 1987) is tracked without a price on moving, so the
//! planner keeps its reach and takes the time people take.
//!
//! The duration is the speed–distance law the synthetic actor's arm follows
//! ([`reach_duration`]: 0.8 s + 0.7 s/m × the distance, 1.1–1.5 s for a
//! 40–100 cm reach, as people take; `crate::synth`), times
//! [`Tempo::scale`]. The goal at each executed control is the reference
//! [`Tempo::lead`] seconds after that control ends, so the rollouts'
//! horizon sees where the hand is going next.

use glam::Vec3;

use super::goal::hand_of;
use super::plan::Wrist;

/// The reference a plan's goals move along ([`super::PlanConfig::tempo`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tempo {
    /// × [`reach_duration`] of the wrist's distance to its goal at the start.
    pub scale: f32,
    /// How far ahead of the end of each executed control the goal is taken
    /// on the reference, s.
    pub lead: f32,
}

impl Default for Tempo {
    /// The setting that brings the planner's neutral-start reaches to the
    /// synthetic actor's pace in every scene (docs/results.md, a goal that
    /// moves at people's pace): the actor's walk and arm take longer than
    /// its arm's law alone where it steps, hence a scale above 1. A lead of
    /// 0.1 s is what the wrist trails the goal by: a plan that starts on its
    /// reference mid-reach then moves as far as the reference does (1.05 ×
    /// the observed travel over a window, where 0.2 s ran 1.35 × ahead and
    /// 0 s fell behind), and the neutral-start reaches keep the same pace
    /// (docs/results.md, seed agreement: the reference placed by the
    /// distance gone).
    fn default() -> Self {
        Tempo {
            scale: 1.3,
            lead: 0.1,
        }
    }
}

impl Tempo {
    /// The reference's duration for a reach of `distance` m, s.
    pub fn duration(self, distance: f64) -> f64 {
        f64::from(self.scale) * reach_duration(distance)
    }
}

/// How long people take to reach `distance` m with the hand, s: 0.8 s +
/// 0.7 s per m (0.8–1.5 s for 40–60 cm reaches, Flash & Hogan 1985; the
/// synthetic actor's arm, `crate::synth`).
pub fn reach_duration(distance: f64) -> f64 {
    0.8 + 0.7 * distance
}

/// The minimum-jerk profile `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`, τ clamped to 0…1.
pub fn min_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

/// The phase τ (0…1) at which the profile has covered `share` of the
/// reach: [`min_jerk`]'s inverse (by bisection; it rises monotonically).
pub fn min_jerk_phase(share: f64) -> f64 {
    if share <= 0.0 {
        return 0.0;
    }
    if share >= 1.0 {
        return 1.0;
    }
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if min_jerk(mid) < share {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Where a pair's reach began, for a plan that starts with the reach under
/// way (inference plans each window from the observed state mid-reach): its
/// reference starts where the wrist was then and is `elapsed` s along at the
/// plan's start, so the goal goes on where a reach begun then would be, not
/// from rest at the plan's start (which would brake a moving wrist).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Onset {
    /// Where the reach began: the wrist then, m.
    pub from: Vec3,
    /// Seconds of the reference gone by at the plan's start (at least 0).
    pub elapsed: f32,
}

/// Per pair of a plan: the reference its goal moves along.
#[derive(Clone, Debug, PartialEq)]
pub struct References {
    /// Where each pair's reference starts, m.
    from: Vec<Vec3>,
    /// Each pair's goal, m.
    to: Vec<Vec3>,
    /// Each pair's reference duration, s.
    duration: Vec<f32>,
    /// Each pair's reference time at the plan's start, s.
    elapsed: Vec<f32>,
    lead: f32,
    /// Seconds an executed control lasts.
    control_dt: f32,
}

impl References {
    /// For pairs starting at rest with their wrists at `wrists[i]` (right,
    /// left) toward `goals[i]`, each executed control lasting `control_dt`
    /// s: each reach begins at the plan's start from the wrist its goal
    /// names ([`super::goal`]), or the one nearer its goal.
    pub fn new(
        tempo: Tempo,
        wrists: &[[Vec3; 2]],
        goals: &[[f32; 4]],
        control_dt: f32,
    ) -> References {
        let onsets: Vec<Onset> = wrists
            .iter()
            .zip(goals)
            .map(|([right, left], goal)| {
                let point = Vec3::new(goal[0], goal[1], goal[2]);
                let from = match hand_of(goal) {
                    Ok(Some(Wrist::Right)) => *right,
                    Ok(Some(Wrist::Left)) => *left,
                    _ if right.distance(point) <= left.distance(point) => *right,
                    _ => *left,
                };
                Onset { from, elapsed: 0.0 }
            })
            .collect();
        References::under_way(tempo, &onsets, goals, control_dt)
    }

    /// For pairs whose reaches began at `onsets[i]` toward `goals[i]`.
    pub fn under_way(
        tempo: Tempo,
        onsets: &[Onset],
        goals: &[[f32; 4]],
        control_dt: f32,
    ) -> References {
        let to: Vec<Vec3> = goals.iter().map(|g| Vec3::new(g[0], g[1], g[2])).collect();
        References {
            from: onsets.iter().map(|o| o.from).collect(),
            duration: onsets
                .iter()
                .zip(&to)
                .map(|(o, goal)| tempo.duration(o.from.distance(*goal) as f64) as f32)
                .collect(),
            elapsed: onsets.iter().map(|o| o.elapsed).collect(),
            to,
            lead: tempo.lead,
            control_dt,
        }
    }

    /// The goals while executed control `step` (0-based) is planned: each
    /// pair's reference `lead` s after that control ends; w (a finished
    /// pair's mark) is kept from `goals`.
    pub fn goals_for(&self, step: u32, goals: &[[f32; 4]]) -> Vec<[f32; 4]> {
        self.goals_at((step + 1) as f32 * self.control_dt, goals)
    }

    /// [`References::goals_for`] the control that ends `elapsed` s after the start.
    fn goals_at(&self, elapsed: f32, goals: &[[f32; 4]]) -> Vec<[f32; 4]> {
        goals
            .iter()
            .enumerate()
            .map(|(i, g)| {
                let t = self.elapsed[i] + elapsed + self.lead;
                let s = min_jerk((t / self.duration[i]) as f64) as f32;
                let p = self.from[i] + (self.to[i] - self.from[i]) * s;
                [p.x, p.y, p.z, g[3]]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::goal::{FINISHED, goal};

    #[test]
    fn the_profile_is_minimum_jerk() {
        assert_eq!(min_jerk(-1.0), 0.0);
        assert_eq!(min_jerk(0.0), 0.0);
        assert!((min_jerk(0.5) - 0.5).abs() < 1e-15);
        // 10/8 − 15/16 + 6/32 at τ = 1/2; at τ = 1/4: (10 − 15/4 + 6/16) / 64.
        assert!((min_jerk(0.25) - 6.625 / 64.0).abs() < 1e-15);
        assert_eq!(min_jerk(1.0), 1.0);
        assert_eq!(min_jerk(2.0), 1.0);
        assert!((reach_duration(0.5) - 1.15).abs() < 1e-12);
    }

    /// By hand: the right wrist at the origin, the left 1 m away; a goal
    /// 0.5 m along x, so the right wrist leads, over 1.3 × 1.15 s.
    #[test]
    fn goals_move_from_the_named_or_nearer_wrist_on_the_profile() {
        let tempo = Tempo {
            scale: 1.3,
            lead: 0.1,
        };
        let wrists = [[Vec3::ZERO, Vec3::new(-1.0, 0.0, 0.0)]];
        let refs = References::new(tempo, &wrists, &[[0.5, 0.0, 0.0, 0.0]], 0.02);
        let t = 1.3 * 1.15_f32;
        // Half way (elapsed + lead = T / 2): half the distance.
        let half = refs.goals_at(t / 2.0 - 0.1, &[[0.5, 0.0, 0.0, 0.0]]);
        assert!((half[0][0] - 0.25).abs() < 1e-6, "{half:?}");
        assert_eq!(&half[0][1..], &[0.0, 0.0, 0.0]);
        // A quarter of the way in time: 0.5 m × 6.625 / 64.
        let quarter = refs.goals_at(t / 4.0 - 0.1, &[[0.5, 0.0, 0.0, FINISHED]]);
        assert!((quarter[0][0] - 0.5 * 6.625 / 64.0).abs() < 1e-6);
        assert_eq!(quarter[0][3], FINISHED, "a finished pair stays marked");
        // After the reference's end: the goal itself.
        assert_eq!(refs.goals_at(5.0, &[[0.5, 0.0, 0.0, 0.0]])[0][0], 0.5);
        // Nearer the left wrist, the reference starts there.
        let left = References::new(tempo, &wrists, &[[-1.5, 0.0, 0.0, 0.0]], 0.02);
        assert_eq!(left.goals_at(-0.1, &[[-1.5, 0.0, 0.0, 0.0]])[0][0], -1.0);
        // A goal for the right wrist starts from it, however near the left is.
        let right = goal(Vec3::new(-1.5, 0.0, 0.0), Some(Wrist::Right));
        let named = References::new(tempo, &wrists, &[right], 0.02);
        assert_eq!(named.goals_at(-0.1, &[right])[0][0], 0.0);
        assert_eq!(named.goals_at(-0.1, &[right])[0][3], right[3]);
        // Control k ends (k + 1) × 20 ms in.
        let (tenth, at) = (
            refs.goals_for(9, &[[0.5, 0.0, 0.0, 0.0]]),
            refs.goals_at(0.2, &[[0.5, 0.0, 0.0, 0.0]]),
        );
        assert!(
            (tenth[0][0] - at[0][0]).abs() < 1e-6,
            "{tenth:?} against {at:?}"
        );
    }

    #[test]
    fn the_phase_inverts_the_profile() {
        // The profile is flat at both ends, so there only its value is exact.
        for tau in [0.0, 0.05, 0.1, 0.3, 0.5, 0.77, 1.0] {
            let share = min_jerk(tau);
            assert!((min_jerk(min_jerk_phase(share)) - share).abs() < 1e-12);
            assert!((min_jerk_phase(share) - tau).abs() < 1e-4, "τ {tau}");
        }
        assert_eq!(min_jerk_phase(-0.5), 0.0);
        assert_eq!(min_jerk_phase(2.0), 1.0);
    }

    /// A reach under way is as far along as its onset's `elapsed` says: the
    /// reference of a reach begun 0.5 s before the plan, 0.1 s after the
    /// plan's start, is the fresh reference 0.6 s in.
    #[test]
    fn a_reach_under_way_goes_on_along_its_reference() {
        let tempo = Tempo {
            scale: 1.3,
            lead: 0.1,
        };
        let goal = [[0.5, 0.0, 0.0, 0.0]];
        let onset = |elapsed| Onset {
            from: Vec3::ZERO,
            elapsed,
        };
        let fresh = References::under_way(tempo, &[onset(0.0)], &goal, 0.02);
        let begun = References::under_way(tempo, &[onset(0.5)], &goal, 0.02);
        assert_eq!(begun.goals_at(0.1, &goal), fresh.goals_at(0.6, &goal));
        assert!(begun.goals_at(0.1, &goal)[0][0] > fresh.goals_at(0.1, &goal)[0][0]);
        // Begun long enough ago, the goal stands at the target.
        let ended = References::under_way(tempo, &[onset(10.0)], &goal, 0.02);
        assert_eq!(ended.goals_for(0, &goal), goal.to_vec());
        // From rest, a reach begins at the nearer wrist, now.
        let at_rest = References::new(tempo, &[[Vec3::ZERO, Vec3::X]], &goal, 0.02);
        assert_eq!(at_rest, fresh);
    }
}

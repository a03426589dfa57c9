//! A pair's goal as the rollout kernel and its mirror read it: the reach
//! point (xyz, m) and, in w, which wrist the cost measures.
//!
//! The paper plans `Plan(g, w, s)`: a reach of wrist `w` to goal `g`. A cost
//! that takes the nearer wrist's distance instead lets both arms serve the
//! goal, and MPPI draws both towards it: on the planner's own reaches the
//! arm that does not reach then travelled nearly as far as the one that
//! does, and the rule that picks the observed reaching wrist (the one
//! farthest from where it started) picked the other one in most seated
//! trials at the 35 % stop (docs/results.md, the hand the models watch).
//! Inference and the positive control therefore name the hand; `bodygen
//! plan` and the value's training keep the nearer wrist.
//!
//! w is also where the MPPI loop marks a pair it has finished planning
//! ([`FINISHED`]): its rollouts then leave every output as it was.

use glam::Vec3;

use super::plan::Wrist;
use crate::error::Error;
pub use crate::gpu::layout::GOAL_FINISHED as FINISHED;
use crate::gpu::layout::{GOAL_EITHER as EITHER, GOAL_LEFT as LEFT, GOAL_RIGHT as RIGHT};

/// The goal `point` (m) for `hand`'s wrist (`None`: the nearer wrist).
pub fn goal(point: Vec3, hand: Option<Wrist>) -> [f32; 4] {
    let w = match hand {
        None => EITHER,
        Some(Wrist::Right) => RIGHT,
        Some(Wrist::Left) => LEFT,
    };
    point.extend(w).to_array()
}

/// The wrist a goal names (`None`: the nearer one); an error for a w that
/// names none (a finished pair's mark included: callers hand in goals to be
/// planned).
pub fn hand_of(goal: &[f32; 4]) -> Result<Option<Wrist>, Error> {
    match goal[3] {
        w if w == EITHER => Ok(None),
        w if w == RIGHT => Ok(Some(Wrist::Right)),
        w if w == LEFT => Ok(Some(Wrist::Left)),
        w => Err(Error::Invalid(format!(
            "goal w = {w}: w names the wrist, {EITHER} (the nearer), {RIGHT} (right) or {LEFT} (left)"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_goal_names_its_hand_and_reads_back() {
        let p = Vec3::new(0.1, -0.2, 0.9);
        for hand in [None, Some(Wrist::Right), Some(Wrist::Left)] {
            let g = goal(p, hand);
            assert_eq!(&g[..3], &p.to_array());
            assert_eq!(hand_of(&g).ok(), Some(hand));
        }
        let finished = [0.0, 0.0, 0.0, FINISHED];
        assert!(hand_of(&finished).is_err_and(|e| e.to_string().contains("w = -1")));
        assert!(hand_of(&[0.0, 0.0, 0.0, 0.5]).is_err());
    }
}

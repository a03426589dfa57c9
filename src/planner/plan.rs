//! What a plan produced ([`Plan`]: per pair the executed wrists, running
//! costs, final state and nominal; [`ExecutedStates`]: where asked for, the state
//! after every executed control) and what callers read from it: one wrist's
//! path, the closest approach to a goal, the cheapest of several restarts.
//! The MPPI loop ([`super::mppi_loop`]) fills it; `inference`, `cli`,
//! `synth` and the value's training read it.

/// What a plan produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// (start, goal) pairs: start-major.
    pub pairs: usize,
    /// Executed controls per pair.
    pub executed: usize,
    /// Per pair, the controls it was planned for: `executed`, or fewer where
    /// [`Planner::plan_pairs_until`](super::Planner::plan_pairs_until) (or
    /// its mirror) finished it early (its later wrists are NaN).
    pub planned: Vec<usize>,
    /// Per pair and executed control: right wrist xyz, left wrist xyz, m.
    pub wrists: Vec<f32>,
    /// Per pair: the final state (positions, velocities).
    pub final_states: Vec<f32>,
    /// Per pair and executed control: the running cost of executing it (its
    /// `control_skip` physics steps, with the weights of
    /// [`PlanConfig::weights`](super::PlanConfig::weights); NaN after the
    /// pair's `planned`). Their sum over a pair is the cost the
    /// planner's reach paid, the measure by which [`best_of_restarts`] keeps one.
    pub costs: Vec<f32>,
    /// Per pair: its nominal controls after its last planned control
    /// (horizon × nu, pair-major; the plan from its final state on), where a
    /// later plan along the same reach can start
    /// ([`Planner::plan_pairs_from`](super::Planner::plan_pairs_from)).
    pub nominals: Vec<f32>,
}

/// One of the two wrists a plan records per control, in its order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrist {
    /// Site `wrist_r`: the first xyz of each control's six numbers.
    Right,
    /// Site `wrist_l`: the last xyz.
    Left,
}

impl Wrist {
    /// Where its xyz starts in each control's six numbers of [`Plan::wrists`].
    pub fn offset(self) -> usize {
        match self {
            Wrist::Right => 0,
            Wrist::Left => 3,
        }
    }
}

impl Plan {
    /// Pair `pair`'s `wrist` after each control it was planned for, m.
    pub fn wrist_path(&self, pair: usize, wrist: Wrist) -> Vec<glam::DVec3> {
        (0..self.planned[pair])
            .map(|step| {
                let p = &self.wrists[(pair * self.executed + step) * 6 + wrist.offset()..][..3];
                glam::DVec3::new(p[0].into(), p[1].into(), p[2].into())
            })
            .collect()
    }
}

/// Every pair's state after each executed control, which
/// [`Planner::plan_with_states`](super::Planner::plan_with_states) (and its
/// mirror) keeps beside the [`Plan`]: the executed reach's pose over time.
#[derive(Clone, Debug, PartialEq)]
pub struct ExecutedStates {
    /// Degrees of freedom: a state is `nv` positions, then `nv` velocities.
    pub nv: usize,
    /// Executed controls per pair (the plan's `executed`).
    pub executed: usize,
    /// Per pair and executed control (pair-major): the state after it
    /// (positions m or rad, velocities m/s or rad/s); NaN after the pair's
    /// `planned`.
    pub values: Vec<f32>,
}

impl ExecutedStates {
    /// Pair `pair`'s state after executed control `step` (0-based).
    pub fn state(&self, pair: usize, step: usize) -> &[f32] {
        &self.values[(pair * self.executed + step) * 2 * self.nv..][..2 * self.nv]
    }

    /// Pair `pair`'s joint positions after executed control `step` (0-based).
    pub fn positions(&self, pair: usize, step: usize) -> &[f32] {
        &self.state(pair, step)[..self.nv]
    }
}

/// `values` laid out control-major (per control, every pair, `width`
/// numbers each) as pair-major.
pub(super) fn pair_major(values: &[f32], pairs: usize, controls: usize, width: usize) -> Vec<f32> {
    (0..pairs * controls)
        .flat_map(|i| {
            let at = ((i % controls) * pairs + i / controls) * width;
            values[at..at + width].iter().copied()
        })
        .collect()
}

/// Of a plan whose pairs are `restarts` runs of the same `goals` (run-major:
/// pair `r · goals + g`, each drawing its own noise), the run kept for each
/// goal: the one whose executed reach cost least (the sum of
/// [`Plan::costs`]). MPPI is local: from one start a short horizon can commit
/// to a route that ends short of the goal (seated at the table's end, walking
/// up its side instead of along its edge), and which route it takes moves
/// with the noise; of several runs the cheapest is the planner's best answer.
pub fn best_of_restarts(plan: &Plan, goals: usize) -> Vec<usize> {
    let restarts = plan.pairs / goals.max(1);
    let total = |pair: usize| -> f64 {
        plan.costs[pair * plan.executed..][..plan.planned[pair]]
            .iter()
            .map(|&c| f64::from(c))
            .sum()
    };
    (0..goals)
        .map(|g| {
            (0..restarts)
                .map(|r| r * goals + g)
                .min_by(|&a, &b| total(a).total_cmp(&total(b)))
                .unwrap_or(g)
        })
        .collect()
}

/// How close a planned reach came to its goal.
#[derive(Clone, Debug, PartialEq)]
pub struct Reach {
    /// The nearer wrist's closest approach to the goal, m.
    pub distance: f64,
    /// When, in executed controls (1 = after the first).
    pub at: usize,
    /// The nearer wrist at each executed control (the wrist nearer the goal at that control).
    pub path: Vec<glam::DVec3>,
}

/// Pair `pair`'s reach toward `goal`.
pub fn closest_approach(plan: &Plan, pair: usize, goal: glam::DVec3) -> Reach {
    let mut reach = Reach {
        distance: f64::INFINITY,
        at: 0,
        path: Vec::with_capacity(plan.executed),
    };
    let left = plan.wrist_path(pair, Wrist::Left);
    for (step, (r, l)) in plan
        .wrist_path(pair, Wrist::Right)
        .into_iter()
        .zip(left)
        .enumerate()
    {
        let p = if (r - goal).length() <= (l - goal).length() {
            r
        } else {
            l
        };
        if (p - goal).length() < reach.distance {
            reach.distance = (p - goal).length();
            reach.at = step + 1;
        }
        reach.path.push(p);
    }
    reach
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two runs of three goals: per goal the run whose executed controls cost
    /// least in all is kept, counting only the controls it was planned for.
    #[test]
    fn the_cheapest_run_of_each_goal_is_kept() {
        let nan = f32::NAN;
        // Pairs run-major: run 0 goals 0–2, then run 1 goals 0–2; 3 controls.
        let costs = vec![
            1.0, 1.0, 1.0, // run 0, goal 0: 3
            5.0, 0.0, 0.0, // run 0, goal 1: 5
            2.0, 2.0, nan, // run 0, goal 2: 4 (finished after 2 controls)
            1.0, 1.0, 2.0, // run 1, goal 0: 4
            1.0, 1.0, 1.0, // run 1, goal 1: 3
            -1.0, 9.0, 0.0, // run 1, goal 2: 8
        ];
        let plan = Plan {
            pairs: 6,
            executed: 3,
            planned: vec![3, 3, 2, 3, 3, 3],
            wrists: vec![0.0; 6 * 3 * 6],
            final_states: Vec::new(),
            costs,
            nominals: Vec::new(),
        };
        assert_eq!(best_of_restarts(&plan, 3), vec![0, 4, 2]);
        // One run: every goal keeps it.
        let one = Plan {
            pairs: 3,
            costs: plan.costs[..9].to_vec(),
            planned: vec![3, 3, 2],
            ..plan.clone()
        };
        assert_eq!(best_of_restarts(&one, 3), vec![0, 1, 2]);
    }

    /// Control-major values (per control, every pair) laid out pair by pair.
    #[test]
    fn costs_read_control_major_come_out_pair_major() {
        // 2 pairs × 3 controls: control c of pair p is 10 p + c.
        let control_major = [0.0, 10.0, 1.0, 11.0, 2.0, 12.0];
        assert_eq!(
            pair_major(&control_major, 2, 3, 1),
            vec![0.0, 1.0, 2.0, 10.0, 11.0, 12.0]
        );
        // Two numbers each (a state): control c of pair p is (10 p + c, −(10 p + c)).
        let wide: Vec<f32> = control_major.iter().flat_map(|&x| [x, -x]).collect();
        assert_eq!(
            pair_major(&wide, 2, 3, 2),
            vec![
                0.0, -0.0, 1.0, -1.0, 2.0, -2.0, 10.0, -10.0, 11.0, -11.0, 12.0, -12.0
            ]
        );
    }
}

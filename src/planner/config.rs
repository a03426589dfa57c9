//! The planner's parameters: how many rollouts of how many controls, the
//! noise and temperature of MPPI, the cost weights, the seed and how pairs
//! share noise streams. Every caller of [`super::Planner`] builds one; the
//! loop ([`super::mppi_loop`]) and its backends read it.

use super::tempo::Tempo;
use crate::error::Error;
use crate::model::Model;

/// The planner's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanConfig {
    /// K: noisy rollouts per (start, goal) and iteration.
    pub samples: u32,
    /// H: controls per rollout.
    pub horizon: u32,
    /// Physics steps each control is held for (10 × 2 ms = 20 ms).
    pub control_skip: u32,
    /// MPPI temperature λ, in cost units.
    pub lambda: f32,
    /// When set, each pair's λ at each iteration is this × the mean excess
    /// of its K rollout costs over their least, and `lambda` is unused. In
    /// cost units the rollouts' costs differ by far more than λ = 0.05 (a
    /// wrist a centimetre further over 150 physics steps costs 7.5), so the
    /// cheapest sample takes nearly all the weight and every executed
    /// control carries that one sample's noise (σ = 0.5): a plan then
    /// depends on the seed more than on the goal. Relative to the costs'
    /// spread, the update averages over many samples whatever their scale.
    pub relative_lambda: Option<f32>,
    /// Control noise σ of the motors of the torso and arms (controls are −1…1).
    pub noise: f64,
    /// Control noise σ of the motors that carry the whole body: those of the
    /// root body's joints (the actor's platform, its walk). A walk needs a push
    /// sustained over many controls, which white noise of σ = 0.5 rarely
    /// draws, so the planner reached with the arms alone (one run from the
    /// neutral start, seed 1: 7 targets missed by over 5 cm in the six scene ×
    /// actor plans at σ = 0.5, 2 at 1.0; 1.5 misses more).
    pub platform_noise: f64,
    /// MPPI iterations per executed step.
    pub iterations: u32,
    /// Cost weights per physics step: p1 wrist distance (per m), p2 head height
    /// (per m), p3 effort (per squared control), p4 contact (per N).
    pub weights: [f32; 4],
    /// p5: cost per physics step of each wrist's squared speed, per (m/s)².
    /// Distance paid at every step makes a reach a race whatever the
    /// effort costs (the arm stops short before it slows); paying for speed
    /// too makes the planner trade time against it, as a person does.
    pub speed_weight: f32,
    /// p6: cost per physics step of the idle wrist's squared speed relative
    /// to the actor's platform (the walk), per (m/s)², where a goal names
    /// the reaching wrist ([`super::goal`]). Nothing else in the cost holds
    /// the idle arm back but its effort, and MPPI's update hands it the
    /// noise of whichever samples the reach picked: on the planner's own
    /// reaches the idle wrist moved about its shoulder as far as the
    /// reaching one did, so the wrist that moved farthest was the idle one
    /// in most seated trials at the 35 % stop.
    pub idle_weight: f32,
    /// q: executed controls.
    pub executed: u32,
    /// Seed of the noise.
    pub seed: u32,
    /// Weight of the value ensemble's terminal cost (when the planner has one).
    pub value_weight: f32,
    /// Pair i of a call draws the noise of pair `noise_offset + i` (0: its
    /// own): a window planned alone (streaming) then gets the numbers it gets
    /// in a call with every window (`bodygen infer`).
    pub noise_offset: u32,
    /// Consecutive pairs (after `noise_offset`) that draw one noise stream
    /// (0 or 1: each its own). The BodyGen likelihood lays a window's pairs
    /// out run by run, every goal of a run together, and shares a run's
    /// noise among its goals (common random numbers): their DTW distances
    /// then differ by the goal, not by the luck of the draw.
    pub noise_share: u32,
    /// Antithetic noise: samples 2j and 2j + 1 draw one draw with opposite
    /// signs (sample 0 is the noise-free one, so sample 1 stands alone; K
    /// must be even). MPPI's update is the weighted mean of the samples'
    /// noise; with equal weights a pair cancels, so what is left is the part
    /// the costs select, not the luck of K draws.
    pub antithetic: bool,
    /// Controls between the noise's knots: each sample's noise is drawn at
    /// every `noise_knots`-th control and interpolated linearly between (0
    /// or 1: white, a draw per control). H × nu white draws (300 for the
    /// actors) make MPPI's step at a soft temperature short and jagged;
    /// knots give a smooth perturbation with fewer numbers to average.
    pub noise_knots: u32,
    /// Where set, each pair's goal moves from its wrist to the target at
    /// people's pace ([`Tempo`]), instead of standing at the target: the
    /// planner then reaches as slowly as people do without a price on
    /// moving. The value at the horizon's end, trained for a goal that
    /// stands still, pulls toward the moving goal as if it did; the pace was
    /// measured without it (`--value none`).
    pub tempo: Option<Tempo>,
}

impl Default for PlanConfig {
    fn default() -> Self {
        PlanConfig {
            samples: 256,
            horizon: 15,
            control_skip: 10,
            // Tuned on the standing scene (18 targets, 1.5 s): mean closest
            // approach of the nearer wrist 7 cm (the hand's sphere meets the table).
            lambda: 0.05,
            relative_lambda: None,
            noise: 0.5,
            platform_noise: 1.0,
            iterations: 1,
            weights: [5.0, 0.1, 0.001, 0.0005],
            speed_weight: 0.0,
            idle_weight: 0.0,
            executed: 10,
            seed: 1,
            value_weight: 1.0,
            noise_offset: 0,
            noise_share: 1,
            antithetic: false,
            noise_knots: 1,
            tempo: None,
        }
    }
}

/// Most controls per rollout (20 s at 20 ms a control).
pub const MAX_HORIZON: u32 = 1000;
/// Most executed controls of one plan (20 minutes at 20 ms a control).
pub const MAX_EXECUTED: u32 = 60_000;
/// Most MPPI iterations per executed control.
pub const MAX_ITERATIONS: u32 = 100;
/// Most noisy rollouts per (start, goal) and iteration.
pub const MAX_SAMPLES: u32 = 1 << 16;
/// Most physics steps one control is held for.
pub const MAX_CONTROL_SKIP: u32 = 1000;

impl PlanConfig {
    /// An error naming every setting that cannot be planned with: counts
    /// out of their bounds (above), a temperature, noise or weight that is
    /// not finite or out of range. Checked before anything is allocated or
    /// compiled (a NaN noise would reach the specialised kernel's source).
    pub fn check(&self) -> Result<(), Error> {
        let wrong: Vec<String> = [
            (
                self.samples < 2,
                format!("samples {} (at least 2)", self.samples),
            ),
            (
                self.antithetic && self.samples % 2 == 1,
                format!(
                    "samples {} with antithetic noise (an even number: the samples come in pairs)",
                    self.samples
                ),
            ),
            (
                !(1..=MAX_HORIZON).contains(&self.horizon),
                format!("horizon {} (1 to {MAX_HORIZON} controls)", self.horizon),
            ),
            (
                !(1..=MAX_EXECUTED).contains(&self.executed),
                format!("executed {} (1 to {MAX_EXECUTED} controls)", self.executed),
            ),
            (
                !(1..=MAX_ITERATIONS).contains(&self.iterations),
                format!("iterations {} (1 to {MAX_ITERATIONS})", self.iterations),
            ),
            (
                self.samples > MAX_SAMPLES,
                format!("samples {} (at most {MAX_SAMPLES})", self.samples),
            ),
            (
                self.control_skip > MAX_CONTROL_SKIP,
                format!(
                    "control skip {} (at most {MAX_CONTROL_SKIP} physics steps per control)",
                    self.control_skip
                ),
            ),
            (
                !(self.value_weight >= 0.0 && self.value_weight.is_finite()),
                format!("value weight {} (finite, at least 0)", self.value_weight),
            ),
            (
                !(self.lambda > 0.0 && self.lambda.is_finite()),
                format!("lambda {} (finite, above 0)", self.lambda),
            ),
            (
                self.relative_lambda
                    .is_some_and(|r| !(r > 0.0 && r.is_finite())),
                format!(
                    "relative lambda {:?} (finite, above 0)",
                    self.relative_lambda
                ),
            ),
            (
                !self.weights.iter().all(|w| *w >= 0.0 && w.is_finite()),
                format!("weights {:?} (finite, at least 0)", self.weights),
            ),
            (
                !(self.speed_weight >= 0.0 && self.speed_weight.is_finite()),
                format!("speed weight {} (finite, at least 0)", self.speed_weight),
            ),
            (
                !(self.idle_weight >= 0.0 && self.idle_weight.is_finite()),
                format!("idle weight {} (finite, at least 0)", self.idle_weight),
            ),
            (
                self.tempo.is_some_and(|t| {
                    !(t.scale > 0.0 && t.scale.is_finite() && t.lead >= 0.0 && t.lead.is_finite())
                }),
                self.tempo.map_or(String::new(), |t| {
                    format!(
                        "tempo scale {} and lead {} s (a finite scale above 0, a finite lead of at least 0 s)",
                        t.scale, t.lead
                    )
                }),
            ),
            (
                !(self.noise >= 0.0 && self.noise.is_finite()),
                format!("noise {} (finite, at least 0)", self.noise),
            ),
            (
                !(self.platform_noise >= 0.0 && self.platform_noise.is_finite()),
                format!(
                    "platform noise {} (finite, at least 0)",
                    self.platform_noise
                ),
            ),
        ]
        .into_iter()
        .filter_map(|(bad, what)| bad.then_some(what))
        .collect();
        if !wrong.is_empty() {
            return Err(Error::Invalid(format!(
                "plan: unusable configuration: {}",
                wrong.join(", ")
            )));
        }
        Ok(())
    }

    /// The noise σ of each of `model`'s actuators: `platform_noise` for the
    /// motors of the root body's joints (bodies whose parent is the world),
    /// `noise` for the rest.
    pub fn actuator_noise(&self, model: &Model) -> Vec<f64> {
        model
            .actuators
            .iter()
            .map(|a| {
                if model.bodies[model.joints[a.joint].body].parent == 0 {
                    self.platform_noise
                } else {
                    self.noise
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The platform's three motors (x, y slides and yaw, on the body whose
    /// parent is the world) draw `platform_noise`; the torso's and arms' draw `noise`.
    #[test]
    fn the_platform_motors_draw_their_own_noise() {
        let scene = crate::scene::Scene::load("sitting", "male").expect("scene");
        let config = PlanConfig {
            noise: 0.3,
            platform_noise: 0.9,
            ..PlanConfig::default()
        };
        let noise = config.actuator_noise(&scene.model);
        assert_eq!(noise.len(), scene.model.nu());
        for (a, sigma) in scene.model.actuators.iter().zip(noise) {
            let expected = if a.name.starts_with("platform_") {
                0.9
            } else {
                0.3
            };
            assert_eq!(sigma, expected, "actuator {}", a.name);
        }
        let platform = scene
            .model
            .actuators
            .iter()
            .filter(|a| a.name.starts_with("platform_"));
        assert_eq!(platform.count(), 3);
    }
}

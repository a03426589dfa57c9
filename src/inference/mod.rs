//! Inference: every model's posterior over the targets from an observed
//! reach. An [`Observer`] of a scene holds the targets, the heuristics with
//! their settings and BodyGen with its planner; `bodygen infer`, `run` and
//! `stream` all ask it, so each step (the active wrist, its path, each
//! model's log-likelihood, the posterior, the frame of a stop) is written
//! once, in [`observer`], and BodyGen's evidence table in [`evidence`].
//!
//! The BodyGen likelihood (paper eq. 2–3): cut the observed reach into
//! windows of `q` frames; from the observed state just before each window,
//! plan `R` times to every goal; compare each planned wrist path with the
//! observed one by DTW. The **evidence table** holds, per (window, goal), the
//! mean and standard deviation of the DTW distance over the runs; the
//! posterior at a stopping point multiplies the windows that end by then and
//! the part of the window still open there (its frames up to the stop, as
//! the heuristics read the frame at the stop; `Evidence::frames`):
//! `log Pr(g) = −β3 · Σ_windows mean DTW(g)`, normalised over the targets
//! present with a uniform prior.
//!
//! Window `t` covers frames `t … t+q−1` (t = 1, 1+q, 1+2q, … while the
//! window fits before `last_frame`) and is planned from frame `t−1`'s state
//! (IK positions and smoothed velocities; by default each frame and the
//! start state smoothed by a local quadratic that reads nothing after the
//! window, [`Window::read`]). The planner runs in controls of
//! `timestep × control_skip` (20 ms by default), so it executes enough
//! controls to cover the window and its path is interpolated linearly at the
//! window's frame times before DTW. The wrist compared is the active one
//! (the one farthest from its first-frame position by the window's end,
//! [`crate::heuristics::active_wrist`]), planned and observed alike. Goals
//! are the targets' reach points ([`crate::scene::Scene::reach_point`]).
//! Other body points can be compared beside the wrist ([`body`],
//! [`BodyGenConfig::body_points`]); the paper's wrist alone is the default.
//! Under matched timing ([`Timing`]) a pair stops being planned at the
//! control where its wrist has gone as far as the observed one
//! ([`plan_windows`]): nothing after it is read.
//! With a tempo ([`crate::planner::PlanConfig::tempo`]) the plans' goals
//! move at people's pace along the reference of a reach begun at the
//! observed reach's onset ([`onset`]), not from rest at each window's start.
//!
//! Run `r` of a window plans to every goal with the same noise (common
//! random numbers, [`BodyGenConfig::common_noise`]): the posterior compares
//! goals, and with independent draws the luck of each goal's draw swamped
//! the differences between goals (at R = 2, K = 64; Standing's 80 % stop:
//! argmax accuracy 0.28 with independent noise, 0.42 with common, 0.61 with
//! R = 8 independent runs at four times the pairs).

pub mod body;
pub mod evidence;
pub mod observer;
pub mod onset;

pub use body::{BodyPoint, BodyPoints};
pub use evidence::{
    BodyGenConfig, Evidence, FitFrames, IDLE_WEIGHT, Pace, Planned, PlannedHand, SMOOTHING, Timing,
    WarmStarts, Window, control_dt, evidence, executed_for, open_window, plan_window_from,
    plan_windows, posterior, posterior_of_sums, sums_at, window_pairs, window_starts,
};
pub use observer::{
    AtStops, BodyGen, Observation, Observer, StopPosterior, check_stops, reaching_path, stop_frame,
};
pub use onset::{ONSET_DISTANCE, ObservedOnset, OnsetDetector, ReferencePhase};

/// The heuristics named in `models` (`distance`, `linh`, `paramh`, with
/// their default parameters), and whether `bodygen` is among them.
pub fn split_models(
    models: &[String],
) -> Result<(Vec<crate::heuristics::Heuristic>, bool), crate::error::Error> {
    let heuristics = models
        .iter()
        .filter(|m| m.trim() != "bodygen")
        .map(|m| crate::heuristics::Heuristic::named(m.trim()))
        .collect::<Result<_, _>>()?;
    Ok((heuristics, models.iter().any(|m| m.trim() == "bodygen")))
}

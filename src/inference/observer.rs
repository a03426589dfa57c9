//! An observer of a scene: the targets it chooses among, the heuristics with
//! their settings and BodyGen with a planner of the scene, and every step
//! from an observed reach to each model's posterior. Offline callers (`infer`,
//! an experiment's trials) hand it a fitted recording and the frames of their
//! stops ([`Observer::observe`]); the live stream hands it the frames it keeps
//! and the windows it completes, one at a time.

use glam::DVec3;

use super::evidence::{
    BodyGenConfig, Evidence, WarmStarts, Window, control_dt, evidence, plan_window_from,
    plan_windows, posterior,
};
use crate::error::Error;
use crate::gpu::context::GpuContext;
use crate::heuristics::{self, Heuristic, active_wrist, summed_distances};
use crate::ik::IkFit;
use crate::planner::Planner;
use crate::scene::Scene;

/// The frame of the stop at `fraction` (0–1) of a recording of `frames`
/// frames: the nearest one.
pub fn stop_frame(frames: usize, fraction: f64) -> usize {
    (frames.saturating_sub(1) as f64 * fraction).round() as usize
}

/// The active wrist's path over every frame of `fit`, the active wrist being
/// the one that has travelled further by `frame` (m).
pub fn reaching_path(fit: &IkFit, frame: usize) -> Vec<DVec3> {
    let wrist = active_wrist(&fit.wrists[..=frame]);
    fit.wrists.iter().map(|w| w[wrist]).collect()
}

/// BodyGen's part of an observer: its settings, and a planner of the scene
/// on a device.
pub struct BodyGen<'p> {
    /// The likelihood's settings (window lengths, runs, β3, the planner's).
    pub config: BodyGenConfig,
    /// The device the planner runs on.
    pub ctx: &'p GpuContext,
    /// A planner of the observed actor in its scene ([`Planner::for_scene`]).
    pub planner: &'p Planner,
}

impl BodyGen<'_> {
    /// The model names it answers under: `bodygen-q<q>` per window length.
    pub fn models(&self) -> Vec<String> {
        self.config
            .q
            .iter()
            .map(|q| format!("bodygen-q{q}"))
            .collect()
    }
}

/// Stops must be fractions of a recording, 0 to 1, increasing (checked before any work).
pub fn check_stops(stops: &[f64]) -> Result<(), Error> {
    if let Some(bad) = stops.iter().find(|s| !(0.0..=1.0).contains(*s)) {
        return Err(Error::Usage(format!(
            "stop {bad} is not a fraction of the recording (0 to 1)"
        )));
    }
    // As an experiment's: each row of the table once, in the recording's order.
    if let Some(w) = stops.windows(2).find(|w| w[1] <= w[0]) {
        return Err(Error::Usage(format!(
            "stops must increase: {} then {}",
            w[0], w[1]
        )));
    }
    Ok(())
}

/// One model's probability of one target at one stop: a row of `bodygen
/// infer`'s table.
#[derive(Clone, Debug, PartialEq)]
pub struct StopPosterior {
    /// The stop as given, a fraction of the recording.
    pub stop: f64,
    /// Its frame.
    pub frame: usize,
    /// The frame's time, s.
    pub time: f64,
    /// `distance`, `linh`, `paramh` or `bodygen-q<q>`.
    pub model: String,
    /// Target id.
    pub target: usize,
    /// P(target).
    pub probability: f64,
}

/// What [`Observer::at_stops`] gives.
#[derive(Clone, Debug)]
pub struct AtStops {
    /// Each stop's frame.
    pub frames: Vec<usize>,
    /// The posteriors and BodyGen's evidence.
    pub observation: Observation,
    /// The table's rows.
    pub rows: Vec<StopPosterior>,
}

/// Every model's posterior at the frames asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// BodyGen's evidence table up to the last frame asked for (empty
    /// without BodyGen).
    pub evidence: Vec<Evidence>,
    /// Per model (heuristics first, in the observer's order, then
    /// `bodygen-q<q>`): its name and its posterior at each frame asked for.
    pub posteriors: Vec<(String, Vec<Vec<f64>>)>,
}

/// Whoever watches a reach in one scene and says, for every model, how
/// probable each target is.
pub struct Observer<'p> {
    ids: Vec<usize>,
    positions: Vec<DVec3>,
    heuristics: Vec<Heuristic>,
    bodygen: Option<BodyGen<'p>>,
}

impl<'p> Observer<'p> {
    /// An observer choosing among `targets` (id, the object's position m)
    /// with `heuristics` and, if given, BodyGen.
    pub fn new(
        targets: &[(usize, DVec3)],
        heuristics: Vec<Heuristic>,
        bodygen: Option<BodyGen<'p>>,
    ) -> Result<Observer<'p>, Error> {
        if targets.is_empty() {
            return Err(Error::Model(
                "an observer needs at least one target to choose among".into(),
            ));
        }
        if let Some(b) = &bodygen
            && b.config.runs == 0
        {
            return Err(Error::Model(
                "BodyGen needs at least one planner run per window and goal".into(),
            ));
        }
        Ok(Observer {
            ids: targets.iter().map(|t| t.0).collect(),
            positions: targets.iter().map(|t| t.1).collect(),
            heuristics,
            bodygen,
        })
    }

    /// An observer choosing among every target of `scene` (ids 1…).
    pub fn of_scene(
        scene: &Scene,
        heuristics: Vec<Heuristic>,
        bodygen: Option<BodyGen<'p>>,
    ) -> Result<Observer<'p>, Error> {
        let targets: Vec<(usize, DVec3)> = (1..).zip(scene.targets.iter().copied()).collect();
        Observer::new(&targets, heuristics, bodygen)
    }

    /// The targets' ids, in the order every posterior lists them.
    pub fn ids(&self) -> &[usize] {
        &self.ids
    }

    /// The heuristics, with their settings.
    pub fn heuristics(&self) -> &[Heuristic] {
        &self.heuristics
    }

    /// BodyGen, if the observer runs it.
    pub fn bodygen(&self) -> Option<&BodyGen<'p>> {
        self.bodygen.as_ref()
    }

    /// The planner's goals: each target's id and reach point
    /// ([`Scene::reach_point`]), m.
    pub fn goals(&self) -> Vec<(usize, DVec3)> {
        self.ids
            .iter()
            .zip(&self.positions)
            .map(|(&id, &p)| (id, Scene::reach_point(p)))
            .collect()
    }

    /// Heuristic `h`'s posterior at sample `stop` of the active wrist's
    /// `path` (m) at `times` (s).
    pub fn heuristic_posterior(
        &self,
        h: &Heuristic,
        path: &[DVec3],
        times: &[f64],
        stop: usize,
    ) -> Result<Vec<f64>, Error> {
        let ll = h.log_likelihoods(path, times, stop, &self.positions)?;
        Ok(heuristics::posterior(&ll))
    }

    /// Heuristic `h`'s posterior at `frame` of a fitted recording.
    pub fn heuristic_posterior_at(
        &self,
        h: &Heuristic,
        fit: &IkFit,
        frame: usize,
    ) -> Result<Vec<f64>, Error> {
        self.heuristic_posterior(h, &reaching_path(fit, frame), &fit.times, frame)
    }

    /// Heuristic `h`'s distances at `frame` of a fitted recording, per window
    /// ending `k = 0..=shifts` samples before it ([`Heuristic::distances`]):
    /// what its posterior is made of, kept so that a fit can try other α.
    pub fn heuristic_distances(
        &self,
        h: &Heuristic,
        fit: &IkFit,
        frame: usize,
        shifts: usize,
    ) -> Result<Vec<Option<Vec<f64>>>, Error> {
        h.distances(
            &reaching_path(fit, frame),
            &fit.times,
            frame,
            &self.positions,
            shifts,
        )
    }

    /// Heuristic `h`'s posterior from its distances per window
    /// ([`Observer::heuristic_distances`]).
    pub fn posterior_of_distances(&self, h: &Heuristic, windows: &[Option<Vec<f64>>]) -> Vec<f64> {
        let summed = summed_distances(windows, h.shifts(), self.positions.len());
        let ll: Vec<f64> = summed.iter().map(|d| -h.beta() * d).collect();
        heuristics::posterior(&ll)
    }

    fn bodygen_or_error(&self) -> Result<&BodyGen<'p>, Error> {
        self.bodygen
            .as_ref()
            .ok_or_else(|| Error::Model("this observer does not run BodyGen".into()))
    }

    /// BodyGen's evidence table of a fitted recording for the posteriors at
    /// `stops` (frames): every window (of each q) that ends by the last of
    /// them and the part of each window open at one, planned to every goal.
    pub fn evidence(&self, fit: &IkFit, stops: &[usize]) -> Result<Vec<Evidence>, Error> {
        let b = self.bodygen_or_error()?;
        evidence(b.ctx, b.planner, fit, &self.goals(), stops, &b.config)
    }

    /// The evidence rows of `windows` of one length, consecutive in their
    /// trial from window number `first` on, planned in one call with the
    /// noise those windows draw in the whole trial's call (so a stream gives
    /// the offline numbers), for as many controls as the first one's span
    /// needs. Where BodyGen warm-starts, each window needs the one before
    /// it: [`Observer::plan_window`] plans them one by one.
    pub fn plan_windows(
        &self,
        windows: &[&Window],
        first: usize,
    ) -> Result<Vec<Vec<Evidence>>, Error> {
        let b = self.bodygen_or_error()?;
        let Some(head) = windows.first() else {
            return Ok(Vec::new());
        };
        if b.config.warm_start {
            return Err(Error::Invalid(
                "BodyGen warm-starts each window from the one before: plan them one by one".into(),
            ));
        }
        let goals = self.goals();
        let runs = b.config.runs as usize;
        let plan_config = b
            .config
            .window_plan(head.span(), self.control_dt()?, first, goals.len());
        plan_windows(
            b.ctx,
            b.planner,
            windows,
            &goals,
            runs,
            &plan_config,
            b.config.pace(),
        )
    }

    /// Whether BodyGen plans each window from the previous one's nominals
    /// ([`BodyGenConfig::warm_start`]): its windows must then be planned one
    /// by one, in order ([`Observer::plan_window`]).
    pub fn warm_starts(&self) -> bool {
        self.bodygen.as_ref().is_some_and(|b| b.config.warm_start)
    }

    /// The evidence rows of window number `index` of its length, planned
    /// alone as the whole trial's evidence plans it: with the noise it draws
    /// there and, where BodyGen warm-starts, from the nominals window
    /// `index − 1` left in `warm` (which then keeps this one's).
    pub fn plan_window(
        &self,
        window: &Window,
        index: usize,
        warm: &mut WarmStarts,
    ) -> Result<Vec<Evidence>, Error> {
        let b = self.bodygen_or_error()?;
        if !b.config.warm_start {
            return Ok(self.plan_windows(&[window], index)?.concat());
        }
        let goals = self.goals();
        let runs = b.config.runs as usize;
        let plan_config =
            b.config
                .window_plan(window.span(), self.control_dt()?, index, goals.len());
        let (rows, nominals) = plan_window_from(
            b.ctx,
            b.planner,
            window,
            warm.before(window.q, index)?,
            &goals,
            runs,
            &plan_config,
            b.config.pace(),
        )?;
        warm.keep(window.q, index, nominals);
        Ok(rows)
    }

    /// The planner's control interval, s.
    pub fn control_dt(&self) -> Result<f64, Error> {
        let b = self.bodygen_or_error()?;
        Ok(control_dt(b.planner, &b.config.plan))
    }

    /// BodyGen's posterior at `frame` from the evidence of window length `q`:
    /// the windows that end by then and the part of the one open there.
    pub fn bodygen_posterior(&self, evidence: &[Evidence], q: usize, frame: usize) -> Vec<f64> {
        let beta3 = self.bodygen.as_ref().map_or(0.0, |b| b.config.beta3);
        posterior(evidence, q, frame, beta3, &self.ids)
    }

    /// Every model's posterior at `stops` (fractions of the recording, 0–1)
    /// of a fitted recording, as the rows of `bodygen infer`'s table (model,
    /// then stop, then target), with the frames and the observation behind
    /// them.
    pub fn at_stops(&self, fit: &IkFit, stops: &[f64]) -> Result<AtStops, Error> {
        check_stops(stops)?;
        let frames: Vec<usize> = stops
            .iter()
            .map(|&s| stop_frame(fit.times.len(), s))
            .collect();
        let observation = self.observe(fit, &frames)?;
        let mut rows = Vec::new();
        for (model, at) in &observation.posteriors {
            for ((&stop, &frame), p) in stops.iter().zip(&frames).zip(at) {
                for (&target, &probability) in self.ids.iter().zip(p) {
                    rows.push(StopPosterior {
                        stop,
                        frame,
                        time: fit.times[frame],
                        model: model.clone(),
                        target,
                        probability,
                    });
                }
            }
        }
        Ok(AtStops {
            frames,
            observation,
            rows,
        })
    }

    /// Every model's posterior at each of `frames` of a fitted recording
    /// (BodyGen's evidence planned once, up to the last of them).
    pub fn observe(&self, fit: &IkFit, frames: &[usize]) -> Result<Observation, Error> {
        let n = fit.times.len();
        if let Some(&bad) = frames.iter().find(|&&f| f >= n) {
            return Err(Error::Model(format!(
                "frame {bad} of a {n}-frame recording"
            )));
        }
        let mut posteriors = Vec::new();
        for h in &self.heuristics {
            let at = frames
                .iter()
                .map(|&f| self.heuristic_posterior_at(h, fit, f))
                .collect::<Result<_, _>>()?;
            posteriors.push((h.name().to_string(), at));
        }
        let mut evidence = Vec::new();
        if let Some(b) = &self.bodygen {
            evidence = self.evidence(fit, frames)?;
            for (&q, name) in b.config.q.iter().zip(b.models()) {
                let at = frames
                    .iter()
                    .map(|&f| self.bodygen_posterior(&evidence, q, f))
                    .collect();
                posteriors.push((name, at));
            }
        }
        Ok(Observation {
            evidence,
            posteriors,
        })
    }
}

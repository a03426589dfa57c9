//! BodyGen's evidence table: the observed reach cut into windows, each
//! planned from its start state to every goal, and compared by DTW (see the
//! module above for the model).

use glam::DVec3;

use super::body::{BodyPoint, BodyPoints, by_point};
use super::onset::{ObservedOnset, OnsetDetector, ReferencePhase};
use crate::error::Error;
use crate::gpu::context::GpuContext;
use crate::heuristics::active_wrist;
use crate::ik::local_fit::{LocalFit, smoothed_until};
use crate::ik::{IkFit, smoothed_velocity};
use crate::planner::{Onset, Pairs, Plan, PlanConfig, Planner, Tempo, ValueChoice, Wrist, goal};

/// How a planned path is laid against an observed window's frames.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Timing {
    /// At the frames' own times (the paper's form), the default. With plans
    /// paced as people move ([`Tempo`]) and each window's reference placed
    /// by the distance gone ([`ReferencePhase::Travelled`]) it keeps the
    /// speed, which tells a near target from the far one behind it on the
    /// same line: over Experiment 1 and the positive control it gives the
    /// true target more than matched timing, and two seeds agree on the
    /// most probable target in 89–97 % of trials from half the reach on
    /// (docs/results.md, seed agreement and the positive control). It plans
    /// every pair over the whole window, so it costs more than matched.
    #[default]
    Clock,
    /// Over the stretch of the plan that takes the wrist as far from the
    /// window's start as the observed wrist went, scaled to the frames' times.
    /// A still window (before the reach starts) then says nothing, and a
    /// moving one says which way the plan to each goal heads, whatever the
    /// plan's speed. It was the default while the planner reached about
    /// three times faster than people, where clock times made the DTW
    /// mostly measure speed; each pair stops being planned once its wrist
    /// has gone the observed distance.
    Matched,
}

/// How the observed reach's seconds meet the planner's: the timing, and
/// under clock timing the planner's pace relative to the observed person's.
///
/// The unpaced planner reaches about three times faster than people
/// (docs/results.md, human speed), and slowing it with a cost on speed
/// costs its reaches; a [`Tempo`] brings it to people's pace, and a scale
/// is the other way to meet it. A clock scale κ < 1 reads the observed
/// reach as the plan slowed down by 1/κ: the frame `t` seconds into a
/// window meets the plan at `κ·t`, and the start state's velocities are the
/// observed ones × 1/κ (what they are at the planner's pace). The speed,
/// which matched timing throws away, then still counts, relative to the
/// planner's own: what tells a near target from a far one on the same line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pace {
    /// Clock or matched.
    pub timing: Timing,
    /// Planner seconds per observed second under clock timing (1: eq. 3 as
    /// the paper writes it); matched timing does not read it.
    pub clock_scale: f64,
    /// Where each window's paced reference stands at its start.
    pub phase: ReferencePhase,
}

impl From<Timing> for Pace {
    fn from(timing: Timing) -> Pace {
        Pace {
            timing,
            clock_scale: 1.0,
            phase: ReferencePhase::default(),
        }
    }
}

impl Pace {
    /// The planner's seconds for `observed` seconds of a window: what its
    /// plans must cover.
    pub fn planner_seconds(self, observed: f64) -> f64 {
        match self.timing {
            Timing::Clock => observed * self.clock_scale,
            Timing::Matched => observed,
        }
    }

    /// What the observed start state's velocities are multiplied by.
    pub fn velocity_factor(self) -> f32 {
        match self.timing {
            Timing::Clock => (1.0 / self.clock_scale) as f32,
            Timing::Matched => 1.0,
        }
    }
}

/// Which wrist BodyGen's plans reach with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlannedHand {
    /// The wrist it watches (the active wrist): `Plan(g, w, s)` of the
    /// paper. A plan in which either hand may serve the goal draws both
    /// arms towards it, and the arm compared is then not the one the
    /// observed reach is made with.
    Watched,
    /// Whichever wrist is nearer the goal, step by step (how BodyGen
    /// planned before 2026-12-24).
    Nearer,
}

/// Settings of the BodyGen likelihood.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyGenConfig {
    /// Window lengths q to tabulate, frames.
    pub q: Vec<usize>,
    /// Planner runs per (window, goal).
    pub runs: u32,
    /// Which wrist the plans reach with.
    pub hand: PlannedHand,
    /// The planner (its `executed` is set per window). By default the
    /// planner whose reaches are validated against the synthetic actor's
    /// (`benches/human_speed.sh`): σ 0.1, its goals paced at 1.3 × people's
    /// reach duration ([`Tempo`], each window's reference from the observed
    /// onset), no value. On the positive control and on Experiment 1 it
    /// gives the true target more probability than the racing planner, and
    /// two seeds agree far more (docs/results.md, the positive control and
    /// human speed). σ 0.1 rather than 0.2 halves the noise MPPI averages
    /// into each plan: over Experiment 1 two seeds' draw between the two
    /// leading targets falls by a third and the true target keeps its
    /// probability, at the same pace and cost (docs/results.md, seed
    /// agreement).
    pub plan: PlanConfig,
    /// The value ensemble the planner adds at the horizon's end (none by
    /// default: the shipped ensembles were trained for the racing planner,
    /// and the paced planner was validated without one).
    pub value: ValueChoice,
    /// β3 of the posterior, per m of mean DTW distance.
    pub beta3: f64,
    /// How planned paths meet the observed frames.
    pub timing: Timing,
    /// Under clock timing, planner seconds per observed second ([`Pace`]).
    pub clock_scale: f64,
    /// Where each window's paced reference stands at the window's start: by
    /// the time since the observed onset, or by how far the wrist has gone
    /// ([`ReferencePhase`]).
    pub reference_phase: ReferencePhase,
    /// Every goal of one run of a window draws the same noise (common random
    /// numbers, [`PlanConfig::noise_share`]): the posterior rests on the
    /// differences between goals, which then come from the goals, not from
    /// independent draws (at R = 2, K = 64 those swamped them).
    pub common_noise: bool,
    /// Each window's plans start from the nominal controls the previous
    /// window's plans (same run, same goal) left ([`Plan::nominals`]), not
    /// from zero controls: the planner goes on along the reach instead of
    /// starting cold at every window. Under matched timing a pair stops
    /// where its wrist has gone as far as the observed one went, which is
    /// where the observed reach stands at the next window's start, so its
    /// nominal is taken as it was then. The windows of one q are then
    /// planned one after another, not in one call. Off by default: the
    /// nominal handed on is one draw's plan, so each window starts where
    /// the last one's draw went and the seed's share of the evidence
    /// carries over and grows along the reach instead of averaging out
    /// over the windows; on Obstacle trials it lowered both the seeds'
    /// agreement and the true target's probability, at the racing
    /// planner's pace and at people's (docs/results.md, warm start).
    ///
    /// [`Plan::nominals`]: crate::planner::Plan::nominals
    pub warm_start: bool,
    /// Body points compared beside the active wrist ([`BodyPoint`]; none:
    /// the wrist alone, as the paper does). A frame's distance is then the
    /// Euclidean one over the wrist's and these points' coordinates
    /// together: where the points go as observed, the wrist's distance.
    pub body_points: Vec<BodyPoint>,
    /// Frames either side of each observed frame that a local quadratic
    /// through them smooths it with ([`Window::read`]; 0: none). The
    /// heuristics fit lines and parabolas through several samples; DTW
    /// compares every frame as it is, and each IK wrist carries keypoint
    /// noise of about a centimetre against a few centimetres of early travel.
    pub smoothing: usize,
}

impl BodyGenConfig {
    /// How the observed seconds meet the planner's.
    pub fn pace(&self) -> Pace {
        Pace {
            timing: self.timing,
            clock_scale: self.clock_scale,
            phase: self.reference_phase,
        }
    }

    /// [`PlanConfig::noise_share`] for a window with `goals` goals.
    pub fn noise_share(&self, goals: usize) -> u32 {
        if self.common_noise { goals as u32 } else { 1 }
    }

    /// The planner's settings for windows `first..` of a trial (window `k`
    /// draws the noise of pairs `k · goals · runs ..`, planned alone or in one
    /// call with the others), with controls enough to cover `span` seconds
    /// observed at `control_dt` planner seconds a control ([`Pace`]).
    pub fn window_plan(
        &self,
        span: f64,
        control_dt: f64,
        first: usize,
        goals: usize,
    ) -> PlanConfig {
        PlanConfig {
            executed: executed_for(self.pace().planner_seconds(span), control_dt),
            noise_offset: self.plan.noise_offset + (first * goals * self.runs as usize) as u32,
            noise_share: self.noise_share(goals),
            ..self.plan.clone()
        }
    }
}

impl Default for BodyGenConfig {
    fn default() -> Self {
        BodyGenConfig {
            q: vec![10],
            runs: 2,
            hand: PlannedHand::Watched,
            plan: PlanConfig {
                samples: 64,
                iterations: 2,
                relative_lambda: Some(0.3),
                antithetic: true,
                noise: 0.1,
                idle_weight: IDLE_WEIGHT,
                tempo: Some(Tempo::default()),
                ..PlanConfig::default()
            },
            value: ValueChoice::None,
            beta3: 20.0,
            timing: Timing::default(),
            clock_scale: 1.0,
            reference_phase: ReferencePhase::default(),
            common_noise: true,
            warm_start: false,
            body_points: Vec::new(),
            smoothing: SMOOTHING,
        }
    }
}

/// The idle wrist's cost in BodyGen's planner ([`PlanConfig::idle_weight`]),
/// per (m/s)². On two draws of the positive control's 72 seated and
/// Obstacle reaches it holds the idle wrist within 12–14 cm of where the
/// walk carries it by the 80 % stop (57–68 cm without), so that the wrist
/// that moved farthest by 35 % is the reaching one in 70 and 69 of 72
/// (33 and 33 without); 1 and 5 hold it as well but cost most reaches
/// their last 5 cm (docs/results.md, the planner reaches with one hand).
pub const IDLE_WEIGHT: f32 = 0.1;

/// [`BodyGenConfig::smoothing`]'s default, frames: a quadratic through nine
/// frames (0.3 s at 30 fps) halves frame-to-frame noise and bends a
/// minimum-jerk reach of 50 cm in 1 s by under a millimetre.
pub const SMOOTHING: usize = 4;

/// Frames of a fitted reach by their numbers in the recording: all of an
/// [`IkFit`]'s, or those a stream keeps.
#[derive(Clone, Copy, Debug)]
pub struct FitFrames<'a> {
    /// The number of the first frame held.
    pub first: usize,
    /// Times, s.
    pub times: &'a [f64],
    /// Joint positions.
    pub qpos: &'a [Vec<f64>],
    /// Wrists (left, right), m.
    pub wrists: &'a [[DVec3; 2]],
}

impl<'a> FitFrames<'a> {
    /// Every frame of `fit`.
    pub fn of_fit(fit: &'a IkFit) -> FitFrames<'a> {
        FitFrames {
            first: 0,
            times: &fit.times,
            qpos: &fit.qpos,
            wrists: &fit.wrists,
        }
    }

    /// The number of the last frame held.
    fn last(&self) -> usize {
        self.first + self.times.len() - 1
    }

    /// The local quadratic's weights for frame `at` through frames
    /// `lo..=hi` (numbers in the recording; those not held are left out).
    fn local_fit(&self, lo: usize, hi: usize, at: usize) -> LocalFit {
        let (lo, hi) = (lo.max(self.first), hi.min(self.last()));
        let mut fit = LocalFit::quadratic(
            self.times,
            lo - self.first,
            hi - self.first,
            at - self.first,
        );
        fit.lo += self.first;
        fit
    }

    fn held(&self, f: usize) -> usize {
        f - self.first
    }

    /// The state at frame `f` (positions then velocities) and wrist `wrist`
    /// there, m, reading no frame after `f + 2`. Where `half_width` is 0:
    /// the frame's positions and wrist, with IK's ±2-frame velocities
    /// ([`smoothed_velocity`]). Otherwise the local quadratic through frames
    /// `f − half_width ..= f + 2`: positions and the wrist its value,
    /// velocities its slope (the two frames after `f` are what the
    /// unsmoothed velocity reads too).
    fn state_at(&self, f: usize, wrist: usize, half_width: usize) -> (Vec<f32>, DVec3) {
        let (q, v, at) = if half_width == 0 {
            let k = self.held(f);
            let v = smoothed_velocity(self.times, self.qpos, k, self.times.len());
            (self.qpos[k].clone(), v, self.wrists[k][wrist])
        } else {
            let fit = self.local_fit(f.saturating_sub(half_width), f + 2, f);
            let (q, v) = fit.state_of(|g| self.qpos[self.held(g)].as_slice());
            (q, v, fit.value_of(|g| self.wrists[self.held(g)][wrist]))
        };
        (q.iter().chain(&v).map(|&x| x as f32).collect(), at)
    }

    /// Wrist `wrist` at frames `first..=last`, m, each through the local
    /// quadratic of the frames within `half_width` of it up to `last` (as
    /// held where `half_width` is 0).
    fn wrist_path(
        &self,
        first: usize,
        last: usize,
        wrist: usize,
        half_width: usize,
    ) -> Vec<[f64; 3]> {
        smoothed_until(
            self.times,
            self.held(first),
            self.held(last),
            half_width,
            |k| self.wrists[k][wrist],
        )
        .iter()
        .map(|p| p.to_array())
        .collect()
    }
}

/// One row of the evidence table.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Evidence {
    /// Window length, frames.
    pub q: usize,
    /// First frame of the window (0-based; planned from frame `start − 1`).
    pub start: usize,
    /// Frames of the window compared: `q` for a whole window; fewer for the
    /// window still open at a stop, which compares the frames it has up to
    /// the stop ([`Evidence::counts_at`]).
    pub frames: usize,
    /// Target id (1–18).
    pub goal: usize,
    /// Mean DTW distance over the runs, m.
    pub mean: f64,
    /// Standard deviation over the runs, m (0 for one run).
    pub sd: f64,
}

impl Evidence {
    /// Whether this row counts towards the posterior of window length `q` at
    /// frame `stop`: a whole window that has ended by then, or the part of
    /// the window still open at `stop` that ends there.
    pub fn counts_at(&self, q: usize, stop: usize) -> bool {
        self.q == q
            && if self.frames == q {
                self.start + q - 1 <= stop
            } else {
                self.start + self.frames - 1 == stop
            }
    }
}

/// Each goal's mean DTW distance (m) summed over the rows of window length
/// `q` that count at frame `stop` ([`Evidence::counts_at`]).
pub fn sums_at(evidence: &[Evidence], q: usize, stop: usize, goals: &[usize]) -> Vec<f64> {
    goals
        .iter()
        .map(|&g| {
            evidence
                .iter()
                .filter(|e| e.goal == g && e.counts_at(q, stop))
                .map(|e| e.mean)
                .sum::<f64>()
        })
        .collect()
}

/// The window of length `q` still open at frame `stop`, if one is: its
/// start and the frames it has by then (fewer than `q`).
pub fn open_window(q: usize, stop: usize) -> Option<(usize, usize)> {
    if q == 0 || stop == 0 {
        return None;
    }
    let start = 1 + (stop - 1) / q * q;
    let frames = stop - start + 1;
    (frames < q).then_some((start, frames))
}

/// Window starts for length `q` over frames `0..=last_frame`.
pub fn window_starts(q: usize, last_frame: usize) -> Vec<usize> {
    if q == 0 {
        return Vec::new();
    }
    (0..)
        .map(|k| 1 + k * q)
        .take_while(|&t| t + q - 1 <= last_frame)
        .collect()
}

/// `path` (points 1, 2, … controls after `from` at 0) at positions `at`
/// (in controls; fractions between points), linearly; positions past the
/// last point take the last point.
fn resample(from: DVec3, path: &[DVec3], at: &[f64]) -> Vec<[f64; 3]> {
    at.iter()
        .map(|&x| {
            let x = x.max(0.0);
            let k = x.floor() as usize;
            let point = |i: usize| {
                if i == 0 {
                    from
                } else {
                    path[(i - 1).min(path.len() - 1)]
                }
            };
            let (a, b) = (point(k), point(k + 1));
            (a + (b - a) * (x - k as f64).min(1.0)).to_array()
        })
        .collect()
}

/// Where (in controls, linearly between points) `path` (points 1, 2, …
/// controls after `from`) first lies `reach` from `from`; its whole length
/// if it never does. It reads the path up to that first point only, so a
/// plan cut there gives the same number.
fn controls_to_travel(from: DVec3, path: &[DVec3], reach: f64) -> f64 {
    let mut before = 0.0_f64;
    for (k, p) in path.iter().enumerate() {
        let d = (*p - from).length();
        if d >= reach {
            let f = if d > before {
                (reach - before) / (d - before)
            } else {
                1.0
            };
            return k as f64 + f.clamp(0.0, 1.0);
        }
        before = d;
    }
    path.len() as f64
}

/// One observed window, ready to be planned from and compared with.
#[derive(Clone, Debug, PartialEq)]
pub struct Window {
    /// Window length, frames (it holds `observed.len()` ≤ `q` of them: fewer
    /// when it is still open at a stop).
    pub q: usize,
    /// First frame (0-based); planned from frame `start − 1`.
    pub start: usize,
    /// The state of frame `start − 1`: positions then velocities.
    pub state: Vec<f32>,
    /// The active wrist (0 left, 1 right, as IK numbers them).
    pub wrist: usize,
    /// The active wrist at frame `start − 1`, m.
    pub from: DVec3,
    /// Where and when the active wrist's reach began, by frame `start − 1`.
    pub onset: ObservedOnset,
    /// The active wrist at the window's frames so far, m.
    pub observed: Vec<[f64; 3]>,
    /// The frames' times after frame `start − 1`, s.
    pub at: Vec<f64>,
    /// The body points compared beside the wrist ([`BodyGenConfig::body_points`]).
    pub points: Vec<BodyPoint>,
    /// Per point: where it is at frame `start − 1` and at each of the
    /// window's frames so far, m (the arm's on the active wrist's side).
    pub body: Vec<Vec<DVec3>>,
    /// Which wrist its plans reach with ([`BodyGenConfig::hand`]).
    pub hand: PlannedHand,
}

impl Window {
    /// Window `start` of length `q` of a fitted recording, with its first
    /// `frames` (≤ `q`) frames, read through the local quadratic of
    /// `half_width` frames ([`Window::read`]): the active wrist is the one
    /// farthest from its first-frame position by the last of them
    /// ([`active_wrist`]), and nothing after it is read but the two frames
    /// after `start − 1` that its start velocity reads.
    pub fn of_fit(
        fit: &IkFit,
        start: usize,
        q: usize,
        frames: usize,
        body: &BodyPoints,
        half_width: usize,
    ) -> Window {
        let wrist = active_wrist(&fit.wrists[..start + frames]);
        let onset =
            OnsetDetector::over((0..start + frames).map(|f| (fit.times[f], fit.wrists[f][wrist])))
                .at(fit.times[start - 1]);
        Window::read(
            &FitFrames::of_fit(fit),
            start,
            q,
            frames,
            wrist,
            onset,
            body,
            half_width,
        )
    }

    /// Window `start` of length `q` of the frames `held`, with its first
    /// `frames` (≤ `q`) frames, of the active wrist `wrist` whose reach
    /// stood at `onset` by frame `start − 1`; each frame read through a
    /// local quadratic ([`LocalFit`]) of `half_width` frames either side of
    /// it (as held where 0), reading no frame after the window's last:
    /// - each observed wrist, from the frames within `half_width` of it up
    ///   to that last frame (one-sided at the window's end);
    /// - the start state and `from` at frame `start − 1`, from the frames
    ///   `start − 1 − half_width ..= start + 1` ([`FitFrames`]' start state;
    ///   the two after it are what the unsmoothed start velocity reads too).
    ///
    /// Where a window open at a stop shares its plan with a longer part of
    /// the same window, the start state is the same for both. The body
    /// points beside the wrist are read off IK's poses as they are.
    #[allow(clippy::too_many_arguments)]
    pub fn read(
        held: &FitFrames,
        start: usize,
        q: usize,
        frames: usize,
        wrist: usize,
        onset: ObservedOnset,
        body: &BodyPoints,
        half_width: usize,
    ) -> Window {
        debug_assert!(frames >= 1 && frames <= q);
        let before = start - 1;
        let (state, from) = held.state_at(before, wrist, half_width);
        let poses: Vec<Vec<f64>> = (before..start + frames)
            .map(|f| body.of_pose(&held.qpos[held.held(f)], wrist))
            .collect();
        let t0 = held.times[held.held(before)];
        Window {
            q,
            start,
            state,
            wrist,
            from,
            onset,
            observed: held.wrist_path(start, start + frames - 1, wrist, half_width),
            at: (start..start + frames)
                .map(|f| held.times[held.held(f)] - t0)
                .collect(),
            points: body.points().to_vec(),
            body: by_point(&poses, body.points().len()),
            hand: PlannedHand::Watched,
        }
    }

    /// The window with plans that reach with `hand`.
    pub fn planned_with(self, hand: PlannedHand) -> Window {
        Window { hand, ..self }
    }

    /// Frames it holds (`q` for a whole window).
    pub fn frames(&self) -> usize {
        self.observed.len()
    }

    /// How long the window lasts, s.
    pub fn span(&self) -> f64 {
        self.at.last().copied().unwrap_or(0.0)
    }

    /// The pairs to plan for it: (states, goals), run-major then goal, so
    /// that one run's goals are consecutive pairs (and can share a noise
    /// stream, [`BodyGenConfig::common_noise`]); the start state at the
    /// planner's pace ([`Pace::velocity_factor`]). Each goal is for the
    /// wrist [`Window::hand`] names.
    pub fn pairs(
        &self,
        goals: &[(usize, DVec3)],
        runs: usize,
        pace: Pace,
    ) -> (Vec<f32>, Vec<[f32; 4]>) {
        // Every joint has one degree of freedom: as many velocities as positions.
        let nv = self.state.len() / 2;
        let factor = pace.velocity_factor();
        let state: Vec<f32> = self.state[..nv]
            .iter()
            .copied()
            .chain(self.state[nv..].iter().map(|v| v * factor))
            .collect();
        let mut states = Vec::with_capacity(goals.len() * runs * state.len());
        let mut targets = Vec::with_capacity(goals.len() * runs);
        for _ in 0..runs {
            for &(_, point) in goals {
                states.extend_from_slice(&state);
                let wrist = match self.hand {
                    PlannedHand::Watched => Some(self.planned_wrist()),
                    PlannedHand::Nearer => None,
                };
                targets.push(goal::goal(point.as_vec3(), wrist));
            }
        }
        (states, targets)
    }

    /// Where each of [`Window::pairs`]' reaches began, for plans paced by
    /// `tempo` ([`ObservedOnset::for_goal`]), in the same order.
    pub fn onsets(
        &self,
        goals: &[(usize, DVec3)],
        runs: usize,
        tempo: Tempo,
        pace: Pace,
    ) -> Vec<Onset> {
        let per_run: Vec<Onset> = goals
            .iter()
            .map(|&(_, goal)| self.onset.for_goal(self.from, goal, tempo, pace))
            .collect();
        per_run.repeat(runs)
    }

    /// Whether a plan's executed wrists so far (per control: right xyz, left
    /// xyz) hold all that [`Window::evidence`] reads from them, for the whole
    /// window and for any first part of it (the window at a stop reuses the
    /// plan). Matched timing reads up to the first control at which the
    /// active wrist lies as far from the window's start as the observed one
    /// went by the frame compared last; the clock reads the whole window.
    pub fn planned_enough(&self, wrists: &[f32], timing: Timing) -> bool {
        match timing {
            Timing::Clock => false,
            Timing::Matched => {
                let offset = self.planned_wrist().offset();
                let reach = self.farthest();
                wrists.chunks_exact(6).any(|w| {
                    let p = &w[offset..offset + 3];
                    let p = DVec3::new(p[0].into(), p[1].into(), p[2].into());
                    (p - self.from).length() >= reach
                })
            }
        }
    }

    /// The active wrist among the planner's: IK numbers its wrists (left,
    /// right), the planner (right, left).
    fn planned_wrist(&self) -> Wrist {
        if self.wrist == 1 {
            Wrist::Right
        } else {
            Wrist::Left
        }
    }

    /// How far the active wrist ends from where it started, m.
    fn travel(&self) -> f64 {
        (DVec3::from_array(self.observed[self.frames() - 1]) - self.from).length()
    }

    /// The farthest the active wrist gets from where it started, m.
    fn farthest(&self) -> f64 {
        self.observed
            .iter()
            .map(|&p| (DVec3::from_array(p) - self.from).length())
            .fold(0.0, f64::max)
    }

    /// The window's evidence rows from `planned`, whose pairs `first..` are
    /// this window's (as [`Window::pairs`] lays them out), at `control_dt`
    /// planner seconds a control.
    pub fn evidence(
        &self,
        planned: &Planned,
        first: usize,
        goals: &[(usize, DVec3)],
        runs: usize,
        pace: Pace,
        control_dt: f64,
    ) -> Result<Vec<Evidence>, Error> {
        let frames = self.frames();
        let mut rows = Vec::with_capacity(goals.len());
        for (g, &(id, _)) in goals.iter().enumerate() {
            let mut d = Vec::with_capacity(runs);
            for r in 0..runs {
                let pair = first + r * goals.len() + g;
                let wrist = planned.plan.wrist_path(pair, self.planned_wrist());
                let at: Vec<f64> = match pace.timing {
                    Timing::Clock => self
                        .at
                        .iter()
                        .map(|&t| pace.planner_seconds(t) / control_dt)
                        .collect(),
                    Timing::Matched => {
                        let until = controls_to_travel(self.from, &wrist, self.travel());
                        // a / last ≤ 1, so no position passes `until`: the
                        // points after it are never read.
                        let last = self.at[frames - 1].max(1e-9);
                        self.at.iter().map(|a| a / last * until).collect()
                    }
                };
                let wrist = resample(self.from, &wrist, &at);
                d.push(if self.points.is_empty() {
                    crate::dtw::distance(&self.observed, &wrist, None)?
                } else {
                    self.with_body(planned, pair, wrist, &at)?
                });
            }
            let mean = d.iter().sum::<f64>() / d.len() as f64;
            let sd = if d.len() > 1 {
                (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (d.len() - 1) as f64).sqrt()
            } else {
                0.0
            };
            rows.push(Evidence {
                q: self.q,
                start: self.start,
                frames,
                goal: id,
                mean,
                sd,
            });
        }
        Ok(rows)
    }

    /// The DTW distance between the window and pair `pair` of `planned` over
    /// the wrist and the body points: the plan's wrist already laid over the
    /// frames (`wrist`, at `at` controls), its points laid over them the same
    /// way; each frame's distance the Euclidean one over all their coordinates.
    fn with_body(
        &self,
        planned: &Planned,
        pair: usize,
        wrist: Vec<[f64; 3]>,
        at: &[f64],
    ) -> Result<f64, Error> {
        let mut observed: Vec<Vec<f64>> = self.observed.iter().map(|p| p.to_vec()).collect();
        let mut plan: Vec<Vec<f64>> = wrist.iter().map(|p| p.to_vec()).collect();
        for (k, path) in self.body.iter().enumerate() {
            let laid = resample(path[0], planned.body_path(pair, k)?, at);
            for (frame, (o, p)) in path[1..].iter().zip(laid).enumerate() {
                observed[frame].extend(o.to_array());
                plan[frame].extend(p);
            }
        }
        crate::dtw::distance(&observed, &plan, None)
    }
}

/// A plan of windows' pairs and, where they compare body points, each
/// pair's points along it.
#[derive(Clone, Debug, PartialEq)]
pub struct Planned {
    /// The plan.
    pub plan: Plan,
    /// Per pair and body point ([`Window::points`] of the pair's window):
    /// where the point is after each control the pair was planned for, m.
    /// Empty where no window compares any.
    pub body: Vec<Vec<Vec<DVec3>>>,
}

impl Planned {
    /// A plan whose windows compare the wrist alone.
    pub fn wrists_only(plan: Plan) -> Planned {
        Planned {
            plan,
            body: Vec::new(),
        }
    }

    /// Pair `pair`'s body point `k` after each control it was planned for.
    fn body_path(&self, pair: usize, k: usize) -> Result<&[DVec3], Error> {
        self.body
            .get(pair)
            .and_then(|points| points.get(k))
            .map(Vec::as_slice)
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "BodyGen evidence: pair {pair} of the plan has no body point {k}"
                ))
            })
    }
}

/// The planner's control interval, s.
pub fn control_dt(planner: &Planner, config: &PlanConfig) -> f64 {
    f64::from(planner.setup.base.timestep) * f64::from(config.control_skip.max(1))
}

/// Controls to execute to cover a window of `span` seconds.
pub fn executed_for(span: f64, control_dt: f64) -> u32 {
    ((span / control_dt).ceil() as u32).max(1)
}

/// The evidence of one trial up to the last of `stops` (frames): every
/// whole window (for each q) that ends by then, and at each stop the window
/// still open there with the frames it has ([`open_window`]); every window ×
/// goal × run planned in one call; `goals` are (target id, reach point).
///
/// Whole window `k` of a q is pairs `k · goals · runs ..` of that call
/// (run-major, [`Window::pairs`]), and draws the noise of those pairs, so
/// planning it alone with `noise_offset = k · goals · runs` (streaming) gives
/// the same rows. A window open at a stop that no whole window starts with is
/// planned after the whole ones; one that does reuses its plan.
pub fn evidence(
    ctx: &GpuContext,
    planner: &Planner,
    fit: &IkFit,
    goals: &[(usize, DVec3)],
    stops: &[usize],
    config: &BodyGenConfig,
) -> Result<Vec<Evidence>, Error> {
    let n = fit.times.len();
    let last_frame = stops.iter().copied().max().unwrap_or(0);
    if n < 2 || last_frame >= n {
        return Err(Error::Invalid(format!(
            "BodyGen evidence: frame {last_frame} of a {n}-frame recording"
        )));
    }
    if goals.is_empty() || config.runs == 0 {
        return Err(Error::Invalid(format!(
            "BodyGen evidence needs at least one goal and one run, not {} goal(s) and {} run(s)",
            goals.len(),
            config.runs
        )));
    }
    let control_dt = control_dt(planner, &config.plan);
    let runs = config.runs as usize;
    let body = BodyPoints::new(planner.model(), &config.body_points)?;
    let mut rows = Vec::new();
    for &q in &config.q {
        let whole = window_starts(q, last_frame);
        let mut open: Vec<(usize, usize)> =
            stops.iter().filter_map(|&s| open_window(q, s)).collect();
        open.sort_unstable();
        open.dedup();
        // What each planned window holds: all q frames, or as many as the
        // latest stop inside it needs.
        let mut planned: Vec<(usize, usize)> = whole.iter().map(|&t| (t, q)).collect();
        for &(t, frames) in &open {
            if whole.contains(&t) {
                continue;
            }
            match planned.iter_mut().find(|(start, _)| *start == t) {
                Some(unit) => unit.1 = unit.1.max(frames),
                None => planned.push((t, frames)),
            }
        }
        if planned.is_empty() {
            continue;
        }
        // In window order: the whole ones, then the one open at the last stop.
        planned.sort_unstable();
        let windows: Vec<Window> = planned
            .iter()
            .map(|&(t, frames)| {
                Window::of_fit(fit, t, q, frames, &body, config.smoothing).planned_with(config.hand)
            })
            .collect();
        let per_window = goals.len() * runs;
        let plan_config =
            |span: f64, first: usize| config.window_plan(span, control_dt, first, goals.len());
        // The plans, and per planned window: which plan holds its pairs, from which pair.
        let mut plans = Vec::with_capacity(windows.len());
        let mut at = Vec::with_capacity(windows.len());
        if config.warm_start {
            // One after another, each from the nominals the last one left;
            // window k draws the noise it draws in one call with all of them.
            let mut nominals: Option<Vec<f32>> = None;
            for (k, w) in windows.iter().enumerate() {
                let plan = plan_window_pairs(
                    planner,
                    ctx,
                    &[w],
                    goals,
                    runs,
                    &plan_config(w.span(), k),
                    config.pace(),
                    nominals.as_deref(),
                )?;
                nominals = Some(plan.plan.nominals.clone());
                at.push((plans.len(), 0));
                plans.push(plan);
            }
        } else {
            // Enough controls to cover the longest window of this q.
            let span = windows.iter().map(Window::span).fold(0.0_f64, f64::max);
            let refs: Vec<&Window> = windows.iter().collect();
            plans.push(plan_window_pairs(
                planner,
                ctx,
                &refs,
                goals,
                runs,
                &plan_config(span, 0),
                config.pace(),
                None,
            )?);
            at.extend((0..windows.len()).map(|k| (0, k * per_window)));
        }
        for ((w, &(t, frames)), &(p, first)) in windows.iter().zip(&planned).zip(&at) {
            let plan = &plans[p];
            if frames == q {
                rows.extend(w.evidence(plan, first, goals, runs, config.pace(), control_dt)?);
            }
            for &(_, m) in open.iter().filter(|&&(start, _)| start == t) {
                let part =
                    Window::of_fit(fit, t, q, m, &body, config.smoothing).planned_with(config.hand);
                rows.extend(part.evidence(plan, first, goals, runs, config.pace(), control_dt)?);
            }
        }
    }
    Ok(rows)
}

/// Every window's pairs ([`Window::pairs`]) one after another: the start
/// states and goals of one planner call for all of them.
pub fn window_pairs(
    windows: &[&Window],
    goals: &[(usize, DVec3)],
    runs: usize,
    pace: Pace,
) -> (Vec<f32>, Vec<[f32; 4]>) {
    let (mut states, mut targets) = (Vec::new(), Vec::new());
    for w in windows {
        let (s, t) = w.pairs(goals, runs, pace);
        states.extend(s);
        targets.extend(t);
    }
    (states, targets)
}

/// The evidence rows of each of `windows`, planned in one call: window `k`
/// is pairs `k · goals · runs ..` of it (so it draws the noise of those pairs
/// after `config.noise_offset`'s). A pair stops being planned once it has
/// all its window's evidence reads ([`Window::planned_enough`]): under
/// matched timing the plans to most goals cover the observed distance in a
/// fraction of the window's controls.
pub fn plan_windows(
    ctx: &GpuContext,
    planner: &Planner,
    windows: &[&Window],
    goals: &[(usize, DVec3)],
    runs: usize,
    config: &PlanConfig,
    pace: Pace,
) -> Result<Vec<Vec<Evidence>>, Error> {
    let per_window = goals.len() * runs;
    let plan = plan_window_pairs(planner, ctx, windows, goals, runs, config, pace, None)?;
    let control_dt = control_dt(planner, config);
    windows
        .iter()
        .enumerate()
        .map(|(k, w)| w.evidence(&plan, k * per_window, goals, runs, pace, control_dt))
        .collect()
}

/// One window's evidence rows and the nominals its plans left
/// ([`BodyGenConfig::warm_start`]): planned from `nominals` (the previous
/// window's, as this returns them; zero controls where `None`), window
/// number `index` of its trial drawing the noise it draws in the whole
/// trial's call after `config.noise_offset`'s.
#[allow(clippy::too_many_arguments)]
pub fn plan_window_from(
    ctx: &GpuContext,
    planner: &Planner,
    window: &Window,
    nominals: Option<&[f32]>,
    goals: &[(usize, DVec3)],
    runs: usize,
    config: &PlanConfig,
    pace: Pace,
) -> Result<(Vec<Evidence>, Vec<f32>), Error> {
    let plan = plan_window_pairs(planner, ctx, &[window], goals, runs, config, pace, nominals)?;
    let rows = window.evidence(&plan, 0, goals, runs, pace, control_dt(planner, config))?;
    Ok((rows, plan.plan.nominals))
}

/// What each window length's last planned window left for the next one
/// ([`BodyGenConfig::warm_start`]): a stream plans its windows one at a
/// time as they complete, and window `k` must start from what window
/// `k − 1` left, as in the offline chain ([`evidence`]).
#[derive(Clone, Debug, Default)]
pub struct WarmStarts {
    /// Per q: the last window's number and the nominals its plans left.
    last: std::collections::BTreeMap<usize, (usize, Vec<f32>)>,
}

impl WarmStarts {
    /// The nominals window `index` of length `q` starts from: none for the
    /// first; an error if window `index − 1` is not the last one kept.
    pub fn before(&self, q: usize, index: usize) -> Result<Option<&[f32]>, Error> {
        if index == 0 {
            return Ok(None);
        }
        match self.last.get(&q) {
            Some((k, nominals)) if *k + 1 == index => Ok(Some(nominals)),
            kept => Err(Error::Invalid(format!(
                "BodyGen warm start: window {index} of q = {q} after {}",
                kept.map_or("none".to_string(), |(k, _)| format!("window {k}"))
            ))),
        }
    }

    /// Keeps what window `index` of length `q` left.
    pub fn keep(&mut self, q: usize, index: usize, nominals: Vec<f32>) {
        self.last.insert(q, (index, nominals));
    }
}

/// The plan of every window's pairs, in one call (from `nominals` where
/// given), each pair cut once it has all its window's evidence reads
/// ([`Window::planned_enough`]); where the windows compare body points,
/// with each pair's points along it, read off the planner's states.
#[allow(clippy::too_many_arguments)]
fn plan_window_pairs(
    planner: &Planner,
    ctx: &GpuContext,
    windows: &[&Window],
    goals: &[(usize, DVec3)],
    runs: usize,
    config: &PlanConfig,
    pace: Pace,
    nominals: Option<&[f32]>,
) -> Result<Planned, Error> {
    let per_window = goals.len() * runs;
    let (states, targets) = window_pairs(windows, goals, runs, pace);
    let onsets: Option<Vec<Onset>> = config.tempo.map(|tempo| {
        windows
            .iter()
            .flat_map(|w| w.onsets(goals, runs, tempo, pace))
            .collect()
    });
    let pairs = Pairs {
        starts: &states,
        goals: &targets,
        nominals,
        onsets: onsets.as_deref(),
    };
    let mut enough = |pair: usize, wrists: &[f32]| {
        windows[pair / per_window].planned_enough(wrists, pace.timing)
    };
    let keep_states = windows.iter().any(|w| !w.points.is_empty());
    let (plan, executed) =
        planner.plan_pairs_of(ctx, pairs, config, Some(&mut enough), keep_states)?;
    let Some(executed) = executed else {
        return Ok(Planned::wrists_only(plan));
    };
    let mut body = Vec::with_capacity(plan.pairs);
    let mut points = BodyPoints::new(planner.model(), &windows[0].points)?;
    for pair in 0..plan.pairs {
        let window = windows[pair / per_window];
        if points.points() != window.points.as_slice() {
            points = BodyPoints::new(planner.model(), &window.points)?;
        }
        let poses: Vec<Vec<f64>> = (0..plan.planned[pair])
            .map(|step| points.of_state(executed.positions(pair, step), window.wrist))
            .collect();
        body.push(by_point(&poses, window.points.len()));
    }
    Ok(Planned { plan, body })
}

/// BodyGen's posterior over `goals` (target ids) at frame `stop` from the
/// evidence of window length `q`: the windows that end by `stop` and the part
/// of the one open there ([`sums_at`]); none → uniform.
pub fn posterior(
    evidence: &[Evidence],
    q: usize,
    stop: usize,
    beta3: f64,
    goals: &[usize],
) -> Vec<f64> {
    posterior_of_sums(&sums_at(evidence, q, stop, goals), beta3)
}

/// BodyGen's posterior from each goal's mean DTW summed over the windows so
/// far (m): `log Pr(g) = −β3 · sum(g)`, normalised.
pub fn posterior_of_sums(sums: &[f64], beta3: f64) -> Vec<f64> {
    let log: Vec<f64> = sums.iter().map(|s| -beta3 * s).collect();
    crate::heuristics::posterior(&log)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::Plan;

    /// A hand-built window's onset: resting at the origin, not yet moving.
    fn at_rest() -> ObservedOnset {
        ObservedOnset {
            rest: DVec3::ZERO,
            moving_for: None,
        }
    }

    /// What window `start` of `frames` frames reads from `held` with
    /// `half_width` of the right wrist: its start state, the wrist there and
    /// its observed path.
    #[derive(Debug, PartialEq)]
    struct Read {
        state: Vec<f32>,
        from: DVec3,
        observed: Vec<[f64; 3]>,
    }

    fn read_window(held: &FitFrames, start: usize, frames: usize, half_width: usize) -> Read {
        let (state, from) = held.state_at(start - 1, 1, half_width);
        Read {
            state,
            from,
            observed: held.wrist_path(start, start + frames - 1, 1, half_width),
        }
    }

    /// Smoothed, a window reads a quadratic path as it is, reads no frame
    /// after its last one (its start state none after `start + 1`), reads
    /// the same from the frames a stream keeps as from the whole fit, and
    /// keeps less of frame-to-frame noise than it was given.
    #[test]
    fn a_smoothed_window_reads_no_frame_after_it_and_keeps_a_quadratic() {
        let n = 60;
        let times: Vec<f64> = (0..n).map(|f| f as f64 / 30.0).collect();
        let path = |t: f64| DVec3::new(0.1 + 0.4 * t * t, -0.2 * t, 1.0 + 0.05 * t);
        let exact: Vec<[DVec3; 2]> = times.iter().map(|&t| [DVec3::ZERO, path(t)]).collect();
        let qpos: Vec<Vec<f64>> = times.iter().map(|&t| vec![t, 2.0 * t * t]).collect();
        let held = |wrists| FitFrames {
            first: 0,
            times: &times,
            qpos: &qpos,
            wrists,
        };
        let w = read_window(&held(&exact), 11, 10, 4);
        for (k, o) in w.observed.iter().enumerate() {
            let truth = path(times[11 + k]);
            assert!(
                (DVec3::from_array(*o) - truth).length() < 1e-12,
                "frame {k}"
            );
        }
        assert!((w.from - path(times[10])).length() < 1e-12);
        let t = times[10];
        let state = [t, 2.0 * t * t, 1.0, 4.0 * t];
        for (got, want) in w.state.iter().zip(state) {
            assert!((f64::from(*got) - want).abs() < 1e-6, "{:?}", w.state);
        }
        // A minimum-jerk reach of 50 cm in 1 s (faster than people's) bends
        // from every window's quadratics by under a millimetre.
        let jerk_free = |t: f64| {
            let u = t.clamp(0.0, 1.0);
            DVec3::X * 0.5 * (10.0 * u.powi(3) - 15.0 * u.powi(4) + 6.0 * u.powi(5))
        };
        let reach: Vec<[DVec3; 2]> = times.iter().map(|&t| [DVec3::ZERO, jerk_free(t)]).collect();
        for start in (1..n - 10).step_by(3) {
            let w = read_window(&held(&reach), start, 10, 4);
            for (k, o) in w.observed.iter().enumerate() {
                let off = (DVec3::from_array(*o) - jerk_free(times[start + k])).length();
                assert!(off < 1e-3, "window {start}, frame {k}: {off} m");
            }
            assert!((w.from - jerk_free(times[start - 1])).length() < 1e-3);
        }
        // 1 cm of noise a frame and axis (a fixed pseudo-random sequence).
        let mut seed = 7_u64;
        let mut noise = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.01 * 12f64.sqrt()
        };
        let noisy: Vec<[DVec3; 2]> = exact
            .iter()
            .map(|&[l, r]| [l, r + DVec3::new(noise(), noise(), noise())])
            .collect();
        let (start, frames) = (21, 8);
        let w = read_window(&held(&noisy), start, frames, 4);
        // Frames after the window's last, beyond `start + 1`, are not read.
        let mut later = noisy.clone();
        for x in &mut later[start + frames..] {
            x[1] += DVec3::splat(0.5);
        }
        let mut later_q = qpos.clone();
        for x in &mut later_q[start + 2..] {
            x[0] += 1.0;
        }
        let read_later = FitFrames {
            qpos: &later_q,
            ..held(&later)
        };
        assert_eq!(read_window(&read_later, start, frames, 4), w);
        // The start state reads frame `start + 1`.
        let mut next_q = qpos.clone();
        next_q[start + 1][0] += 1.0;
        let read_next = FitFrames {
            qpos: &next_q,
            ..held(&noisy)
        };
        assert_ne!(read_window(&read_next, start, frames, 4).state, w.state);
        let mut last = noisy.clone();
        last[start + frames - 1][1].x += 0.5;
        assert_ne!(
            read_window(&held(&last), start, frames, 4).observed,
            w.observed
        );
        // A stream's frames from number 9 on read as the whole fit's.
        let kept = FitFrames {
            first: 9,
            times: &times[9..],
            qpos: &qpos[9..],
            wrists: &noisy[9..],
        };
        assert_eq!(read_window(&kept, start, frames, 4), w);
        // No smoothing: the frames as held, and IK's ±2-frame velocity.
        let raw = read_window(&held(&noisy), start, frames, 0);
        let held_path: Vec<[f64; 3]> = noisy[start..start + frames]
            .iter()
            .map(|w| w[1].to_array())
            .collect();
        assert_eq!(raw.observed, held_path);
        assert_eq!(raw.from, noisy[start - 1][1]);
        let velocity = smoothed_velocity(&times, &qpos, start - 1, n);
        let state: Vec<f32> = qpos[start - 1]
            .iter()
            .chain(&velocity)
            .map(|&x| x as f32)
            .collect();
        assert_eq!(raw.state, state);
        // Over a long window, less noise than the frames had.
        let w = read_window(&held(&noisy), 11, 40, 4);
        let error = |f: &dyn Fn(usize) -> DVec3| -> f64 {
            ((0..40)
                .map(|k| (f(k) - path(times[11 + k])).length_squared())
                .sum::<f64>()
                / 40.0)
                .sqrt()
        };
        let raw = error(&|k| noisy[11 + k][1]);
        let smoothed = error(&|k| DVec3::from_array(w.observed[k]));
        assert!(
            smoothed < 0.65 * raw,
            "RMS error {smoothed} against {raw} m"
        );
    }

    #[test]
    fn windows_tile_the_frames_after_the_first() {
        assert_eq!(window_starts(3, 9), vec![1, 4, 7]);
        assert_eq!(window_starts(3, 8), vec![1, 4]);
        assert_eq!(window_starts(10, 5), Vec::<usize>::new());
    }

    #[test]
    fn resampling_interpolates_from_the_start() {
        let path = [DVec3::X, DVec3::X * 2.0];
        let got = resample(DVec3::ZERO, &path, &[0.5, 1.0, 1.5, 2.5]);
        assert_eq!(
            got,
            vec![
                [0.5, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.5, 0.0, 0.0],
                [2.0, 0.0, 0.0]
            ]
        );
    }

    #[test]
    fn travel_interpolates_between_controls_and_saturates() {
        let path = [DVec3::X * 0.1, DVec3::X * 0.3];
        assert!((controls_to_travel(DVec3::ZERO, &path, 0.2) - 1.5).abs() < 1e-12);
        assert!((controls_to_travel(DVec3::ZERO, &path, 0.05) - 0.5).abs() < 1e-12);
        assert_eq!(controls_to_travel(DVec3::ZERO, &path, 1.0), 2.0);
        assert_eq!(controls_to_travel(DVec3::ZERO, &path, 0.0), 0.0);
        // Exactly at a point: that point, and nothing after it is needed.
        assert_eq!(controls_to_travel(DVec3::ZERO, &path, 0.1), 1.0);
        assert_eq!(controls_to_travel(DVec3::ZERO, &path[..1], 0.1), 1.0);
    }

    /// What `plan_pairs_until` keeps of a plan (the controls up to the one
    /// that passes the observed travel, NaN after) gives the evidence of the
    /// whole plan.
    #[test]
    fn a_plan_cut_where_it_has_planned_enough_gives_the_same_evidence() {
        let window = Window {
            q: 3,
            start: 1,
            state: Vec::new(),
            wrist: 1,
            from: DVec3::ZERO,
            onset: at_rest(),
            observed: vec![[0.01, 0.0, 0.0], [0.02, 0.0, 0.0], [0.03, 0.0, 0.0]],
            at: vec![1.0 / 30.0, 2.0 / 30.0, 3.0 / 30.0],
            points: Vec::new(),
            body: Vec::new(),
            hand: PlannedHand::Watched,
        };
        let executed = 8;
        // Goal 1's plan heads along x at 2.5 cm per control (right wrist, then
        // the left at rest); goal 2's creeps along y and never travels 3 cm.
        let mut wrists = Vec::new();
        for pair in 0..2 {
            for k in 1..=executed {
                let s = k as f32;
                let right = if pair == 0 {
                    [0.025 * s, 0.0, 0.01 * s]
                } else {
                    [0.0, 0.002 * s, 0.0]
                };
                wrists.extend(right);
                wrists.extend([0.3, 0.0, 0.0]);
            }
        }
        let full = Plan {
            pairs: 2,
            executed,
            planned: vec![executed; 2],
            wrists: wrists.clone(),
            final_states: Vec::new(),
            costs: vec![0.0; 2 * executed],
            nominals: Vec::new(),
        };
        let enough = |pair: usize| {
            (1..=executed)
                .find(|&s| {
                    window.planned_enough(&wrists[pair * executed * 6..][..s * 6], Timing::Matched)
                })
                .unwrap_or(executed)
        };
        // 3 cm is passed at the second control.
        assert_eq!((enough(0), enough(1)), (2, executed));
        let mut cut = full.clone();
        cut.planned = vec![2, executed];
        cut.wrists[2 * 6..executed * 6].fill(f32::NAN);
        let goals = [(1, DVec3::X), (2, DVec3::Y)];
        let a = window
            .evidence(
                &Planned::wrists_only(full.clone()),
                0,
                &goals,
                1,
                Timing::Matched.into(),
                0.02,
            )
            .expect("full");
        let b = window
            .evidence(
                &Planned::wrists_only(cut.clone()),
                0,
                &goals,
                1,
                Timing::Matched.into(),
                0.02,
            )
            .expect("cut");
        assert_eq!(a, b);
        assert!(a[0].mean < a[1].mean, "{a:?}");
        assert!(!window.planned_enough(&wrists[..executed * 6], Timing::Clock));
    }

    /// With a body point beside the wrist, each frame's distance is the
    /// Euclidean one over both points' coordinates: by hand, two goals whose plans move the
    /// wrist exactly as observed, one keeping the shoulder where the
    /// observed one goes and one leaving it 3 cm behind; and where no
    /// shoulder is compared, nothing tells them apart.
    #[test]
    fn body_points_count_beside_the_wrist() {
        let observed: Vec<[f64; 3]> = (1..=3).map(|k| [0.02 * k as f64, 0.0, 0.0]).collect();
        let shoulder: Vec<DVec3> = (0..=3)
            .map(|k| DVec3::new(0.0, 0.01 * k as f64, 1.4))
            .collect();
        let window = Window {
            q: 3,
            start: 1,
            state: Vec::new(),
            wrist: 1,
            from: DVec3::ZERO,
            onset: at_rest(),
            observed: observed.clone(),
            at: (1..=3).map(|k| k as f64 / 30.0).collect(),
            points: vec![BodyPoint::Shoulder],
            body: vec![shoulder.clone()],
            hand: PlannedHand::Watched,
        };
        // Two pairs whose right wrists go 2 cm along x a control, as observed.
        let mut plan = straight_plan(3, [0.02, 0.0, 0.0]);
        plan.pairs = 2;
        plan.planned = vec![3, 3];
        plan.wrists = [plan.wrists.clone(), plan.wrists.clone()].concat();
        plan.costs = vec![0.0; 6];
        let behind: Vec<DVec3> = shoulder[1..]
            .iter()
            .map(|p| *p - DVec3::new(0.0, 0.03, 0.0))
            .collect();
        let planned = Planned {
            plan: plan.clone(),
            body: vec![vec![shoulder[1..].to_vec()], vec![behind]],
        };
        let goals = [(3, DVec3::X), (9, DVec3::X)];
        let rows = window
            .evidence(&planned, 0, &goals, 1, Timing::Matched.into(), 0.02)
            .expect("evidence");
        assert!(rows[0].mean < 1e-7, "{rows:?}");
        // Each frame: wrist 0, shoulder 3 cm (any warp costs more than the
        // diagonal), so √(3 · 0.03²).
        let expected = (3.0 * 0.03_f64.powi(2)).sqrt();
        assert!((rows[1].mean - expected).abs() < 1e-12, "{rows:?}");
        let wrist_alone = Window {
            points: Vec::new(),
            body: Vec::new(),
            ..window.clone()
        };
        let rows = wrist_alone
            .evidence(
                &Planned::wrists_only(plan),
                0,
                &goals,
                1,
                Timing::Matched.into(),
                0.02,
            )
            .expect("evidence");
        assert_eq!(rows[0].mean, rows[1].mean);
        // A plan without the points the window compares is an error, not a zero.
        let missing = window.evidence(
            &Planned::wrists_only(planned.plan),
            0,
            &goals,
            1,
            Timing::Matched.into(),
            0.02,
        );
        assert!(missing.is_err_and(|e| e.to_string().contains("no body point 0")));
    }

    #[test]
    fn the_window_open_at_a_stop_is_the_one_the_stop_falls_in() {
        assert_eq!(open_window(10, 35), Some((31, 5)));
        assert_eq!(open_window(10, 31), Some((31, 1)));
        // A stop on a window's last frame ends it: nothing is open.
        assert_eq!(open_window(10, 30), None);
        assert_eq!(open_window(10, 0), None);
        assert_eq!(open_window(1, 7), None);
    }

    /// One pair's plan of `executed` controls: the right wrist `per_control`
    /// further from the origin after each (m), the left at rest.
    fn straight_plan(executed: usize, per_control: [f32; 3]) -> Plan {
        let mut wrists = Vec::new();
        for k in 1..=executed {
            wrists.extend(per_control.map(|x| x * k as f32));
            wrists.extend([0.3, 0.0, 0.0]);
        }
        Plan {
            pairs: 1,
            executed,
            planned: vec![executed],
            wrists,
            final_states: Vec::new(),
            costs: vec![0.0; executed],
            nominals: Vec::new(),
        }
    }

    /// A window open at a stop compares the frames it has with the plan's
    /// stretch over the same span: by hand, observed along x, planned along y
    /// at 2.5 cm per control, matched timing.
    #[test]
    fn a_window_open_at_a_stop_compares_the_frames_it_has() {
        let observed: Vec<[f64; 3]> = (1..=4).map(|k| [0.01 * k as f64, 0.0, 0.0]).collect();
        let window = |frames: usize| Window {
            q: 4,
            start: 1,
            state: Vec::new(),
            wrist: 1,
            from: DVec3::ZERO,
            onset: at_rest(),
            observed: observed[..frames].to_vec(),
            at: (1..=frames).map(|k| k as f64 / 30.0).collect(),
            points: Vec::new(),
            body: Vec::new(),
            hand: PlannedHand::Watched,
        };
        let plan = Planned::wrists_only(straight_plan(8, [0.0, 0.025, 0.0]));
        let goals = [(7, DVec3::Y)];
        let rows = |frames| {
            window(frames)
                .evidence(&plan, 0, &goals, 1, Timing::Matched.into(), 0.02)
                .expect("evidence")
        };
        // Two frames, 1 and 2 cm along x; the plan's first 2 cm of travel at
        // the same fractions: 1 and 2 cm along y. Squared distances 2e-4 and
        // 8e-4 along the diagonal.
        let part = rows(2);
        assert_eq!(
            (part[0].q, part[0].start, part[0].frames, part[0].goal),
            (4, 1, 2, 7)
        );
        assert!((part[0].mean - 0.001_f64.sqrt()).abs() < 1e-7, "{part:?}");
        // The whole window: 2e-4 · (1 + 4 + 9 + 16).
        let whole = rows(4);
        assert_eq!(whole[0].frames, 4);
        assert!((whole[0].mean - 0.006_f64.sqrt()).abs() < 1e-7, "{whole:?}");
        // The part's plan reads no further than the whole's does.
        assert!(window(2).planned_enough(&plan.plan.wrists[..6], Timing::Matched));
    }

    /// Under clock timing with scale κ the frame t seconds in meets the plan
    /// at κ·t: by hand, an observed wrist at 1 cm a frame (30 fps, 0.3 m/s)
    /// against a plan at 1.5 cm a control (20 ms, 0.75 m/s), which at κ = 0.4
    /// lies on it exactly, at κ = 1/3 lags it a little and at κ = 1 runs far
    /// ahead.
    #[test]
    fn a_clock_scale_reads_the_plan_at_the_planners_pace() {
        let window = Window {
            q: 3,
            start: 1,
            state: vec![0.1, 0.2, 3.0, -6.0],
            wrist: 1,
            from: DVec3::ZERO,
            onset: at_rest(),
            observed: (1..=3).map(|k| [0.01 * k as f64, 0.0, 0.0]).collect(),
            at: (1..=3).map(|k| k as f64 / 30.0).collect(),
            points: Vec::new(),
            body: Vec::new(),
            hand: PlannedHand::Watched,
        };
        let plan = Planned::wrists_only(straight_plan(6, [0.015, 0.0, 0.0]));
        let goals = [(4, DVec3::X)];
        let at_scale = |clock_scale| {
            let pace = Pace {
                clock_scale,
                ..Timing::Clock.into()
            };
            window
                .evidence(&plan, 0, &goals, 1, pace, 0.02)
                .expect("evidence")[0]
                .mean
        };
        // Frame k meets the plan 0.015 m × κ·(k/30 s) / 0.02 s = 0.025·κ·k m
        // out; the observed wrist is 0.01·k m out.
        let slow = at_scale(1.0 / 3.0);
        let paper = at_scale(1.0);
        let exact = at_scale(0.4);
        assert!(exact < 1e-9, "{exact}");
        assert!(slow < paper, "{slow} {paper}");
        // The plans cover the window at the planner's pace, and start from
        // the observed velocities at that pace.
        let pace = Pace {
            clock_scale: 0.25,
            ..Timing::Clock.into()
        };
        assert_eq!(pace.planner_seconds(0.4), 0.1);
        assert_eq!(Pace::from(Timing::Matched).planner_seconds(0.4), 0.4);
        let (states, _) = window.pairs(&goals, 2, pace);
        assert_eq!(states, [0.1, 0.2, 12.0, -24.0, 0.1, 0.2, 12.0, -24.0]);
        let (states, _) = window.pairs(&goals, 1, Timing::Matched.into());
        assert_eq!(states, window.state);
        // Its goals are for the wrist it watches (IK's 1, the right), or
        // for either where its plans reach with the nearer.
        let (_, targets) = window.pairs(&goals, 2, pace);
        let right = goal::goal(DVec3::X.as_vec3(), Some(Wrist::Right));
        assert_eq!(targets, [right, right]);
        let mut left = window.clone().planned_with(PlannedHand::Watched);
        left.wrist = 0;
        let (_, targets) = left.pairs(&goals, 1, pace);
        assert_eq!(targets, [goal::goal(DVec3::X.as_vec3(), Some(Wrist::Left))]);
        let (_, targets) = window
            .planned_with(PlannedHand::Nearer)
            .pairs(&goals, 1, pace);
        assert_eq!(targets, [[1.0, 0.0, 0.0, 0.0]]);
    }

    #[test]
    fn a_stop_inside_a_window_counts_its_part_until_the_window_ends() {
        let row = |start, frames, goal, mean| Evidence {
            q: 2,
            start,
            frames,
            goal,
            mean,
            sd: 0.0,
        };
        let ev = [
            row(1, 2, 1, 0.1),
            row(1, 2, 2, 0.2),
            row(3, 1, 1, 0.4),
            row(3, 1, 2, 0.1),
            row(3, 2, 1, 0.1),
            row(3, 2, 2, 0.3),
        ];
        // At frame 3: window 1 and the first frame of window 3.
        assert_eq!(sums_at(&ev, 2, 3, &[1, 2]), vec![0.5, 0.30000000000000004]);
        // At frames 4 and 5: both whole windows, not the part.
        assert_eq!(sums_at(&ev, 2, 4, &[1, 2]), vec![0.2, 0.5]);
        assert_eq!(sums_at(&ev, 2, 5, &[1, 2]), vec![0.2, 0.5]);
        // Another q counts nothing.
        assert_eq!(sums_at(&ev, 3, 5, &[1, 2]), vec![0.0, 0.0]);
    }

    #[test]
    fn the_posterior_multiplies_windows_up_to_the_stop() {
        let row = |start, goal, mean| Evidence {
            q: 2,
            start,
            frames: 2,
            goal,
            mean,
            sd: 0.0,
        };
        let ev = [
            row(1, 1, 0.1),
            row(1, 2, 0.2),
            row(3, 1, 0.1),
            row(3, 2, 0.3),
        ];
        // By frame 2 only the first window counts: exp(−10·0.1) : exp(−10·0.2).
        let p = posterior(&ev, 2, 2, 10.0, &[1, 2]);
        let want = 1.0 / (1.0 + (-1.0_f64).exp());
        assert!((p[0] - want).abs() < 1e-12, "{p:?}");
        // By frame 4 both: exp(−2) : exp(−5).
        let p = posterior(&ev, 2, 4, 10.0, &[1, 2]);
        assert!(
            (p[0] - 1.0 / (1.0 + (-3.0_f64).exp())).abs() < 1e-12,
            "{p:?}"
        );
        // Before any window ends: uniform.
        assert_eq!(posterior(&ev, 2, 1, 10.0, &[1, 2]), vec![0.5, 0.5]);
    }
}

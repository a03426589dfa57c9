//! Where and when the observed reach began, for the planner's paced goals
//! ([`crate::planner::PlanConfig::tempo`]). Inference plans each window from
//! the observed state mid-reach; a reference starting from rest there would
//! brake a wrist already moving. So each window's paced plans follow the
//! reference of a reach begun where the wrist rested: the reach a person
//! heading for that goal would be making by now. Where that reference
//! stands at the window's start is [`ReferencePhase`]'s choice: as long
//! after it lay [`ONSET_DISTANCE`] along as the observed wrist has been
//! going, or as far along as the observed wrist has gone.
//!
//! The onset is found frame by frame ([`OnsetDetector`]), so offline
//! inference and a stream, which keeps only its recent frames, find the same.

use glam::DVec3;

use super::evidence::Pace;
use crate::planner::tempo::min_jerk_phase;
use crate::planner::{Onset, Tempo};

/// How far the active wrist must lie from where it rested before its reach
/// counts as begun, m: beyond what the keypoints' noise moves it (1 cm per
/// axis, `crate::synth`: about 2 cm between a frame and the rest), and
/// under a tenth of a 50 cm reach.
pub const ONSET_DISTANCE: f64 = 0.05;

/// Frames at the recording's start whose mean is where the wrist rests:
/// one frame's noise alone would be a third of [`ONSET_DISTANCE`].
pub const REST_FRAMES: usize = 3;

/// Where a window's paced reference stands at the window's start
/// ([`ObservedOnset::for_goal`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReferencePhase {
    /// As long after it lay [`ONSET_DISTANCE`] along as the observed wrist
    /// has been going since it did: the time since the onset.
    Elapsed,
    /// As far from the rest as the observed wrist has gone. The reference's
    /// law (one minimum-jerk stroke from the rest) is not the actor's (a
    /// walk, then the arm), so by time it lies up to 10 cm ahead of the
    /// observed wrist mid-reach, most for far goals, whose plans then race
    /// to catch up; placed by distance, each goal's reference starts where
    /// the wrist is and moves at the speed a reach to that goal has there.
    /// Under clock timing that is what parts a near target from the one
    /// behind it without leaning to the near one (docs/results.md, seed
    /// agreement: the reference placed by the distance gone).
    #[default]
    Travelled,
}

/// The observed reach's onset as of one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObservedOnset {
    /// Where the wrist rested: its mean over the recording's first
    /// [`REST_FRAMES`] frames, m.
    pub rest: DVec3,
    /// How long before that frame the wrist first lay [`ONSET_DISTANCE`]
    /// from `rest` (linearly between frames), s; `None` while it has not.
    pub moving_for: Option<f64>,
}

impl ObservedOnset {
    /// Where the reference of a paced plan toward `goal` (m), from a window
    /// whose start state has the wrist at `from`, begins ([`Onset`]): from
    /// the rest, and by [`Pace::phase`] either as far along as the observed
    /// reach has been going (in planner seconds, `pace`) plus the time the
    /// reference takes to its first [`ONSET_DISTANCE`], or as far along as
    /// the reference takes to lie as far from the rest as `from` does (at
    /// the goal, where that is as far as the goal or farther); where the
    /// reach has not begun, from `from`, now.
    pub fn for_goal(&self, from: DVec3, goal: DVec3, tempo: Tempo, pace: Pace) -> Onset {
        let Some(moving_for) = self.moving_for else {
            return Onset {
                from: from.as_vec3(),
                elapsed: 0.0,
            };
        };
        let distance = (goal - self.rest).length();
        let phase_at = |gone: f64| min_jerk_phase(gone / distance.max(gone).max(1e-9));
        let elapsed = match pace.phase {
            ReferencePhase::Elapsed => {
                pace.planner_seconds(moving_for)
                    + phase_at(ONSET_DISTANCE) * tempo.duration(distance)
            }
            ReferencePhase::Travelled => {
                phase_at((from - self.rest).length()) * tempo.duration(distance)
            }
        };
        Onset {
            from: self.rest.as_vec3(),
            elapsed: elapsed as f32,
        }
    }
}

/// One wrist's onset, found frame by frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OnsetDetector {
    /// The first frames (time s, wrist m) until the rest is known.
    first: Vec<(f64, DVec3)>,
    rest: Option<DVec3>,
    /// The last frame tested: time, s, and distance from the rest, m.
    previous: Option<(f64, f64)>,
    /// When the wrist first lay [`ONSET_DISTANCE`] from the rest, s.
    crossed: Option<f64>,
}

impl OnsetDetector {
    /// A detector that has seen `frames` (time s, wrist m), in order.
    pub fn over(frames: impl IntoIterator<Item = (f64, DVec3)>) -> OnsetDetector {
        let mut detector = OnsetDetector::default();
        for (time, wrist) in frames {
            detector.push(time, wrist);
        }
        detector
    }

    /// The next frame: the wrist at `wrist` m, `time` s.
    pub fn push(&mut self, time: f64, wrist: DVec3) {
        match self.rest {
            Some(rest) => self.test(rest, time, wrist),
            None => {
                self.first.push((time, wrist));
                if self.first.len() == REST_FRAMES {
                    self.settle();
                }
            }
        }
    }

    /// The onset as of the frame at `now` s (one this detector has seen): a
    /// crossing after it does not count yet. With fewer than
    /// [`REST_FRAMES`] frames seen, the rest is the mean of those there are.
    pub fn at(&self, now: f64) -> ObservedOnset {
        let settled;
        let detector = if self.rest.is_some() {
            self
        } else {
            let mut copy = self.clone();
            copy.settle();
            settled = copy;
            &settled
        };
        ObservedOnset {
            rest: detector.rest.unwrap_or(DVec3::ZERO),
            moving_for: detector
                .crossed
                .filter(|&crossed| crossed <= now)
                .map(|crossed| now - crossed),
        }
    }

    /// Fixes the rest at the mean of the first frames and tests them.
    fn settle(&mut self) {
        let first = std::mem::take(&mut self.first);
        if first.is_empty() {
            return;
        }
        let rest = first.iter().map(|&(_, w)| w).sum::<DVec3>() / first.len() as f64;
        self.rest = Some(rest);
        for (time, wrist) in first {
            self.test(rest, time, wrist);
        }
    }

    fn test(&mut self, rest: DVec3, time: f64, wrist: DVec3) {
        if self.crossed.is_some() {
            return;
        }
        let away = (wrist - rest).length();
        if away >= ONSET_DISTANCE {
            self.crossed = Some(match self.previous {
                Some((before, was)) if away > was => {
                    let share = ((ONSET_DISTANCE - was) / (away - was)).clamp(0.0, 1.0);
                    before + share * (time - before)
                }
                _ => time,
            });
        }
        self.previous = Some((time, away));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inference::Timing;
    use crate::planner::tempo::min_jerk;

    /// At 30 fps: three frames at rest around the origin, then 2 cm a frame
    /// along x: 4 cm at frame 4, 6 cm at frame 5, so the wrist crossed 5 cm
    /// half way between them, 0.15 s in.
    fn frames() -> Vec<(f64, DVec3)> {
        let x = [0.001, -0.001, 0.0, 0.02, 0.04, 0.06, 0.08, 0.10];
        x.iter()
            .enumerate()
            .map(|(f, &x)| (f as f64 / 30.0, DVec3::new(x, 0.0, 0.0)))
            .collect()
    }

    #[test]
    fn the_onset_is_where_the_wrist_first_lay_five_centimetres_from_its_rest() {
        let all = frames();
        let detector = OnsetDetector::over(all.iter().copied());
        let onset = detector.at(all[7].0);
        assert!(onset.rest.length() < 1e-12, "{:?}", onset.rest);
        let crossed = 4.5 / 30.0;
        assert!((onset.moving_for.expect("begun") - (7.0 / 30.0 - crossed)).abs() < 1e-12);
        // As of frame 4 it had not begun: a later crossing does not count.
        assert_eq!(detector.at(all[4].0).moving_for, None);
        // Frame by frame, a detector that has seen fewer frames agrees.
        assert_eq!(
            OnsetDetector::over(all[..6].iter().copied()).at(all[5].0),
            detector.at(all[5].0)
        );
        // Before the rest frames are in, the rest is the mean of those seen.
        let two = OnsetDetector::over(all[..2].iter().copied()).at(all[1].0);
        assert_eq!(
            two,
            ObservedOnset {
                rest: DVec3::ZERO,
                moving_for: None
            }
        );
        // A wrist that starts away from where it then rests never "began".
        let still = OnsetDetector::over((0..10).map(|f| (f as f64, DVec3::Y)));
        assert_eq!(still.at(9.0).moving_for, None);
    }

    /// By hand: a reach to a goal 0.5 m from the rest at tempo 1.3 lasts
    /// 1.3 × 1.15 s; placed by the time since the onset, it lies 5 cm (a
    /// tenth) along at τ with s(τ) = 0.1, and the observed reach has been
    /// going for 0.2 s (0.1 s in planner seconds at a clock scale of 0.5).
    #[test]
    fn a_goal_s_reference_is_as_far_along_as_the_observed_reach() {
        let tempo = Tempo::default();
        let onset = ObservedOnset {
            rest: DVec3::ZERO,
            moving_for: Some(0.2),
        };
        let goal = DVec3::new(0.5, 0.0, 0.0);
        let from = DVec3::new(0.1, 0.0, 0.0);
        let tau = min_jerk_phase(0.1);
        assert!((min_jerk(tau) - 0.1).abs() < 1e-12);
        let by_time = |timing: Timing| Pace {
            phase: ReferencePhase::Elapsed,
            ..timing.into()
        };
        let matched = onset.for_goal(from, goal, tempo, by_time(Timing::Matched));
        assert_eq!(matched.from, glam::Vec3::ZERO);
        assert!((f64::from(matched.elapsed) - (0.2 + tau * 1.3 * 1.15)).abs() < 1e-6);
        let clock = Pace {
            clock_scale: 0.5,
            ..by_time(Timing::Clock)
        };
        let slowed = onset.for_goal(from, goal, tempo, clock);
        assert!((f64::from(slowed.elapsed) - (0.1 + tau * 1.3 * 1.15)).abs() < 1e-6);
        // Placed by the distance gone: the wrist 0.1 m from the rest (a
        // fifth of the way) meets the reference where it lies a fifth
        // along, whatever the time since the onset or the clock's scale.
        let travelled = Pace {
            phase: ReferencePhase::Travelled,
            ..clock
        };
        let by_distance = onset.for_goal(from, goal, tempo, travelled);
        assert_eq!(by_distance.from, glam::Vec3::ZERO);
        let fifth = min_jerk_phase(0.2) * 1.3 * 1.15;
        assert!((f64::from(by_distance.elapsed) - fifth).abs() < 1e-6);
        // Past the goal's distance, at the goal: its reference stands there.
        let beyond = onset.for_goal(DVec3::new(0.0, 0.7, 0.0), goal, tempo, travelled);
        assert!((f64::from(beyond.elapsed) - 1.3 * 1.15).abs() < 1e-6);
        // Not begun: from the window's wrist, now.
        let at_rest = ObservedOnset {
            moving_for: None,
            ..onset
        };
        assert_eq!(
            at_rest.for_goal(from, goal, tempo, Timing::Matched.into()),
            Onset {
                from: from.as_vec3(),
                elapsed: 0.0
            }
        );
    }
}

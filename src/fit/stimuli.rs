//! The fitting's view of a results folder (or of several runs of one
//! experiment, [`Stimuli::load_all`]): per stimulus (a trial shown to
//! observers), stop and model, the **costs** `D` of the shown targets, for
//! every value of the model's discrete parameter, such that the model's
//! posterior is `softmax(−β · D)`:
//!
//! - Distance: the active wrist's distance to each target at the stop, m (θ).
//! - LinH / ParamH: the distance to the extrapolated line / parabola, summed
//!   over the windows ending 0 … α samples before the stop, m (β1 / β2),
//!   for α ∈ 0..=[`Heuristic::FIT_SHIFTS`].
//! - BodyGen: the mean DTW over runs, summed over the windows of q frames
//!   that end by the stop (eq. 2–3), for every q the run planned (β3).
//!
//! These are exactly what `bodygen run` made its posteriors from (tested).

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::Error;
use crate::experiment::run::{
    RunSettings, TrialResult, first_difference, read_settings, read_trials,
};
use crate::heuristics::{Heuristic, summed_distances};
use crate::inference::sums_at;

/// A model family as the fitting sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Family {
    /// The Distance heuristic.
    Distance,
    /// Line extrapolation.
    LinH,
    /// Parabola extrapolation.
    ParamH,
    /// Inverse planning.
    BodyGen,
}

impl Family {
    /// All four, in the order tables list them.
    pub const ALL: [Family; 4] = [
        Family::BodyGen,
        Family::ParamH,
        Family::LinH,
        Family::Distance,
    ];

    /// The name the CLI and tables use.
    pub fn name(self) -> &'static str {
        match self {
            Family::Distance => "distance",
            Family::LinH => "linh",
            Family::ParamH => "paramh",
            Family::BodyGen => "bodygen",
        }
    }

    /// Parses a name.
    pub fn parse(name: &str) -> Result<Family, Error> {
        Family::ALL
            .into_iter()
            .find(|f| f.name() == name.trim())
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "no model \"{name}\": use bodygen, paramh, linh or distance"
                ))
            })
    }

    /// The paper's name of the discrete parameter (fitted by Nelder–Mead).
    pub fn grid_name(self) -> &'static str {
        match self {
            Family::Distance => "-",
            Family::LinH => "alpha1",
            Family::ParamH => "alpha2",
            Family::BodyGen => "q",
        }
    }

    /// The paper's name of the inverse temperature (fitted by Adam).
    pub fn beta_name(self) -> &'static str {
        match self {
            Family::Distance => "theta",
            Family::LinH => "beta1",
            Family::ParamH => "beta2",
            Family::BodyGen => "beta3",
        }
    }
}

/// One stimulus: a trial of the experiment as observers saw it.
#[derive(Clone, Debug)]
pub struct Stimulus {
    /// Trial name.
    pub trial: String,
    /// Condition (environment).
    pub condition: String,
    /// Actor.
    pub actor: String,
    /// True target.
    pub target: usize,
    /// Shown target ids.
    pub shown: Vec<usize>,
    /// `costs[family][grid index][stop index][shown index]`.
    costs: BTreeMap<Family, Vec<Vec<Vec<f64>>>>,
}

impl Stimulus {
    /// The costs of the shown targets under `family` at grid index `g` and stop index `s`.
    pub fn costs(&self, family: Family, g: usize, s: usize) -> &[f64] {
        &self.costs[&family][g][s]
    }
}

/// Every stimulus of a results folder.
#[derive(Clone, Debug)]
pub struct Stimuli {
    /// The experiment's name.
    pub experiment: String,
    /// The experiment's stops.
    pub stops: Vec<f64>,
    /// The stimuli, in the experiment's order.
    pub stimuli: Vec<Stimulus>,
    /// The families the run computed, with their grids of the discrete parameter.
    pub grids: BTreeMap<Family, Vec<usize>>,
}

impl Stimuli {
    /// Reads a results folder (`run.json` and `trials/`).
    pub fn load(results: &Path) -> Result<Stimuli, Error> {
        Stimuli::load_all(&[results])
    }

    /// Reads several results folders of one experiment as one: runs made
    /// apart (one condition each, say, or pooled a condition at a time)
    /// whose settings differ only in the conditions they ran. Their stimuli
    /// follow in the folders' order. Refused: other settings (the first
    /// difference named), a trial in two folders, a folder with no finished
    /// trial.
    pub fn load_all<P: AsRef<Path>>(folders: &[P]) -> Result<Stimuli, Error> {
        let Some(first) = folders.first().map(AsRef::as_ref) else {
            return Err(Error::Usage("no results folder given".into()));
        };
        let settings = read_settings(first)?;
        // What the folders must share: everything but which trials they ran.
        let shared = |s: &RunSettings| {
            let mut s = s.clone();
            s.experiment.conditions.clear();
            s.shard = None;
            s
        };
        let want = shared(&settings);
        let mut trials = Vec::new();
        let mut seen: BTreeMap<String, &Path> = BTreeMap::new();
        for folder in folders.iter().map(AsRef::as_ref) {
            let own = read_settings(folder)?;
            let have = shared(&own);
            if have != want {
                return Err(Error::Invalid(format!(
                    "{} was run with other settings than {} ({}); only runs of one experiment \
                     that differ in their conditions are read together",
                    folder.display(),
                    first.display(),
                    first_difference(&have, &want)
                )));
            }
            let finished = read_trials(folder, &own)?;
            if finished.is_empty() {
                return Err(Error::Invalid(format!(
                    "{}: no finished trials here yet (bodygen run, or run --resume, finishes them)",
                    folder.display()
                )));
            }
            for t in &finished {
                if let Some(other) = seen.insert(t.trial.clone(), folder) {
                    return Err(Error::Invalid(format!(
                        "trial {} is in both {} and {}: give each trial's results once",
                        t.trial,
                        other.display(),
                        folder.display()
                    )));
                }
            }
            trials.extend(finished);
        }
        Stimuli::new(&settings, &trials)
    }

    /// The stimuli of `trials`, run with `settings`.
    pub fn new(settings: &RunSettings, trials: &[TrialResult]) -> Result<Stimuli, Error> {
        let experiment = &settings.experiment;
        let mut grids = BTreeMap::new();
        for m in &settings.models {
            let family = Family::parse(m)?;
            let grid = match family {
                Family::Distance => vec![0],
                Family::LinH | Family::ParamH => (0..=Heuristic::FIT_SHIFTS).collect(),
                Family::BodyGen => experiment.models.bodygen_q.clone(),
            };
            grids.insert(family, grid);
        }
        let stops = experiment.stops.clone();
        let stimuli = trials
            .iter()
            .map(|r| stimulus(r, &stops, &grids))
            .collect::<Result<Vec<_>, Error>>()?;
        Ok(Stimuli {
            experiment: experiment.name.clone(),
            stops,
            stimuli,
            grids,
        })
    }

    /// The families the results hold, in table order.
    pub fn families(&self) -> Vec<Family> {
        Family::ALL
            .into_iter()
            .filter(|f| self.grids.contains_key(f))
            .collect()
    }

    /// The conditions, in the order the stimuli first show them.
    pub fn conditions(&self) -> Vec<String> {
        let mut v: Vec<String> = Vec::new();
        for s in &self.stimuli {
            if !v.contains(&s.condition) {
                v.push(s.condition.clone());
            }
        }
        v
    }

    /// The grid of `family`'s discrete parameter.
    pub fn grid(&self, family: Family) -> &[usize] {
        &self.grids[&family]
    }

    /// The stimulus of `condition`, `actor`, `target`.
    pub fn find(&self, condition: &str, actor: &str, target: usize) -> Option<usize> {
        self.stimuli
            .iter()
            .position(|s| s.condition == condition && s.actor == actor && s.target == target)
    }

    /// The index of stop `stop` (the experiment's value).
    pub fn stop_index(&self, stop: f64) -> Option<usize> {
        self.stops.iter().position(|s| (s - stop).abs() < 1e-9)
    }
}

fn stimulus(
    r: &TrialResult,
    stops: &[f64],
    grids: &BTreeMap<Family, Vec<usize>>,
) -> Result<Stimulus, Error> {
    let shown: Vec<usize> = r.shown.iter().map(|(id, _)| *id).collect();
    let missing = |what: &str| {
        Error::Invalid(format!(
            "trial {}: no {what} in its results; rerun it with this version of bodygen",
            r.trial
        ))
    };
    let mut costs = BTreeMap::new();
    for (&family, grid) in grids {
        let mut per_grid = Vec::new();
        for &g in grid {
            let mut per_stop = Vec::new();
            for &stop in stops {
                let d = match family {
                    Family::BodyGen => {
                        let frame = r
                            .stops
                            .iter()
                            .find(|s| s.stop == stop)
                            .ok_or_else(|| missing(&format!("stop {stop}")))?
                            .frame;
                        sums_at(&r.evidence, g, frame, &shown)
                    }
                    _ => {
                        let e = r
                            .heuristic_evidence
                            .iter()
                            .find(|e| e.stop == stop && e.model == family.name())
                            .ok_or_else(|| {
                                missing(&format!("{} evidence at stop {stop}", family.name()))
                            })?;
                        summed_distances(&e.windows(), g, shown.len())
                    }
                };
                per_stop.push(d);
            }
            per_grid.push(per_stop);
        }
        costs.insert(family, per_grid);
    }
    Ok(Stimulus {
        trial: r.trial.clone(),
        condition: r.environment.clone(),
        actor: r.actor.clone(),
        target: r.target,
        shown,
        costs,
    })
}

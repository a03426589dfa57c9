//! How far each BodyGen window's plans carry the wrist, against how far the
//! observed wrist went and how far each plan's paced reference moved: the
//! check that the plans to the goals of one column (a near target and those
//! behind it) move as fast as a reach to each would, which clock timing
//! reads and matched timing does not.
//!
//! ```sh
//! cargo run --release --example window_travel -- STIMULI/standing-male-t09.csv … \
//!     [--timing clock|matched] [--lead 0.2] [--phase elapsed|travelled] [--all-goals] [--out rows.csv]
//! ```
//!
//! Each recording is named as `bodygen synth` names them,
//! `<environment>-<actor>-t<NN>`; its goals are the true target's column of
//! the fixed 3 × 6 layout (ids `c`, `c + 6`, `c + 12`), or with
//! `--all-goals` all 18. One planner run per (window, goal), the rest at
//! BodyGen's defaults. Printed: over the windows that start after the
//! observed onset and see the wrist move 5 cm or more, the median ratio of
//! the true goal's plan travel and of its reference's to the observed
//! travel; and how often the true goal has the least DTW distance, per
//! window and over each trial's windows up to the 80 % stop. `--out` adds
//! which way the observed and each planned wrist went over each window
//! (`benches/walk_split.py windows` reads it).

use std::path::PathBuf;

use bodygen::Error;
use bodygen::gpu::context::{AdapterRequest, GpuContext};
use bodygen::ik;
use bodygen::inference::{
    BodyGenConfig, BodyPoints, Planned, ReferencePhase, Timing, Window, control_dt, window_pairs,
    window_starts,
};
use bodygen::planner::tempo::min_jerk;
use bodygen::planner::{Pairs, Planner, Wrist};
use bodygen::recording::Recording;
use bodygen::scene::Scene;
use clap::Parser;
use glam::DVec3;

#[derive(Parser)]
struct Args {
    /// Compact CSV recordings, named `<environment>-<actor>-t<NN>.csv`.
    recordings: Vec<PathBuf>,
    /// How plans meet the frames.
    #[arg(long, value_enum, default_value = "clock")]
    timing: TimingArg,
    /// The tempo's lead, s (BodyGen's default when left out).
    #[arg(long)]
    lead: Option<f32>,
    /// Where each window's reference stands at its start (BodyGen's default
    /// when left out).
    #[arg(long, value_enum)]
    phase: Option<PhaseArg>,
    /// Window length, frames.
    #[arg(long, default_value_t = 10)]
    q: usize,
    /// Plan every target of the layout, not only the true target's column.
    #[arg(long)]
    all_goals: bool,
    /// Every (trial, window, goal) row, as CSV.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum TimingArg {
    Clock,
    Matched,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum PhaseArg {
    Elapsed,
    Travelled,
}

/// One (window, goal): travel over the window, m, and the DTW distance.
struct Row {
    trial: String,
    window: usize,
    moving_for: Option<f64>,
    goal: usize,
    truth: usize,
    observed: f64,
    planned: f64,
    reference: f64,
    dtw: f64,
    /// Where the observed and the planned wrist end the window, less where
    /// the window starts, m (world frame): which way each went.
    observed_step: DVec3,
    planned_step: DVec3,
}

fn main() -> Result<(), Error> {
    let args = Args::parse();
    let mut config = BodyGenConfig {
        runs: 1,
        timing: match args.timing {
            TimingArg::Clock => Timing::Clock,
            TimingArg::Matched => Timing::Matched,
        },
        ..BodyGenConfig::default()
    };
    if let Some(phase) = args.phase {
        config.reference_phase = match phase {
            PhaseArg::Elapsed => ReferencePhase::Elapsed,
            PhaseArg::Travelled => ReferencePhase::Travelled,
        };
    }
    let mut tempo = config
        .plan
        .tempo
        .ok_or_else(|| Error::Invalid("BodyGen's default planner has no tempo".into()))?;
    tempo.lead = args.lead.unwrap_or(tempo.lead);
    config.plan.tempo = Some(tempo);
    let ctx = GpuContext::new(&AdapterRequest {
        name: None,
        backends: None,
    })?;
    let mut rows = Vec::new();
    for path in &args.recordings {
        rows.extend(trial_rows(&ctx, path, &config, args.q, args.all_goals)?);
    }
    if let Some(out) = &args.out {
        let mut w = csv::Writer::from_path(out).map_err(|e| Error::Invalid(e.to_string()))?;
        w.write_record([
            "trial",
            "window",
            "moving_for",
            "goal",
            "truth",
            "observed",
            "planned",
            "reference",
            "dtw",
            "observed_dx",
            "observed_dy",
            "observed_dz",
            "planned_dx",
            "planned_dy",
            "planned_dz",
        ])
        .map_err(|e| Error::Invalid(e.to_string()))?;
        for r in &rows {
            w.write_record([
                r.trial.clone(),
                r.window.to_string(),
                r.moving_for.map_or(String::new(), |m| format!("{m:.4}")),
                r.goal.to_string(),
                r.truth.to_string(),
                format!("{:.5}", r.observed),
                format!("{:.5}", r.planned),
                format!("{:.5}", r.reference),
                format!("{:.5}", r.dtw),
                format!("{:.5}", r.observed_step.x),
                format!("{:.5}", r.observed_step.y),
                format!("{:.5}", r.observed_step.z),
                format!("{:.5}", r.planned_step.x),
                format!("{:.5}", r.planned_step.y),
                format!("{:.5}", r.planned_step.z),
            ])
            .map_err(|e| Error::Invalid(e.to_string()))?;
        }
        w.flush().map_err(|e| Error::io(out, e))?;
    }
    summarise(&rows);
    Ok(())
}

/// The rows of one recording's windows up to its 80 % stop.
fn trial_rows(
    ctx: &GpuContext,
    path: &std::path::Path,
    config: &BodyGenConfig,
    q: usize,
    all_goals: bool,
) -> Result<Vec<Row>, Error> {
    let name = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or_default()
        .to_string();
    let parts: Vec<&str> = name.split('-').collect();
    let truth = match parts.as_slice() {
        [_, _, t] => t.strip_prefix('t').and_then(|n| n.parse::<usize>().ok()),
        _ => None,
    }
    .filter(|t| (1..=18).contains(t))
    .ok_or_else(|| {
        Error::Invalid(format!(
            "{}: not named <environment>-<actor>-t<NN>",
            path.display()
        ))
    })?;
    let scene = Scene::load(parts[0], parts[1])?;
    let recording = Recording::load(path, None)?;
    let fit = ik::fit(&scene.model, &recording, &ik::IkOptions::default())?;
    let planner = Planner::with_value_choice(ctx, &scene, &config.plan, &config.value)?;
    let column = (truth - 1) % 6 + 1;
    let ids: Vec<usize> = if all_goals {
        (1..=18).collect()
    } else {
        vec![column, column + 6, column + 12]
    };
    let goals: Vec<(usize, DVec3)> = ids
        .iter()
        .map(|&id| (id, scene.reach_point_of(id)))
        .collect();
    let last = (0.8 * (fit.times.len() - 1) as f64).round() as usize;
    let body = BodyPoints::new(planner.model(), &[])?;
    let dt = control_dt(&planner, &config.plan);
    let tempo = config.plan.tempo.expect("set in main");
    let pace = config.pace();
    let mut rows = Vec::new();
    for (k, start) in window_starts(q, last).into_iter().enumerate() {
        let window =
            Window::of_fit(&fit, start, q, q, &body, config.smoothing).planned_with(config.hand);
        let plan_config = config.window_plan(window.span(), dt, k, goals.len());
        let (states, targets) = window_pairs(&[&window], &goals, 1, pace);
        let onsets = window.onsets(&goals, 1, tempo, pace);
        let pairs = Pairs {
            starts: &states,
            goals: &targets,
            nominals: None,
            onsets: Some(&onsets),
        };
        let (plan, _) = planner.plan_pairs_of(ctx, pairs, &plan_config, None, false)?;
        let wrist = if window.wrist == 1 {
            Wrist::Right
        } else {
            Wrist::Left
        };
        let path = |g: usize| plan.wrist_path(g, wrist);
        let planned = Planned::wrists_only(plan.clone());
        let evidence = window.evidence(&planned, 0, &goals, 1, pace, dt)?;
        let span = window.span();
        let observed_end = DVec3::from_array(*window.observed.last().expect("q ≥ 1 frames"));
        for (g, &(id, point)) in goals.iter().enumerate() {
            let steps = ((span / dt).round() as usize).clamp(1, path(g).len());
            let onset = onsets[g];
            let from = onset.from.as_dvec3();
            let duration = tempo.duration((point - from).length());
            let along = |t: f64| from + (point - from) * min_jerk(t / duration);
            let elapsed = f64::from(onset.elapsed);
            let planned_end = path(g)[steps - 1];
            rows.push(Row {
                trial: name.clone(),
                window: k,
                moving_for: window.onset.moving_for,
                goal: id,
                truth,
                observed: (observed_end - window.from).length(),
                planned: (planned_end - window.from).length(),
                observed_step: observed_end - window.from,
                planned_step: planned_end - window.from,
                reference: (along(elapsed + pace.planner_seconds(span)) - along(elapsed)).length(),
                dtw: evidence[g].mean,
            });
        }
    }
    Ok(rows)
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    if x.is_empty() {
        f64::NAN
    } else {
        x[x.len() / 2]
    }
}

fn summarise(rows: &[Row]) {
    let moving = |r: &Row| r.moving_for.is_some() && r.observed >= 0.05;
    let truth_rows: Vec<&Row> = rows
        .iter()
        .filter(|r| r.goal == r.truth && moving(r))
        .collect();
    let planned = median(truth_rows.iter().map(|r| r.planned / r.observed).collect());
    let reference = median(
        truth_rows
            .iter()
            .map(|r| r.reference / r.observed)
            .collect(),
    );
    // Per window and per trial: whether the true goal has the least DTW.
    let mut windows = std::collections::BTreeMap::<(&str, usize), Vec<&Row>>::new();
    let mut trials = std::collections::BTreeMap::<&str, Vec<&Row>>::new();
    for r in rows {
        windows.entry((&r.trial, r.window)).or_default().push(r);
        trials.entry(&r.trial).or_default().push(r);
    }
    let least = |rs: &[&Row]| -> bool {
        let mut sums = std::collections::BTreeMap::<usize, f64>::new();
        for r in rs {
            *sums.entry(r.goal).or_default() += r.dtw;
        }
        let best = sums
            .iter()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(g, _)| *g);
        best == rs.first().map(|r| r.truth)
    };
    let moving_windows: Vec<&Vec<&Row>> = windows
        .values()
        .filter(|rs| rs.first().is_some_and(|r| r.moving_for.is_some()))
        .collect();
    let windows_least = moving_windows.iter().filter(|rs| least(rs)).count();
    let trials_least = trials.values().filter(|rs| least(rs)).count();
    println!(
        "true goal's travel ÷ observed, median over {} moving windows: plan {planned:.2}, reference {reference:.2}",
        truth_rows.len()
    );
    println!(
        "true goal's DTW least of its goals: {windows_least} of {} windows after the onset; {trials_least} of {} trials, summed to the 80 % stop",
        moving_windows.len(),
        trials.len()
    );
}

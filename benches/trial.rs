//! Criterion bench of BodyGen's evidence for one whole trial on the default
//! adapter (lavapipe in CI): a synthetic standing reach of the male actor to
//! target 10 (75 frames), inverse kinematics done beforehand, every 10-frame
//! window up to the last stop (80 %) planned to all 18 targets × 2 runs with
//! the default settings (K = 64, H = 15, the shipped value ensemble), DTW and
//! the evidence table; the same with each window warm-started from the one
//! before (`bodygen_warm_start`, one call per window); with the shoulder and
//! body centre compared beside the wrist (`bodygen_body_points`); beside
//! them, the same pairs planned for the whole
//! window (what the evidence cost before a pair stopped once its plan held
//! what the evidence reads).

use std::hint::black_box;

use bodygen::gpu::context::{AdapterRequest, GpuContext, describe};
use bodygen::inference::{
    BodyGenConfig, BodyPoint, BodyPoints, Window, control_dt, evidence, executed_for, window_pairs,
    window_starts,
};
use bodygen::planner::{PlanConfig, Planner};
use bodygen::scene::Scene;
use bodygen::synth::{SynthOptions, synthesize};
use criterion::{Criterion, criterion_group, criterion_main};

fn trial(c: &mut Criterion) {
    let ctx = GpuContext::new(&AdapterRequest::default()).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("adapter: {}", describe(&ctx.info));
    let scene = Scene::load("standing", "male").expect("scene");
    let reach = synthesize(
        &scene,
        10,
        &SynthOptions {
            seed: 7,
            ..Default::default()
        },
    )
    .expect("synth");
    let fit = bodygen::ik::fit(&scene.model, &reach.recording, &Default::default()).expect("ik");
    let config = BodyGenConfig::default();
    let planner = Planner::with_value_choice(&ctx, &scene, &config.plan, &config.value)
        .unwrap_or_else(|e| panic!("{e}"));
    let goals: Vec<_> = (1..=18).map(|id| (id, scene.reach_point_of(id))).collect();
    let last = ((fit.times.len() - 1) as f64 * 0.8).round() as usize;
    c.bench_function("bodygen_evidence_one_trial_18_goals", |b| {
        b.iter(|| {
            evidence(&ctx, &planner, &fit, &goals, &[black_box(last)], &config).expect("evidence")
        })
    });
    // Each window planned from the nominals the one before left, one call per window.
    let warm = BodyGenConfig {
        warm_start: true,
        ..config.clone()
    };
    c.bench_function("bodygen_evidence_one_trial_18_goals_warm_start", |b| {
        b.iter(|| {
            evidence(&ctx, &planner, &fit, &goals, &[black_box(last)], &warm).expect("evidence")
        })
    });
    // The shoulder and body centre beside the wrist: the states kept on the
    // device and read back, and each pose's markers on the CPU.
    let body = BodyGenConfig {
        body_points: vec![BodyPoint::Shoulder, BodyPoint::BodyCentre],
        ..config.clone()
    };
    c.bench_function("bodygen_evidence_one_trial_18_goals_body_points", |b| {
        b.iter(|| {
            evidence(&ctx, &planner, &fit, &goals, &[black_box(last)], &body).expect("evidence")
        })
    });
    // The same pairs planned for the whole window, as before pairs stopped
    // once their plan held what the evidence reads (`plan_pairs_until`).
    let q = config.q[0];
    let wrist_alone = BodyPoints::new(&scene.model, &[]).expect("no body points");
    let windows: Vec<Window> = window_starts(q, last)
        .into_iter()
        .map(|t| Window::of_fit(&fit, t, q, q, &wrist_alone, config.smoothing))
        .collect();
    let (states, targets) = window_pairs(
        &windows.iter().collect::<Vec<_>>(),
        &goals,
        config.runs as usize,
        config.pace(),
    );
    let span = windows.iter().map(Window::span).fold(0.0_f64, f64::max);
    let whole = PlanConfig {
        executed: executed_for(span, control_dt(&planner, &config.plan)),
        noise_share: config.noise_share(goals.len()),
        ..config.plan.clone()
    };
    c.bench_function("bodygen_plans_one_trial_18_goals_whole_windows", |b| {
        b.iter(|| {
            planner
                .plan_pairs(&ctx, black_box(&states), &targets, &whole)
                .expect("plan")
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(60));
    targets = trial
}
criterion_main!(benches);

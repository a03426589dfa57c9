//! Criterion benches of the MPPI planner on the default adapter (lavapipe in
//! CI), standing male actor, all 18 targets from the neutral start, K = 256,
//! H = 15 controls of 10 physics steps: one MPPI iteration (with its executed
//! control), and a whole plan of q = 10 executed controls, each without and
//! with the shipped value ensemble at the horizon's end.

use std::hint::black_box;

use bodygen::dynamics::Data;
use bodygen::gpu::context::{AdapterRequest, GpuContext, describe};
use bodygen::planner::{PlanConfig, Planner};
use bodygen::scene::Scene;
use criterion::{Criterion, criterion_group, criterion_main};

fn planner(c: &mut Criterion) {
    let ctx = GpuContext::new(&AdapterRequest::default()).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("adapter: {}", describe(&ctx.info));
    let scene = Scene::load("standing", "male").expect("scene");
    let d = Data::new(&scene.model);
    let starts: Vec<f32> = d.qpos.iter().chain(&d.qvel).map(|&x| x as f32).collect();
    let goals: Vec<[f32; 4]> = scene
        .targets
        .iter()
        .map(|t| t.as_vec3().extend(0.0).to_array())
        .collect();
    let mut group = c.benchmark_group("planner");
    let value = bodygen::value::ValueEnsemble::builtin("male", "standing")
        .expect("shipped")
        .expect("loads");
    for (name, executed, with_value) in [
        ("mppi_iteration_18x256x15", 1, false),
        ("plan_18_goals_q10", 10, false),
        ("mppi_iteration_18x256x15_value", 1, true),
        ("plan_18_goals_q10_value", 10, true),
    ] {
        let config = PlanConfig {
            executed,
            ..PlanConfig::default()
        };
        let planner = Planner::with_value(
            &ctx,
            &scene.model,
            &config,
            0.75,
            with_value.then_some(&value),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        group.bench_function(name, |b| {
            b.iter(|| {
                planner
                    .plan(&ctx, black_box(&starts), &goals, &config)
                    .expect("plan")
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(20));
    targets = planner
}
criterion_main!(benches);

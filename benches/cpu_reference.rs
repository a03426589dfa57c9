//! Criterion benches of the f64 CPU reference on the male actor (standing):
//! one step with and without contacts, and batches of noisy rollouts on one
//! and two threads (throughput in physics steps). `benches/compare_mujoco.py`
//! runs these and MuJoCo's `rollout` side by side.

use std::hint::black_box;

use bodygen::bench::cpu_throughput;
use bodygen::dynamics::{Data, step};
use bodygen::scene::Scene;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

/// Rollouts per batch and steps per rollout of the throughput benches.
const ROLLOUTS: usize = 64;
const HORIZON: usize = 100;

fn actor(contacts: bool) -> bodygen::model::Model {
    let mut model = Scene::load("standing", "male")
        .expect("built-in scene")
        .model;
    model.options.contact = contacts;
    model
}

fn steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("cpu_reference");
    for contacts in [false, true] {
        let model = actor(contacts);
        let mut d = Data::new(&model);
        // A pose with the right hand resting on the table, so contacts are active.
        for (joint, q) in [
            ("platform_y", 0.28),
            ("torso_lean_forward", 0.45),
            ("shoulder_flex_r", 1.1),
        ] {
            d.qpos[model.joint_id(joint).expect("joint")] = q;
        }
        let start = d.clone();
        group.throughput(Throughput::Elements(1));
        let name = if contacts {
            "step_contacts"
        } else {
            "step_no_contacts"
        };
        group.bench_function(name, |b| {
            b.iter_batched_ref(
                || start.clone(),
                |d| step(&model, black_box(d)).expect("step"),
                criterion::BatchSize::SmallInput,
            )
        });
    }
    let model = actor(false);
    for threads in [1, 2] {
        group.throughput(Throughput::Elements((ROLLOUTS * HORIZON) as u64));
        group.bench_function(format!("rollouts_{threads}thread"), |b| {
            b.iter(|| cpu_throughput(&model, ROLLOUTS, HORIZON, threads, 7).expect("rollouts"))
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(4));
    targets = steps
}
criterion_main!(benches);

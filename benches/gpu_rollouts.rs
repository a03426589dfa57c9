//! Criterion bench of the rollout kernel on the default adapter (lavapipe in
//! CI): noisy rollouts of the male actor (standing) with cost accumulation,
//! contacts off and on; throughput in physics steps.

use std::hint::black_box;

use bodygen::dynamics::Data;
use bodygen::gpu::context::{AdapterRequest, GpuContext, describe};
use bodygen::gpu::rollout::{RolloutBatch, RolloutKernel, RolloutSetup};
use bodygen::scene::Scene;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const ROLLOUTS: u32 = 4096;
const HORIZON: u32 = 100;

fn rollouts(c: &mut Criterion) {
    let ctx = GpuContext::new(&AdapterRequest::default()).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("adapter: {}", describe(&ctx.info));
    let mut group = c.benchmark_group("gpu_rollouts");
    group.throughput(Throughput::Elements(u64::from(ROLLOUTS * HORIZON)));
    for contacts in [false, true] {
        let scene = Scene::load("standing", "male").expect("scene");
        let mut model = scene.model;
        model.options.contact = contacts;
        let setup = RolloutSetup::new(&model, &vec![0.3; model.nu()], 0.75).expect("setup");
        let kernel = RolloutKernel::new(&ctx, &setup).unwrap_or_else(|e| panic!("{e}"));
        let start = Data::new(&model);
        let batch = RolloutBatch {
            starts: start
                .qpos
                .iter()
                .chain(&start.qvel)
                .map(|&x| x as f32)
                .collect(),
            goals: vec![scene.targets[0].as_vec3().extend(0.0).to_array()],
            nominal: vec![0.0; HORIZON as usize * model.nu()],
            samples: ROLLOUTS,
            horizon: HORIZON,
            seed: 1,
            weights: [1.0, 0.5, 0.01, 0.001],
            speed_weight: 0.02,
            idle_weight: 0.0,
            path_sample: None,
            final_states: false,
            control_skip: 1,
            starts_per_pair: false,
        };
        let name = if contacts {
            "4096x100_contacts"
        } else {
            "4096x100_no_contacts"
        };
        group.bench_function(name, |b| {
            b.iter(|| {
                kernel
                    .run(&ctx, &setup, black_box(&batch), None)
                    .expect("run")
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(5));
    targets = rollouts
}
criterion_main!(benches);

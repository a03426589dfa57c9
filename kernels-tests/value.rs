//! The value ensemble: its packed form in the kernel's mirror against the
//! plain forward pass, the rollout kernel with a value at the horizon against
//! its mirror and against the ensemble evaluated on the final states, the
//! safetensors files, and the Adam fit on a known function. GPU tests are
//! skipped only with `BODYGEN_SKIP_GPU_TESTS=1`.

use bodygen::dynamics::{Data, kinematics};
use bodygen::gpu::mirror::value::{ensemble_value, pack_features};
use bodygen::gpu::rollout::{RolloutBatch, RolloutKernel, RolloutSetup, Split};
use bodygen::scene::Scene;
use bodygen::train::{TrainConfig, fit, fit_error};
use bodygen::value::{HIDDEN, Mlp, ValueEnsemble, ValueMeta, combine, feature_count, features};
use rand::{Rng, SeedableRng};

mod support;
use support::{device, temp_dir};

/// An ensemble with random weights and scalings for `nv` dofs.
fn random_ensemble(nv: usize, members: usize, kappa: f32, seed: u64) -> ValueEnsemble {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let nf = feature_count(nv);
    let mut v =
        |n: usize, a: f32| -> Vec<f32> { (0..n).map(|_| rng.random_range(-a..a)).collect() };
    let members = (0..members)
        .map(|_| Mlp {
            w1: v(HIDDEN * nf, 0.3),
            b1: v(HIDDEN, 0.5),
            w2: v(HIDDEN * HIDDEN, 0.2),
            b2: v(HIDDEN, 0.5),
            w3: v(HIDDEN, 0.5),
            b3: 0.1,
        })
        .collect();
    ValueEnsemble {
        members,
        feature_mean: v(nf, 0.5),
        feature_std: v(nf, 0.4).iter().map(|s| 0.6 + s).collect(),
        target_mean: 200.0,
        target_std: 60.0,
        target_range: [-1e4, 1e4],
        baseline: 30.0,
        kappa,
        meta: ValueMeta {
            actor: "male".into(),
            environment: "standing".into(),
            horizon: 15,
            control_skip: 10,
            weights: [5.0, 0.1, 0.001, 0.0005],
            speed_weight: 0.5,
            covers: 45,
            notes: vec![("seed".into(), seed.to_string())],
        },
    }
}

#[test]
fn packed_weights_give_the_ensembles_value() {
    for kappa in [0.0, 20.0] {
        let e = random_ensemble(13, 5, kappa, 3);
        let packed = e.pack();
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        for _ in 0..50 {
            let x: Vec<f32> = (0..e.inputs())
                .map(|_| rng.random_range(-1.5..1.5))
                .collect();
            let want = e.value(&x);
            let d = bodygen::value::nearer_distance(&x);
            let got = ensemble_value(&packed, 5, &pack_features(&x), kappa, d);
            assert!(
                (got - want).abs() <= 1e-4 * want.abs().max(1.0),
                "kappa {kappa}: packed {got} vs plain {want}"
            );
        }
    }
}

#[test]
fn the_soft_minimum_lies_between_the_minimum_and_the_mean() {
    let v = [10.0, 12.0, 30.0];
    assert_eq!(combine(&v, 0.0), 52.0 / 3.0);
    let s = combine(&v, 2.0);
    assert!(s > 10.0 && s < 52.0 / 3.0, "{s}");
    // Hand-computed: 10 − 2·ln((1 + e⁻¹ + e⁻¹⁰)/3).
    let want = 10.0 - 2.0 * ((1.0 + (-1.0_f32).exp() + (-10.0_f32).exp()) / 3.0).ln();
    assert!((s - want).abs() < 1e-5, "{s} vs {want}");
    assert!((combine(&v, 1e-3) - 10.0).abs() < 0.01);
}

#[test]
fn safetensors_files_round_trip_and_bad_ones_are_named() {
    let dir = temp_dir("value");
    let path = dir.join("v.safetensors");
    let e = random_ensemble(13, 5, 0.0, 4);
    e.save(&path).expect("save");
    let back = ValueEnsemble::load(&path).expect("load");
    assert_eq!(back, e);
    let bytes = std::fs::read(&path).expect("read");
    let cut = dir.join("cut.safetensors");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("write");
    let err = ValueEnsemble::load(&cut)
        .expect_err("truncated")
        .to_string();
    assert!(
        err.contains("cut.safetensors") && err.contains("safetensors"),
        "{err}"
    );
    let mut nan = e.clone();
    nan.members[2].w2[7] = f32::NAN;
    let err = nan
        .save(&dir.join("nan.safetensors"))
        .expect_err("NaN")
        .to_string();
    assert!(
        err.contains("member2") && err.contains("not finite"),
        "{err}"
    );
    // An ensemble for another body is refused by the kernel's setup.
    let scene = Scene::load("standing", "male").expect("scene");
    let setup = RolloutSetup::new(&scene.model, &vec![0.3; scene.model.nu()], 0.75).expect("setup");
    let err = setup
        .with_value(&random_ensemble(7, 5, 0.0, 5), 1.0)
        .expect_err("7-dof value on a 13-dof body")
        .to_string();
    assert!(err.contains("23 features") && err.contains("35"), "{err}");
}

/// A small batch from two start states to three goals.
fn batch(scene: &Scene) -> RolloutBatch {
    let model = &scene.model;
    let rest = Data::new(model);
    let mut starts: Vec<f32> = rest
        .qpos
        .iter()
        .chain(&rest.qvel)
        .map(|&x| x as f32)
        .collect();
    let mut moving = rest.clone();
    moving.qpos[model.joint_id("shoulder_flex_r").expect("joint")] = 0.7;
    moving.qvel[model.joint_id("elbow_r").expect("joint")] = 1.0;
    starts.extend(moving.qpos.iter().chain(&moving.qvel).map(|&x| x as f32));
    let goals = [1usize, 8, 16]
        .iter()
        .map(|&i| scene.targets[i].as_vec3().extend(0.0).to_array())
        .collect::<Vec<_>>();
    let (horizon, nu) = (12usize, model.nu());
    RolloutBatch {
        nominal: (0..2 * goals.len() * horizon * nu)
            .map(|i| (i as f32 * 0.29).sin() * 0.5)
            .collect(),
        starts,
        goals,
        samples: 5,
        horizon: horizon as u32,
        seed: 77,
        weights: [5.0, 0.1, 0.001, 0.0005],
        speed_weight: 0.5,
        idle_weight: 0.0,
        path_sample: Some(0),
        final_states: true,
        control_skip: 3,
        starts_per_pair: false,
    }
}

#[test]
fn rollouts_add_the_value_at_the_horizon_as_the_mirror_does() {
    let Some(ctx) = device() else { return };
    let scene = Scene::load("obstacle", "male").expect("scene");
    let model = &scene.model;
    let plain = RolloutSetup::new(model, &vec![0.3; model.nu()], 0.75).expect("setup");
    let ensemble = random_ensemble(model.nv(), 5, 0.0, 6);
    let valued = plain.clone().with_value(&ensemble, 0.5).expect("value");
    let batch = batch(&scene);
    let kernel = RolloutKernel::new(&ctx, &valued).expect("kernel");
    let gpu = kernel.run(&ctx, &valued, &batch, None).expect("gpu");
    let mirror = valued.mirror(&batch, Split::WHOLE).expect("mirror");
    let without = plain.mirror(&batch, Split::WHOLE).expect("mirror without");
    // Cut into 5-step dispatches, the value is still added once, at the end.
    let split = kernel
        .run(
            &ctx,
            &valued,
            &batch,
            Some(Split {
                rollouts: 7,
                steps: 5,
            }),
        )
        .expect("split");
    let mut worst = 0.0_f32;
    for (i, (g, c)) in gpu.costs.iter().zip(&mirror.costs).enumerate() {
        assert!(
            (g - c).abs() <= 1e-4 * c.abs().max(1.0),
            "cost {i}: gpu {g} vs mirror {c}"
        );
        assert_eq!(gpu.costs[i], split.costs[i], "cost {i}: split dispatches");
        worst = worst.max((g - c).abs() / c.abs().max(1.0));
    }
    eprintln!("worst relative cost difference, gpu vs mirror: {worst:e}");
    assert_eq!(gpu.finals.len(), mirror.finals.len());
    // The added cost is 0.5 × the ensemble's value of each final state, by the
    // plain f32 forward pass on features from the f64 kinematics.
    let nv = model.nv();
    let (wr, wl) = (
        model.site_id("wrist_r").expect("site"),
        model.site_id("wrist_l").expect("site"),
    );
    let mut d = Data::new(model);
    for r in 0..mirror.costs.len() {
        let state = &mirror.finals[r * 2 * nv..(r + 1) * 2 * nv];
        for j in 0..nv {
            d.qpos[j] = state[j].into();
            d.qvel[j] = state[nv + j].into();
        }
        kinematics(model, &mut d);
        let goal = batch.goals[(r / batch.samples as usize) % batch.goals.len()];
        let goal = glam::DVec3::new(goal[0].into(), goal[1].into(), goal[2].into());
        let x = features(&d.qpos, &d.qvel, d.site_xpos[wr], d.site_xpos[wl], goal);
        let want = 0.5 * ensemble.value(&x);
        let added = mirror.costs[r] - without.costs[r];
        assert!(
            (added - want).abs() <= 1e-3 * want.abs().max(1.0),
            "rollout {r}: added {added}, value {want}"
        );
    }
}

#[test]
fn adam_fits_a_known_smooth_function() {
    // y = 50·sin(x0) + 20·x1·x2 + 10·x3² on 8 inputs (the rest do not matter).
    let mut rng = rand::rngs::StdRng::seed_from_u64(1);
    let f = |x: &[f32]| 50.0 * x[0].sin() + 20.0 * x[1] * x[2] + 10.0 * x[3] * x[3];
    let rows: Vec<Vec<f32>> = (0..1200)
        .map(|_| (0..8).map(|_| rng.random_range(-1.5..1.5)).collect())
        .collect();
    let y: Vec<f32> = rows.iter().map(|r| f(r)).collect();
    let config = TrainConfig {
        epochs: 60,
        members: 3,
        ..TrainConfig::default()
    };
    let e = fit(&rows[..1000], &y[..1000], &config, 1).expect("fit");
    let predicted: Vec<f32> = rows[1000..].iter().map(|r| e.value(r)).collect();
    let err = fit_error(&predicted, &y[1000..]);
    eprintln!("held-out error on a known function: {err:?}");
    assert!(err.relative < 0.25 && err.correlation > 0.97, "{err:?}");
    // Same seed, same weights.
    assert_eq!(
        fit(&rows[..1000], &y[..1000], &config, 1).expect("again"),
        e
    );
}

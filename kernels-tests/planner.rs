//! The MPPI planner on the device against its CPU mirror (same seeds: the
//! noise is regenerated from the counter-based generator on both), and its
//! determinism. Skipped only with `BODYGEN_SKIP_GPU_TESTS=1`.

use bodygen::dynamics::Data;
use bodygen::planner::{PlanConfig, Planner};
use bodygen::scene::Scene;

mod support;
use support::device;

#[test]
fn plan_matches_the_mirror_and_repeats_bit_for_bit() {
    let Some(ctx) = device() else { return };
    for env in ["standing", "obstacle"] {
        let scene = Scene::load(env, "female").expect("scene");
        // A mild temperature: with a sharp one, f32 rounding differences between the
        // device and the mirror pick different winners and the plans part ways.
        let config = PlanConfig {
            samples: 13,
            horizon: 5,
            control_skip: 4,
            executed: 6,
            iterations: 2,
            lambda: 1.0,
            noise: 0.3,
            ..PlanConfig::default()
        };
        let planner =
            Planner::new(&ctx, &scene.model, &config, 0.75).unwrap_or_else(|e| panic!("{e}"));
        let d = Data::new(&scene.model);
        let mut starts: Vec<f32> = d.qpos.iter().chain(&d.qvel).map(|&x| x as f32).collect();
        // A second start, leaning forward.
        let lean = scene.model.joint_id("torso_lean_forward").expect("joint");
        let mut second = starts.clone();
        second[lean] = 0.3;
        starts.extend(second);
        let goals: Vec<[f32; 4]> = [2usize, 9, 16]
            .iter()
            .map(|&i| scene.targets[i].as_vec3().extend(0.0).to_array())
            .collect();
        let gpu = planner
            .plan(&ctx, &starts, &goals, &config)
            .unwrap_or_else(|e| panic!("{e}"));
        let again = planner.plan(&ctx, &starts, &goals, &config).expect("again");
        assert_eq!(gpu, again, "{env}: same seed, same plan");
        let cpu = planner
            .plan_mirror(&starts, &goals, &config)
            .expect("mirror");
        assert_eq!(gpu.wrists.len(), 2 * 3 * 6 * 6);
        for (i, (g, c)) in gpu.wrists.iter().zip(&cpu.wrists).enumerate() {
            assert!(
                g.is_finite() && (g - c).abs() < 1e-3,
                "{env}: wrist value {i}: gpu {g} vs mirror {c}"
            );
        }
        let worst = gpu
            .wrists
            .iter()
            .zip(&cpu.wrists)
            .map(|(g, c)| (g - c).abs())
            .fold(0.0_f32, f32::max);
        let worst_state = gpu
            .final_states
            .iter()
            .zip(&cpu.final_states)
            .map(|(g, c)| (g - c).abs())
            .fold(0.0_f32, f32::max);
        eprintln!(
            "{env}: worst wrist difference {worst:e} m, worst state difference {worst_state:e}"
        );
        let nv = scene.model.nv();
        for (i, (g, c)) in gpu.final_states.iter().zip(&cpu.final_states).enumerate() {
            // Positions within 1 mm or mrad, velocities within 1 cm/s or 10 mrad/s.
            let tol = if i % (2 * nv) < nv { 1e-3 } else { 1e-2 };
            assert!(
                (g - c).abs() < tol,
                "{env}: final state value {i}: {g} vs {c}"
            );
        }
        let other = planner
            .plan(
                &ctx,
                &starts,
                &goals,
                &PlanConfig {
                    seed: 2,
                    ..config.clone()
                },
            )
            .expect("seed 2");
        assert_ne!(
            other.wrists, gpu.wrists,
            "{env}: another seed, another plan"
        );
    }
}

/// Streaming plans one window at a time: a pair planned alone with
/// `noise_offset = i` must give what pair `i` of the bigger call gives, on
/// the device bit for bit and on the mirror.
#[test]
fn a_pair_planned_alone_draws_the_noise_of_its_place_in_a_bigger_call() {
    let Some(ctx) = device() else { return };
    let scene = Scene::load("standing", "male").expect("scene");
    let config = PlanConfig {
        samples: 16,
        horizon: 5,
        control_skip: 4,
        executed: 4,
        iterations: 2,
        ..PlanConfig::default()
    };
    let planner = Planner::new(&ctx, &scene.model, &config, 0.75).unwrap_or_else(|e| panic!("{e}"));
    let d = Data::new(&scene.model);
    let start: Vec<f32> = d.qpos.iter().chain(&d.qvel).map(|&x| x as f32).collect();
    let goals: Vec<[f32; 4]> = [0usize, 4, 4, 11, 17]
        .iter()
        .map(|&i| scene.targets[i].as_vec3().extend(0.0).to_array())
        .collect();
    let starts: Vec<f32> = start.repeat(goals.len());
    let all = planner
        .plan_pairs(&ctx, &starts, &goals, &config)
        .expect("all pairs");
    // The mirror's one start × five goals is the same five pairs.
    let all_mirror = planner
        .plan_mirror(&start, &goals, &config)
        .expect("mirror");
    let per_pair = all.wrists.len() / goals.len();
    // Pairs 1 and 2 share a goal and a start: only their noise tells them apart.
    assert_ne!(
        all.wrists[per_pair..2 * per_pair],
        all.wrists[2 * per_pair..3 * per_pair]
    );
    for i in [0usize, 2, 4] {
        let alone = PlanConfig {
            noise_offset: i as u32,
            ..config.clone()
        };
        let one = planner
            .plan_pairs(&ctx, &start, &goals[i..=i], &alone)
            .expect("one pair");
        assert_eq!(
            one.wrists,
            all.wrists[i * per_pair..(i + 1) * per_pair],
            "pair {i} on the device"
        );
        let mirror = planner
            .plan_mirror(&start, &goals[i..=i], &alone)
            .expect("one pair, mirror");
        assert_eq!(
            mirror.wrists,
            all_mirror.wrists[i * per_pair..(i + 1) * per_pair],
            "pair {i} on the mirror"
        );
    }
}

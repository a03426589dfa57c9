//! Inverse kinematics: the wrists reconstructed from clean and noisy
//! keypoints, a hand kept clear of the table, velocities that follow the true
//! ones, and only the joints allowed to move moving.

use bodygen::dynamics::{Data, kinematics};
use bodygen::ik::{Clearance, IkOptions, Markers, Moving, fit, solve_frame_moving};
use bodygen::recording::joint;
use bodygen::scene::Scene;
use bodygen::synth::Hand;
use glam::DVec3;

mod support;
use support::trial;

#[test]
fn ik_reconstructs_the_wrists() {
    for (env, target) in [("standing", 3), ("obstacle", 16), ("sitting", 7)] {
        let (scene, clean) = trial(env, "female", target, 0.0, 4);
        let w = usize::from(clean.hand == Hand::Right);
        let f = fit(&scene.model, &clean.recording, &IkOptions::default()).expect("ik");
        let off: Vec<f64> = f
            .wrists
            .iter()
            .zip(&clean.wrists)
            .map(|(a, b)| (a[w] - b[w]).length())
            .collect();
        let worst = off.iter().copied().fold(0.0, f64::max);
        let rms = (off.iter().map(|x| x * x).sum::<f64>() / off.len() as f64).sqrt();
        eprintln!(
            "{env}: noise-free wrists {:.1} mm RMS, {:.1} mm at worst",
            rms * 1e3,
            worst * 1e3
        );
        // The smoothness that holds unseen joints still lags fast seen ones a little.
        assert!(
            rms < 3e-3 && worst < 0.015,
            "{env}: noise-free wrists off by {rms} m RMS, up to {worst} m"
        );
        let (_, noisy) = trial(env, "female", target, 0.01, 4);
        let f = fit(&scene.model, &noisy.recording, &IkOptions::default()).expect("ik");
        let errs: Vec<f64> = f
            .wrists
            .iter()
            .zip(&noisy.wrists)
            .map(|(a, b)| (a[w] - b[w]).length_squared())
            .collect();
        let rms = (errs.iter().sum::<f64>() / errs.len() as f64).sqrt();
        assert!(
            rms < 0.02,
            "{env}: wrists with 1 cm keypoint noise are {rms} m RMS off"
        );
        assert_eq!(f.qvel.len(), f.qpos.len());
    }
}

#[test]
fn ik_kept_clear_stops_the_hand_on_the_table_top() {
    let scene = Scene::load("standing", "male").expect("scene");
    let model = &scene.model;
    let markers = Markers::new(model).expect("markers");
    let mut d = Data::new(model);
    kinematics(model, &mut d);
    let clearance = Clearance::from_start(model, &d, 0.01);
    let hand = model.geom_id("hand_r").expect("hand");
    let table = model.geom_id("table_top").expect("table");
    // The right wrist asked 3 cm above the table top (z = 0.75 m), 15 cm in
    // from its edge: the hand, 6 cm beyond it with a 4 cm radius, goes in.
    let goal = DVec3::new(0.2, -0.2, 0.78);
    let every = vec![true; model.nv()];
    let options = IkOptions {
        max_iterations: 400,
        tolerance: 1e-12,
        smoothness: 1e-6,
    };
    let solve = |keep: Option<&Clearance>, d: &mut Data| {
        let mut q = model.qpos0();
        solve_frame_moving(
            model,
            &markers,
            d,
            &mut q,
            &[(joint::R_WRIST, goal, 1.0)],
            &options,
            Moving {
                joints: &every,
                clearance: keep,
            },
        );
        let gap = bodygen::dynamics::contact::separation(model, d, hand, table, 1.0)
            .expect("the hand is near the table");
        (gap, (markers.wrists(d)[1] - goal).length())
    };
    let (free_gap, free_miss) = solve(None, &mut d);
    let (kept_gap, kept_miss) = solve(Some(&clearance), &mut d);
    eprintln!(
        "free: hand {:.1} cm from the table, wrist misses by {:.1} cm; kept clear: {:.1} cm, {:.1} cm",
        free_gap * 100.0,
        free_miss * 100.0,
        kept_gap * 100.0,
        kept_miss * 100.0
    );
    assert!(
        free_gap < -0.02 && free_miss < 0.005,
        "free, the hand goes in"
    );
    // Kept clear, the hand stops about the margin above the top (measured
    // 1.0 cm) and the wrist gives way (6.4 cm short).
    assert!(kept_gap > 0.005, "kept clear: {:.1} mm", kept_gap * 1000.0);
    assert!(clearance.lacking(model, &d) < 0.005);
}

#[test]
fn ik_velocities_follow_the_true_ones() {
    // The planner starts from IK's positions and velocities: a joint the
    // keypoints barely see (the shoulder's rotation while the elbow is
    // straight) must not follow their noise.
    let scene = Scene::load("standing", "female").expect("scene");
    let mut errors: Vec<Vec<f64>> = vec![Vec::new(); scene.model.nv()];
    for target in [2, 9, 16] {
        let (_, t) = trial("standing", "female", target, 0.01, 7);
        let fitted = fit(&scene.model, &t.recording, &IkOptions::default()).expect("ik");
        let truth = bodygen::ik::smoothed_velocities(&fitted.times, &t.qpos);
        for (got, want) in fitted.qvel.iter().zip(&truth) {
            for (j, (g, w)) in got.iter().zip(want).enumerate() {
                errors[j].push((g - w).abs());
            }
        }
    }
    for (j, e) in errors.iter_mut().enumerate() {
        e.sort_by(f64::total_cmp);
        let p95 = e[e.len() * 95 / 100];
        let name = &scene.model.joints[j].name;
        eprintln!("{name}: velocity error p95 {p95:.2}");
        // Slides in m/s, hinges in rad/s; 1 cm keypoint noise at 30 fps (with
        // next to no smoothness a straight arm's rotation is off by 15 rad/s).
        assert!(p95 < 2.5, "{name}: velocity error p95 {p95:.2}");
    }
}

#[test]
fn ik_moves_only_the_joints_it_may() {
    let scene = Scene::load("standing", "male").expect("scene");
    let model = &scene.model;
    let markers = Markers::new(model).expect("markers");
    let mut d = Data::new(model);
    let q0 = model.qpos0();
    d.qpos.copy_from_slice(&q0);
    kinematics(model, &mut d);
    // The left wrist 20 cm forward and up: the left arm alone can do it.
    let goal = markers.wrists(&d)[0] + DVec3::new(0.0, 0.2, 0.2);
    let arm = model.body_id("upper_arm_l").expect("arm");
    let moving: Vec<bool> = model
        .joints
        .iter()
        .map(|j| model.is_in_subtree(j.body, arm))
        .collect();
    let mut q = q0.clone();
    let options = IkOptions {
        max_iterations: 200,
        tolerance: 1e-12,
        smoothness: 1e-8,
    };
    let residual = solve_frame_moving(
        model,
        &markers,
        &mut d,
        &mut q,
        &[(joint::L_WRIST, goal, 1.0)],
        &options,
        Moving {
            joints: &moving,
            clearance: None,
        },
    );
    assert!(residual < 1e-4, "the arm alone reaches: {residual} m");
    for (j, joint) in model.joints.iter().enumerate() {
        if moving[j] {
            continue;
        }
        assert_eq!(q[j], q0[j], "{} is held", joint.name);
    }
    assert!(
        (0..q.len()).any(|j| moving[j] && (q[j] - q0[j]).abs() > 0.1),
        "the arm moved"
    );
}

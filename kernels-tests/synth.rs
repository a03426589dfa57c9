//! The synthetic actor: every target reached in every scene with the idle
//! hand at rest, bodies kept off the table and the panel, and seeded trials
//! that repeat and vary.

use bodygen::dynamics::{Data, kinematics};
use bodygen::ik::{Clearance, Markers};
use bodygen::scene::{ACTORS, ENVIRONMENTS, Scene};
use bodygen::synth::Hand;
use glam::DVec3;

mod support;
use support::{noise_free, trial};

#[test]
fn every_target_is_reached_in_every_scene() {
    // The built-in table: top at z = 0.75 m, 1.4 × 0.7 m about the origin.
    const TABLE_TOP: f64 = 0.75;
    for (env, _) in ENVIRONMENTS {
        for (actor, _) in ACTORS {
            let scene = Scene::load(env, actor).expect("scene");
            let px = scene.model.joint_id("platform_x").expect("slide");
            let py = scene.model.joint_id("platform_y").expect("slide");
            let markers = Markers::new(&scene.model).expect("markers");
            let mut d = Data::new(&scene.model);
            let mut idle_worst = 0.0_f64;
            let mut low_worst = f64::INFINITY;
            for target in 1..=18 {
                let t = noise_free(&scene, target);
                let w = usize::from(t.hand == Hand::Right);
                // Where each wrist would be, carried (translated) by the walk alone.
                let carried: Vec<[DVec3; 2]> = t
                    .qpos
                    .iter()
                    .map(|q| {
                        let mut walked = t.qpos[0].clone();
                        (walked[px], walked[py]) = (q[px], q[py]);
                        d.qpos.copy_from_slice(&walked);
                        kinematics(&scene.model, &mut d);
                        markers.wrists(&d)
                    })
                    .collect();
                // The idle hand rests where it started, carried only by the walk,
                // and the reaching one is never inside or just above the table
                // but at its end.
                for (wrists, carried) in t.wrists.iter().zip(&carried) {
                    idle_worst = idle_worst.max((wrists[1 - w] - carried[1 - w]).length());
                    let hand = wrists[w];
                    if hand.x.abs() < 0.7 && hand.y.abs() < 0.35 {
                        low_worst = low_worst.min(hand.z - TABLE_TOP);
                    }
                }
                let end = t.wrists.last().expect("frames")[w];
                let goal = scene.targets[target - 1] + DVec3::new(0.0, 0.0, 0.05);
                assert!(
                    (end - goal).length() < 0.06,
                    "{env}/{actor} target {target}: wrist ends {end}, goal {goal}"
                );
                if env == "obstacle" && target > 12 {
                    // Wherever the wrist crosses the panel's plane it is above the panel.
                    for p in t.wrists.windows(2).map(|p| (p[0][w], p[1][w])) {
                        if (p.0.y - 0.1) * (p.1.y - 0.1) < 0.0 {
                            assert!(
                                p.0.z.min(p.1.z) > 0.95,
                                "{actor} target {target} crosses the panel at {}",
                                p.0
                            );
                        }
                    }
                }
            }
            eprintln!(
                "{env}/{actor}: the idle wrist strays at most {:.1} cm; the reaching one comes \
                 {:.1} cm above the table at the lowest",
                idle_worst * 100.0,
                low_worst * 100.0
            );
            // Keypoint noise is 1 cm per axis; where the seated body cannot
            // do both exactly, the two wrists share a miss of up to 7.4 cm
            // (sitting female, target 8).
            let idle_allowed = if env == "sitting" { 0.08 } else { 0.04 };
            assert!(
                idle_worst < idle_allowed,
                "{env}/{actor}: the idle wrist strays {:.1} cm from where it rests",
                idle_worst * 100.0
            );
            // Over the table the wrist stays about a hand's thickness up.
            assert!(
                low_worst > 0.04,
                "{env}/{actor}: the wrist comes within {:.1} cm of the table top",
                low_worst * 100.0
            );
        }
    }
}

/// The planner's physics starts from each observed pose: a body inside the
/// table or the panel is thrown off by its contacts (a hand 4 cm into the
/// table's edge flung the arm up 50 cm in 0.1 s), so the synthetic actor
/// keeps every sphere and capsule off the boxes it does not start on. Where
/// the model cannot reach a target clear, the reach goes through, and this
/// names those trials.
#[test]
fn synthetic_bodies_keep_off_the_table_and_the_panel() {
    // (environment, actor): targets reached only through a box (overlapping
    // one by more than 5 mm beyond where the body started), and the most
    // any other trial's body may overlap one, m.
    const EVERY: &[usize] = &[
        1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18,
    ];
    let expected: [(&str, &str, &[usize], f64); 6] = [
        ("standing", "male", &[], 0.001),
        ("standing", "female", &[], 0.001),
        // The seated hands start under the table top's edge; kept clear, they
        // were pushed out below it, so Sitting's frames are posed without
        // clearance (only the end pose is kept clear, where it can be).
        ("sitting", "male", EVERY, 0.0),
        ("sitting", "female", EVERY, 0.0),
        ("obstacle", "male", &[], 0.001),
        // Her legs meet the table before she can lean over the panel.
        ("obstacle", "female", &[13, 15, 16, 17, 18], 0.001),
    ];
    let mut wrong = Vec::new();
    for (env, actor, through, allowed) in expected {
        let scene = Scene::load(env, actor).expect("scene");
        let model = &scene.model;
        let mut d = Data::new(model);
        kinematics(model, &mut d);
        let clearance = Clearance::from_start(model, &d, 0.0);
        let mut found = Vec::new();
        let mut worst = 0.0_f64;
        for target in 1..=18 {
            let t = noise_free(&scene, target);
            let lacking = t.qpos.iter().fold(0.0_f64, |m, q| {
                d.qpos.copy_from_slice(q);
                kinematics(model, &mut d);
                m.max(clearance.lacking(model, &d))
            });
            if lacking > 0.005 {
                found.push(target);
            } else {
                worst = worst.max(lacking);
            }
        }
        eprintln!(
            "{env}/{actor}: through a box {found:?}; the others overlap one by at most {:.1} mm",
            worst * 1000.0
        );
        if found != through {
            wrong.push(format!(
                "{env}/{actor}: through a box {found:?}, not {through:?}"
            ));
        }
        if worst > allowed {
            wrong.push(format!(
                "{env}/{actor}: a body overlaps a box by {:.1} mm",
                worst * 1000.0
            ));
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

#[test]
fn sitting_walks_to_the_far_side_and_trials_vary() {
    let (scene, t) = trial("sitting", "male", 1, 0.0, 1);
    let px = scene.model.joint_id("platform_x").expect("slide");
    let py = scene.model.joint_id("platform_y").expect("slide");
    let (a, b) = (&t.qpos[0], t.qpos.last().expect("frames"));
    let walked = ((b[px] - a[px]).powi(2) + (b[py] - a[py]).powi(2)).sqrt();
    assert!(
        walked > 0.5,
        "the far-left target needs walking ({walked} m)"
    );
    let (_, again) = trial("sitting", "male", 1, 0.0, 1);
    assert_eq!(again.recording, t.recording, "same seed, same trial");
    let (_, other) = trial("sitting", "male", 1, 0.0, 2);
    assert_ne!(
        other.recording.frames.len(),
        t.recording.frames.len(),
        "another seed, another duration"
    );
}

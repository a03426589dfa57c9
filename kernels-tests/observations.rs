//! Observations: recordings (Panoptic and compact, with bad input), the
//! synthetic actor, inverse kinematics and the heuristics' posteriors.

use std::path::{Path, PathBuf};

use bodygen::Error;
use bodygen::dynamics::{Data, kinematics};
use bodygen::heuristics::{Heuristic, active_wrist, posterior};
use bodygen::ik::{Clearance, IkOptions, Markers, Moving, fit, solve_frame_moving};
use bodygen::recording::{Recording, joint};
use bodygen::scene::{ACTORS, ENVIRONMENTS, Scene};
use bodygen::synth::{Hand, SynthOptions, synthesize};
use glam::DVec3;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bodygen-obs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// The default trial to `target` without keypoint noise.
fn noise_free(scene: &Scene, target: usize) -> bodygen::synth::SynthTrial {
    let options = SynthOptions {
        noise: 0.0,
        ..SynthOptions::default()
    };
    synthesize(scene, target, &options)
        .unwrap_or_else(|e| panic!("{}/{}: {e}", scene.environment, scene.actor))
}

fn trial(
    env: &str,
    actor: &str,
    target: usize,
    noise: f64,
    seed: u64,
) -> (Scene, bodygen::synth::SynthTrial) {
    let scene = Scene::load(env, actor).expect("scene");
    let t = synthesize(
        &scene,
        target,
        &SynthOptions {
            hand: Hand::Auto,
            seed,
            noise,
        },
    )
    .expect("synth");
    (scene, t)
}

#[test]
fn panoptic_and_compact_round_trip() {
    let (_, t) = trial("standing", "female", 5, 0.01, 2);
    let dir = temp_dir("roundtrip");
    t.recording
        .write_panoptic(&dir.join("pan"))
        .expect("write panoptic");
    t.recording
        .write_compact(&dir.join("rec.csv"))
        .expect("write compact");
    let pan = Recording::load(&dir.join("pan"), None).expect("read panoptic");
    let compact = Recording::load(&dir.join("rec.csv"), None).expect("read compact");
    assert_eq!(
        compact.frames, t.recording.frames,
        "the compact file is lossless"
    );
    assert_eq!(pan.frames.len(), t.recording.frames.len());
    for (a, b) in pan.frames.iter().zip(&t.recording.frames) {
        assert!((a.time - b.time).abs() < 1e-9);
        for (ja, jb) in a.joints.iter().zip(&b.joints) {
            let (ja, jb) = (ja.expect("joint"), jb.expect("joint"));
            assert!(
                (ja.position - jb.position).length() < 1e-9,
                "cm ↔ m and y-down ↔ z-up are inverse"
            );
        }
    }
}

fn frame(id: i64, joints: &[f64]) -> String {
    let list: Vec<String> = joints.iter().map(|x| x.to_string()).collect();
    format!(r#"{{"id": {id}, "joints19": [{}]}}"#, list.join(","))
}

#[test]
fn panoptic_bodies_missing_joints_dropped_frames_and_bad_files() {
    let dir = temp_dir("panoptic");
    let mut joints = vec![0.0; 76];
    for k in 0..19 {
        joints[4 * k] = k as f64;
        joints[4 * k + 1] = -100.0;
        joints[4 * k + 2] = 50.0;
        joints[4 * k + 3] = 0.9;
    }
    let mut weak = joints.clone();
    weak[4 * joint::R_WRIST + 3] = 0.05;
    let write = |n: u32, body: String| {
        std::fs::write(
            dir.join(format!("body3DScene_{n:08}.json")),
            format!(
                r#"{{"univTime": {}, "bodies": [{body}]}}"#,
                1000.0 + n as f64 * 33.3667
            ),
        )
        .expect("write")
    };
    write(10, format!("{},{}", frame(1, &joints), frame(4, &joints)));
    write(11, format!("{},{}", frame(1, &weak), frame(4, &joints)));
    write(12, frame(4, &joints));
    match Recording::load(&dir, None) {
        Err(Error::Invalid(m)) => assert!(
            m.contains("several bodies") && m.contains("frame 10"),
            "{m}"
        ),
        other => panic!("expected a choice of bodies, got {other:?}"),
    }
    let rec = Recording::load(&dir, Some(1)).expect("body 1");
    assert_eq!(rec.frames.len(), 3);
    assert!((rec.frames[1].time - 0.0333667).abs() < 1e-9);
    let p = rec.frames[0].joints[joint::NECK].expect("neck").position;
    assert!(
        (p - DVec3::new(0.0, 0.5, 1.0)).length() < 1e-12,
        "cm, y down → m, z up: {p}"
    );
    assert!(
        rec.frames[1].joints[joint::R_WRIST].is_none(),
        "low confidence is missing"
    );
    let report = rec.report();
    assert_eq!((report.dropped, report.missing_joints), (1, 1), "{report}");
    std::fs::write(
        dir.join("body3DScene_00000013.json"),
        r#"{"bodies": [{"id": 1, "joints19": [1, 2]}]}"#,
    )
    .expect("write");
    match Recording::load(&dir, Some(1)) {
        Err(Error::Invalid(m)) => assert!(
            m.contains("body3DScene_00000013.json") && m.contains("frame 13") && m.contains("76"),
            "{m}"
        ),
        other => panic!("expected a located error, got {other:?}"),
    }
    std::fs::write(
        dir.join("body3DScene_00000013.json"),
        r#"{"bodies": [{"id": 1, "joints19": "#,
    )
    .expect("write");
    match Recording::load(&dir, Some(1)) {
        Err(Error::Invalid(m)) => assert!(
            m.contains("frame 13") && m.contains("malformed JSON"),
            "{m}"
        ),
        other => panic!("expected a located error, got {other:?}"),
    }
    let empty = temp_dir("empty");
    assert!(Recording::load(&empty, None).is_err());
}

#[test]
fn compact_file_errors_name_the_line() {
    let (_, t) = trial("standing", "male", 1, 0.0, 1);
    let dir = temp_dir("compact");
    let path = dir.join("rec.csv");
    t.recording.write_compact(&path).expect("write");
    let text = std::fs::read_to_string(&path).expect("read");
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[3] = lines[3].replacen(',', ",x", 3);
    std::fs::write(&path, lines.join("\n")).expect("write");
    match Recording::load(&path, None) {
        Err(Error::Csv { line, message, .. }) => assert!(
            line == 4 && message.contains("not a number"),
            "{line}: {message}"
        ),
        other => panic!("expected a located CSV error, got {other:?}"),
    }
}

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

#[test]
fn heuristics_grow_surer_of_the_true_target_as_the_reach_unfolds() {
    let scene = Scene::load("standing", "male").expect("scene");
    let models = [
        Heuristic::Distance { theta: 10.0 },
        Heuristic::LinH {
            history: 5,
            shifts: 2,
            beta: 10.0,
        },
        Heuristic::ParamH {
            history: 8,
            shifts: 2,
            beta: 10.0,
            extrapolate: 1.0,
        },
    ];
    for h in models {
        let (mut early, mut late) = (0.0, 0.0);
        for target in 1..=18 {
            let t = synthesize(
                &scene,
                target,
                &SynthOptions {
                    seed: 9,
                    ..SynthOptions::default()
                },
            )
            .expect("synth");
            let f = fit(&scene.model, &t.recording, &IkOptions::default()).expect("ik");
            let n = f.times.len();
            let prob = |fraction: f64| {
                let stop = ((n - 1) as f64 * fraction).round() as usize;
                let w = active_wrist(&f.wrists[..=stop]);
                let path: Vec<DVec3> = f.wrists.iter().map(|x| x[w]).collect();
                posterior(
                    &h.log_likelihoods(&path, &f.times, stop, &scene.targets)
                        .expect("ll"),
                )[target - 1]
            };
            early += prob(0.35) / 18.0;
            late += prob(0.8) / 18.0;
        }
        assert!(
            late > early && late > 2.0 / 18.0,
            "{}: mean P(true target) {early:.3} at 35 %, {late:.3} at 80 %",
            h.name()
        );
    }
}

#[test]
fn cli_synth_and_infer() {
    let dir = temp_dir("cli");
    let exe = env!("CARGO_BIN_EXE_bodygen");
    let run = |args: &[&str]| {
        std::process::Command::new(exe)
            .args(args)
            .output()
            .expect("run")
    };
    let s = |p: &Path| p.to_str().expect("utf8").to_string();
    let o = run(&[
        "synth",
        "--scene",
        "obstacle",
        "--actor",
        "female",
        "--target",
        "15",
        "--seed",
        "3",
        "--out",
        &s(&dir),
        "--svg",
        &s(&dir.join("paths.svg")),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        dir.join("obstacle-female-t15").is_dir() && dir.join("obstacle-female-t15.csv").is_file()
    );
    let out = dir.join("post.csv");
    let rec = dir.join("obstacle-female-t15");
    let o = run(&[
        "infer",
        "--scene",
        "obstacle",
        "--actor",
        "female",
        "--recording",
        &s(&rec),
        "--models",
        "distance,linh,paramh",
        "--out",
        &s(&out),
        "--svg",
        &s(&dir.join("post.svg")),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = std::fs::read_to_string(&out).expect("posterior");
    assert_eq!(table.lines().count(), 1 + 3 * 5 * 18);
    for stop in ["0.2", "0.8"] {
        for model in ["distance", "linh", "paramh"] {
            let total: f64 = table
                .lines()
                .filter(|l| l.starts_with(&format!("{stop},")) && l.contains(&format!(",{model},")))
                .map(|l| {
                    l.rsplit(',')
                        .next()
                        .and_then(|p| p.parse::<f64>().ok())
                        .unwrap_or(0.0)
                })
                .sum();
            assert!(
                (total - 1.0).abs() < 1e-4,
                "{model} at {stop}: probabilities sum to {total}"
            );
        }
    }
    assert!(
        std::fs::read_to_string(dir.join("post.svg"))
            .expect("svg")
            .contains("paramh")
    );
    let o = run(&[
        "infer",
        "--recording",
        &s(&rec),
        "--models",
        "bogus",
        "--out",
        &s(&out),
    ]);
    assert!(
        !o.status.success() && String::from_utf8_lossy(&o.stderr).contains("no model \"bogus\"")
    );
    let o = run(&["infer", "--recording", "no/such/dir", "--out", &s(&out)]);
    assert!(!o.status.success());
}

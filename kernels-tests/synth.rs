//! The synthetic actor: every target reached in every scene with the idle
//! hand at rest, bodies kept off the table and the panel, and seeded trials
//! that repeat and vary; its stimulus set as the command line writes it; and
//! the positive control, the set made by the planner (`--source planner`).

use std::path::Path;

use bodygen::dynamics::{Data, kinematics};
use bodygen::ik::{Clearance, Markers};
use bodygen::recording::{PANOPTIC_FPS, Recording, joint};
use bodygen::scene::{ACTORS, ENVIRONMENTS, Scene};
use bodygen::synth::{EndScatter, Hand, trial_seed};
use glam::DVec3;

mod support;
use support::{bodygen, bodygen_ok, gpu_tests_skipped, noise_free, s, temp_dir, trial};

#[test]
fn every_target_is_reached_in_every_scene() {
    // The built-in table: top at z = 0.75 m, 1.4 × 0.7 m about the origin.
    const TABLE_TOP: f64 = 0.75;
    for (env, _) in ENVIRONMENTS {
        for (actor, _) in ACTORS {
            let scene = Scene::load(env, actor).expect("scene");
            let px = scene.model.joint_id("platform_x").expect("slide");
            let py = scene.model.joint_id("platform_y").expect("slide");
            let yaw = scene.model.joint_id("platform_yaw").expect("turn");
            let markers = Markers::new(&scene.model).expect("markers");
            let mut d = Data::new(&scene.model);
            let mut idle_worst = 0.0_f64;
            let mut idle_rise = 0.0_f64;
            let mut low_worst = f64::INFINITY;
            for target in 1..=18 {
                let t = noise_free(&scene, target);
                let w = usize::from(t.hand == Hand::Right);
                // Where each wrist would be, carried by the walk alone:
                // translated, and turned on a walk round the table.
                let carried: Vec<[DVec3; 2]> = t
                    .qpos
                    .iter()
                    .map(|q| {
                        let mut walked = t.qpos[0].clone();
                        (walked[px], walked[py]) = (q[px], q[py]);
                        if t.round_walk.is_some() {
                            walked[yaw] = q[yaw];
                        }
                        d.qpos.copy_from_slice(&walked);
                        kinematics(&scene.model, &mut d);
                        markers.wrists(&d)
                    })
                    .collect();
                // The idle hand rests where it started, carried only by the walk
                // (and lifted over what it is carried over: the seated hands
                // hang beside the chair's seat), and the reaching one is never
                // inside or just above the table but at its end.
                for (wrists, carried) in t.wrists.iter().zip(&carried) {
                    let stray = wrists[1 - w] - carried[1 - w];
                    idle_worst = idle_worst.max(stray.with_z(0.0).length());
                    idle_rise = idle_rise.max(stray.z);
                    let hand = wrists[w];
                    if hand.x.abs() < 0.7 && hand.y.abs() < 0.35 {
                        low_worst = low_worst.min(hand.z - TABLE_TOP);
                    }
                }
                let end = t.wrists.last().expect("frames")[w];
                // The end point scatters about the reach point (EndScatter:
                // 4 cm along a 50 cm reach); the wrist ends where it was sent.
                let goal = t.goal;
                let aim = Scene::reach_point(scene.targets[target - 1]);
                assert!(
                    (goal - aim).length() < 0.2,
                    "{env}/{actor} target {target}: sent to {goal}, {aim} aimed at"
                );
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
                "{env}/{actor}: the idle wrist strays at most {:.1} cm sideways and rises \
                 {:.1} cm; the reaching one comes {:.1} cm above the table at the lowest",
                idle_worst * 100.0,
                idle_rise * 100.0,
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
            // Seated, the hanging hand's depth below the wrist (11 cm) and air.
            let rise_allowed = if env == "sitting" { 0.13 } else { 0.04 };
            assert!(
                idle_rise < rise_allowed,
                "{env}/{actor}: the idle wrist rises {:.1} cm",
                idle_rise * 100.0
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

/// The most any pose of `qpos` lacks of `clearance`, m (`d` is scratch).
fn deepest_overlap(
    clearance: &Clearance,
    model: &bodygen::model::Model,
    d: &mut Data,
    qpos: &[Vec<f64>],
) -> f64 {
    qpos.iter().fold(0.0_f64, |m, q| {
        d.qpos.copy_from_slice(q);
        kinematics(model, d);
        m.max(clearance.lacking(model, d))
    })
}

/// The planner's physics starts from each observed pose: a body inside the
/// table or the panel is thrown off by its contacts (a hand 4 cm into the
/// table's edge flung the arm up 50 cm in 0.1 s), so the synthetic actor
/// keeps every sphere and capsule off the boxes it does not start on, in
/// every frame of every Experiment 1 stimulus (`synth --experiment exp1`'s
/// seeds, and those of another stimulus set): an end point whose frames do
/// not keep clear is drawn again, and the body walks round the table where
/// a target is reached clear only from another side of it. Where the model
/// could not reach a target clear, the reach would go through, and this
/// names those trials: none.
#[test]
fn synthetic_bodies_keep_off_the_table_and_the_panel() {
    // (environment, actor): the targets that may be reached only through a
    // box (a frame overlapping one by more than 5 mm beyond where the body
    // started), and the most any other trial's body may overlap one, m.
    let expected: [(&str, &str, &[usize], f64); 6] = [
        ("standing", "male", &[], 0.001),
        ("standing", "female", &[], 0.001),
        // The far left corner from the chair, where the seated chest met the
        // table's near edge before the wrist was there, is reached from the
        // table's left end, walking round its corner.
        ("sitting", "male", &[], 0.004),
        ("sitting", "female", &[], 0.004),
        ("obstacle", "male", &[], 0.001),
        ("obstacle", "female", &[], 0.002),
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
        let mut elsewhere = Vec::new();
        let mut overlap = |stimuli: u64, target: usize| {
            let (_, t) = trial(env, actor, target, 0.0, trial_seed(stimuli, target));
            deepest_overlap(&clearance, model, &mut d, &t.qpos)
        };
        for target in 1..=18 {
            let lacking = overlap(1, target);
            if lacking > 0.005 {
                found.push(target);
            } else {
                worst = worst.max(lacking);
            }
            // Another stimulus set, whose first drawn end points took three
            // seated bodies into the table or the chair's back.
            if overlap(4, target) > 0.005 {
                elsewhere.push(target);
            }
        }
        if !elsewhere.is_empty() {
            wrong.push(format!(
                "{env}/{actor}: stimulus set 4 goes through a box in targets {elsewhere:?}"
            ));
        }
        eprintln!(
            "{env}/{actor}: through a box {found:?}; the others overlap one by at most {:.1} mm",
            worst * 1000.0
        );
        if !found.iter().all(|t| through.contains(t)) {
            wrong.push(format!(
                "{env}/{actor}: through a box {found:?}; only {through:?} may be"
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

/// People's hand paths are nearly straight (Morasso 1981; Flash & Hogan
/// 1985) and people step towards what they reach for: standing, the
/// reaching wrist of every Experiment 1 trial sets off within 15° of the
/// line to where it was sent (the wrist where joint-space interpolation put
/// it set off up to 35° off), and the walk heads along that line (the
/// least-moving pose stepped up to 80° off it). So do the Obstacle trials
/// in front of the panel; behind it, a walk along the line takes the body
/// into the panel or the table for some targets, and it steps around.
/// Seated, the line runs into the table and the walk goes along it; the
/// hand rises over the table's edge first.
#[test]
fn reaching_hands_head_for_their_goal_and_the_walk_steps_towards_it() {
    let mut wrong = Vec::new();
    for (env, targets) in [("standing", 1..=18), ("obstacle", 1..=12)] {
        for (actor, _) in ACTORS {
            let mut worst_heading = 0.0_f64;
            let mut worst_walk = 0.0_f64;
            for target in targets.clone() {
                let (scene, t) = trial(env, actor, target, 0.0, trial_seed(1, target));
                let px = scene.model.joint_id("platform_x").expect("slide");
                let py = scene.model.joint_id("platform_y").expect("slide");
                let w = usize::from(t.hand == Hand::Right);
                let start = t.wrists[0][w];
                let line = (t.goal - start).with_z(0.0);
                let angle = |v: DVec3| v.with_z(0.0).angle_between(line).to_degrees();
                for d in [0.1, 0.2] {
                    let at = t
                        .wrists
                        .iter()
                        .map(|p| p[w] - start)
                        .find(|v| v.with_z(0.0).length() >= d)
                        .expect("the wrist travels 20 cm");
                    worst_heading = worst_heading.max(angle(at));
                }
                let (a, b) = (&t.qpos[0], t.qpos.last().expect("frames"));
                let walk = DVec3::new(b[px] - a[px], b[py] - a[py], 0.0);
                if walk.length() > 0.05 {
                    worst_walk = worst_walk.max(angle(walk));
                }
            }
            eprintln!(
                "{env}/{actor}, targets {targets:?}: the wrist sets off at most {worst_heading:.1}° \
                 off the line to its goal; the walk heads at most {worst_walk:.1}° off it"
            );
            if worst_heading > 15.0 || worst_walk > 10.0 {
                wrong.push(format!(
                    "{env}/{actor}: wrist {worst_heading:.1}°, walk {worst_walk:.1}° off the line"
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

/// Seated at the table's right end, the chest meets the table's near edge
/// before the wrist reaches the far left corner (target 13), wherever its
/// end point was drawn; the body walks round the table's corners and turns
/// to face another side of it, from where the corner is a short reach, as a
/// person gets up and walks round. Every frame keeps the body off the boxes
/// and the wrist ends where it was sent, with the Experiment 1 stimuli's
/// seed (which must walk round) and others (which may find an end point
/// reached from the near side).
#[test]
fn seated_bodies_walk_round_the_table_to_its_far_left_corner() {
    // The built-in table's footprint: 1.4 × 0.7 m about the origin.
    let off_the_table = |p: &glam::DVec2| p.x.abs() > 0.7 || p.y.abs() > 0.35;
    for (actor, _) in ACTORS {
        for stimuli in [1, 2, 7] {
            let seed = trial_seed(stimuli, 13);
            let (scene, t) = trial("sitting", actor, 13, 0.0, seed);
            let model = &scene.model;
            let yaw = model.joint_id("platform_yaw").expect("turn");
            match &t.round_walk {
                Some(path) => {
                    let walked: f64 = path.windows(2).map(|s| (s[1] - s[0]).length()).sum();
                    // The far way round is 1.6 m longer than the near one.
                    assert!(
                        path.iter().all(off_the_table) && walked < 3.0,
                        "{actor}, seed {seed}: walked {path:.2?} ({walked:.2} m)"
                    );
                    let turned =
                        (t.qpos.last().expect("frames")[yaw] - t.qpos[0][yaw]).to_degrees();
                    let off_square = (turned / 90.0 - (turned / 90.0).round()).abs() * 90.0;
                    assert!(
                        turned.abs() > 45.0 && off_square < 1.0,
                        "{actor}, seed {seed}: turned {turned:.1}°, not to face a side of the table"
                    );
                }
                None => assert!(stimuli != 1, "{actor}, seed {seed}: the walk goes straight"),
            }
            let mut d = Data::new(model);
            kinematics(model, &mut d);
            let clearance = Clearance::from_start(model, &d, 0.0);
            let worst = deepest_overlap(&clearance, model, &mut d, &t.qpos);
            assert!(
                worst < 0.004,
                "{actor}, seed {seed}: the body overlaps a box by {:.1} mm",
                worst * 1000.0
            );
            let w = usize::from(t.hand == Hand::Right);
            let miss = (t.wrists.last().expect("frames")[w] - t.goal).length();
            assert!(
                miss < 0.03,
                "{actor}, seed {seed}: the wrist ends {miss:.3} m from its goal"
            );
        }
    }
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

/// Every file under `dir` (relative path → bytes), sorted.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("folder") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let rel = path.strip_prefix(dir).expect("under").display().to_string();
                out.push((rel, std::fs::read(&path).expect("file")));
            }
        }
    }
    out.sort();
    out
}

/// A manifest's header and its rows, each cell by column name.
fn manifest(dir: &Path) -> (String, Vec<std::collections::HashMap<String, String>>) {
    let text = std::fs::read_to_string(dir.join("manifest.csv")).expect("manifest");
    let mut lines = text.lines();
    let header = lines.next().expect("header").to_string();
    let names: Vec<String> = header.split(',').map(str::to_string).collect();
    let rows = lines
        .map(|l| {
            names
                .iter()
                .cloned()
                .zip(l.split(',').map(str::to_string))
                .collect()
        })
        .collect();
    (header, rows)
}

/// The stimulus set of the synthetic actor is what it was: `--source actor`
/// is the default, its trials (`--trials` picks some) are the single reaches
/// `bodygen synth` makes with the trial's seed, byte for byte, and its
/// manifest keeps its columns; the planner's settings are refused without
/// `--source planner`.
#[test]
fn the_actor_source_is_unchanged() {
    let dir = temp_dir("actor-set");
    let (default, actor, single) = (dir.join("default"), dir.join("actor"), dir.join("single"));
    let trials = "standing-male-t03,obstacle-female-t15";
    let set = |out: &Path, extra: &[&str]| {
        let mut args = vec![
            "synth",
            "--experiment",
            "exp1",
            "--trials",
            trials,
            "--out",
            s(out),
        ];
        args.extend(extra);
        bodygen_ok(&args);
    };
    set(&default, &[]);
    set(&actor, &["--source", "actor"]);
    assert_eq!(
        files(&default),
        files(&actor),
        "--source actor is the default"
    );
    for (env, actor_name, target) in [("standing", "male", "3"), ("obstacle", "female", "15")] {
        let seed = format!("{}", 1000 + target.parse::<u64>().expect("target"));
        bodygen_ok(&[
            "synth",
            "--scene",
            env,
            "--actor",
            actor_name,
            "--target",
            target,
            "--seed",
            &seed,
            "--out",
            s(&single),
        ]);
    }
    let set_files: Vec<_> = files(&default)
        .into_iter()
        .filter(|(name, _)| name.contains("-t"))
        .collect();
    assert_eq!(
        set_files,
        files(&single),
        "the set's trials are the single reaches"
    );
    let (header, rows) = manifest(&default);
    assert_eq!(
        header,
        "name,environment,actor,target,hand,frames,duration_s,seed"
    );
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1]["name"], "obstacle-female-t15");
    let o = bodygen(&[
        "synth",
        "--experiment",
        "exp1",
        "--restarts",
        "2",
        "--out",
        s(&dir),
    ]);
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && said.contains("--source planner"),
        "{said}"
    );
    let o = bodygen(&[
        "synth",
        "--experiment",
        "exp1",
        "--trials",
        "standing-male-t19",
        "--out",
        s(&dir),
    ]);
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && said.contains("standing-male-t19"),
        "{said}"
    );
}

/// `bodygen synth --source planner` of the standing male's targets 3 and 5
/// into `dir`: one run of K = 64, one MPPI iteration, `executed` controls,
/// no keypoint noise, and `extra` flags (otherwise the planner of BodyGen's
/// inference: at people's pace).
fn planned_set(dir: &Path, executed: u32, extra: &[&str]) {
    planned_set_of(dir, "standing-male-t03,standing-male-t05", executed, extra);
}

/// [`planned_set`] of the trials `trials` (comma-separated names).
fn planned_set_of(dir: &Path, trials: &str, executed: u32, extra: &[&str]) {
    let executed = executed.to_string();
    let mut args = vec![
        "synth",
        "--experiment",
        "exp1",
        "--source",
        "planner",
        "--trials",
        trials,
        "--samples",
        "64",
        "--restarts",
        "1",
        "--iterations",
        "1",
        "--executed",
        &executed,
        "--noise",
        "0",
        "--out",
        s(dir),
    ];
    args.extend(extra);
    bodygen_ok(&args);
}

/// The positive control on a small case (the standing male's targets 3 and
/// 5, one run of K = 64 of `bodygen plan`'s racing planner, 40 controls, no
/// keypoint noise): both recordings
/// read back as the manifest says (frames, duration); they stand still for
/// 0.3 s; 0.2 s before they end the reach arrives, its wrist within 5 cm of
/// the reach point (or 2 cm of the closest approach the manifest gives), and
/// it ends within 10 cm of it; the reaching hand is the synthetic actor's
/// for the target, and the wrist that came nearer. A trial asked for alone
/// is the same, byte for byte, as beside another.
#[test]
fn the_planner_makes_a_positive_control() {
    if gpu_tests_skipped() {
        return;
    }
    let dir = temp_dir("planned-set");
    let executed = 40;
    planned_set(&dir, executed, &["--planner", "plan"]);
    let alone = temp_dir("planned-alone");
    planned_set_of(
        &alone,
        "standing-male-t05",
        executed,
        &["--planner", "plan"],
    );
    let trial_files = |d: &Path| -> Vec<_> {
        files(d)
            .into_iter()
            .filter(|(name, _)| name.contains("-t05"))
            .collect()
    };
    assert!(!trial_files(&alone).is_empty());
    assert_eq!(
        trial_files(&alone),
        trial_files(&dir),
        "target 5 planned alone and beside target 3"
    );
    let (header, rows) = manifest(&dir);
    assert_eq!(
        header,
        "name,environment,actor,target,hand,frames,duration_s,seed,closest_cm,reached"
    );
    assert_eq!(rows.len(), 2);
    let scene = Scene::load("standing", "male").expect("scene");
    let dt = 1.0 / PANOPTIC_FPS;
    for row in &rows {
        let name = &row["name"];
        let target: usize = row["target"].parse().expect("target");
        let frames: usize = row["frames"].parse().expect("frames");
        let duration: f64 = row["duration_s"].parse().expect("duration");
        let closest = row["closest_cm"].parse::<f64>().expect("closest") / 100.0;
        assert_eq!(row["reached"], (closest <= 0.05).to_string(), "{name}");
        let panoptic = Recording::load(&dir.join(name), None).expect("panoptic");
        let compact = Recording::load(&dir.join(format!("{name}.csv")), None).expect("csv");
        for r in [&panoptic, &compact] {
            assert_eq!(r.frames.len(), frames, "{name}: frames");
            assert!((r.duration() - duration).abs() < 1e-3, "{name}: duration");
        }
        // 0.3 s before, at least one control, 0.2 s after, at most every control.
        assert!(
            duration >= 0.5 && duration <= 0.5 + f64::from(executed) * 0.02 + dt,
            "{name}: {duration} s"
        );
        let wrist = |f: &bodygen::recording::Frame, j: usize| f.joints[j].expect("wrist").position;
        let side = match bodygen::synth::side_hand(&scene, target).expect("a hand") {
            bodygen::synth::Hand::Left => "left",
            _ => "right",
        };
        assert_eq!(row["hand"], side, "{name}: the synthetic actor's hand");
        let reaching = if row["hand"] == "right" {
            joint::R_WRIST
        } else {
            joint::L_WRIST
        };
        let idle = if row["hand"] == "right" {
            joint::L_WRIST
        } else {
            joint::R_WRIST
        };
        let goal = scene.reach_point_of(target);
        let start = wrist(&compact.frames[0], reaching);
        for f in compact.frames.iter().take_while(|f| f.time < 0.3 - 1e-9) {
            assert!(
                (wrist(f, reaching) - start).length() < 1e-9,
                "{name}: still at {}",
                f.time
            );
        }
        let distance = |f: &bodygen::recording::Frame| (wrist(f, reaching) - goal).length();
        let end = distance(compact.frames.last().expect("frames"));
        // The reach arrived 0.2 s before the recording ends (to within a
        // frame, the duration being whole frames): the frames about then.
        let arrived = compact
            .frames
            .iter()
            .filter(|f| (f.time - (duration - 0.2)).abs() <= 1.5 * dt)
            .map(distance)
            .fold(f64::INFINITY, f64::min);
        let nearest = |j: usize| {
            compact
                .frames
                .iter()
                .map(|f| (wrist(f, j) - goal).length())
                .fold(f64::INFINITY, f64::min)
        };
        eprintln!(
            "{name}: {frames} frames ({duration} s), the {} wrist {:.1} cm from the reach point on arriving, {:.1} cm at the end, closest {:.1} cm",
            row["hand"],
            arrived * 100.0,
            end * 100.0,
            closest * 100.0
        );
        // On arriving, within 5 cm of the reach point, or 2 cm of the closest
        // approach (and 1 cm for the frames falling between controls).
        assert!(
            arrived <= (closest + 0.02).max(0.05) + 0.01,
            "{name}: {arrived} m away on arriving"
        );
        assert!(end < 0.1, "{name}: ends {end} m away");
        assert!(
            nearest(reaching) >= closest - 0.005,
            "{name}: frames come nearer than the plan"
        );
        assert!(
            nearest(reaching) <= nearest(idle),
            "{name}: the reaching hand is the nearer"
        );
        assert!(
            closest < 0.06,
            "{name}: the small planner comes within {closest} m"
        );
    }
    assert!(dir.join("standing-male-paths.svg").is_file());
}

/// The positive control's reaches are at people's pace by default, as
/// BodyGen's inference plans: the same two targets, planned with the goal
/// moving from the wrist on a minimum-jerk profile (σ 0.1, no value), take
/// at least twice as long to cover half the way to their reach points as
/// with `--planner plan`, which races to a goal standing at the target.
#[test]
fn a_positive_control_at_peoples_pace_takes_longer() {
    if gpu_tests_skipped() {
        return;
    }
    let scene = Scene::load("standing", "male").expect("scene");
    // Per trial: seconds from the reach's start (after 0.3 s still) until
    // the reaching wrist has covered half its way to the reach point.
    let halfway = |extra: &[&str], name: &str| {
        let dir = temp_dir(name);
        planned_set(&dir, 100, extra);
        let (_, rows) = manifest(&dir);
        rows.iter()
            .map(|row| {
                let name = &row["name"];
                let r = Recording::load(&dir.join(format!("{name}.csv")), None).expect("csv");
                let j = if row["hand"] == "right" {
                    joint::R_WRIST
                } else {
                    joint::L_WRIST
                };
                let wrist = |f: &bodygen::recording::Frame| f.joints[j].expect("wrist").position;
                let goal = scene.reach_point_of(row["target"].parse().expect("target"));
                let start = wrist(&r.frames[0]);
                let half = r
                    .frames
                    .iter()
                    .find(|f| (wrist(f) - start).length() >= 0.5 * (goal - start).length())
                    .unwrap_or_else(|| panic!("{name}: never half way"));
                half.time - 0.3
            })
            .collect::<Vec<f64>>()
    };
    let (racing, paced) = (
        halfway(&["--planner", "plan"], "planned-racing"),
        halfway(&[], "planned-paced"),
    );
    eprintln!("half way to the reach point after: racing {racing:?} s, paced {paced:?} s");
    for (r, p) in racing.iter().zip(&paced) {
        assert!(*p > 2.0 * r, "paced {p} s against racing {r} s");
    }
}

/// The end-point scatter grows with the reach, is wider along it than
/// across, and grows again for a target hidden behind an opaque box: by
/// hand on Obstacle, whose glass panel hides nothing until it is made opaque.
#[test]
fn end_points_scatter_with_distance_and_behind_what_hides_them() {
    let mut scene = Scene::load("obstacle", "male").expect("scene");
    let mut d = Data::new(&scene.model);
    kinematics(&scene.model, &mut d);
    let markers = Markers::new(&scene.model).expect("markers");
    let start = markers.wrists(&d)[1];
    let people = EndScatter::PEOPLE;
    let plain =
        |aim: DVec3| people.base + people.per_metre * (aim - start).length().min(people.arm);
    let sds = |scene: &Scene, d: &Data| -> Vec<(f64, f64)> {
        (0..18)
            .map(|i| people.sd(&scene.model, d, start, Scene::reach_point(scene.targets[i])))
            .collect()
    };
    for (i, (along, across)) in sds(&scene, &d).into_iter().enumerate() {
        let aim = Scene::reach_point(scene.targets[i]);
        assert!(
            (along - plain(aim)).abs() < 1e-12,
            "target {}: {along}",
            i + 1
        );
        assert!((across - 0.6 * along).abs() < 1e-12);
    }
    let panel = scene
        .model
        .geoms
        .iter()
        .position(|g| g.name == "panel")
        .expect("panel");
    scene.model.geoms[panel].rgba[3] = 1.0;
    for (i, (along, _)) in sds(&scene, &d).into_iter().enumerate() {
        let aim = Scene::reach_point(scene.targets[i]);
        // Rows at y = -0.2 and 0 are before the panel (y = 0.1), row 3 behind it.
        let factor = if i >= 12 { people.occluded } else { 1.0 };
        assert!(
            (along - factor * plain(aim)).abs() < 1e-12,
            "target {}: {along} m, not {factor} × {}",
            i + 1,
            plain(aim)
        );
    }
}

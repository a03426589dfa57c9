//! The rollout kernel on the device against its CPU mirror (same seeded
//! inputs, awkward sizes, outputs NaN-filled beforehand), the mirror against
//! the f64 CPU reference, and batch splitting.
//!
//! These run on whatever adapter `GpuContext` picks (lavapipe in CI). To skip
//! them, set `BODYGEN_SKIP_GPU_TESTS=1`; without that, no adapter is a failure.

use bodygen::dynamics::{Data, step};
use bodygen::gpu::rollout::{RolloutBatch, RolloutKernel, RolloutOutput, RolloutSetup, Split};
use bodygen::model::Model;
use bodygen::planner::Wrist;
use bodygen::planner::goal::{FINISHED, goal};
use bodygen::scene::Scene;

mod support;
use support::device;

/// Two start states (rest, and leaning with the arms moving) × 3 goals (for
/// the nearer wrist, the right and the left, the idle wrist paying for its
/// speed) × 7 samples × 30 steps: 42 rollouts, not a multiple of the workgroup.
fn batch(model: &Model, targets: &[glam::DVec3]) -> RolloutBatch {
    let nv = model.nv();
    let mut starts = Vec::new();
    let rest = Data::new(model);
    starts.extend(rest.qpos.iter().chain(&rest.qvel).map(|&x| x as f32));
    let mut moving = rest.clone();
    for (name, q, v) in [
        ("torso_lean_forward", 0.3, 0.2),
        ("shoulder_flex_r", 0.6, 1.0),
        ("elbow_l", 0.5, -0.5),
    ] {
        let j = model.joint_id(name).expect("joint");
        moving.qpos[j] = q;
        moving.qvel[j] = v;
    }
    starts.extend(moving.qpos.iter().chain(&moving.qvel).map(|&x| x as f32));
    assert_eq!(starts.len(), 2 * 2 * nv);
    let goals: Vec<[f32; 4]> = [(0, None), (8, Some(Wrist::Right)), (15, Some(Wrist::Left))]
        .iter()
        .map(|&(i, hand)| goal(targets[i].as_vec3(), hand))
        .collect();
    let (horizon, nu) = (30usize, model.nu());
    let nominal = (0..2 * goals.len() * horizon * nu)
        .map(|i| (i as f32 * 0.37).sin() * 0.4)
        .collect();
    RolloutBatch {
        starts,
        goals,
        nominal,
        samples: 7,
        horizon: horizon as u32,
        seed: 1234,
        weights: [1.0, 0.5, 0.01, 0.001],
        speed_weight: 0.02,
        idle_weight: 0.05,
        path_sample: Some(0),
        final_states: true,
        control_skip: 1,
        starts_per_pair: false,
    }
}

fn setup(env: &str) -> (Scene, RolloutSetup) {
    let scene = Scene::load(env, "male").expect("scene");
    let noise = vec![0.3; scene.model.nu()];
    let setup = RolloutSetup::new(&scene.model, &noise, 0.75).expect("setup");
    (scene, setup)
}

#[track_caller]
fn close(what: &str, gpu: &[f32], cpu: &[f32], rel: f32, abs: f32) {
    assert_eq!(gpu.len(), cpu.len(), "{what}: lengths");
    for (i, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        assert!(
            g.is_finite() && c.is_finite(),
            "{what}[{i}]: gpu {g}, mirror {c} (not written?)"
        );
        let tol = abs.max(rel * c.abs());
        assert!(
            (g - c).abs() <= tol,
            "{what}[{i}]: gpu {g} vs mirror {c} (tolerance {tol})"
        );
    }
}

#[test]
fn kernel_matches_its_cpu_mirror() {
    let Some(ctx) = device() else { return };
    eprintln!("adapter: {}", bodygen::gpu::context::describe(&ctx.info));
    for env in ["standing", "obstacle"] {
        let (scene, setup) = setup(env);
        let batch = batch(&scene.model, &scene.targets);
        let kernel = RolloutKernel::new(&ctx, &setup).unwrap_or_else(|e| panic!("{e}"));
        let gpu = kernel
            .run(&ctx, &setup, &batch, None)
            .unwrap_or_else(|e| panic!("{e}"));
        let cpu = setup.mirror(&batch, Split::WHOLE).expect("mirror");
        close(&format!("{env} costs"), &gpu.costs, &cpu.costs, 1e-4, 1e-4);
        close(
            &format!("{env} final states"),
            &gpu.finals,
            &cpu.finals,
            0.0,
            1e-3,
        );
        close(
            &format!("{env} wrist paths"),
            &gpu.paths,
            &cpu.paths,
            0.0,
            1e-3,
        );
    }
}

/// A goal whose w is negative marks a finished pair: on the device and the
/// mirror alike its rollouts write nothing (their NaN-filled outputs stay
/// NaN), and the other pairs get what they get without the mark, bit for bit.
#[test]
fn a_finished_pair_leaves_its_outputs_and_the_others_alone() {
    let Some(ctx) = device() else { return };
    let (scene, setup) = setup("standing");
    let plain = batch(&scene.model, &scene.targets);
    let mut marked = plain.clone();
    marked.goals[1][3] = FINISHED;
    let kernel = RolloutKernel::new(&ctx, &setup).unwrap_or_else(|e| panic!("{e}"));
    let run = |b: &RolloutBatch| {
        kernel
            .run(&ctx, &setup, b, None)
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let (gpu_plain, gpu_marked) = (run(&plain), run(&marked));
    let cpu_marked = setup.mirror(&marked, Split::WHOLE).expect("mirror");
    let (goals, samples, nv) = (plain.goals.len(), plain.samples as usize, scene.model.nv());
    let horizon = plain.horizon as usize;
    for (name, out) in [("device", &gpu_marked), ("mirror", &cpu_marked)] {
        // Rollout r belongs to (item, goal) pair r / samples; pair p's goal is p % goals.
        for (r, &cost) in out.costs.iter().enumerate() {
            let finished = (r / samples) % goals == 1;
            assert_eq!(cost.is_nan(), finished, "{name}: rollout {r}'s cost {cost}");
            let state = &out.finals[r * 2 * nv..(r + 1) * 2 * nv];
            assert!(
                state.iter().all(|x| x.is_nan() == finished),
                "{name}: rollout {r}'s state"
            );
            if !finished && name == "device" {
                assert_eq!(
                    cost.to_bits(),
                    gpu_plain.costs[r].to_bits(),
                    "rollout {r}'s cost"
                );
                assert_eq!(state, &gpu_plain.finals[r * 2 * nv..(r + 1) * 2 * nv]);
            }
        }
        for (p, path) in out.paths.chunks(horizon * 6).enumerate() {
            let finished = p % goals == 1;
            assert!(
                path.iter().all(|x| x.is_nan() == finished),
                "{name}: pair {p}'s path"
            );
        }
    }
    // The rest agrees with the mirror as in `kernel_matches_its_cpu_mirror`.
    let unfinished = |v: &[f32], per_rollout: usize| -> Vec<f32> {
        v.chunks(per_rollout)
            .enumerate()
            .filter(|(r, _)| (r / samples) % goals != 1)
            .flat_map(|(_, x)| x.iter().copied())
            .collect()
    };
    close(
        "costs",
        &unfinished(&gpu_marked.costs, 1),
        &unfinished(&cpu_marked.costs, 1),
        1e-4,
        1e-4,
    );
    close(
        "final states",
        &unfinished(&gpu_marked.finals, 2 * nv),
        &unfinished(&cpu_marked.finals, 2 * nv),
        0.0,
        1e-3,
    );
}

#[test]
fn long_horizons_with_contacts_match_the_mirror() {
    // Software adapters cap an invocation's loop iterations; the host splits
    // the horizon so that a long rollout still runs every step.
    let Some(ctx) = device() else { return };
    let (scene, setup) = setup("obstacle");
    let mut batch = batch(&scene.model, &scene.targets);
    let (nu, h) = (scene.model.nu(), 250usize);
    batch.starts.truncate(batch.starts.len() / 2);
    batch.goals.truncate(1);
    batch.samples = 3;
    batch.horizon = h as u32;
    // Full forward lean and shoulder flexion: the hand meets the panel or the table.
    batch.nominal = (0..h * nu)
        .map(|i| if i % nu == 3 || i % nu == 5 { 0.8 } else { 0.0 })
        .collect();
    let kernel = RolloutKernel::new(&ctx, &setup).unwrap_or_else(|e| panic!("{e}"));
    let gpu = kernel
        .run(&ctx, &setup, &batch, None)
        .unwrap_or_else(|e| panic!("{e}"));
    let cpu = setup.mirror(&batch, Split::WHOLE).expect("mirror");
    close("long costs", &gpu.costs, &cpu.costs, 1e-3, 1e-3);
    close("long wrist paths", &gpu.paths, &cpu.paths, 0.0, 5e-3);
}

#[test]
fn held_controls_and_per_pair_starts_match_the_mirror() {
    let Some(ctx) = device() else { return };
    let (scene, setup) = setup("standing");
    let mut batch = batch(&scene.model, &scene.targets);
    let nv = scene.model.nv();
    // One start per (item, goal): the two starts, each repeated for the three goals, nudged apart.
    let per_item: Vec<Vec<f32>> = batch.starts.chunks(2 * nv).map(<[f32]>::to_vec).collect();
    batch.starts = (0..6)
        .flat_map(|p| {
            per_item[p / 3]
                .iter()
                .enumerate()
                .map(move |(j, x)| if j == 3 { x + 0.05 * p as f32 } else { *x })
        })
        .collect();
    batch.starts_per_pair = true;
    batch.control_skip = 4;
    batch.horizon = 10;
    batch.nominal.truncate(6 * 10 * scene.model.nu());
    let kernel = RolloutKernel::new(&ctx, &setup).unwrap_or_else(|e| panic!("{e}"));
    let gpu = kernel
        .run(&ctx, &setup, &batch, None)
        .unwrap_or_else(|e| panic!("{e}"));
    let cpu = setup.mirror(&batch, Split::WHOLE).expect("mirror");
    assert_eq!(
        gpu.paths.len(),
        6 * 10 * 6,
        "a wrist sample per held control"
    );
    close("held costs", &gpu.costs, &cpu.costs, 1e-4, 1e-4);
    close("held final states", &gpu.finals, &cpu.finals, 0.0, 1e-3);
    close("held wrist paths", &gpu.paths, &cpu.paths, 0.0, 1e-3);
}

#[test]
fn split_dispatches_give_the_same_results() {
    let Some(ctx) = device() else { return };
    let (scene, setup) = setup("standing");
    let mut batch = batch(&scene.model, &scene.targets);
    let kernel = RolloutKernel::new(&ctx, &setup).unwrap_or_else(|e| panic!("{e}"));
    let whole: RolloutOutput = kernel.run(&ctx, &setup, &batch, None).expect("whole");
    for (rollouts, steps) in [(1, u32::MAX), (5, 7), (17, 1), (41, 30)] {
        let split = Split { rollouts, steps };
        let out = kernel
            .run(&ctx, &setup, &batch, Some(split))
            .expect("split");
        assert_eq!(whole, out, "{split:?}");
    }
    // Controls held for 4 physics steps, dispatches of 7 and 1 steps: most
    // dispatches start inside a control interval.
    batch.control_skip = 4;
    let held: RolloutOutput = kernel.run(&ctx, &setup, &batch, None).expect("whole");
    for steps in [7, 1] {
        let split = Split {
            rollouts: 13,
            steps,
        };
        let out = kernel
            .run(&ctx, &setup, &batch, Some(split))
            .expect("split");
        assert_eq!(held, out, "held controls, {split:?}");
    }
    let mirror = setup.mirror(&batch, Split::WHOLE).expect("mirror");
    assert_eq!(
        setup
            .mirror(
                &batch,
                Split {
                    rollouts: 5,
                    steps: 7
                }
            )
            .expect("mirror"),
        mirror
    );
}

#[test]
fn mirror_follows_the_f64_reference() {
    // The noise-free sample with the nominal controls is the reference's trajectory, in f32.
    for env in ["standing", "obstacle"] {
        let (scene, setup) = setup(env);
        let model = &scene.model;
        let batch = batch(model, &scene.targets);
        let out = setup.mirror(&batch, Split::WHOLE).expect("mirror");
        let (nv, nu, h) = (model.nv(), model.nu(), batch.horizon as usize);
        for item in 0..2 {
            for goal in 0..batch.goals.len() {
                let mut d = start_of(model, &batch, item);
                let pair = item * batch.goals.len() + goal;
                let wrist = model.site_id("wrist_r").expect("wrist");
                for t in 0..h {
                    for a in 0..nu {
                        d.ctrl[a] = f64::from(batch.nominal[(pair * h + t) * nu + a]);
                    }
                    step(model, &mut d).expect("step");
                    let p = &out.paths[(pair * h + t) * 6..(pair * h + t) * 6 + 3];
                    let w = d.site_xpos[wrist];
                    let err =
                        (w - glam::DVec3::new(p[0].into(), p[1].into(), p[2].into())).length();
                    assert!(
                        err < 1e-3,
                        "{env} item {item} goal {goal} step {t}: wrist off by {err} m"
                    );
                }
                let r = pair * batch.samples as usize;
                let fin = &out.finals[r * 2 * nv..(r + 1) * 2 * nv];
                for j in 0..nv {
                    let (q, v) = (f64::from(fin[j]), f64::from(fin[nv + j]));
                    assert!(
                        (q - d.qpos[j]).abs() < 1e-3,
                        "{env}: {} {q} vs {}",
                        model.joints[j].name,
                        d.qpos[j]
                    );
                    assert!(
                        (v - d.qvel[j]).abs() < 2e-2,
                        "{env}: {}.v {v} vs {}",
                        model.joints[j].name,
                        d.qvel[j]
                    );
                }
            }
        }
    }
}

/// `batch` run on the mirror, and on the device where there is one.
fn on_mirror_and_device(
    setup: &RolloutSetup,
    batch: &RolloutBatch,
) -> Vec<(&'static str, RolloutOutput)> {
    let mut outputs = vec![("mirror", setup.mirror(batch, Split::WHOLE).expect("mirror"))];
    if let Some(ctx) = device() {
        let kernel = RolloutKernel::new(&ctx, setup).unwrap_or_else(|e| panic!("{e}"));
        let gpu = kernel
            .run(&ctx, setup, batch, None)
            .unwrap_or_else(|e| panic!("{e}"));
        outputs.push(("device", gpu));
    }
    outputs
}

/// The f64 reference's state of `batch`'s start `item`, its kinematics done.
fn start_of(model: &Model, batch: &RolloutBatch, item: usize) -> Data {
    let nv = model.nv();
    let mut d = Data::new(model);
    for j in 0..nv {
        d.qpos[j] = f64::from(batch.starts[item * 2 * nv + j]);
        d.qvel[j] = f64::from(batch.starts[item * 2 * nv + nv + j]);
    }
    bodygen::dynamics::kinematics(model, &mut d);
    d
}

/// The speed term by hand: with only p5 set, the noise-free rollout's cost
/// is p5 × Σ over physics steps of both wrists' squared finite-difference
/// speeds, from the wrists of the start state (the f64 reference's
/// kinematics) through the path the kernel records at every step; on the
/// device as on the mirror.
#[test]
fn the_speed_cost_sums_both_wrists_squared_speeds() {
    let (scene, setup) = setup("standing");
    let model = &scene.model;
    let mut batch = batch(model, &scene.targets);
    batch.weights = [0.0; 4];
    batch.speed_weight = 0.25;
    batch.idle_weight = 0.0;
    let h = model.options.timestep;
    let sites = [
        model.site_id("wrist_r").expect("wrist_r"),
        model.site_id("wrist_l").expect("wrist_l"),
    ];
    let steps = batch.horizon as usize;
    let outputs = on_mirror_and_device(&setup, &batch);
    for (what, out) in outputs {
        for pair in 0..2 * batch.goals.len() {
            let item = pair / batch.goals.len();
            let d = start_of(model, &batch, item);
            let mut last = sites.map(|s| d.site_xpos[s]);
            let mut by_hand = 0.0;
            for t in 0..steps {
                let p = &out.paths[(pair * steps + t) * 6..(pair * steps + t + 1) * 6];
                for (w, at) in last.iter_mut().zip([0, 3]) {
                    let now = glam::DVec3::new(p[at].into(), p[at + 1].into(), p[at + 2].into());
                    by_hand += ((now - *w) / h).length_squared();
                    *w = now;
                }
            }
            by_hand *= f64::from(batch.speed_weight);
            let cost = f64::from(out.costs[pair * batch.samples as usize]);
            assert!(
                by_hand > 0.01,
                "{what} pair {pair}: the wrists hardly move ({by_hand})"
            );
            assert!(
                (cost - by_hand).abs() <= 2e-3 * by_hand,
                "{what} pair {pair}: cost {cost}, by hand {by_hand}"
            );
        }
    }
}

/// The hand terms by hand: with only p1 and p6 set, the noise-free
/// rollout's cost is p1 × Σ over physics steps of the distance of the wrist
/// the goal names (of the nearer one where it names neither) plus p6 × Σ
/// of the idle wrist's squared finite-difference speed relative to the
/// platform's origin (none for a goal for either wrist), stepped by the f64
/// reference from the same start and nominal controls; on the device as on
/// the mirror. The three goals sit at one target, so the named wrist is
/// what makes their costs differ.
#[test]
fn a_goal_for_one_wrist_pays_its_distance_and_the_idle_speed() {
    let (scene, setup) = setup("standing");
    let model = &scene.model;
    let mut batch = batch(model, &scene.targets);
    let target = scene.reach_point_of(4).as_vec3();
    batch.goals = [None, Some(Wrist::Right), Some(Wrist::Left)]
        .map(|hand| goal(target, hand))
        .to_vec();
    batch.weights = [1.0, 0.0, 0.0, 0.0];
    batch.speed_weight = 0.0;
    batch.idle_weight = 0.5;
    let h = model.options.timestep;
    let wrists = ["wrist_r", "wrist_l"].map(|s| model.site_id(s).expect("wrist site"));
    let platform = model.body_id("platform").expect("platform");
    let (nu, steps) = (model.nu(), batch.horizon as usize);
    let outputs = on_mirror_and_device(&setup, &batch);
    for (what, out) in outputs {
        for pair in 0..2 * batch.goals.len() {
            let (item, g) = (pair / batch.goals.len(), pair % batch.goals.len());
            let mut d = start_of(model, &batch, item);
            // Right-named goals leave the left wrist idle; left-named, the right.
            let idle = |d: &Data| match g {
                1 => Some(d.site_xpos[wrists[1]] - d.xpos[platform]),
                2 => Some(d.site_xpos[wrists[0]] - d.xpos[platform]),
                _ => None,
            };
            let mut last_idle = idle(&d);
            let (mut distance, mut idle_speed) = (0.0, 0.0);
            for t in 0..steps {
                for a in 0..nu {
                    d.ctrl[a] = f64::from(batch.nominal[(pair * steps + t) * nu + a]);
                }
                step(model, &mut d).expect("step");
                let [r, l] = wrists.map(|s| (d.site_xpos[s] - target.as_dvec3()).length());
                distance += match g {
                    1 => r,
                    2 => l,
                    _ => r.min(l),
                };
                if let (Some(before), Some(now)) = (last_idle, idle(&d)) {
                    idle_speed += ((now - before) / h).length_squared();
                    last_idle = Some(now);
                }
            }
            let by_hand = distance + f64::from(batch.idle_weight) * idle_speed;
            let cost = f64::from(out.costs[pair * batch.samples as usize]);
            eprintln!("{what} pair {pair}: cost {cost}, distance {distance}, idle {idle_speed}");
            if g > 0 {
                assert!(
                    idle_speed > 0.1,
                    "{what} pair {pair}: the idle wrist hardly moves ({idle_speed})"
                );
            }
            assert!(
                (cost - by_hand).abs() <= 2e-4 * by_hand,
                "{what} pair {pair}: cost {cost}, by hand {by_hand} (distance {distance}, idle {idle_speed})"
            );
        }
    }
}

/// Given controls (each rollout its own, from its own start state) run
/// alike on the kernel, its mirror and the f64 reference (`batch::Runner`,
/// what the Python package's `rollout` calls): the kernel equals the mirror,
/// the reference's wrists and final states stay near both, the reference
/// equals stepping `dynamics::step` by hand, and a batch of the wrong size
/// is refused naming its argument.
#[test]
fn given_controls_run_alike_on_the_kernel_its_mirror_and_the_reference() {
    use bodygen::batch::{Backend, Controlled, CostWeights, Runner};
    let scene = Scene::load("obstacle", "male").expect("scene");
    let m = &scene.model;
    let (nv, nu, n, horizon) = (m.nv(), m.nu(), 6, 40);
    let start = Data::new(m);
    let mut starts = Vec::new();
    for i in 0..n {
        starts.extend(&start.qpos);
        starts.extend((0..nv).map(|j| 0.02 * ((i * nv + j) as f64).sin()));
    }
    let controls: Vec<f64> = (0..n * horizon * nu)
        .map(|k| 0.6 * ((k as f64) * 0.37).sin())
        .collect();
    let batch = Controlled {
        starts: &starts,
        controls: &controls,
        rollouts: n,
        horizon,
        goal: scene.reach_point_of(9),
        weights: CostWeights::default(),
        record_wrists: true,
    };
    let mut runner = Runner::new(m).expect("runner");
    let mirror = runner.run(None, Backend::Mirror, &batch).expect("mirror");
    let reference = runner
        .run(None, Backend::Reference, &batch)
        .expect("reference");
    assert!(reference.costs.is_none());
    let f32s = |x: &[f64]| x.iter().map(|&v| v as f32).collect::<Vec<f32>>();
    // The reference is dynamics::step, rollout by rollout.
    for i in 0..n {
        let mut d = start.clone();
        d.qpos.copy_from_slice(&starts[i * 2 * nv..][..nv]);
        d.qvel.copy_from_slice(&starts[i * 2 * nv + nv..][..nv]);
        bodygen::dynamics::kinematics(m, &mut d);
        for t in 0..horizon {
            d.ctrl
                .copy_from_slice(&controls[(i * horizon + t) * nu..][..nu]);
            step(m, &mut d).expect("step");
        }
        let state: Vec<f64> = d.qpos.iter().chain(&d.qvel).copied().collect();
        assert_eq!(
            state,
            reference.finals[i * 2 * nv..][..2 * nv],
            "rollout {i}"
        );
    }
    // f32 against f64 over 40 steps (80 ms): wrists within 2 mm.
    close(
        "wrists (mirror vs reference)",
        &f32s(&mirror.wrists),
        &f32s(&reference.wrists),
        0.0,
        2e-3,
    );
    if let Some(ctx) = device() {
        let gpu = runner
            .run(Some(&ctx), Backend::Gpu, &batch)
            .expect("kernel");
        let costs = |r: &bodygen::batch::Rollouts| f32s(r.costs.as_deref().expect("costs"));
        close("costs", &costs(&gpu), &costs(&mirror), 1e-4, 1e-3);
        close(
            "final states",
            &f32s(&gpu.finals),
            &f32s(&mirror.finals),
            1e-4,
            1e-4,
        );
        close(
            "wrists",
            &f32s(&gpu.wrists),
            &f32s(&mirror.wrists),
            0.0,
            1e-4,
        );
    }
    // Without the wrists the same states and costs come back, and no paths.
    let bare = Controlled {
        record_wrists: false,
        ..batch.clone()
    };
    let without = runner
        .run(None, Backend::Mirror, &bare)
        .expect("mirror without wrists");
    assert!(without.wrists.is_empty());
    assert_eq!(
        (&without.finals, &without.costs),
        (&mirror.finals, &mirror.costs)
    );
    let short = Controlled {
        controls: &controls[..controls.len() - 1],
        ..batch.clone()
    };
    let e = runner
        .run(None, Backend::Mirror, &short)
        .expect_err("one control short");
    assert!(
        e.to_string()
            .starts_with(&format!("control: expected {n} × {horizon} × {nu}")),
        "{e}"
    );
    let mut bad = controls.clone();
    bad[horizon * nu + 5] = f64::NAN;
    let e = runner
        .run(
            None,
            Backend::Reference,
            &Controlled {
                controls: &bad,
                ..batch.clone()
            },
        )
        .expect_err("NaN control");
    assert!(
        e.to_string().contains("control: rollout 1, entry 5 is NaN"),
        "{e}"
    );
}

/// A box on a body, not the world's: a tray held in the male actor's left
/// hand, which the right arm, the chest and the head can touch. The kernel
/// then gathers the box's pose, velocity and chain per pair, and the contact
/// row has dofs on both chains (the torso's and the platform's, + for the
/// primitive and − for the tray).
#[test]
fn a_box_on_a_body_matches_the_mirror() {
    let actor = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/actors/male.xml"),
    )
    .expect("male.xml");
    let hand = r#"<geom name="hand_l" type="sphere" pos="0 0 -0.3272" size="0.0445" mass="0.45"/>"#;
    assert!(actor.contains(hand), "male.xml's left hand");
    let tray = r#"<geom name="tray_l" type="box" pos="0.2 0.1 -0.36" size="0.25 0.2 0.01" mass="0.2" contype="0" conaffinity="1"/>"#;
    let dir = std::env::temp_dir().join(format!("bodygen-tray-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("male_tray.xml");
    std::fs::write(&path, actor.replace(hand, &format!("{hand}\n{tray}"))).expect("write");
    let scene = Scene::load("standing", path.to_str().expect("utf-8")).expect("scene");
    std::fs::remove_dir_all(&dir).ok();
    let m = &scene.model;
    let tray = m.geom_id("tray_l").expect("tray");
    let on_tray = m.contact_pairs.iter().filter(|&&(_, b)| b == tray).count();
    assert!(on_tray >= 3, "{on_tray} pairs with the tray");
    let noise = vec![0.3; m.nu()];
    let setup = RolloutSetup::new(m, &noise, 0.75).expect("setup");
    let mut batch = batch(m, &scene.targets);
    // Contact cost only: a rollout costs something only where it touches.
    batch.weights = [0.0, 0.0, 0.0, 1.0];
    batch.speed_weight = 0.0;
    let cpu = setup.mirror(&batch, Split::WHOLE).expect("mirror");
    let touching = cpu.costs.iter().filter(|&&c| c > 0.0).count();
    eprintln!("{touching} of {} rollouts touch", cpu.costs.len());
    assert!(touching > 0, "no rollout touches anything");
    let Some(ctx) = device() else { return };
    let kernel = RolloutKernel::new(&ctx, &setup).unwrap_or_else(|e| panic!("{e}"));
    let gpu = kernel
        .run(&ctx, &setup, &batch, None)
        .unwrap_or_else(|e| panic!("{e}"));
    close("tray costs", &gpu.costs, &cpu.costs, 1e-3, 1e-4);
    close("tray final states", &gpu.finals, &cpu.finals, 0.0, 1e-3);
    close("tray wrist paths", &gpu.paths, &cpu.paths, 0.0, 1e-3);
}

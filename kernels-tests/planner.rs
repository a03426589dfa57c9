//! The MPPI planner on the device against its CPU mirror (same seeds: the
//! noise is regenerated from the counter-based generator on both), and its
//! determinism. Skipped only with `BODYGEN_SKIP_GPU_TESTS=1`.

use bodygen::dynamics::Data;
use bodygen::planner::goal::goal;
use bodygen::planner::{PlanConfig, Planner, ValueChoice, Wrist};
use bodygen::scene::Scene;

mod support;
use support::device;

/// `until`'s pair `pair`, finished after `n` of its controls, is `full`'s
/// over those controls (wrists and costs) and NaN after them.
fn assert_cut_where_planned(
    until: &bodygen::planner::Plan,
    full: &bodygen::planner::Plan,
    pair: usize,
    n: usize,
) {
    let q = full.executed;
    let got = &until.wrists[pair * q * 6..(pair + 1) * q * 6];
    assert_eq!(
        &got[..n * 6],
        &full.wrists[pair * q * 6..][..n * 6],
        "pair {pair}'s planned wrists"
    );
    assert!(
        got[n * 6..].iter().all(|x| x.is_nan()),
        "pair {pair}'s later wrists"
    );
    let costs = &until.costs[pair * q..(pair + 1) * q];
    assert_eq!(
        &costs[..n],
        &full.costs[pair * q..][..n],
        "pair {pair}'s costs"
    );
    assert!(
        costs[n..].iter().all(|x| x.is_nan()),
        "pair {pair}'s later costs"
    );
}

#[test]
fn plan_matches_the_mirror_and_repeats_bit_for_bit() {
    let Some(ctx) = device() else { return };
    // The temperature in cost units, and relative to each pair's costs;
    // antithetic noise (an even K) and noise drawn at knots; goals for
    // either wrist, or for a named one with the idle wrist's cost.
    for (env, relative_lambda, antithetic, noise_knots, idle_weight) in [
        ("standing", None, false, 1, None),
        ("obstacle", None, false, 1, None),
        ("obstacle", Some(0.5), false, 1, None),
        ("standing", Some(1.0), true, 1, None),
        ("obstacle", Some(0.5), true, 2, None),
        ("obstacle", Some(0.3), true, 1, Some(0.2)),
    ] {
        let scene = Scene::load(env, "female").expect("scene");
        // A mild temperature: with a sharp one, f32 rounding differences between the
        // device and the mirror pick different winners and the plans part ways.
        let config = PlanConfig {
            samples: if antithetic { 14 } else { 13 },
            horizon: 5,
            control_skip: 4,
            executed: 6,
            iterations: 2,
            lambda: 1.0,
            relative_lambda,
            antithetic,
            noise_knots,
            noise: 0.3,
            // Each start's three goals draw one noise stream, as BodyGen's do.
            noise_share: 3,
            idle_weight: idle_weight.unwrap_or(0.0),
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
        let hands = match idle_weight {
            Some(_) => [Some(Wrist::Right), Some(Wrist::Left), None],
            None => [None; 3],
        };
        let goals: Vec<[f32; 4]> = [2usize, 9, 16]
            .iter()
            .zip(hands)
            .map(|(&i, hand)| goal(scene.targets[i].as_vec3(), hand))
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
        // The executed controls' running costs (p1 · cm-scale distances over
        // 4 physics steps: a few units), within 1e-3 of the mirror's, relative.
        assert_eq!(gpu.costs.len(), 2 * 3 * 6);
        for (i, (g, c)) in gpu.costs.iter().zip(&cpu.costs).enumerate() {
            assert!(
                g.is_finite() && (g - c).abs() <= 1e-3 * c.abs().max(1.0),
                "{env}: executed cost {i}: gpu {g} vs mirror {c}"
            );
        }
        let nv = scene.model.nv();
        for (i, (g, c)) in gpu.final_states.iter().zip(&cpu.final_states).enumerate() {
            // Positions within 1 mm or mrad, velocities within 1 cm/s or 10 mrad/s.
            let tol = if i % (2 * nv) < nv { 1e-3 } else { 1e-2 };
            assert!(
                (g - c).abs() < tol,
                "{env}: final state value {i}: {g} vs {c}"
            );
        }
        assert_states_kept(
            &ctx,
            &scene,
            &planner,
            &starts,
            &goals,
            &config,
            (&gpu, &cpu),
        );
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

/// `plan_with_states` on the device and on the mirror: the plans are `plan`'s
/// and `plan_mirror`'s (`plans`) bit for bit; the kept states agree with the
/// mirror's as the final states do, the last is the final state, and each
/// puts the wrists (by the CPU reference's kinematics) where the plan
/// recorded them after that control.
fn assert_states_kept(
    ctx: &bodygen::gpu::context::GpuContext,
    scene: &Scene,
    planner: &Planner,
    starts: &[f32],
    goals: &[[f32; 4]],
    config: &PlanConfig,
    (gpu, cpu): (&bodygen::planner::Plan, &bodygen::planner::Plan),
) {
    let env = &scene.environment;
    let (plan, states) = planner
        .plan_with_states(ctx, starts, goals, config)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(&plan, gpu, "{env}: keeping the states changes no plan");
    let (mirror_plan, mirror) = planner
        .plan_mirror_with_states(starts, goals, config)
        .expect("mirror");
    assert_eq!(&mirror_plan, cpu, "{env}: nor the mirror's");
    let model = &scene.model;
    let nv = model.nv();
    let q = config.executed as usize;
    assert_eq!((states.nv, states.executed), (nv, q));
    assert_eq!(states.values.len(), gpu.pairs * q * 2 * nv);
    assert_eq!(mirror.values.len(), states.values.len());
    for (i, (g, c)) in states.values.iter().zip(&mirror.values).enumerate() {
        let tol = if i % (2 * nv) < nv { 1e-3 } else { 1e-2 };
        assert!(
            g.is_finite() && (g - c).abs() < tol,
            "{env}: kept state value {i}: gpu {g} vs mirror {c}"
        );
    }
    let wrist_sites = ["wrist_r", "wrist_l"].map(|n| model.site_id(n).expect("site"));
    let mut d = Data::new(model);
    let mut worst = 0.0_f64;
    for pair in 0..gpu.pairs {
        assert_eq!(
            states.state(pair, q - 1),
            &gpu.final_states[pair * 2 * nv..][..2 * nv],
            "{env}: pair {pair}'s last kept state is its final state"
        );
        for step in 0..q {
            for (x, &p) in d.qpos.iter_mut().zip(states.positions(pair, step)) {
                *x = f64::from(p);
            }
            bodygen::dynamics::kinematics(model, &mut d);
            let recorded = &gpu.wrists[(pair * q + step) * 6..][..6];
            for (w, &site) in wrist_sites.iter().enumerate() {
                for axis in 0..3 {
                    let diff = (d.site_xpos[site][axis] - f64::from(recorded[w * 3 + axis])).abs();
                    worst = worst.max(diff);
                }
            }
        }
    }
    eprintln!("{env}: the kept states put the wrists within {worst:e} m of the recorded ones");
    assert!(worst < 1e-4, "{env}: kept states' wrists {worst} m off");
}

/// A small plan of the standing male (K = 16, H = 5, 4 controls executed,
/// 2 iterations) drawing noise `noise_share` pairs to a stream: its config,
/// planner, neutral start state and the goals at `targets` (0-based).
fn small_standing(
    ctx: &bodygen::gpu::context::GpuContext,
    noise_share: u32,
    targets: &[usize],
) -> (PlanConfig, Planner, Vec<f32>, Vec<[f32; 4]>) {
    let scene = Scene::load("standing", "male").expect("scene");
    let config = PlanConfig {
        samples: 16,
        horizon: 5,
        control_skip: 4,
        executed: 4,
        iterations: 2,
        noise_share,
        ..PlanConfig::default()
    };
    let planner = Planner::new(ctx, &scene.model, &config, 0.75).unwrap_or_else(|e| panic!("{e}"));
    let d = Data::new(&scene.model);
    let start: Vec<f32> = d.qpos.iter().chain(&d.qvel).map(|&x| x as f32).collect();
    let goals: Vec<[f32; 4]> = targets
        .iter()
        .map(|&i| scene.targets[i].as_vec3().extend(0.0).to_array())
        .collect();
    (config, planner, start, goals)
}

/// Every pair of `goals` from `start` planned on the device and on the mirror,
/// and pair `i` alone at `noise_offset = i` on both: (all, all on the mirror,
/// alone, alone on the mirror), each pair's wrists apart.
fn all_and_alone(
    ctx: &bodygen::gpu::context::GpuContext,
    planner: &Planner,
    config: &PlanConfig,
    start: &[f32],
    goals: &[[f32; 4]],
    i: usize,
) -> [Vec<Vec<f32>>; 4] {
    let starts: Vec<f32> = start.repeat(goals.len());
    let alone = PlanConfig {
        noise_offset: i as u32,
        ..config.clone()
    };
    let plans = [
        planner.plan_pairs(ctx, &starts, goals, config),
        // The mirror's one start × the goals is the same pairs.
        planner.plan_mirror(start, goals, config),
        planner.plan_pairs(ctx, start, &goals[i..=i], &alone),
        planner.plan_mirror(start, &goals[i..=i], &alone),
    ];
    plans.map(|p| {
        let p = p.unwrap_or_else(|e| panic!("{e}"));
        let n = p.wrists.len() / p.pairs;
        p.wrists.chunks(n).map(<[f32]>::to_vec).collect()
    })
}

/// Streaming plans one window at a time: a pair planned alone with
/// `noise_offset = i` must give what pair `i` of the bigger call gives, on
/// the device bit for bit and on the mirror.
#[test]
fn a_pair_planned_alone_draws_the_noise_of_its_place_in_a_bigger_call() {
    let Some(ctx) = device() else { return };
    let (config, planner, start, goals) = small_standing(&ctx, 1, &[0, 4, 4, 11, 17]);
    for i in [0usize, 2, 4] {
        let [all, mirror, alone, alone_mirror] =
            all_and_alone(&ctx, &planner, &config, &start, &goals, i);
        // Pairs 1 and 2 share a goal and a start: only their noise tells them apart.
        assert_ne!(all[1], all[2]);
        assert_eq!(alone[0], all[i], "pair {i} on the device");
        assert_eq!(alone_mirror[0], mirror[i], "pair {i} on the mirror");
    }
}

/// The planner reaches with the wrist a goal names, and the idle wrist's
/// cost holds the other still: from the Standing start to the three
/// targets of the table's left column, planned for the right wrist, the right
/// wrist comes nearer every target than it does when either may reach (the
/// left, nearer, then comes nearer than the right), and with p6 = 1 the left wrist ends nearer
/// where it started relative to the platform than with p6 = 0, on average
/// by more than half.
#[test]
fn a_plan_reaches_with_the_named_wrist_and_holds_the_other_still() {
    let Some(ctx) = device() else { return };
    let scene = Scene::load("standing", "female").expect("scene");
    let model = &scene.model;
    let config = PlanConfig {
        samples: 32,
        antithetic: true,
        relative_lambda: Some(0.3),
        iterations: 2,
        noise: 0.2,
        executed: 60,
        ..PlanConfig::default()
    };
    let planner = Planner::new(&ctx, model, &config, 0.75).unwrap_or_else(|e| panic!("{e}"));
    let mut d = Data::new(model);
    bodygen::dynamics::kinematics(model, &mut d);
    let start: Vec<f32> = d.qpos.iter().chain(&d.qvel).map(|&x| x as f32).collect();
    // The table's left column, x −0.55 m.
    let ids = [1usize, 7, 13];
    let goals = |hand: Option<Wrist>| -> Vec<[f32; 4]> {
        ids.iter()
            .map(|&i| goal(scene.reach_point_of(i).as_vec3(), hand))
            .collect()
    };
    let plan = |goals: &[[f32; 4]], idle_weight: f32| {
        let config = PlanConfig {
            idle_weight,
            ..config.clone()
        };
        planner
            .plan(&ctx, &start, goals, &config)
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let either = plan(&goals(None), 0.0);
    let right = plan(&goals(Some(Wrist::Right)), 0.0);
    let held = plan(&goals(Some(Wrist::Right)), 1.0);
    let closest = |p: &bodygen::planner::Plan, pair: usize, wrist: Wrist| {
        let reach = scene.reach_point_of(ids[pair]);
        p.wrist_path(pair, wrist)
            .iter()
            .map(|w| (*w - reach).length())
            .fold(f64::INFINITY, f64::min)
    };
    for (pair, id) in ids.iter().enumerate() {
        let (named, free) = (
            closest(&right, pair, Wrist::Right),
            closest(&either, pair, Wrist::Right),
        );
        let nearer = closest(&either, pair, Wrist::Left);
        assert!(
            nearer < free,
            "target {id}: when either may reach, the left wrist comes within {nearer:.3} m, the right {free:.3} m"
        );
        assert!(
            named < free,
            "target {id}: the named right wrist comes within {named:.3} m, the free one {free:.3} m"
        );
    }
    // The left wrist's offset from the platform at the end less at the start, m.
    let platform = model.body_id("platform").expect("platform");
    let left = model.site_id("wrist_l").expect("wrist_l");
    let start_offset = d.site_xpos[left] - d.xpos[platform];
    let nv = model.nv();
    let idle_travel = |p: &bodygen::planner::Plan| -> f64 {
        (0..ids.len())
            .map(|pair| {
                let mut end = Data::new(model);
                for (q, &x) in end
                    .qpos
                    .iter_mut()
                    .zip(&p.final_states[pair * 2 * nv..][..nv])
                {
                    *q = f64::from(x);
                }
                bodygen::dynamics::kinematics(model, &mut end);
                (end.site_xpos[left] - end.xpos[platform] - start_offset).length()
            })
            .sum::<f64>()
            / ids.len() as f64
    };
    let (wandering, still) = (idle_travel(&right), idle_travel(&held));
    eprintln!("the idle left wrist: {wandering:.3} m at p6 = 0, {still:.3} m at p6 = 1");
    assert!(
        still < 0.5 * wandering,
        "the idle left wrist moves {still:.3} m with p6 = 1 against {wandering:.3} m without"
    );
}

/// A configuration the planner cannot run (no samples, a negative or NaN
/// noise, a zero temperature) is refused with what was asked, not planned.
#[test]
fn an_unusable_configuration_is_refused() {
    let Some(ctx) = device() else { return };
    let (config, planner, start, goals) = small_standing(&ctx, 1, &[0]);
    let bad = [
        PlanConfig {
            samples: 1,
            ..config.clone()
        },
        PlanConfig {
            noise: -0.1,
            ..config.clone()
        },
        PlanConfig {
            platform_noise: f64::NAN,
            ..config.clone()
        },
        PlanConfig {
            lambda: 0.0,
            ..config.clone()
        },
        PlanConfig {
            relative_lambda: Some(-1.0),
            ..config.clone()
        },
        PlanConfig {
            relative_lambda: Some(f32::INFINITY),
            ..config.clone()
        },
        PlanConfig {
            samples: 15,
            antithetic: true,
            ..config.clone()
        },
        PlanConfig {
            weights: [f32::NAN, 0.0, 0.0, 0.0],
            ..config.clone()
        },
        PlanConfig {
            speed_weight: -1.0,
            ..config.clone()
        },
        PlanConfig {
            tempo: Some(bodygen::planner::Tempo {
                scale: f32::NAN,
                lead: 0.2,
            }),
            ..config.clone()
        },
        PlanConfig {
            tempo: Some(bodygen::planner::Tempo {
                scale: 1.0,
                lead: -0.1,
            }),
            ..config.clone()
        },
    ];
    for c in bad {
        let error = planner
            .plan(&ctx, &start, &goals, &c)
            .expect_err("refused")
            .to_string();
        assert!(error.contains("unusable configuration"), "{error}");
    }
}

/// Pairs that share a noise stream (`noise_share`) draw the same noise: two
/// pairs with one start and one goal in a block plan the same reach, bit for
/// bit, on the device and on the mirror; the same pair in the next block does
/// not; and a pair planned alone at its offset draws its block's stream.
#[test]
fn pairs_sharing_a_noise_stream_draw_the_same_noise() {
    let Some(ctx) = device() else { return };
    // Blocks of three: (goals 0, 4, 4), (4, 11, 17).
    let (config, planner, start, goals) = small_standing(&ctx, 3, &[0, 4, 4, 4, 11, 17]);
    for i in [2usize, 4] {
        let [all, mirror, alone, alone_mirror] =
            all_and_alone(&ctx, &planner, &config, &start, &goals, i);
        for plan in [&all, &mirror] {
            assert_eq!(plan[1], plan[2], "one block, one goal: one plan");
            assert_ne!(plan[2], plan[3], "the next block draws other noise");
        }
        assert_eq!(alone[0], all[i], "pair {i} alone on the device");
        assert_eq!(alone_mirror[0], mirror[i], "pair {i} alone on the mirror");
    }
}

/// `plan_pairs_until` stops planning each pair when its caller has what it
/// needs; over the controls a pair was planned for, it gets exactly what
/// `plan_pairs` gives (the noise of later controls never reaches earlier ones),
/// and the others go on as if nothing had stopped.
#[test]
fn pairs_finished_early_keep_their_plan_bit_for_bit() {
    let Some(ctx) = device() else { return };
    let scene = Scene::load("obstacle", "male").expect("scene");
    let config = PlanConfig {
        samples: 16,
        horizon: 5,
        control_skip: 4,
        executed: 6,
        iterations: 2,
        ..PlanConfig::default()
    };
    let planner = Planner::new(&ctx, &scene.model, &config, 0.75).unwrap_or_else(|e| panic!("{e}"));
    let d = Data::new(&scene.model);
    let start: Vec<f32> = d.qpos.iter().chain(&d.qvel).map(|&x| x as f32).collect();
    let goals: Vec<[f32; 4]> = [0usize, 4, 11, 16]
        .iter()
        .map(|&i| scene.targets[i].as_vec3().extend(0.0).to_array())
        .collect();
    let starts = start.repeat(goals.len());
    let full = planner
        .plan_pairs(&ctx, &starts, &goals, &config)
        .expect("full plan");
    let q = config.executed as usize;
    let prefix = |pair: usize, steps: usize| &full.wrists[pair * q * 6..][..steps * 6];
    // Pair 0 stops after 2 controls, pair 3 after 4, pair 2 once its right
    // wrist is 2 cm from where the first control left it; pair 1 never.
    let moved = |w: &[f32]| {
        let steps = w.len() / 6;
        let (a, b) = (&w[..3], &w[(steps - 1) * 6..][..3]);
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f32>()
            .sqrt()
            >= 0.02
    };
    let mut asked = 0;
    let until = planner
        .plan_pairs_until(&ctx, &starts, &goals, &config, &mut |pair, w| {
            asked += 1;
            assert_eq!(
                w,
                prefix(pair, w.len() / 6),
                "pair {pair} is shown its plan so far"
            );
            match pair {
                0 => w.len() / 6 >= 2,
                2 => moved(w),
                3 => w.len() / 6 >= 4,
                _ => false,
            }
        })
        .expect("plan until");
    let second = (1..=q).find(|&s| moved(prefix(2, s))).unwrap_or(q);
    assert_eq!(until.planned, vec![2, q, second, 4]);
    assert!(
        asked < goals.len() * q,
        "finished pairs are not asked again"
    );
    let nv = scene.model.nv();
    for (pair, &n) in until.planned.iter().enumerate() {
        assert_cut_where_planned(&until, &full, pair, n);
        // Its final state is the state after its planned controls.
        let shorter = planner
            .plan_pairs(
                &ctx,
                &starts,
                &goals,
                &PlanConfig {
                    executed: n as u32,
                    ..config.clone()
                },
            )
            .expect("shorter plan");
        let state = |p: &bodygen::planner::Plan| p.final_states[pair * 2 * nv..][..2 * nv].to_vec();
        assert_eq!(state(&until), state(&shorter), "pair {pair}'s final state");
    }
    // Keeping the states changes no plan; they stop where each pair does.
    let (kept, states) = planner
        .plan_pairs_with_states(
            &ctx,
            &starts,
            None,
            &goals,
            &config,
            Some(&mut |pair, w| match pair {
                0 => w.len() / 6 >= 2,
                2 => moved(w),
                3 => w.len() / 6 >= 4,
                _ => false,
            }),
        )
        .expect("plan until, keeping the states");
    // Debug prints each float's shortest exact form, and NaN as NaN.
    assert_eq!(
        format!("{kept:?}"),
        format!("{until:?}"),
        "keeping the states changes no plan"
    );
    for (pair, &n) in kept.planned.iter().enumerate() {
        for step in 0..q {
            let finite = states.state(pair, step).iter().all(|x| x.is_finite());
            assert_eq!(finite, step < n, "pair {pair}'s state after control {step}");
        }
        assert_eq!(
            states.state(pair, n - 1),
            &kept.final_states[pair * 2 * nv..][..2 * nv],
            "pair {pair}'s last kept state is its final state"
        );
    }
    // Every pair finished after the first control: the plan stops there.
    let first = planner
        .plan_pairs_until(&ctx, &starts, &goals, &config, &mut |_, _| true)
        .expect("one control");
    assert_eq!(first.planned, vec![1; goals.len()]);
    for pair in 0..goals.len() {
        assert_eq!(&first.wrists[pair * q * 6..][..6], prefix(pair, 1));
    }
    // w < 0 is the finished mark; a caller's goal may not carry one, nor a
    // w that names no wrist.
    for w in [bodygen::planner::goal::FINISHED, 0.5, 3.0, f32::NAN] {
        let mut marked = goals.clone();
        marked[2][3] = w;
        let err = planner
            .plan_pairs(&ctx, &starts, &marked, &config)
            .expect_err("a goal whose w names no wrist");
        let text = format!("{err}");
        let why = if w.is_nan() {
            "not finite"
        } else {
            "names the wrist"
        };
        assert!(text.contains("goal 2") && text.contains(why), "{err}");
    }
}

/// The small obstacle plan of the early-stopping tests (K = 16, H = 5,
/// 6 controls executed, 2 iterations) from the male's neutral start toward
/// four targets: its config, planner, start state and goals.
fn small_obstacle(
    ctx: &bodygen::gpu::context::GpuContext,
) -> (PlanConfig, Planner, Vec<f32>, Vec<[f32; 4]>) {
    let scene = Scene::load("obstacle", "male").expect("scene");
    let config = PlanConfig {
        samples: 16,
        horizon: 5,
        control_skip: 4,
        executed: 6,
        iterations: 2,
        ..PlanConfig::default()
    };
    let planner = Planner::new(ctx, &scene.model, &config, 0.75).unwrap_or_else(|e| panic!("{e}"));
    let d = Data::new(&scene.model);
    let start: Vec<f32> = d.qpos.iter().chain(&d.qvel).map(|&x| x as f32).collect();
    let goals: Vec<[f32; 4]> = [0usize, 4, 11, 16]
        .iter()
        .map(|&i| scene.targets[i].as_vec3().extend(0.0).to_array())
        .collect();
    (config, planner, start, goals)
}

/// The mirror stops pairs early as the device does: over each pair's planned
/// controls its plan is the full mirror plan's bit for bit, its later wrists
/// and costs are NaN, its final state is the state after its planned
/// controls; and the device's early-stopped plan of the same pairs stops at
/// the same controls and agrees with it to the mirror's tolerance.
#[test]
fn the_mirror_finishes_pairs_early_as_the_device_does() {
    let Some(ctx) = device() else { return };
    let (config, planner, start, goals) = small_obstacle(&ctx);
    let nv = planner.setup.sizes.nv;
    let q = config.executed as usize;
    let per_nominal = config.horizon as usize * planner.setup.sizes.nu;
    let full = planner
        .plan_mirror(&start, &goals, &config)
        .expect("full mirror plan");
    let prefix = |pair: usize, steps: usize| &full.wrists[pair * q * 6..][..steps * 6];
    // Pair 0 stops after 2 controls, pair 2 after 3, pair 3 after 4; pair 1 never.
    let done = |pair: usize, w: &[f32]| match pair {
        0 => w.len() / 6 >= 2,
        2 => w.len() / 6 >= 3,
        3 => w.len() / 6 >= 4,
        _ => false,
    };
    let mut asked = 0;
    let until = planner
        .plan_mirror_until(&start, &goals, &config, &mut |pair, w| {
            asked += 1;
            assert_eq!(
                w,
                prefix(pair, w.len() / 6),
                "pair {pair} is shown its plan so far"
            );
            done(pair, w)
        })
        .expect("mirror plan until");
    assert_eq!(until.planned, vec![2, q, 3, 4]);
    assert!(
        asked < goals.len() * q,
        "finished pairs are not asked again"
    );
    let state = |p: &bodygen::planner::Plan, pair: usize| {
        p.final_states[pair * 2 * nv..][..2 * nv].to_vec()
    };
    for (pair, &n) in until.planned.iter().enumerate() {
        assert_cut_where_planned(&until, &full, pair, n);
        let shorter = planner
            .plan_mirror(
                &start,
                &goals,
                &PlanConfig {
                    executed: n as u32,
                    ..config.clone()
                },
            )
            .expect("shorter mirror plan");
        assert_eq!(
            state(&until, pair),
            state(&shorter, pair),
            "pair {pair}'s final state"
        );
        assert_eq!(
            &until.nominals[pair * per_nominal..][..per_nominal],
            &shorter.nominals[pair * per_nominal..][..per_nominal],
            "pair {pair}'s nominal where it finished"
        );
    }
    // The device, asked the same, stops the same pairs at the same controls.
    let starts = start.repeat(goals.len());
    let gpu = planner
        .plan_pairs_until(&ctx, &starts, &goals, &config, &mut |pair, w| done(pair, w))
        .expect("device plan until");
    assert_eq!(gpu.planned, until.planned);
    for (i, (g, c)) in gpu.wrists.iter().zip(&until.wrists).enumerate() {
        assert!(
            (g.is_nan() && c.is_nan()) || (g - c).abs() < 1e-3,
            "wrist value {i}: gpu {g} vs mirror {c}"
        );
    }
    for (i, (g, c)) in gpu.costs.iter().zip(&until.costs).enumerate() {
        assert!(
            (g.is_nan() && c.is_nan()) || (g - c).abs() <= 1e-3 * c.abs().max(1.0),
            "executed cost {i}: gpu {g} vs mirror {c}"
        );
    }
    for (i, (g, c)) in gpu.final_states.iter().zip(&until.final_states).enumerate() {
        // Positions within 1 mm or mrad, velocities within 1 cm/s or 10 mrad/s.
        let tol = if i % (2 * nv) < nv { 1e-3 } else { 1e-2 };
        assert!((g - c).abs() < tol, "final state value {i}: {g} vs {c}");
    }
    assert_close_nominals(&gpu.nominals, &until.nominals);
}

/// Nominal controls (−1…1) of the device and the mirror within 1e-3.
fn assert_close_nominals(gpu: &[f32], mirror: &[f32]) {
    assert_eq!(gpu.len(), mirror.len());
    for (i, (g, c)) in gpu.iter().zip(mirror).enumerate() {
        assert!(
            (g - c).abs() < 1e-3,
            "nominal control {i}: gpu {g} vs mirror {c}"
        );
    }
}

/// A plan can go on from where another left off: from its final states and
/// nominals (the warm start of BodyGen's next window), on the device as on
/// the mirror; zero nominals are the cold start, and nominals of the wrong
/// size or not finite are refused.
#[test]
fn a_plan_goes_on_from_given_nominals_as_on_the_mirror() {
    let Some(ctx) = device() else { return };
    let (config, planner, start, goals) = small_obstacle(&ctx);
    let starts = start.repeat(goals.len());
    let first = planner
        .plan_mirror(&start, &goals, &config)
        .expect("first mirror plan");
    let zeros = vec![0.0_f32; first.nominals.len()];
    assert_eq!(
        planner
            .plan_mirror_pairs_from(&starts, &zeros, &goals, &config, None)
            .expect("from zero nominals"),
        first,
        "zero nominals are the cold start"
    );
    let (from, nominals) = (&first.final_states, &first.nominals);
    let mirror = planner
        .plan_mirror_pairs_from(from, nominals, &goals, &config, None)
        .expect("mirror plan going on");
    let cold = planner
        .plan_mirror_pairs_from(from, &zeros, &goals, &config, None)
        .expect("mirror plan from the same states, cold");
    assert_ne!(mirror.wrists, cold.wrists, "the nominals are used");
    let gpu = planner
        .plan_pairs_from(&ctx, from, nominals, &goals, &config, None)
        .expect("device plan going on");
    for (i, (g, c)) in gpu.wrists.iter().zip(&mirror.wrists).enumerate() {
        assert!(
            (g - c).abs() < 1e-3,
            "wrist value {i}: gpu {g} vs mirror {c}"
        );
    }
    assert_close_nominals(&gpu.nominals, &mirror.nominals);
    // Finished early, it keeps the nominal it had then, on both.
    let mut done = |_: usize, w: &[f32]| w.len() / 6 >= 2;
    let gpu_until = planner
        .plan_pairs_from(&ctx, from, nominals, &goals, &config, Some(&mut done))
        .expect("device plan going on, cut");
    let mut done = |_: usize, w: &[f32]| w.len() / 6 >= 2;
    let mirror_until = planner
        .plan_mirror_pairs_from(from, nominals, &goals, &config, Some(&mut done))
        .expect("mirror plan going on, cut");
    assert_eq!(gpu_until.planned, vec![2; goals.len()]);
    assert_close_nominals(&gpu_until.nominals, &mirror_until.nominals);
    let err = planner
        .plan_pairs_from(&ctx, from, &nominals[1..], &goals, &config, None)
        .expect_err("a nominal short");
    assert!(
        format!("{err}").contains("nominal controls for 4 pairs"),
        "{err}"
    );
    let mut bad = nominals.clone();
    bad[7] = f32::NAN;
    let err = planner
        .plan_pairs_from(&ctx, from, &bad, &goals, &config, None)
        .expect_err("a NaN nominal");
    assert!(
        format!("{err}").contains("nominal control 7 of pair 0"),
        "{err}"
    );
}

/// The value's training targets (MPPI-improved costs, the value at the
/// horizon's end included) on the device agree with the mirror's.
#[test]
fn improved_costs_match_the_mirror() {
    let Some(ctx) = device() else { return };
    let scene = Scene::load("standing", "male").expect("scene");
    // A mild temperature, as in the plan's comparison with the mirror.
    let config = PlanConfig {
        samples: 13,
        horizon: 5,
        control_skip: 4,
        iterations: 2,
        lambda: 1.0,
        noise: 0.3,
        ..PlanConfig::default()
    };
    let planner = Planner::with_value_choice(&ctx, &scene, &config, &ValueChoice::Builtin)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(planner.setup.base.value_members > 0, "a value ships");
    let d = Data::new(&scene.model);
    let start: Vec<f32> = d.qpos.iter().chain(&d.qvel).map(|&x| x as f32).collect();
    let goals: Vec<[f32; 4]> = [1usize, 8, 15]
        .iter()
        .map(|&i| scene.targets[i].as_vec3().extend(0.0).to_array())
        .collect();
    let starts = start.repeat(goals.len());
    let gpu = planner
        .improved_costs(&ctx, &starts, &goals, &config)
        .expect("device");
    let cpu = planner
        .improved_costs_mirror(&starts, &goals, &config)
        .expect("mirror");
    assert_eq!(gpu.len(), goals.len());
    for (i, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
        assert!(
            g.is_finite() && (g - c).abs() <= 1e-3 * c.abs().max(1.0),
            "pair {i}: gpu {g} vs mirror {c}"
        );
    }
}

/// With a tempo the goals move along their references between executed
/// controls ([`PlanConfig::tempo`]): the device takes each step's goals
/// where the mirror does (they are written between the steps' recorded
/// kernels), and the wrist, pulled toward a goal that starts where it is,
/// goes a fraction of the way the unpaced plan goes in its first 0.3 s.
#[test]
fn a_paced_plan_follows_its_moving_goals_on_the_device_as_on_the_mirror() {
    let Some(ctx) = device() else { return };
    let (config, planner, start, goals) = small_standing(&ctx, 1, &[1, 9]);
    let paced = PlanConfig {
        tempo: Some(bodygen::planner::Tempo::default()),
        ..config.clone()
    };
    let gpu = planner
        .plan(&ctx, &start, &goals, &paced)
        .unwrap_or_else(|e| panic!("{e}"));
    let cpu = planner.plan_mirror(&start, &goals, &paced).expect("mirror");
    for (i, (g, c)) in gpu.wrists.iter().zip(&cpu.wrists).enumerate() {
        assert!(
            g.is_finite() && (g - c).abs() < 1e-3,
            "wrist value {i}: gpu {g} vs mirror {c}"
        );
    }
    let unpaced = planner
        .plan(&ctx, &start, &goals, &config)
        .expect("unpaced");
    assert_ne!(gpu.wrists, unpaced.wrists, "the tempo changes the plan");
    // 0.3 s: 15 controls of 20 ms, K 32, the default cost's race otherwise.
    let long = |tempo| PlanConfig {
        samples: 32,
        horizon: 15,
        control_skip: 10,
        executed: 15,
        relative_lambda: Some(0.3),
        tempo,
        ..config.clone()
    };
    // How much nearer the goal the nearer wrist came, m.
    let progress = |c: &PlanConfig| {
        let p = planner.plan(&ctx, &start, &goals, c).expect("plan");
        let q = p.executed;
        (0..p.pairs)
            .map(|pair| {
                let goal = glam::Vec3::from_slice(&goals[pair][..3]);
                let nearer = |k: usize| {
                    let v = &p.wrists[(pair * q + k) * 6..][..6];
                    let [r, l] = [&v[..3], &v[3..]].map(glam::Vec3::from_slice);
                    r.distance(goal).min(l.distance(goal))
                };
                nearer(0) - nearer(q - 1)
            })
            .collect::<Vec<f32>>()
    };
    let (slow, fast) = (
        progress(&long(Some(bodygen::planner::Tempo::default()))),
        progress(&long(None)),
    );
    eprintln!("nearer the goal after 0.3 s: paced {slow:?} m, unpaced {fast:?} m");
    for (s, f) in slow.iter().zip(&fast) {
        assert!(*s < 0.6 * f, "paced {s} m against unpaced {f} m");
    }
}

/// A plan of a reach already under way ([`Pairs::onsets`]) follows the
/// reference of the reach begun at its onset. One whose reference has ended
/// plans as the unpaced plan does, bit for bit, on the device and on the
/// mirror. From the state of a synthetic reach part way along, the paced
/// plan to its target goes on where a reference begun from rest there (no
/// onset) brakes the moving wrist; and unusable onsets are refused.
#[test]
fn a_reach_under_way_goes_on_from_its_onset() {
    use bodygen::inference::{BodyPoints, Timing, Window};
    use bodygen::planner::{Onset, Pairs, Tempo};
    let Some(ctx) = device() else { return };
    let (config, planner, start, goals) = small_standing(&ctx, 1, &[1, 9]);
    let paced = PlanConfig {
        tempo: Some(Tempo::default()),
        ..config.clone()
    };
    let starts = start.repeat(goals.len());
    let onsets = |elapsed: f32| -> Vec<Onset> {
        goals
            .iter()
            .map(|_| Onset {
                from: glam::Vec3::ZERO,
                elapsed,
            })
            .collect()
    };
    let ended = onsets(100.0);
    let pairs = Pairs {
        onsets: Some(&ended),
        ..Pairs::new(&starts, &goals)
    };
    let unpaced = planner
        .plan_pairs(&ctx, &starts, &goals, &config)
        .expect("unpaced");
    let (gpu, _) = planner
        .plan_pairs_of(&ctx, pairs, &paced, None, false)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(gpu.wrists, unpaced.wrists, "device");
    let (cpu, _) = planner
        .plan_mirror_pairs_of(pairs, &paced, None, false)
        .expect("mirror");
    let unpaced_cpu = planner
        .plan_mirror(&start, &goals, &config)
        .expect("mirror");
    assert_eq!(cpu.wrists, unpaced_cpu.wrists, "mirror");
    for (bad, says) in [
        (onsets(f32::NAN), "reach began"),
        (onsets(-1.0), "reach began"),
        (onsets(0.0)[..1].to_vec(), "1 reach onsets for 2 pairs"),
    ] {
        let pairs = Pairs {
            onsets: Some(&bad),
            ..Pairs::new(&starts, &goals)
        };
        let error = planner
            .plan_pairs_of(&ctx, pairs, &paced, None, false)
            .expect_err("refused")
            .to_string();
        assert!(error.contains(says), "{error}");
    }

    // Standing male's reach to target 5, noise-free, planned from the frame
    // where its wrist has gone 40 % of the way, for the 0.2 s of a window.
    let (scene, trial) = support::trial("standing", "male", 5, 0.0, 3);
    let fit = bodygen::ik::fit(
        &scene.model,
        &trial.recording,
        &bodygen::ik::IkOptions::default(),
    )
    .expect("ik");
    // IK numbers the wrists (left, right).
    let wrist = bodygen::heuristics::active_wrist(&fit.wrists);
    let path: Vec<glam::DVec3> = fit.wrists.iter().map(|w| w[wrist]).collect();
    let total = (path[path.len() - 1] - path[0]).length();
    let from = path
        .iter()
        .position(|p| (*p - path[0]).length() >= 0.4 * total)
        .expect("part way");
    let window = Window::of_fit(
        &fit,
        from + 1,
        6,
        6,
        &BodyPoints::new(&scene.model, &[]).expect("points"),
        0,
    );
    let config = PlanConfig {
        samples: 32,
        horizon: 15,
        control_skip: 10,
        executed: 10,
        relative_lambda: Some(0.3),
        noise: 0.2,
        tempo: Some(Tempo::default()),
        ..PlanConfig::default()
    };
    let planner = Planner::new(&ctx, &scene.model, &config, bodygen::scene::TABLE_HEIGHT)
        .unwrap_or_else(|e| panic!("{e}"));
    let goal = [(5, scene.reach_point_of(5))];
    let pace = Timing::Matched.into();
    let (states, targets) = window.pairs(&goal, 1, pace);
    let begun = window.onsets(&goal, 1, Tempo::default(), pace);
    assert!(window.onset.moving_for.is_some(), "the reach has begun");
    let travel = |onsets: Option<&[Onset]>| {
        let pairs = Pairs {
            onsets,
            ..Pairs::new(&states, &targets)
        };
        let (plan, _) = planner
            .plan_pairs_of(&ctx, pairs, &config, None, false)
            .expect("plan");
        let side = if wrist == 1 { 0 } else { 3 };
        let end = &plan.wrists[(plan.executed - 1) * 6 + side..][..3];
        (glam::DVec3::new(end[0].into(), end[1].into(), end[2].into()) - window.from).length()
    };
    let (going_on, from_rest) = (travel(Some(&begun)), travel(None));
    let observed = (glam::DVec3::from_array(window.observed[5]) - window.from).length();
    // 2026-12-25 (lead 0.1 s, the reference placed by the distance gone):
    // observed 0.176 m, from the onset 0.121 m, from rest 0.010 m.
    eprintln!(
        "over 0.2 s from 40 % along: observed {observed:.3} m, from the onset {going_on:.3} m, from rest {from_rest:.3} m"
    );
    assert!(
        going_on > 3.0 * from_rest,
        "{going_on} m against {from_rest} m"
    );
    assert!(
        going_on > 0.5 * observed,
        "{going_on} m against {observed} m observed"
    );
}

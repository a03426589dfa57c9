//! The specialised rollout kernel against the generic one on the device:
//! for the standing scene of both actors (with their shipped value
//! ensembles, so that every block runs), the same seeded batch through the kernel with every block
//! specialised and through the template as written, which walks the model
//! from its buffer. Where they part, each block is specialised alone (the
//! rest generic) to name the blocks that part on their own.
//!
//! The seated and Obstacle scenes are left out until the generic template is
//! mended there: the specialised kernel is the one every plan runs, and it
//! matches the CPU mirror in every scene (`kernels-tests/rollout.rs`); the
//! generic template, run here for the first time, departs from it for the
//! seated female actor, and in the Obstacle scene it (and, seated, a kernel
//! with only some blocks specialised) did not finish its 16 one-step
//! dispatches of 30 rollouts within minutes on lavapipe, where the standing
//! scenes take about a second.
//!
//! These run on whatever adapter `GpuContext` picks (lavapipe in CI). To skip
//! them, set `BODYGEN_SKIP_GPU_TESTS=1`; without that, no adapter is a failure.

use bodygen::dynamics::Data;
use bodygen::error::Error;
use bodygen::gpu::context::GpuContext;
use bodygen::gpu::rollout::{RolloutBatch, RolloutKernel, RolloutOutput, RolloutSetup, Split};
use bodygen::gpu::specialize::Block;
use bodygen::model::{GeomShape, Model};
use bodygen::scene::{ACTORS, ENVIRONMENTS, Scene};
use bodygen::value::ValueEnsemble;

mod support;
use support::device;

/// Largest departure from the generic kernel's output, as a fraction of the
/// largest magnitude in that output (costs, states or paths).
const TOLERANCE: f32 = 1e-4;

/// Steps per dispatch: the generic kernel's loops count against a software
/// adapter's per-invocation loop limit, which the host sizes for the
/// specialised kernel. Both kernels run the same split.
const SPLIT: Split = Split {
    rollouts: u32::MAX,
    steps: 1,
};

/// Three start states (rest; every joint off rest and moving; at the
/// table's near edge, pressing against it and leaning forward) × 2 goals ×
/// 5 samples × 16 steps: 30 rollouts, not a multiple of the workgroup.
fn batch(model: &Model, targets: &[glam::DVec3]) -> RolloutBatch {
    let nv = model.nv();
    let rest = Data::new(model);
    let mut moving = rest.clone();
    for j in 0..nv {
        moving.qpos[j] += 0.15 * (j as f64 * 1.3).sin();
        moving.qvel[j] = 0.8 * (j as f64 * 0.7).cos();
    }
    // The platform slides to 8 cm before the table's near edge, middle: the
    // legs (standing) or the chest (sitting) reach a centimetre or two into it.
    let table = &model.geoms[model.geom_id("table_top").expect("table")];
    let GeomShape::Box { half_size } = table.shape else {
        panic!("the table top is a box")
    };
    let start = model.bodies[model.body_id("platform").expect("platform")].pos;
    let edge = glam::DVec2::new(table.pos.x, table.pos.y - half_size.y - 0.08);
    let mut at_table = rest.clone();
    for (name, q, v) in [
        ("platform_x", edge.x - start.x, 0.0),
        ("platform_y", edge.y - start.y, 0.1),
        ("torso_lean_forward", 0.4, 0.5),
        ("shoulder_flex_r", 1.2, 2.0),
    ] {
        let j = model.joint_id(name).expect("joint");
        at_table.qpos[j] = q;
        at_table.qvel[j] = v;
    }
    let starts: Vec<f32> = [&rest, &moving, &at_table]
        .iter()
        .flat_map(|d| d.qpos.iter().chain(&d.qvel).map(|&x| x as f32))
        .collect();
    let goals: Vec<[f32; 4]> = [0, targets.len() - 1]
        .iter()
        .map(|&i| targets[i].as_vec3().extend(0.0).to_array())
        .collect();
    let (horizon, nu) = (16usize, model.nu());
    let nominal = (0..3 * goals.len() * horizon * nu)
        .map(|i| (i as f32 * 0.37).sin() * 0.6)
        .collect();
    RolloutBatch {
        starts,
        goals,
        nominal,
        samples: 5,
        horizon: horizon as u32,
        seed: 4321,
        weights: [1.0, 0.5, 0.01, 0.001],
        speed_weight: 0.02,
        idle_weight: 0.0,
        path_sample: Some(0),
        final_states: true,
        control_skip: 1,
        starts_per_pair: false,
    }
}

/// A scene's rollout setup with its shipped value ensemble at the horizon.
fn setup(env: &str, actor: &str) -> (Scene, RolloutSetup) {
    let scene = Scene::load(env, actor).expect("scene");
    let noise = vec![0.3; scene.model.nu()];
    let value = ValueEnsemble::builtin(actor, env)
        .expect("a shipped value")
        .expect("it loads");
    let setup = RolloutSetup::new(&scene.model, &noise, 0.75)
        .and_then(|s| s.with_value(&value, 1.0))
        .expect("setup");
    (scene, setup)
}

/// Where `out` departs from the generic kernel's `generic` by more than
/// [`TOLERANCE`] of the largest magnitude in `generic`; `None` where it does not.
fn departure(what: &str, generic: &[f32], out: &[f32]) -> Option<String> {
    if generic.len() != out.len() {
        return Some(format!(
            "{what}: {} values, generic {}",
            out.len(),
            generic.len()
        ));
    }
    let scale = generic.iter().fold(0.0f32, |m, x| m.max(x.abs()));
    let tol = TOLERANCE * scale;
    generic
        .iter()
        .zip(out)
        .position(|(g, o)| !g.is_finite() || !o.is_finite() || (g - o).abs() > tol)
        .map(|i| {
            format!(
                "{what}[{i}]: {} vs generic {} (tolerance {tol})",
                out[i], generic[i]
            )
        })
}

/// Every output where `out` departs from `generic`, or `None`.
fn departures(generic: &RolloutOutput, out: &RolloutOutput) -> Option<String> {
    let found: Vec<String> = [
        departure("costs", &generic.costs, &out.costs),
        departure("final states", &generic.finals, &out.finals),
        departure("wrist paths", &generic.paths, &out.paths),
    ]
    .into_iter()
    .flatten()
    .collect();
    (!found.is_empty()).then(|| found.join("; "))
}

/// One scene's batch on one device.
struct Case<'a> {
    ctx: &'a GpuContext,
    setup: &'a RolloutSetup,
    batch: &'a RolloutBatch,
}

impl Case<'_> {
    fn run(&self, kernel: &RolloutKernel) -> RolloutOutput {
        kernel
            .run(self.ctx, self.setup, self.batch, Some(SPLIT))
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// The blocks of `candidates` that, specialised alone by `build`, depart
    /// from `generic`, each with how.
    fn departing_blocks(
        &self,
        generic: &RolloutOutput,
        candidates: &[Block],
        build: &dyn Fn(&[Block]) -> Result<RolloutKernel, Error>,
    ) -> Vec<(Block, String)> {
        candidates
            .iter()
            .filter_map(|&block| {
                let kernel = build(&[block]).unwrap_or_else(|e| panic!("{}: {e}", block.name()));
                departures(generic, &self.run(&kernel)).map(|how| (block, how))
            })
            .collect()
    }
}

#[test]
fn specialised_kernel_matches_the_generic_one_standing() {
    let Some(ctx) = device() else { return };
    eprintln!("adapter: {}", bodygen::gpu::context::describe(&ctx.info));
    let mut failures = Vec::new();
    for env in ["standing"] {
        for (actor, _) in ACTORS {
            let (scene, setup) = setup(env, actor);
            let batch = batch(&scene.model, &scene.targets);
            let case = Case {
                ctx: &ctx,
                setup: &setup,
                batch: &batch,
            };
            let t0 = std::time::Instant::now();
            let generic = case.run(&RolloutKernel::generic(&ctx, &setup).expect("generic"));
            eprintln!(
                "{env}/{actor}: generic kernel {:.1} s",
                t0.elapsed().as_secs_f64()
            );
            let specialised = case.run(&RolloutKernel::new(&ctx, &setup).expect("specialised"));
            eprintln!(
                "{env}/{actor}: specialised kernel {:.1} s",
                t0.elapsed().as_secs_f64()
            );
            let Some(how) = departures(&generic, &specialised) else {
                continue;
            };
            let build =
                |blocks: &[Block]| RolloutKernel::with_specialised_blocks(&ctx, &setup, blocks);
            let blocks = case.departing_blocks(&generic, &Block::ALL, &build);
            let named = if blocks.is_empty() {
                "no block departs alone (they depart together)".to_string()
            } else {
                blocks
                    .iter()
                    .map(|(b, how)| format!("{} ({how})", b.name()))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            failures.push(format!(
                "{env}/{actor}: {how}; blocks departing alone: {named}"
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "the specialised kernel departs from the generic one:\n{}",
        failures.join("\n")
    );
}

/// The batch reaches the branches worth comparing: in every scene some
/// rollouts touch something (the contact term of the cost), and the value
/// adds to the cost (checked on the CPU mirror).
#[test]
fn the_batch_exercises_contacts_and_the_value() {
    for (env, _) in ENVIRONMENTS {
        let (scene, setup) = setup(env, "male");
        let mut batch = batch(&scene.model, &scene.targets);
        let with_value = setup.mirror(&batch, SPLIT).expect("mirror");
        let mut plain = setup.clone();
        plain.base.value_members = 0;
        let without_value = plain.mirror(&batch, SPLIT).expect("mirror");
        assert_ne!(
            with_value.costs, without_value.costs,
            "{env}: the value counts"
        );
        batch.weights = [0.0, 0.0, 0.0, 1.0];
        batch.speed_weight = 0.0;
        let contact = plain.mirror(&batch, SPLIT).expect("mirror");
        let touching = contact.costs.iter().filter(|&&c| c > 0.0).count();
        eprintln!(
            "{env}: {touching} of {} rollouts touch",
            contact.costs.len()
        );
        assert!(touching > 0, "{env}: no rollout touches anything");
    }
}

/// A block whose specialisation departs is named: a kernel whose
/// `site_positions` is specialised for a right wrist 5 cm off departs there
/// and nowhere else.
#[test]
fn a_departing_block_is_named() {
    let Some(ctx) = device() else { return };
    let (scene, setup) = setup("standing", "male");
    let batch = batch(&scene.model, &scene.targets);
    let case = Case {
        ctx: &ctx,
        setup: &setup,
        batch: &batch,
    };
    let mut moved_wrist = setup.clone();
    moved_wrist.base.wrist_r_pos[0] += 0.05;
    let build = |blocks: &[Block]| {
        let built_for = if blocks.contains(&Block::SitePositions) {
            &moved_wrist
        } else {
            &setup
        };
        RolloutKernel::with_specialised_blocks(&ctx, built_for, blocks)
    };
    let generic = case.run(&RolloutKernel::generic(&ctx, &setup).expect("generic"));
    let candidates = [Block::Forces, Block::SitePositions, Block::Integrate];
    let named: Vec<Block> = case
        .departing_blocks(&generic, &candidates, &build)
        .into_iter()
        .map(|(b, _)| b)
        .collect();
    assert_eq!(named, [Block::SitePositions]);
}

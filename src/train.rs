//! Training the planner's value ensemble ([`crate::value`]) by fitted value
//! iteration with MPPI-improved
//! targets (POLO): round `r` plans from every training state toward its goal
//! with the round-`r − 1` ensemble at the horizon's end, takes the improved
//! plan's cost as the target, and fits a fresh ensemble to it with Adam. So
//! after `rounds` rounds the value covers `rounds × horizon` controls beyond
//! the horizon.
//!
//! Training states are what the planner starts from when it infers: states
//! along human-like reaches (the synthetic actor, [`crate::synth`], to every
//! target, several trials each), with small perturbations, paired with goals
//! that are the reach point of the reach's own target, of another target, or
//! of a random point on the table (Experiment 2 moves targets), each jittered
//! by a few centimetres.

use crate::adam::Adam;
use glam::DVec3;
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal, Uniform};
use rayon::prelude::*;

use crate::dynamics::{Data, kinematics};
use crate::error::Error;
use crate::gpu::context::GpuContext;
use crate::planner::{PlanConfig, Planner};
use crate::scene::Scene;
use crate::synth::{Hand, SynthOptions, synthesize};
use crate::value::{HIDDEN, MEMBERS, Mlp, ValueEnsemble, ValueMeta, features, nearer_distance};

/// What and how long to train.
#[derive(Clone, Debug)]
pub struct TrainConfig {
    /// (state, goal) samples fitted to.
    pub samples: usize,
    /// Further samples held out, to measure the error.
    pub heldout: usize,
    /// Fitted value iterations.
    pub rounds: u32,
    /// The planner that improves the targets (horizon, K, MPPI iterations, cost weights).
    pub plan: PlanConfig,
    /// Adam: passes over the samples per member, minibatch size, step size.
    pub epochs: usize,
    /// See `epochs`.
    pub batch: usize,
    /// See `epochs`.
    pub learning_rate: f32,
    /// Decoupled weight decay (AdamW) of the weight matrices, per step × learning rate.
    pub weight_decay: f32,
    /// Members of the ensemble.
    pub members: usize,
    /// Seed of the samples, the initial weights and the bootstrap resampling.
    pub seed: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            samples: 1200,
            heldout: 200,
            rounds: 3,
            plan: PlanConfig {
                samples: 128,
                iterations: 3,
                ..PlanConfig::default()
            },
            epochs: 150,
            batch: 64,
            learning_rate: 1e-3,
            weight_decay: 1e-3,
            members: MEMBERS,
            seed: 1,
        }
    }
}

/// Most (state, goal) samples, fitted or held out, of one training.
pub const MAX_SAMPLES: usize = 100_000;
/// Most fitted value iterations.
pub const MAX_ROUNDS: u32 = 20;
/// Most Adam passes over the samples per member and round.
pub const MAX_EPOCHS: usize = 10_000;

impl TrainConfig {
    /// An error naming the first count outside its bound (above), or an
    /// unusable step size, before anything is planned or allocated.
    pub fn check(&self) -> Result<(), Error> {
        let bad = |m: String| Err(Error::Invalid(format!("train-value: {m}")));
        if !(1..=MAX_SAMPLES).contains(&self.samples) || self.heldout > MAX_SAMPLES {
            return bad(format!(
                "{} samples and {} held out: each at most {MAX_SAMPLES} (and at least 1 fitted)",
                self.samples, self.heldout
            ));
        }
        if !(1..=MAX_ROUNDS).contains(&self.rounds) {
            return bad(format!("{} rounds: needs 1 to {MAX_ROUNDS}", self.rounds));
        }
        if !(1..=MAX_EPOCHS).contains(&self.epochs) || self.batch == 0 || self.members == 0 {
            return bad(format!(
                "{} epochs of batches of {} for {} members: needs 1 to {MAX_EPOCHS} epochs and batches and members of at least 1",
                self.epochs, self.batch, self.members
            ));
        }
        let usable = |x: f32, least: f32| x.is_finite() && x >= least;
        if !usable(self.learning_rate, f32::MIN_POSITIVE) || !usable(self.weight_decay, 0.0) {
            return bad(format!(
                "learning rate {} and weight decay {}: finite, the rate above 0",
                self.learning_rate, self.weight_decay
            ));
        }
        self.plan.check()
    }
}

/// One training sample: a state (positions then velocities) and a goal.
#[derive(Clone, Debug)]
pub struct Sample {
    /// nv positions then nv velocities.
    pub state: Vec<f32>,
    /// The goal, m.
    pub goal: DVec3,
}

/// `n` samples of states along synthetic reaches in `scene`, paired with goals.
pub fn training_set(scene: &Scene, n: usize, seed: u64) -> Result<Vec<Sample>, Error> {
    let model = &scene.model;
    let nv = model.nv();
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let trials_per_target = n.div_ceil(18 * 12).max(1);
    let mut trials = Vec::new();
    for target in 1..=scene.targets.len() {
        for t in 0..trials_per_target {
            let options = SynthOptions {
                hand: Hand::Auto,
                seed: seed
                    .wrapping_mul(1000)
                    .wrapping_add((target * 31 + t) as u64),
                noise: 0.0,
            };
            trials.push(synthesize(scene, target, &options)?.qpos);
        }
    }
    let fps = crate::recording::PANOPTIC_FPS;
    let jitter = |sd: f64| {
        Normal::new(0.0, sd).map_err(|e| Error::Invalid(format!("the samples' jitter σ {sd}: {e}")))
    };
    let (dq, dv, dg) = (jitter(0.03)?, jitter(0.1)?, jitter(0.03)?);
    let table_x = Uniform::new(-0.65, 0.65)
        .map_err(|e| Error::Invalid(format!("the goals' x on the table, −0.65 to 0.65 m: {e}")))?;
    let table_y = Uniform::new(-0.3, 0.3)
        .map_err(|e| Error::Invalid(format!("the goals' y on the table, −0.3 to 0.3 m: {e}")))?;
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let qpos = &trials[i % trials.len()];
        let f = rng.random_range(1..qpos.len() - 1);
        let mut state = vec![0.0_f32; 2 * nv];
        for j in 0..nv {
            let v = (qpos[f + 1][j] - qpos[f - 1][j]) * fps / 2.0;
            state[j] = (qpos[f][j] + dq.sample(&mut rng)) as f32;
            state[nv + j] = (v + dv.sample(&mut rng)) as f32;
        }
        let own = (i % trials.len()) / trials_per_target;
        let object = match rng.random_range(0..10) {
            0..5 => scene.targets[own],
            5..8 => scene.targets[rng.random_range(0..scene.targets.len())],
            _ => DVec3::new(
                table_x.sample(&mut rng),
                table_y.sample(&mut rng),
                scene.targets[0].z,
            ),
        };
        let goal = Scene::reach_point(object);
        let goal = goal + DVec3::new(dg.sample(&mut rng), dg.sample(&mut rng), 0.0);
        out.push(Sample { state, goal });
    }
    Ok(out)
}

/// Moves every other sample's state to where a noisy rollout of one horizon
/// (zero nominal, the planner's noise) takes it: the value is evaluated at
/// the ends of the planner's noisy rollouts, so it must have seen such states
/// (faster, less tidy than a reach's) or the planner exploits its guesses there.
fn spread_like_rollouts(
    ctx: &GpuContext,
    scene: &Scene,
    plan: &PlanConfig,
    samples: &mut [Sample],
) -> Result<(), Error> {
    let model = &scene.model;
    let nv = model.nv();
    let moved: Vec<usize> = (1..samples.len()).step_by(2).collect();
    if moved.is_empty() {
        return Ok(());
    }
    let setup = crate::gpu::rollout::RolloutSetup::new(
        model,
        &plan.actuator_noise(model),
        crate::scene::TABLE_HEIGHT,
    )?;
    let batch = crate::gpu::rollout::RolloutBatch {
        starts: moved
            .iter()
            .flat_map(|&i| samples[i].state.iter().copied())
            .collect(),
        goals: vec![[0.0, 0.0, crate::scene::TABLE_HEIGHT as f32, 0.0]],
        nominal: vec![0.0; moved.len() * plan.horizon as usize * model.nu()],
        samples: 1,
        horizon: plan.horizon,
        seed: plan.seed ^ 0x5eed,
        weights: plan.weights,
        speed_weight: plan.speed_weight,
        idle_weight: plan.idle_weight,
        path_sample: None,
        final_states: true,
        control_skip: plan.control_skip,
        starts_per_pair: false,
    };
    let kernel = crate::gpu::rollout::RolloutKernel::new(ctx, &setup)?;
    let out = kernel.run(ctx, &setup, &batch, None)?;
    for (k, &i) in moved.iter().enumerate() {
        let state = &out.finals[k * 2 * nv..(k + 1) * 2 * nv];
        // A rollout that diverged keeps its start.
        if state.iter().all(|x| x.is_finite() && x.abs() < 1e3) {
            samples[i].state.copy_from_slice(state);
        }
    }
    Ok(())
}

/// Each sample's raw features (the wrists from the f64 kinematics).
pub fn sample_features(scene: &Scene, samples: &[Sample]) -> Result<Vec<Vec<f32>>, Error> {
    let model = &scene.model;
    let nv = model.nv();
    let site = |name: &str| {
        model
            .site_id(name)
            .ok_or_else(|| Error::Model(format!("model {} has no site {name}", model.name)))
    };
    let (wr, wl) = (site("wrist_r")?, site("wrist_l")?);
    let mut d = Data::new(model);
    Ok(samples
        .iter()
        .map(|s| {
            for j in 0..nv {
                d.qpos[j] = f64::from(s.state[j]);
                d.qvel[j] = f64::from(s.state[nv + j]);
            }
            kinematics(model, &mut d);
            features(&d.qpos, &d.qvel, d.site_xpos[wr], d.site_xpos[wl], s.goal)
        })
        .collect())
}

/// A layer's weights with Adam's moment estimates.
struct Param {
    w: DMatrix<f32>,
    adam: Adam<f32>,
}

impl Param {
    fn new(w: DMatrix<f32>, lr: f32) -> Param {
        let adam = Adam::new(w.len(), lr);
        Param { w, adam }
    }

    /// One AdamW step with weight decay `decay`.
    fn step(&mut self, grad: &DMatrix<f32>, decay: f32) {
        self.adam
            .step(self.w.as_mut_slice(), grad.as_slice(), decay);
    }
}

/// Adds the row vector `b` to every row of `z`.
fn add_rows(z: &mut DMatrix<f32>, b: &DMatrix<f32>) {
    for mut row in z.row_iter_mut() {
        row += b;
    }
}

/// Where the Huber loss turns from quadratic to linear, in standard deviations of the targets.
const HUBER_DELTA: f32 = 1.0;

/// Fits one member to standardised `x` (rows) and `y` by minibatch Adam on
/// the Huber loss; Glorot-uniform initial weights.
fn fit_member(x: &DMatrix<f32>, y: &DVector<f32>, config: &TrainConfig, seed: u64) -> Mlp {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let nf = x.ncols();
    let mut glorot = |rows: usize, cols: usize| {
        let a = (6.0 / (rows + cols) as f32).sqrt();
        DMatrix::from_fn(rows, cols, |_, _| rng.random_range(-a..a))
    };
    let lr = config.learning_rate;
    let mut w1 = Param::new(glorot(HIDDEN, nf), lr);
    let mut w2 = Param::new(glorot(HIDDEN, HIDDEN), lr);
    let mut w3 = Param::new(glorot(1, HIDDEN), lr);
    let mut b1 = Param::new(DMatrix::zeros(1, HIDDEN), lr);
    let mut b2 = Param::new(DMatrix::zeros(1, HIDDEN), lr);
    let mut b3 = Param::new(DMatrix::zeros(1, 1), lr);
    // A bootstrap resample of the rows: each member sees its own data set.
    let n = x.nrows();
    let rows: Vec<usize> = (0..n).map(|_| rng.random_range(0..n)).collect();
    for _ in 0..config.epochs {
        let mut order = rows.clone();
        for i in (1..order.len()).rev() {
            order.swap(i, rng.random_range(0..=i));
        }
        for batch in order.chunks(config.batch.max(1)) {
            let xb = x.select_rows(batch);
            let yb = DMatrix::from_fn(batch.len(), 1, |r, _| y[batch[r]]);
            let mut z1 = &xb * w1.w.transpose();
            add_rows(&mut z1, &b1.w);
            let a1 = z1.map(f32::tanh);
            let mut z2 = &a1 * w2.w.transpose();
            add_rows(&mut z2, &b2.w);
            let a2 = z2.map(f32::tanh);
            let out = &a2 * w3.w.transpose() + DMatrix::from_element(batch.len(), 1, b3.w[0]);
            // Huber loss (quadratic within one standard deviation of the
            // targets, linear beyond): contact-heavy states cost 10× the
            // rest and would otherwise dominate the fit.
            let dy =
                (out - yb).map(|e| e.clamp(-HUBER_DELTA, HUBER_DELTA)) * (2.0 / batch.len() as f32);
            let g3 = dy.transpose() * &a2;
            let gb3 = DMatrix::from_element(1, 1, dy.sum());
            let dz2 = (&dy * &w3.w).component_mul(&a2.map(|a| 1.0 - a * a));
            let g2 = dz2.transpose() * &a1;
            let gb2 = DMatrix::from_row_slice(1, HIDDEN, dz2.row_sum().as_slice());
            let dz1 = (&dz2 * &w2.w).component_mul(&a1.map(|a| 1.0 - a * a));
            let g1 = dz1.transpose() * &xb;
            let gb1 = DMatrix::from_row_slice(1, HIDDEN, dz1.row_sum().as_slice());
            let wd = config.weight_decay;
            w1.step(&g1, wd);
            b1.step(&gb1, 0.0);
            w2.step(&g2, wd);
            b2.step(&gb2, 0.0);
            w3.step(&g3, wd);
            b3.step(&gb3, 0.0);
        }
    }
    let row_major = |m: &DMatrix<f32>| -> Vec<f32> {
        m.row_iter()
            .flat_map(|r| r.iter().copied().collect::<Vec<_>>())
            .collect()
    };
    Mlp {
        w1: row_major(&w1.w),
        b1: b1.w.iter().copied().collect(),
        w2: row_major(&w2.w),
        b2: b2.w.iter().copied().collect(),
        w3: w3.w.iter().copied().collect(),
        b3: b3.w[0],
    }
}

/// Fits an ensemble to raw features and costs (members in parallel).
pub fn fit(
    features: &[Vec<f32>],
    targets: &[f32],
    config: &TrainConfig,
    seed: u64,
) -> Result<ValueEnsemble, Error> {
    fit_with_baseline(features, targets, 0.0, config, seed)
}

/// [`fit`] of the members to what `baseline` × the nearer wrist's distance
/// leaves of the targets.
pub fn fit_with_baseline(
    features: &[Vec<f32>],
    targets: &[f32],
    baseline: f32,
    config: &TrainConfig,
    seed: u64,
) -> Result<ValueEnsemble, Error> {
    let range = [
        targets.iter().copied().fold(f32::INFINITY, f32::min),
        targets.iter().copied().fold(f32::NEG_INFINITY, f32::max),
    ];
    let residual: Vec<f32> = features
        .iter()
        .zip(targets)
        .map(|(x, t)| {
            if baseline == 0.0 {
                *t
            } else {
                t - baseline * nearer_distance(x)
            }
        })
        .collect();
    let targets = &residual[..];
    let n = features.len();
    if n < 2 || targets.len() != n {
        return Err(Error::Invalid(format!(
            "value fit: {n} feature rows and {} targets",
            targets.len()
        )));
    }
    if let Some(i) = targets.iter().position(|t| !t.is_finite()) {
        return Err(Error::Model(format!(
            "value fit: target {i} is not finite (a planned rollout diverged)"
        )));
    }
    let nf = features[0].len();
    let mean: Vec<f32> = (0..nf)
        .map(|j| features.iter().map(|r| r[j]).sum::<f32>() / n as f32)
        .collect();
    let std: Vec<f32> = (0..nf)
        .map(|j| {
            let var = features
                .iter()
                .map(|r| (r[j] - mean[j]).powi(2))
                .sum::<f32>()
                / n as f32;
            // Features that never vary (a joint that stays put) keep unit scale.
            if var.sqrt() > 1e-4 { var.sqrt() } else { 1.0 }
        })
        .collect();
    let y_mean = targets.iter().sum::<f32>() / n as f32;
    let y_std = (targets.iter().map(|t| (t - y_mean).powi(2)).sum::<f32>() / n as f32)
        .sqrt()
        .max(1e-6);
    let x = DMatrix::from_fn(n, nf, |r, c| (features[r][c] - mean[c]) / std[c]);
    let y = DVector::from_iterator(n, targets.iter().map(|t| (t - y_mean) / y_std));
    let members: Vec<Mlp> = (0..config.members)
        .into_par_iter()
        .map(|m| {
            fit_member(
                &x,
                &y,
                config,
                seed.wrapping_mul(7919).wrapping_add(m as u64),
            )
        })
        .collect();
    Ok(ValueEnsemble {
        members,
        feature_mean: mean,
        feature_std: std,
        target_mean: y_mean,
        target_std: y_std,
        target_range: range,
        baseline,
        kappa: 0.0,
        meta: ValueMeta::default(),
    })
}

/// Errors of a value against reference costs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitError {
    /// Root mean square error, cost units.
    pub rmse: f64,
    /// RMSE over the references' standard deviation (0: perfect, 1: no better than their mean).
    pub relative: f64,
    /// Pearson correlation of value and reference.
    pub correlation: f64,
}

/// How well `predicted` matches `reference`.
pub fn fit_error(predicted: &[f32], reference: &[f32]) -> FitError {
    let n = reference.len().max(1) as f64;
    let p: Vec<f64> = predicted.iter().map(|&x| x.into()).collect();
    let r: Vec<f64> = reference.iter().map(|&x| x.into()).collect();
    let (pm, rm) = (p.iter().sum::<f64>() / n, r.iter().sum::<f64>() / n);
    let rmse = (p.iter().zip(&r).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / n).sqrt();
    let rsd = (r.iter().map(|b| (b - rm).powi(2)).sum::<f64>() / n).sqrt();
    let psd = (p.iter().map(|a| (a - pm).powi(2)).sum::<f64>() / n).sqrt();
    let cov = p
        .iter()
        .zip(&r)
        .map(|(a, b)| (a - pm) * (b - rm))
        .sum::<f64>()
        / n;
    FitError {
        rmse,
        relative: rmse / rsd.max(1e-12),
        correlation: cov / (psd * rsd).max(1e-12),
    }
}

/// What training measured.
#[derive(Clone, Debug, Default)]
pub struct TrainReport {
    /// Per round: (train error, held-out error) against that round's targets.
    pub rounds: Vec<(FitError, FitError)>,
    /// Held out: the value against the MPPI cost over the controls it covers
    /// (a long-horizon plan without a value).
    pub long_horizon: Option<FitError>,
    /// Seconds spent planning targets and fitting.
    pub plan_seconds: f64,
    /// See `plan_seconds`.
    pub fit_seconds: f64,
}

/// Trains an ensemble for `scene`; `log` hears progress.
pub fn train(
    ctx: &GpuContext,
    scene: &Scene,
    config: &TrainConfig,
    log: &mut dyn FnMut(&str),
) -> Result<(ValueEnsemble, TrainReport), Error> {
    config.check()?;
    let model = &scene.model;
    let table = crate::scene::TABLE_HEIGHT;
    let mut samples = training_set(scene, config.samples + config.heldout, config.seed)?;
    spread_like_rollouts(ctx, scene, &config.plan, &mut samples)?;
    let x = sample_features(scene, &samples)?;
    let starts: Vec<f32> = samples
        .iter()
        .flat_map(|s| s.state.iter().copied())
        .collect();
    let goals: Vec<[f32; 4]> = samples
        .iter()
        .map(|s| s.goal.as_vec3().extend(0.0).to_array())
        .collect();
    let (train_rows, held_rows) = (0..config.samples, config.samples..samples.len());
    let mut report = TrainReport::default();
    let mut value: Option<ValueEnsemble> = None;
    for round in 0..config.rounds {
        let t0 = std::time::Instant::now();
        let planner = Planner::with_value(ctx, model, &config.plan, table, value.as_ref())?;
        let plan = PlanConfig {
            seed: config.plan.seed.wrapping_add(round),
            ..config.plan.clone()
        };
        let y = planner.improved_costs(ctx, &starts, &goals, &plan)?;
        report.plan_seconds += t0.elapsed().as_secs_f64();
        let t1 = std::time::Instant::now();
        // Round r's targets cover r horizons of physics steps.
        let steps = (round + 1) * config.plan.horizon * config.plan.control_skip.max(1);
        let fitted = fit_with_baseline(
            &x[train_rows.clone()],
            &y[train_rows.clone()],
            config.plan.weights[0] * steps as f32,
            config,
            config.seed.wrapping_add(u64::from(round) * 101),
        )?;
        report.fit_seconds += t1.elapsed().as_secs_f64();
        let predict = |rows: std::ops::Range<usize>| -> Vec<f32> {
            x[rows].iter().map(|r| fitted.value(r)).collect()
        };
        let errors = (
            fit_error(&predict(train_rows.clone()), &y[train_rows.clone()]),
            fit_error(&predict(held_rows.clone()), &y[held_rows.clone()]),
        );
        log(&format!(
            "round {}/{}: targets {:.1}–{:.1} (mean {:.1}); train RMSE {:.2} ({:.0} % of sd), held-out RMSE {:.2} ({:.0} % of sd, r = {:.3}); {:.0} s planning, {:.0} s fitting",
            round + 1,
            config.rounds,
            y.iter().copied().fold(f32::INFINITY, f32::min),
            y.iter().copied().fold(f32::NEG_INFINITY, f32::max),
            y.iter().sum::<f32>() / y.len() as f32,
            errors.0.rmse,
            errors.0.relative * 100.0,
            errors.1.rmse,
            errors.1.relative * 100.0,
            errors.1.correlation,
            t0.elapsed().as_secs_f64() - t1.elapsed().as_secs_f64(),
            t1.elapsed().as_secs_f64(),
        ));
        report.rounds.push(errors);
        value = Some(fitted);
    }
    let mut value =
        value.ok_or_else(|| Error::Invalid("train-value: at least one round is needed".into()))?;
    let covers = config.rounds * config.plan.horizon;
    if config.heldout > 0 {
        // The reference: plans over the controls the value covers, no value.
        let t0 = std::time::Instant::now();
        let long = PlanConfig {
            horizon: covers,
            seed: config.plan.seed.wrapping_add(1000),
            ..config.plan.clone()
        };
        let planner = Planner::new(ctx, model, &long, table)?;
        let held_starts = &starts[held_rows.start * 2 * model.nv()..];
        let reference =
            planner.improved_costs(ctx, held_starts, &goals[held_rows.clone()], &long)?;
        let predicted: Vec<f32> = x[held_rows].iter().map(|r| value.value(r)).collect();
        let e = fit_error(&predicted, &reference);
        report.plan_seconds += t0.elapsed().as_secs_f64();
        log(&format!(
            "held out: value vs the {covers}-control MPPI cost without a value: RMSE {:.2} ({:.0} % of sd), r = {:.3}, mean {:.1} vs {:.1}",
            e.rmse,
            e.relative * 100.0,
            e.correlation,
            predicted.iter().sum::<f32>() / predicted.len() as f32,
            reference.iter().sum::<f32>() / reference.len() as f32,
        ));
        report.long_horizon = Some(e);
    }
    value.meta = ValueMeta {
        actor: scene.actor.clone(),
        environment: scene.environment.clone(),
        horizon: config.plan.horizon,
        control_skip: config.plan.control_skip,
        weights: config.plan.weights,
        speed_weight: config.plan.speed_weight,
        covers,
        notes: training_notes(config, &report),
    };
    Ok((value, report))
}

fn training_notes(config: &TrainConfig, report: &TrainReport) -> Vec<(String, String)> {
    let mut notes = vec![
        ("seed".to_string(), config.seed.to_string()),
        ("samples".into(), config.samples.to_string()),
        ("heldout".into(), config.heldout.to_string()),
        ("rounds".into(), config.rounds.to_string()),
        ("mppi_samples".into(), config.plan.samples.to_string()),
        ("mppi_iterations".into(), config.plan.iterations.to_string()),
        ("mppi_noise".into(), config.plan.noise.to_string()),
        (
            "mppi_platform_noise".into(),
            config.plan.platform_noise.to_string(),
        ),
        ("epochs".into(), config.epochs.to_string()),
        ("plan_seconds".into(), format!("{:.0}", report.plan_seconds)),
        ("fit_seconds".into(), format!("{:.0}", report.fit_seconds)),
    ];
    if let Some((_, held)) = report.rounds.last() {
        notes.push((
            "heldout_rmse_last_round".into(),
            format!("{:.3}", held.rmse),
        ));
    }
    if let Some(e) = report.long_horizon {
        notes.push(("heldout_rmse_long_horizon".into(), format!("{:.3}", e.rmse)));
        notes.push((
            "heldout_correlation_long_horizon".into(),
            format!("{:.3}", e.correlation),
        ));
    }
    notes
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every shipped ensemble loads, fits its body and says what it was trained for.
    #[test]
    fn the_shipped_ensembles_load_and_match_their_scenes() {
        for (env, _) in crate::scene::ENVIRONMENTS {
            for (actor, _) in crate::scene::ACTORS {
                let v = ValueEnsemble::builtin(actor, env)
                    .unwrap_or_else(|| panic!("no ensemble for {actor}-{env}"))
                    .unwrap_or_else(|e| panic!("{e}"));
                let scene = crate::scene::Scene::load(env, actor).expect("scene");
                assert_eq!(v.inputs(), crate::value::feature_count(scene.model.nv()));
                assert_eq!(
                    (v.meta.actor.as_str(), v.meta.environment.as_str()),
                    (actor, env)
                );
                assert_eq!(v.members.len(), MEMBERS);
                assert_eq!(v.meta.weights, PlanConfig::default().weights);
                assert!(
                    v.meta
                        .notes
                        .iter()
                        .any(|(k, _)| k == "heldout_rmse_long_horizon")
                );
            }
        }
    }
}

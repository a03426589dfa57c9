//! `bodygen train-value`: the value ensemble that lets a short horizon plan
//! a whole reach, trained for an actor in a scene and written as safetensors.

use std::path::PathBuf;

use clap::Args;

use crate::error::Error;
use crate::scene::Scene;
use crate::train::{TrainConfig, train};

/// `bodygen train-value`'s flags.
#[derive(Args, Debug)]
pub struct TrainValueArgs {
    /// Environment (name or MJCF path).
    #[arg(long, default_value = "standing")]
    scene: String,
    /// Actor (name or MJCF path).
    #[arg(long, default_value = "male")]
    actor: String,
    /// (state, goal) samples to fit.
    #[arg(long, default_value_t = 1200)]
    samples: usize,
    /// Further samples held out to measure the error.
    #[arg(long, default_value_t = 200)]
    heldout: usize,
    /// Fitted value iterations (the value covers rounds × horizon controls).
    #[arg(long, default_value_t = 3)]
    rounds: u32,
    /// Adam passes over the samples, per member and round.
    #[arg(long, default_value_t = 150)]
    epochs: usize,
    /// The planner's cost p5 per physics step of each wrist's squared
    /// speed, per (m/s)² (the value is the cost to go under it).
    #[arg(long, default_value_t = crate::planner::PlanConfig::default().speed_weight)]
    speed_weight: f32,
    /// Seed of samples, weights and noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// GPU adapter (substring of its name).
    #[arg(long)]
    adapter: Option<String>,
    /// The safetensors file to write (scenes/values/<actor>-<scene>.safetensors to ship it).
    #[arg(long)]
    out: PathBuf,
}

impl From<&TrainValueArgs> for TrainConfig {
    /// The training's settings from the flags, the rest as [`TrainConfig::default`].
    fn from(args: &TrainValueArgs) -> TrainConfig {
        TrainConfig {
            samples: args.samples,
            heldout: args.heldout,
            rounds: args.rounds,
            epochs: args.epochs,
            seed: args.seed,
            plan: crate::planner::PlanConfig {
                speed_weight: args.speed_weight,
                ..TrainConfig::default().plan
            },
            ..Default::default()
        }
    }
}

impl TrainValueArgs {
    /// Trains the ensemble, its progress on stderr, and writes it to `--out`.
    pub fn run(self) -> Result<(), Error> {
        let config = TrainConfig::from(&self);
        config.check()?;
        let scene = Scene::load(&self.scene, &self.actor)?;
        let ctx = super::adapters::open(self.adapter)?;
        let t0 = std::time::Instant::now();
        let (value, report) = train(&ctx, &scene, &config, &mut |line| eprintln!("{line}"))?;
        value.save(&self.out)?;
        eprintln!(
            "wrote {} ({} members, covers {} controls after the horizon) in {:.0} s ({:.0} s planning targets, {:.0} s fitting)",
            self.out.display(),
            value.members.len(),
            value.meta.covers,
            t0.elapsed().as_secs_f64(),
            report.plan_seconds,
            report.fit_seconds
        );
        Ok(())
    }
}

//! `sgrv2 bench train`: training steps per second on a backend, and what a step's time goes to
//! (building the examples, forward, backward, optimizer).

use super::summary;
use crate::options::BackendArg;
use anyhow::Context;
use sgrv2::data::PointSampling;
use std::time::Instant;

/// Arguments of `sgrv2 bench train`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    backend: BackendArg,
    /// Network preset.
    #[arg(long, default_value = "tiny")]
    preset: String,
    /// Timed steps (after 3 warm-up steps).
    #[arg(long, default_value_t = 30)]
    steps: usize,
    /// Batch size (the shipped models: 8).
    #[arg(long, default_value_t = 8)]
    batch: usize,
    /// Points (default: the preset's).
    #[arg(long)]
    points: Option<usize>,
    /// Threads the batch is split over (`train --replicas`).
    #[arg(long, default_value_t = 1)]
    replicas: usize,
}

/// Runs `sgrv2 bench train`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    use rand::SeedableRng;
    use sgrv2::policy::PolicyConfig;
    use sgrv2::train::{Augmentation, TrainConfig, TrainingSet, train_on};
    let device = args.backend.device()?;
    let mut network = crate::options::preset("--preset", &args.preset)?;
    network.num_points = args.points.unwrap_or(network.num_points);
    let mut config = TrainConfig::authors(PolicyConfig::new(network));
    let warm_up = 3;
    config.steps = args.steps.max(1) + warm_up;
    config.batch = args.batch;
    config.replicas = args.replicas;
    config.checkpoint_every = usize::MAX;
    let task = sgrv2::sim::task_by_name("pick_and_lift").context("pick_and_lift: missing")?;
    let episodes = (0..5)
        .map(|k| sgrv2::sim::demonstrate(task, k).map(|d| d.episode))
        .collect::<Result<Vec<_>, _>>()?;
    let set = TrainingSet::new(episodes, true, config.policy.bounds);
    // The data side alone: augmented, resampled examples.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let sampling = PointSampling { seed: None, ..config.policy.sampling };
    let mut example = Vec::new();
    for i in 0..40 {
        let t = Instant::now();
        set.example(i % set.len(), &Augmentation::default(), &sampling, &mut rng)?;
        example.push(t.elapsed().as_secs_f64());
    }
    let run = std::env::temp_dir().join(format!("sgrv2-bench-train-{}", std::process::id()));
    let trained = train_on(&device, &config, &set, &run, false, |_| {})?;
    let _ = std::fs::remove_dir_all(&run);
    let seconds: Vec<f64> = trained.log.iter().map(|l| l.seconds).collect();
    let steps: Vec<f64> = seconds.windows(2).skip(warm_up - 1).map(|w| w[1] - w[0]).collect();
    let (step, _) = summary(&steps);
    let (prep, _) = summary(&example);
    outln!(
        "train {} on {} ({} points, batch {}, {} replica(s)): {:.2} steps/s; a step {step:.0} ms of forward + backward \
         + AdamW, while a second thread builds the next batch's examples ({:.0} ms: {} x {prep:.1} ms) \
         and index plans (medians of {} steps)",
        args.preset,
        args.backend.name,
        config.policy.sampling.points,
        args.batch,
        args.replicas,
        1000.0 / step,
        prep * args.batch as f64,
        args.batch,
        steps.len()
    );
    Ok(())
}

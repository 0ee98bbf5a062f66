//! `sgrv2 train --control dense`: a dense-control policy from demonstrations (every frame pair of
//! the suite's episodes, or of a dataset folder's, and DAgger's labelled rollouts), with the
//! paper's dense recipe; progress bar, JSON-lines log, checkpoints, `--resume`, a loss-curve
//! picture, and `<out>/model/`.

use super::train::{Args, demonstrations};
use crate::progress;
use anyhow::Context;
use indicatif::ProgressBar;
use sgrv2::policy::DensePolicy;
use sgrv2::train::dagger::{DAGGER_SEED_OFFSET, DaggerSettings, collect_rollouts};
use sgrv2::train::plot::{Series, YAxis, line_chart, smooth};
use sgrv2::train::{DenseStepLog, DenseTrainingSet, TrainConfig, train_dense};

/// The loss curves of a dense log as an SVG chart.
fn loss_curve(log: &[DenseStepLog], title: &str) -> String {
    let window = (log.len() / 50).max(1);
    let term = |name: &str, f: fn(&DenseStepLog) -> f64| Series {
        name: name.into(),
        points: smooth(&log.iter().map(|l| (l.step as f64, f(l))).collect::<Vec<_>>(), window),
    };
    let series = [
        term("total", |l| l.total),
        term("direction", |l| l.direction),
        term("magnitude", |l| l.magnitude),
        term("rotation", |l| l.rotation),
        term("open", |l| l.open),
        term("smoothness", |l| l.smoothness),
    ];
    line_chart(title, "step", "loss (moving average)", &series, YAxis::Log)
}

/// The DAgger rounds `--dagger` names: each model's rollouts on its seeds, labelled by the dense
/// expert, added to `set`; what each round was, for `data.json`.
fn dagger_rounds(
    args: &Args,
    config: &TrainConfig,
    set: &mut DenseTrainingSet,
    device: &burn::prelude::Device,
) -> anyhow::Result<Vec<serde_json::Value>> {
    if args.dagger.is_empty() {
        return Ok(Vec::new());
    }
    let Some(name) = args.task.as_deref() else {
        anyhow::bail!("--dagger labels rollouts with a suite task's expert: give --task");
    };
    if !(0.0..=1.0).contains(&args.dagger_beta) {
        anyhow::bail!("--dagger-beta {}: give a probability in [0, 1]", args.dagger_beta);
    }
    let task = crate::options::task(name)?;
    let mut rounds = Vec::with_capacity(args.dagger.len());
    for (k, dir) in args.dagger.iter().enumerate() {
        let policy = DensePolicy::load_dir(dir, device)
            .with_context(|| format!("--dagger {}", dir.display()))?;
        let first = DAGGER_SEED_OFFSET + 1000 * k as u64;
        let settings = DaggerSettings {
            seeds: (first..first + args.dagger_rollouts).collect(),
            beta: args.dagger_beta.powi(k as i32 + 1),
            seed: args.seed + k as u64,
        };
        let bar = progress::styled(
            ProgressBar::new(args.dagger_rollouts),
            "{bar:30} {pos}/{len} DAgger rollouts, ETA {eta}",
        );
        let rollouts = collect_rollouts(&policy, task, &settings, |done, _| {
            bar.set_position(done as u64);
        })?;
        bar.finish_and_clear();
        let successes = rollouts.iter().filter(|r| r.success).count();
        let frames: usize = rollouts.iter().map(|r| r.actions.len()).sum();
        eprintln!(
            "DAgger round {}: {} rolled out on seeds {first}-{} (beta {}): {successes} of {} \
             succeeded, {frames} frames labelled by the expert",
            k + 1,
            dir.display(),
            first + args.dagger_rollouts - 1,
            settings.beta,
            rollouts.len()
        );
        for rollout in rollouts {
            set.add_labelled(rollout.episode, &rollout.actions, config.policy.dense_turn);
        }
        rounds.push(serde_json::json!({
            "model": dir.display().to_string(), "seeds": settings.seeds, "beta": settings.beta,
            "successes": successes, "frames": frames,
        }));
    }
    Ok(rounds)
}

/// Runs `sgrv2 train --control dense` with `config` (from [`super::train::train_config`]).
pub fn run(args: &Args, config: &TrainConfig) -> anyhow::Result<()> {
    let episodes = demonstrations(
        args.task.as_deref(),
        args.data.as_deref(),
        args.demos,
        args.demo_seed,
        args.detours,
    )?;
    let mut set = DenseTrainingSet::new(episodes, config.policy.bounds, config.policy.dense_turn);
    let device = burn::prelude::Device::flex();
    let dagger = dagger_rounds(args, config, &mut set, &device)?;
    eprintln!(
        "training dense {} ({} parameters) on {} frame pairs of {} demonstrations: {} steps of batch {}",
        config.policy.network.name,
        config.policy.network.init_dense(&device)?.trainable_params(),
        set.len(),
        set.episodes().len(),
        config.steps,
        config.batch
    );
    std::fs::create_dir_all(&args.out).with_context(|| format!("{}", args.out.display()))?;
    let data = match (&args.task, &args.data) {
        (Some(task), _) => serde_json::json!({
            "task": task, "demos": args.demos, "detours": args.detours,
            "demo_seeds": (args.demo_seed..args.demo_seed + args.demos).collect::<Vec<_>>(),
            "dagger": dagger,
        }),
        (None, Some(dir)) => {
            serde_json::json!({ "data": dir.display().to_string(), "episodes": set.episodes().len() })
        }
        (None, None) => serde_json::Value::Null,
    };
    let data_path = args.out.join("data.json");
    std::fs::write(&data_path, serde_json::to_string_pretty(&data)?)
        .with_context(|| format!("{}", data_path.display()))?;
    let bar = progress::styled(ProgressBar::new(config.steps as u64), progress::STEPS);
    let trained = train_dense(config, &set, &args.out, args.resume, |line| {
        bar.set_position(line.step as u64 + 1);
        bar.set_message(format!(
            "loss {:.3} (direction {:.3}, magnitude {:.3}, rotation {:.3}, open {:.3})",
            line.total, line.direction, line.magnitude, line.rotation, line.open
        ));
    })?;
    bar.finish();
    let title = format!(
        "{} (dense, {})",
        args.task.as_deref().unwrap_or("dataset"),
        config.policy.network.name
    );
    std::fs::write(args.out.join("loss_curve.svg"), loss_curve(&trained.log, &title))?;
    let steps = config.steps.saturating_sub(trained.start);
    outln!(
        "trained {steps} steps in {:.0} s ({:.2} steps/s); dense policy in {}",
        trained.seconds,
        steps as f64 / trained.seconds.max(1e-9),
        args.out.join("model").display()
    );
    Ok(())
}

//! `sgrv2 train --control dense`: a dense-control policy from demonstrations (every frame pair of
//! the suite's episodes, or of a dataset folder's), with the paper's dense recipe; progress bar,
//! JSON-lines log, checkpoints, `--resume`, a loss-curve picture, and `<out>/model/`.

use super::train::{Args, demonstrations};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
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

/// Runs `sgrv2 train --control dense` with `config` (from [`super::train::train_config`]).
pub fn run(args: &Args, config: &TrainConfig) -> anyhow::Result<()> {
    let episodes = demonstrations(
        args.task.as_deref(),
        args.data.as_deref(),
        args.demos,
        args.demo_seed,
        args.detours,
    )?;
    let set = DenseTrainingSet::new(episodes, config.policy.bounds, config.policy.dense_turn);
    let device = burn::prelude::Device::flex();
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
            "demo_seeds": (args.demo_seed..args.demo_seed + args.demos).collect::<Vec<_>>()
        }),
        (None, Some(dir)) => {
            serde_json::json!({ "data": dir.display().to_string(), "episodes": set.episodes().len() })
        }
        (None, None) => serde_json::Value::Null,
    };
    let data_path = args.out.join("data.json");
    std::fs::write(&data_path, serde_json::to_string_pretty(&data)?)
        .with_context(|| format!("{}", data_path.display()))?;
    let bar = ProgressBar::new(config.steps as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} steps, {per_sec}, ETA {eta} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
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

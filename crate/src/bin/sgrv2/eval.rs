//! `sgrv2 eval`: a policy on a task of the suite — closed-loop success over fresh seeds (disjoint from
//! the training seeds) and offline errors on held-out demonstrations; with `--run RUN --last 5`, the
//! paper's protocol (the mean over the run's last 5 checkpoints). A table, or `--json`.

use burn::prelude::Device;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use sgrv2::eval::{ClosedLoopReport, EVAL_SEED_OFFSET, OfflineReport, closed_loop, offline};
use sgrv2::model::Policy;
use sgrv2::sim::{demonstrate, task_by_name};
use sgrv2::train::trainer::last_checkpoints;
use std::error::Error;
use std::path::PathBuf;

/// Seeds of the held-out demonstrations: apart from training and closed-loop seeds.
pub const HELDOUT_SEED_OFFSET: u64 = 200_000;

/// Arguments of `sgrv2 eval`.
#[derive(clap::Args)]
pub struct Args {
    /// A policy folder (`config.json`, `model.safetensors`).
    #[arg(long, required_unless_present = "run")]
    model: Option<PathBuf>,
    /// A training run folder: evaluate its last `--last` checkpoints and report their mean.
    #[arg(long, conflicts_with = "model")]
    run: Option<PathBuf>,
    /// Checkpoints averaged with `--run` (the paper: 5).
    #[arg(long, default_value_t = 5)]
    last: usize,
    /// The suite task.
    #[arg(long)]
    task: String,
    /// Closed-loop episodes.
    #[arg(long, default_value_t = 50)]
    episodes: u64,
    /// Seed of the first closed-loop episode.
    #[arg(long, default_value_t = EVAL_SEED_OFFSET)]
    seed: u64,
    /// Held-out demonstrations for the offline errors.
    #[arg(long, default_value_t = 5)]
    heldout: u64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// One policy's results.
#[derive(Serialize)]
pub struct PolicyReport {
    /// The policy folder.
    pub model: String,
    /// Closed loop.
    pub closed_loop: ClosedLoopReport,
    /// Offline.
    pub offline: OfflineReport,
}

/// The whole evaluation.
#[derive(Serialize)]
pub struct Report {
    /// The task.
    pub task: String,
    /// Mean closed-loop success over the policies.
    pub success_rate: f64,
    /// Its spread: the standard deviation over checkpoints, or for one policy the binomial standard
    /// error `sqrt(p (1 - p) / n)`.
    pub success_spread: f64,
    /// Every policy evaluated.
    pub policies: Vec<PolicyReport>,
}

fn table(r: &Report) {
    println!(
        "task {}: closed-loop success {:.1} % +- {:.1} ({} polic{})",
        r.task,
        100.0 * r.success_rate,
        100.0 * r.success_spread,
        r.policies.len(),
        if r.policies.len() == 1 { "y" } else { "ies" }
    );
    println!(
        "{:<48} {:>9} {:>12} {:>12} {:>9} {:>10}",
        "model", "success", "position cm", "rotation deg", "gripper", "collision"
    );
    for p in &r.policies {
        let o = &p.offline.overall;
        if o.count == 0 {
            println!(
                "{:<48} {:>8.1}%   (no held-out demonstrations)",
                p.model,
                100.0 * p.closed_loop.success_rate
            );
            continue;
        }
        println!(
            "{:<48} {:>8.1}% {:>12.2} {:>12.1} {:>8.0}% {:>9.0}%",
            p.model,
            100.0 * p.closed_loop.success_rate,
            100.0 * o.position_error_m,
            o.rotation_error_deg,
            100.0 * o.gripper_accuracy,
            100.0 * o.collision_accuracy
        );
        for (k, m) in p.offline.per_keyframe.iter().enumerate() {
            println!(
                "  keyframe {k:<37} {:>9} {:>12.2} {:>12.1} {:>8.0}% {:>9.0}%",
                m.count,
                100.0 * m.position_error_m,
                m.rotation_error_deg,
                100.0 * m.gripper_accuracy,
                100.0 * m.collision_accuracy
            );
        }
    }
}

/// Evaluates the policy folders `models` on `task`.
pub fn evaluate(
    models: &[PathBuf],
    task_name: &str,
    episodes: u64,
    seed: u64,
    heldout: u64,
    quiet: bool,
) -> Result<Report, Box<dyn Error>> {
    let task = task_by_name(task_name)
        .ok_or_else(|| format!("--task {task_name}: unknown (see sgrv2 generate --list)"))?;
    if episodes == 0 {
        return Err("--episodes 0: evaluate at least one closed-loop episode".into());
    }
    if models.is_empty() {
        return Err("no policy to evaluate".into());
    }
    let heldout: Vec<_> = (0..heldout)
        .map(|k| demonstrate(task, HELDOUT_SEED_OFFSET + k).map(|d| d.episode))
        .collect::<Result<_, _>>()?;
    let seeds: Vec<u64> = (0..episodes).map(|k| seed + k).collect();
    let mut policies = Vec::new();
    for dir in models {
        let policy = Policy::load_dir(dir, &Device::flex())?;
        let bar = if quiet { ProgressBar::hidden() } else { ProgressBar::new(seeds.len() as u64) };
        bar.set_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} episodes, ETA {eta} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_message(dir.display().to_string());
        let closed = closed_loop(&policy, task, &seeds, |done, _| bar.set_position(done as u64))?;
        bar.finish_and_clear();
        let offline = offline(&policy, &heldout)?;
        policies.push(PolicyReport {
            model: dir.display().to_string(),
            closed_loop: closed,
            offline,
        });
    }
    let rates: Vec<f64> = policies.iter().map(|p| p.closed_loop.success_rate).collect();
    let mean = rates.iter().sum::<f64>() / rates.len().max(1) as f64;
    let spread = if rates.len() > 1 {
        (rates.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (rates.len() - 1) as f64).sqrt()
    } else {
        (mean * (1.0 - mean) / seeds.len().max(1) as f64).sqrt()
    };
    Ok(Report { task: task.name().into(), success_rate: mean, success_spread: spread, policies })
}

/// Runs `sgrv2 eval`.
pub fn run(args: &Args) -> Result<(), Box<dyn Error>> {
    let models: Vec<PathBuf> = match (&args.model, &args.run) {
        (Some(m), _) => vec![m.clone()],
        (None, Some(run)) => last_checkpoints(run, args.last)?,
        (None, None) => return Err("give --model or --run".into()),
    };
    let report = evaluate(&models, &args.task, args.episodes, args.seed, args.heldout, args.json)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        table(&report);
    }
    Ok(())
}

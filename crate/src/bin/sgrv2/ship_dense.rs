//! `sgrv2 ship --task T --control dense [--semantic E]`: trains a suite task's dense-control model
//! with the shipped dense settings (or finishes the run already in `runs/T_dense`, `runs/T_dense_E`
//! with the semantic branch; first the DAgger rounds' runs, `runs/T_dense[_E]_round<k>`, where the
//! task has them), evaluates it — closed loop on 50 fresh seeds, the paper's mean over the last 5
//! checkpoints, offline errors on held-out demonstrations, the random-action rate on 100 seeds —
//! and writes `models/T_dense[_E]/`:
//! `config.json`, `model.safetensors`, `loss_curve.svg`, `eval.json` and the card `README.md`.

use super::eval::evaluate_dense_with_progress;
use super::ship::{Args, CardFigures, copy, sha256};
use crate::train;
use sgrv2::data::{DENSE_CAMERAS, MAX_STEP_METRES, MAX_STEP_RADIANS};
use sgrv2::eval::{DenseEvalReport, EVAL_SEED_OFFSET, EvalSettings};
use sgrv2::geometry::bounds::TABLE_TOP;
use sgrv2::sim::dense_env::step_limit;
use sgrv2::sim::random_actions::random_rollout;
use sgrv2::sim::task_by_name;
use sgrv2::train::dense_loss::BETA;
use sgrv2::train::{DenseStepLog, TrainConfig, last_checkpoints, read_log, wall_seconds};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Random-action episodes of the card (seeds from [`EVAL_SEED_OFFSET`]).
const RANDOM_EPISODES: u64 = 100;

/// What `ship --control dense` measured.
#[derive(serde::Serialize)]
struct ShippedDenseEval {
    /// The shipped (final) model.
    model: DenseEvalReport,
    /// The paper's protocol: the last 5 checkpoints.
    last_5_checkpoints: DenseEvalReport,
    /// Successes of random actions in [`RANDOM_EPISODES`] episodes.
    random_action_successes: usize,
}

/// The card's words for the DAgger rounds in a run's `data.json` (empty without): each round's
/// rollouts, and the wall time of each round's run in `runs`.
fn dagger_data(rounds: &serde_json::Value, runs: &Path, name: &str) -> anyhow::Result<String> {
    let Some(rounds) = rounds.as_array().filter(|r| !r.is_empty()) else {
        return Ok(String::new());
    };
    let rounds_said = match rounds.len() {
        1 => "a DAgger round".to_string(),
        n => format!("{n} DAgger rounds"),
    };
    let mut s = format!(
        "; and the rollouts of {rounds_said} labelled by the dense expert (`train::dagger`):"
    );
    for (k, round) in rounds.iter().enumerate() {
        let seeds = round["seeds"].as_array().map_or(&[][..], Vec::as_slice);
        let (first, last) = (seeds.first(), seeds.last());
        let log: Vec<DenseStepLog> = read_log(&train::dense_round_run(runs, name, k))?;
        write!(
            s,
            " round {k}'s model (trained {:.0} s) on seeds {}-{} at beta {}, {} of {} succeeded, {} frames;",
            wall_seconds(log.iter().map(|l| l.seconds)),
            first.unwrap_or(&serde_json::Value::Null),
            last.unwrap_or(&serde_json::Value::Null),
            round["beta"],
            round["successes"],
            seeds.len(),
            round["frames"]
        )?;
    }
    Ok(s.trim_end_matches(';').to_string())
}

/// The card of a shipped dense model.
fn card(
    args: &Args,
    run: &Path,
    log: &[DenseStepLog],
    wall: f64,
    eval: &ShippedDenseEval,
    hashes: &[(&str, String)],
) -> anyhow::Result<String> {
    let task = args.task.as_str();
    let semantic = args.semantic.as_deref();
    let name = train::dense_model_name(task, semantic);
    let config = std::fs::read_to_string(run.join("train_config.json"))?;
    let config: TrainConfig = serde_json::from_str(&config)?;
    let data: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("data.json"))?)?;
    let seeds = data["demo_seeds"].as_array().map_or(0, Vec::len);
    let description = task_by_name(task).map_or("", |t| t.description());
    let limit = task_by_name(task).map_or(0, step_limit);
    let (m, last) = (&eval.model, &eval.last_5_checkpoints);
    let network = &config.policy.network;
    let mut s = String::new();
    let with = if semantic.is_some() { " with the semantic branch" } else { "" };
    writeln!(
        s,
        "# {task}: dense-control SGRv2 `{}`{with} trained on {seeds} demonstrations\n",
        network.name
    )?;
    writeln!(s, "Task: {description}.\n")?;
    writeln!(s, "| | |\n|---|---|")?;
    writeln!(
        s,
        "| training data | suite demonstrations, seeds 0-{}, every frame pair{} |",
        seeds.max(1) - 1,
        dagger_data(&data["dagger"], &args.runs, &name)?
    )?;
    if let Some(branch) = super::ship::semantic_branch(network) {
        writeln!(s, "| semantic branch | {branch}, of the front and wrist cameras' images |")?;
    }
    writeln!(
        s,
        "| control | one delta action a step (motion in the gripper's frame, shortened to {} cm and \
         {} degrees; open state), from {} points of the {} cameras in the end-effector frame \
         ({}); at most {limit} steps |",
        100.0 * MAX_STEP_METRES,
        MAX_STEP_RADIANS.to_degrees().round(),
        config.policy.sampling.points,
        DENSE_CAMERAS.join(" and "),
        if config.policy.bounds.min[2] > TABLE_TOP {
            "the table cropped away"
        } else {
            "the table kept"
        }
    )?;
    writeln!(
        s,
        "| recipe | {} steps of batch {}, AdamW lr {} (no warm-up, cosine), weight decay {}, loss \
         betas {:?} (direction and magnitude, rotation, open, smoothness), {}, seed {} |",
        config.steps,
        config.batch,
        config.lr,
        config.weight_decay,
        BETA,
        match network.semantic_channels {
            Some(_) => format!("feature drop {}", config.augmentation.feature_drop),
            None => "no augmentation".into(),
        },
        config.seed
    )?;
    CardFigures::new(wall, log.len(), m, last).write_rows(&mut s)?;
    writeln!(
        s,
        "| random actions | {} of {RANDOM_EPISODES} episodes (seeds {EVAL_SEED_OFFSET}-{}) |",
        eval.random_action_successes,
        EVAL_SEED_OFFSET + RANDOM_EPISODES - 1
    )?;
    for (file, hash) in hashes {
        writeln!(s, "| sha256 of `{file}` | `{hash}` |")?;
    }
    let o = &m.policies[0].offline;
    writeln!(
        s,
        "\n## Offline errors on {} held-out demonstrations (seeds from 200000), {} frames\n",
        args.heldout, o.count
    )?;
    writeln!(s, "| direction (deg) | step length (mm) | turn (deg) | open state |")?;
    writeln!(s, "|---:|---:|---:|---:|")?;
    writeln!(
        s,
        "| {:.1} | {:.2} | {:.3} | {:.1} % |",
        o.direction_error_deg,
        o.magnitude_error_mm,
        o.rotation_error_deg,
        100.0 * o.open_accuracy
    )?;
    let steps: Vec<usize> = m.policies[0].closed_loop.episodes.iter().map(|e| e.steps).collect();
    let succeeded: Vec<usize> =
        m.policies[0].closed_loop.episodes.iter().filter(|e| e.success).map(|e| e.steps).collect();
    if let (Some(min), Some(max)) = (succeeded.iter().min(), succeeded.iter().max()) {
        writeln!(
            s,
            "\nSuccessful episodes took {min}-{max} steps (all episodes: {} steps in total).",
            steps.iter().sum::<usize>()
        )?;
    }
    writeln!(s, "\n![loss curve](loss_curve.svg)\n")?;
    let argv = train::shipped_dense(
        task,
        semantic,
        PathBuf::from("runs").join(&name),
        false,
        Default::default(),
    )
    .argv();
    let flag = semantic.map_or(String::new(), |e| format!(" --semantic {e}"));
    writeln!(
        s,
        "## Re-train\n\n```\ncargo run -p sgrv2 --features cli --release -- ship --task {task} --control dense{flag}\n```\n"
    )?;
    let runs = Path::new("runs");
    let rounds: Vec<String> = (0..train::shipped_dense_dagger_rounds(task))
        .map(|k| {
            let round = train::shipped_dense_dagger_round(
                task,
                semantic,
                runs,
                k,
                false,
                Default::default(),
            );
            format!("`sgrv2 {}`, ", round.argv().join(" "))
        })
        .collect();
    writeln!(
        s,
        "which runs {}`sgrv2 {}`, then `sgrv2 eval` on the final model and on `--run runs/{name} --last 5`.",
        rounds.concat(),
        argv.join(" ")
    )?;
    Ok(s)
}

/// Runs `sgrv2 ship --control dense`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let semantic = args.semantic.as_deref();
    if let Some(encoder) = semantic {
        crate::options::semantic_encoder(encoder, None)?;
    }
    let name = train::dense_model_name(&args.task, semantic);
    let run = args.runs.join(&name);
    let trained = |run: &Path| run.join("model").join("model.safetensors").is_file();
    let rounds = train::shipped_dense_dagger_rounds(&args.task);
    for k in 0..rounds {
        let round = train::dense_round_run(&args.runs, &name, k);
        if !trained(&round) {
            eprintln!("DAgger round {k} of {rounds}: {}", round.display());
            let resume = round.join("log.jsonl").is_file();
            let backend = args.backend.clone();
            train::run(&train::shipped_dense_dagger_round(
                &args.task, semantic, &args.runs, k, resume, backend,
            ))?;
        }
    }
    if !trained(&run) {
        let resume = run.join("log.jsonl").is_file();
        let backend = args.backend.clone();
        train::run(&train::shipped_dense(&args.task, semantic, run.clone(), resume, backend))?;
    }
    let log: Vec<DenseStepLog> = read_log(&run)?;
    let wall = wall_seconds(log.iter().map(|l| l.seconds));
    eprintln!("evaluating {} ...", run.display());
    let settings =
        EvalSettings { heldout: args.heldout, ..EvalSettings::new(&args.task, args.episodes) };
    let model =
        evaluate_dense_with_progress(&[run.join("model")], &settings, &args.backend, false, None)?;
    let settings =
        EvalSettings { heldout: 0, ..EvalSettings::new(&args.task, args.checkpoint_episodes) };
    let last = last_checkpoints(&run, 5)?;
    let last_5_checkpoints =
        evaluate_dense_with_progress(&last, &settings, &args.backend, false, None)?;
    let task = crate::options::task(&args.task)?;
    let random_action_successes = (EVAL_SEED_OFFSET..EVAL_SEED_OFFSET + RANDOM_EPISODES)
        .filter(|&seed| random_rollout(task, seed).success)
        .count();
    let eval = ShippedDenseEval { model, last_5_checkpoints, random_action_successes };
    let out = args.models.join(&name);
    std::fs::create_dir_all(&out).map_err(|e| anyhow::anyhow!("{}: {e}", out.display()))?;
    for file in ["config.json", "model.safetensors"] {
        copy(&run.join("model").join(file), &out.join(file))?;
    }
    copy(&run.join("loss_curve.svg"), &out.join("loss_curve.svg"))?;
    std::fs::write(out.join("eval.json"), serde_json::to_string_pretty(&eval)?)?;
    let hashes = vec![
        ("model.safetensors", sha256(&out.join("model.safetensors"))?),
        ("config.json", sha256(&out.join("config.json"))?),
    ];
    std::fs::write(out.join("README.md"), card(args, &run, &log, wall, &eval, &hashes)?)?;
    outln!(
        "{} (dense): closed-loop success {:.0} % (last 5 checkpoints {:.1} % +- {:.1}; random actions \
         {} of {RANDOM_EPISODES}); card in {}",
        args.task,
        100.0 * eval.model.success_rate,
        100.0 * eval.last_5_checkpoints.success_rate,
        100.0 * eval.last_5_checkpoints.success_spread,
        eval.random_action_successes,
        out.join("README.md").display()
    );
    Ok(())
}

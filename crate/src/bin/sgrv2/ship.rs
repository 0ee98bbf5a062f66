//! `sgrv2 ship --task T`: trains a suite task's model with the shipped settings (or finishes the run
//! already in `runs/T`) until a training seed fits its training demonstrations (`ship_tries`),
//! evaluates it — closed loop on 50 fresh seeds, the paper's mean over the last 5
//! checkpoints, offline errors on held-out demonstrations — and writes `models/T/`: `config.json`,
//! `model.safetensors`, `loss_curve.svg`, `eval.json` and the card `README.md`.

use crate::eval::evaluate_with_progress;
use crate::options::BackendArg;
use crate::ship_tries::{Try, closest, run_folder, train_until_fit};
use crate::train;
use crate::train::ControlArg;
use anyhow::Context;
use sgrv2::eval::{DenseEvalReport, EVAL_SEED_OFFSET, EvalReport, EvalSettings, FIT_LIMIT_M};
use sgrv2::model::semantic::SemanticEncoder;
use sgrv2::policy::{Policy, PolicySource};
use sgrv2::sim::task_by_name;
use sgrv2::train::loss::DENSE_TEMPERATURE_OTHERS;
use sgrv2::train::{StepLog, TrainConfig};
use sgrv2::train::{last_checkpoints, read_log};
use sha2::{Digest, Sha256};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `sgrv2 ship`.
#[derive(clap::Args)]
pub struct Args {
    /// The suite task.
    #[arg(long)]
    pub(super) task: String,
    /// Where runs live (the run is `<runs>/<task>`).
    #[arg(long, default_value = "runs")]
    pub(super) runs: PathBuf,
    /// Where models live (the model is `<models>/<task>`).
    #[arg(long, default_value = "models")]
    pub(super) models: PathBuf,
    /// Closed-loop episodes (fresh seeds from 100,000).
    #[arg(long, default_value_t = 50)]
    pub(super) episodes: u64,
    /// Closed-loop episodes for each of the last 5 checkpoints (the same first seeds).
    #[arg(long, default_value_t = 20)]
    pub(super) checkpoint_episodes: u64,
    /// Held-out demonstrations for the offline errors (seeds from 200,000).
    #[arg(long, default_value_t = 5)]
    pub(super) heldout: u64,
    /// Training seeds to try (0, 1, ...) until one fits its training demonstrations (keyframe
    /// models; each retry is the run `<runs>/<task>_seed<seed>`).
    #[arg(long, default_value_t = 3)]
    pub(super) tries: u64,
    /// With the semantic branch of this frozen 2-D encoder (`mobilenet_v2`): the run is
    /// `<runs>/<task>_<encoder>` and the model `<models>/<task>_<encoder>` (`<task>_dense_<encoder>`
    /// with `--control dense`), beside the geometric one.
    #[arg(long, value_name = "ENCODER")]
    pub(super) semantic: Option<String>,
    /// The control mode: `dense` trains the dense-control model, `<runs>/<task>_dense` and
    /// `<models>/<task>_dense`.
    #[arg(long, value_enum, default_value_t = ControlArg::Keyframe)]
    control: ControlArg,
    #[command(flatten)]
    pub(super) backend: BackendArg,
}

/// What `evaluate` reports of the shipped model and of the last 5 checkpoints.
#[derive(serde::Serialize)]
struct ShippedEval {
    /// The shipped (final) model.
    model: EvalReport,
    /// The paper's protocol: the last 5 checkpoints.
    last_5_checkpoints: EvalReport,
    /// The training seed of the shipped model.
    shipped_seed: u64,
    /// The training seeds tried, each with its fit to its training demonstrations.
    training_tries: Vec<Try>,
}

pub(super) fn sha256(path: &Path) -> anyhow::Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("{}", path.display()))?;
    Ok(Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect())
}

pub(super) fn copy(from: &Path, to: &Path) -> anyhow::Result<()> {
    std::fs::copy(from, to).with_context(|| format!("{} -> {}", from.display(), to.display()))?;
    Ok(())
}

/// The figures every card's table gives, keyframe and dense alike.
pub(super) struct CardFigures {
    /// Training seconds.
    wall: f64,
    /// Training steps.
    steps: usize,
    /// The shipped model's closed-loop success and its spread.
    success: (f64, f64),
    /// Its closed-loop episodes (seeds from [`EVAL_SEED_OFFSET`]).
    episodes: usize,
    /// The last checkpoints' mean success and its spread.
    last_5: (f64, f64),
    /// Checkpoints in that mean.
    checkpoints: usize,
    /// Episodes of each checkpoint.
    checkpoint_episodes: usize,
}

/// What a card reads from an evaluation, keyframe or dense.
pub(super) trait Evaluated {
    /// The mean closed-loop success and its spread.
    fn success(&self) -> (f64, f64);
    /// Each policy's closed-loop episodes.
    fn episodes(&self) -> Vec<usize>;
}

impl Evaluated for EvalReport {
    fn success(&self) -> (f64, f64) {
        (self.success_rate, self.success_spread)
    }

    fn episodes(&self) -> Vec<usize> {
        self.policies.iter().map(|p| p.closed_loop.episodes.len()).collect()
    }
}

impl Evaluated for DenseEvalReport {
    fn success(&self) -> (f64, f64) {
        (self.success_rate, self.success_spread)
    }

    fn episodes(&self) -> Vec<usize> {
        self.policies.iter().map(|p| p.closed_loop.episodes.len()).collect()
    }
}

impl CardFigures {
    /// The figures of a run of `steps` in `wall` seconds whose model gave `model` and whose last
    /// checkpoints gave `last`.
    pub fn new(wall: f64, steps: usize, model: &impl Evaluated, last: &impl Evaluated) -> Self {
        let checkpoints = last.episodes();
        Self {
            wall,
            steps,
            success: model.success(),
            episodes: model.episodes().first().copied().unwrap_or(0),
            last_5: last.success(),
            checkpoints: checkpoints.len(),
            checkpoint_episodes: checkpoints.first().copied().unwrap_or(0),
        }
    }

    /// The wall-time and closed-loop rows.
    pub fn write_rows(&self, s: &mut String) -> std::fmt::Result {
        let (wall, n) = (self.wall, self.episodes);
        writeln!(
            s,
            "| wall time | {wall:.0} s on this 2-core machine ({:.2} steps/s) |",
            self.steps as f64 / wall.max(1e-9)
        )?;
        writeln!(
            s,
            "| closed loop, this model | {:.0} % +- {:.0} (binomial standard error) on {n} fresh seeds ({}-{}) |",
            100.0 * self.success.0,
            100.0 * self.success.1,
            EVAL_SEED_OFFSET,
            EVAL_SEED_OFFSET + n as u64 - 1
        )?;
        writeln!(
            s,
            "| closed loop, paper's protocol | {:.1} % +- {:.1} (mean and standard deviation over the last {} checkpoints, {} seeds each) |",
            100.0 * self.last_5.0,
            100.0 * self.last_5.1,
            self.checkpoints,
            self.checkpoint_episodes
        )
    }
}

/// A card's words for `network`'s semantic branch, `None` without one.
pub fn semantic_branch(network: &sgrv2::model::SgrV2Config) -> Option<String> {
    match (network.semantic_encoder, network.semantic_channels) {
        (Some(SemanticEncoder::MobileNetV2 { layer }), Some(channels)) => Some(format!(
            "frozen ImageNet MobileNetV2 `features[0 ..= {layer}]` (torchvision's weights, \
             `mobilenet_v2-b0353104.pth`), its map projected to {channels} channels, read at each \
             point's pixel and fused after stage 2"
        )),
        (Some(SemanticEncoder::Clip), Some(channels)) => Some(format!(
            "frozen CLIP ResNet-50 layer 4, projected to {channels} channels, fused after stage 2"
        )),
        _ => None,
    }
}

/// The card of a shipped model, the training try `shipped` (one of `eval.training_tries`).
fn card(
    task: &str,
    semantic: Option<&str>,
    shipped: &Try,
    log: &[StepLog],
    eval: &ShippedEval,
    heldout: u64,
    hashes: &[(&str, String)],
) -> anyhow::Result<String> {
    let run = &shipped.run;
    let config = std::fs::read_to_string(run.join("train_config.json"))?;
    let config: TrainConfig = serde_json::from_str(&config)?;
    let description = task_by_name(task).map_or("", |t| t.description());
    let (m, last) = (&eval.model, &eval.last_5_checkpoints);
    let offline = &m.policies[0].offline;
    let mut s = String::new();
    let network = &config.policy.network;
    let branch = semantic_branch(network);
    let with = if branch.is_some() { " with the semantic branch" } else { "" };
    writeln!(s, "# {task}: SGRv2 `{}`{with} trained on 5 demonstrations\n", network.name)?;
    writeln!(s, "Task: {description}.\n")?;
    writeln!(s, "| | |\n|---|---|")?;
    let data: serde_json::Value = std::fs::read_to_string(run.join("data.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_else(|| serde_json::json!({ "demo_seeds": [0, 1, 2, 3, 4] }));
    let seeds: Vec<String> = data["demo_seeds"]
        .as_array()
        .map(|a| a.iter().map(|v| v.to_string()).collect())
        .unwrap_or_default();
    writeln!(s, "| training data | suite demonstrations, seeds {} |", seeds.join(", "))?;
    if let Some(branch) = &branch {
        writeln!(s, "| semantic branch | {branch} |")?;
    }
    let network = &config.policy.network;
    if let Some(encoding) = network.point_normals {
        let mut frame = network.point_yaw_frame_degrees.map_or(String::new(), |period| {
            format!(
                "; each point predicts the yaw in its own frame, its normal's azimuth folded into \
                 {period} degrees (`model::yaw_frames`)"
            )
        });
        if network.offset_frame() {
            frame.push_str(
                "; each point predicts its offset's horizontal part in its normal's frame \
                 (`model::yaw_frames`)",
            );
        }
        writeln!(
            s,
            "| not the authors' | each point's surface normal as an input ({} encoding){frame} |",
            encoding.name()
        )?;
    }
    if let Some(period) = network.yaw_label_period_degrees {
        writeln!(
            s,
            "| not the authors' | the yaw label's period: {period} degrees, the z bins a period apart one \
             class in the loss and the decoding (`model::yaw_period`) |"
        )?;
    }
    writeln!(
        s,
        "| recipe | {} steps of batch {}, {} points, AdamW lr {} (warm-up {}, cosine), weight decay {}, \
         dense supervision {}, demo augmentation {}, seed {} |",
        config.steps,
        config.batch,
        config.policy.sampling.points,
        config.lr,
        config.warmup,
        config.weight_decay,
        dense_supervision(&config),
        if config.demo_augmentation { "on" } else { "off" },
        config.seed
    )?;
    let a = &config.augmentation;
    let label = match a.label_yaw {
        sgrv2::sim::ExpertYaw::Turns => "turned with the scene".to_string(),
        sgrv2::sim::ExpertYaw::Fixed => "kept (the expert's yaw does not follow the scene)".into(),
        sgrv2::sim::ExpertYaw::TurnsModulo { period_degrees } => {
            format!(
                "turned with the scene, folded every {period_degrees} degrees as the expert does"
            )
        }
    };
    let mirror = if a.mirror > 0.0 {
        format!("; mirrored across y = 0 with probability {} (not the authors')", a.mirror)
    } else {
        String::new()
    };
    let whole_demo = if a.whole_demo_in_bounds {
        " (re-drawn until every keyframe of the demonstration stays inside the bounds; not the \
         authors')"
    } else {
        ""
    };
    writeln!(
        s,
        "| augmentation | translation +-{} m, yaw +-{} degrees in {}-degree steps{whole_demo}; \
         rotation label {label}; colour drop {}{mirror} |",
        a.translation, a.yaw_degrees, a.yaw_step_degrees, a.colour_drop
    )?;
    CardFigures::new(shipped.wall_s, log.len(), m, last).write_rows(&mut s)?;
    let fit = match shipped.fit.fits() {
        true => format!("worst {}", shipped.worst()),
        false => {
            format!("**did not fit**: worst {}, the closest of the seeds tried", shipped.worst())
        }
    };
    let others: String = eval
        .training_tries
        .iter()
        .filter(|t| t.seed != shipped.seed)
        .map(|t| {
            format!(
                "; training seed {}: {} after {:.0} s, not shipped",
                t.seed,
                t.worst(),
                t.wall_s
            )
        })
        .collect();
    writeln!(
        s,
        "| fit to its training demonstrations | {fit} (limit {:.0} cm, `sgrv2::eval::fit`){others} |",
        100.0 * FIT_LIMIT_M
    )?;
    writeln!(s, "| random actions | 0 of 100 episodes (the suite's test) |")?;
    for (file, hash) in hashes {
        writeln!(s, "| sha256 of `{file}` | `{hash}` |")?;
    }
    writeln!(s, "\n## Offline errors on {heldout} held-out demonstrations (seeds from 200000)\n")?;
    writeln!(s, "| keyframe | samples | position (cm) | rotation (deg) | gripper | collision |")?;
    writeln!(s, "|---|---|---|---|---|---|")?;
    let row = |name: String, k: &sgrv2::eval::KeyframeMetrics| {
        format!(
            "| {name} | {} | {:.2} | {:.1} | {:.0} % | {:.0} % |",
            k.count,
            100.0 * k.position_error_m,
            k.rotation_error_deg,
            100.0 * k.gripper_accuracy,
            100.0 * k.collision_accuracy
        )
    };
    for (i, k) in offline.per_keyframe.iter().enumerate() {
        writeln!(s, "{}", row(i.to_string(), k))?;
    }
    writeln!(s, "{}", row("all".into(), &offline.overall))?;
    writeln!(s, "\n![loss curve](loss_curve.svg)\n")?;
    let (flag, name) = match semantic {
        Some(e) => (format!(" --semantic {e}"), format!("{task}_{e}")),
        None => (String::new(), task.to_string()),
    };
    writeln!(
        s,
        "## Re-train\n\n```\ncargo run -p sgrv2 --features cli --release -- ship --task {task}{flag}\n```\n"
    )?;
    let retrain = run_folder(Path::new("runs"), &name, shipped.seed);
    let argv = train::shipped(task, retrain.clone(), false, Default::default())
        .with_seed(shipped.seed)
        .with_semantic(semantic.map(str::to_string))
        .argv();
    writeln!(
        s,
        "which trains seeds 0, 1, ... until one fits its training demonstrations; for the shipped \
         seed it runs `sgrv2 {}`, then `sgrv2 eval` on the final model and on `--run {} --last 5`.",
        argv.join(" "),
        retrain.display()
    )?;
    Ok(s)
}

/// Runs `sgrv2 ship`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    crate::options::task(&args.task)?;
    if args.control == ControlArg::Dense {
        return super::ship_dense::run(args);
    }
    let name = match &args.semantic {
        Some(encoder) => {
            crate::options::semantic_encoder(encoder, None)?;
            format!("{}_{encoder}", args.task)
        }
        None => args.task.clone(),
    };
    let training_tries = train_until_fit(args, &name)?;
    let shipped = closest(&training_tries).context("no training try")?.clone();
    let run = &shipped.run;
    let log: Vec<StepLog> = read_log(run)?;
    let last = last_checkpoints(run, 5)?;
    eprintln!("evaluating {} ...", run.display());
    let settings =
        EvalSettings { heldout: args.heldout, ..EvalSettings::new(&args.task, args.episodes) };
    let model = [PolicySource::Folder(run.join("model"))];
    let model = evaluate_with_progress(&model, &settings, &args.backend, false, None)?;
    let settings =
        EvalSettings { heldout: 0, ..EvalSettings::new(&args.task, args.checkpoint_episodes) };
    let last: Vec<PolicySource> = last.into_iter().map(PolicySource::Folder).collect();
    let last_5_checkpoints = evaluate_with_progress(&last, &settings, &args.backend, false, None)?;
    let eval =
        ShippedEval { model, last_5_checkpoints, shipped_seed: shipped.seed, training_tries };
    let out = args.models.join(&name);
    std::fs::create_dir_all(&out).with_context(|| format!("{}", out.display()))?;
    // Saved again rather than copied: the weights file in its canonical byte layout.
    Policy::load_dir(&run.join("model"), &args.backend.device()?)?.save_dir(&out)?;
    copy(&run.join("loss_curve.svg"), &out.join("loss_curve.svg"))?;
    std::fs::write(out.join("eval.json"), serde_json::to_string_pretty(&eval)?)?;
    let hashes = vec![
        ("model.safetensors", sha256(&out.join("model.safetensors"))?),
        ("config.json", sha256(&out.join("config.json"))?),
    ];
    std::fs::write(
        out.join("README.md"),
        card(&args.task, args.semantic.as_deref(), &shipped, &log, &eval, args.heldout, &hashes)?,
    )?;
    outln!(
        "{}: closed-loop success {:.0} % (last 5 checkpoints {:.1} % +- {:.1}); card in {}",
        args.task,
        100.0 * eval.model.success_rate,
        100.0 * eval.last_5_checkpoints.success_rate,
        100.0 * eval.last_5_checkpoints.success_spread,
        out.join("README.md").display()
    );
    Ok(())
}

/// The card's words for the dense supervision: on or off, and its rotation / gripper / collision
/// temperature where it is not the authors'.
fn dense_supervision(config: &TrainConfig) -> String {
    let t = config.dense_temperature_others;
    match config.dense {
        false => "off".into(),
        true if t == DENSE_TEMPERATURE_OTHERS => "on".into(),
        true => format!(
            "on (rotation / gripper / collision temperature {t}, authors {DENSE_TEMPERATURE_OTHERS})"
        ),
    }
}

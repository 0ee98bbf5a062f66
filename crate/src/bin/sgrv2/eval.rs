//! `sgrv2 eval`: a policy on a task of the suite — closed-loop success over fresh seeds (disjoint from
//! the training seeds) and offline errors on held-out demonstrations; with `--run RUN --last 5`, the
//! paper's protocol (the mean over the run's last 5 checkpoints). Dense-control model folders are
//! evaluated the dense way (their own closed loop and offline errors). A table, or `--json`.

use crate::options::{BackendArg, ModelArg};
use crate::progress;
use anyhow::Context;
use indicatif::ProgressBar;
use sgrv2::eval::{
    DenseEvalReport, EVAL_SEED_OFFSET, EvalProgress, EvalReport, EvalSettings, HELDOUT_SEED_OFFSET,
    TraceStep, evaluate, evaluate_dense,
};
use sgrv2::policy::{Control, PolicyConfig, PolicySource};
use sgrv2::sim::Palette;
use sgrv2::train::last_checkpoints;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Arguments of `sgrv2 eval`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    model: ModelArg,
    /// A training run folder: evaluate its last `--last` checkpoints and report their mean.
    #[arg(long, conflicts_with_all = ["model", "weights"])]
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
    /// Seed of the first held-out demonstration; the training's `--demo-seed` (0 by default)
    /// measures the offline errors on the demonstrations it learned from instead.
    #[arg(long, default_value_t = HELDOUT_SEED_OFFSET)]
    heldout_seed: u64,
    /// The closed-loop scenes' distractor colours: `training` (those of every demonstration) or
    /// `unseen` (held-out twins no demonstration shows; the same layouts).
    #[arg(long, default_value = "training", value_parser = parse_palette)]
    colours: Palette,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Also write every closed-loop step to this file, one JSON object a line (the model, seed,
    /// step, the gripper's pose, the action — a keyframe or a dense delta —, what blocked it, every
    /// object's place).
    #[arg(long)]
    trace: Option<PathBuf>,
    #[command(flatten)]
    backend: BackendArg,
}

fn parse_palette(name: &str) -> Result<Palette, String> {
    Palette::from_name(name).ok_or_else(|| format!("`{name}`: give `training` or `unseen`"))
}

fn table(r: &EvalReport, palette: Palette) {
    outln!(
        "task {}: closed-loop success {:.1} % +- {:.1} ({} polic{}, {} colours)",
        r.task,
        100.0 * r.success_rate,
        100.0 * r.success_spread,
        r.policies.len(),
        if r.policies.len() == 1 { "y" } else { "ies" },
        palette.name()
    );
    outln!(
        "{:<48} {:>9} {:>12} {:>12} {:>9} {:>10}",
        "model",
        "success",
        "position cm",
        "rotation deg",
        "gripper",
        "collision"
    );
    for p in &r.policies {
        let o = &p.offline.overall;
        if o.count == 0 {
            outln!(
                "{:<48} {:>8.1}%   (no held-out demonstrations)",
                p.model,
                100.0 * p.closed_loop.success_rate
            );
            continue;
        }
        outln!(
            "{:<48} {:>8.1}% {:>12.2} {:>12.1} {:>8.0}% {:>9.0}%",
            p.model,
            100.0 * p.closed_loop.success_rate,
            100.0 * o.position_error_m,
            o.rotation_error_deg,
            100.0 * o.gripper_accuracy,
            100.0 * o.collision_accuracy
        );
        for (k, m) in p.offline.per_keyframe.iter().enumerate() {
            outln!(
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

/// The progress bar of an evaluation: the episodes of the model being run.
struct EpisodeBar(ProgressBar);

impl EpisodeBar {
    /// A bar over `episodes`, hidden when `quiet`.
    fn new(episodes: u64, quiet: bool) -> Self {
        let bar = if quiet { ProgressBar::hidden() } else { ProgressBar::new(episodes) };
        Self(progress::styled(bar, "{bar:30} {pos}/{len} episodes, ETA {eta} {msg}"))
    }

    /// Shows `p`, starting over at each model's first episode.
    fn show(&self, p: EvalProgress<'_>) {
        if p.episode == 1 {
            self.0.reset();
            self.0.set_message(p.model.display().to_string());
        }
        self.0.set_position(p.episode as u64);
    }
}

/// `--trace`: closed-loop steps written as JSON lines, the first write error kept for the end.
struct TraceFile {
    path: PathBuf,
    out: BufWriter<File>,
    written: std::io::Result<()>,
}

impl TraceFile {
    /// The trace at `path` (its folder made), or `None` without one.
    fn create(path: Option<&Path>) -> anyhow::Result<Option<Self>> {
        let Some(path) = path else { return Ok(None) };
        if let Some(folder) = path.parent().filter(|f| !f.as_os_str().is_empty()) {
            std::fs::create_dir_all(folder)
                .with_context(|| format!("{}: cannot create", folder.display()))?;
        }
        let file =
            File::create(path).with_context(|| format!("{}: cannot create", path.display()))?;
        Ok(Some(Self { path: path.into(), out: BufWriter::new(file), written: Ok(()) }))
    }

    /// Writes `step` of `model`'s closed loop as a line.
    fn write(&mut self, model: &Path, step: &TraceStep) {
        if self.written.is_ok() {
            let row = TraceRow { model: model.display().to_string(), step };
            self.written = serde_json::to_writer(&mut self.out, &row)
                .map_err(std::io::Error::from)
                .and_then(|()| writeln!(self.out));
        }
    }

    /// Flushes the file; the first error of any write.
    fn finish(mut self) -> anyhow::Result<()> {
        let path = self.path.display().to_string();
        self.written
            .and_then(|()| self.out.flush())
            .with_context(|| format!("{path}: cannot write"))
    }
}

/// Evaluates the policies `models` with `settings` on `backend`, with a progress bar unless
/// `quiet`, writing every closed-loop step to `trace` when given (JSON lines).
pub fn evaluate_with_progress(
    models: &[PolicySource],
    settings: &EvalSettings,
    backend: &BackendArg,
    quiet: bool,
    trace: Option<&Path>,
) -> anyhow::Result<EvalReport> {
    let bar = EpisodeBar::new(settings.episodes, quiet);
    let mut file = TraceFile::create(trace)?;
    let report = evaluate(
        models,
        settings,
        &backend.device()?,
        |p| bar.show(p),
        |model, episode, step| {
            if let Some(file) = file.as_mut() {
                file.write(model, &TraceStep::keyframe(episode, step));
            }
        },
    )?;
    bar.0.finish_and_clear();
    file.map_or(Ok(()), TraceFile::finish)?;
    Ok(report)
}

/// The folders of `models` when they are dense-control policies (their `config.json` says so),
/// `None` when they are keyframe ones; an error for a mix, or a dense policy given as a weights
/// file.
fn dense_folders(models: &[PolicySource]) -> anyhow::Result<Option<Vec<PathBuf>>> {
    let mut dense = Vec::new();
    for source in models {
        let PolicySource::Folder(dir) = source else { continue };
        let path = dir.join("config.json");
        let text = std::fs::read_to_string(&path).map_err(|e| {
            anyhow::anyhow!("{}: {e} (is {} a policy folder?)", path.display(), dir.display())
        })?;
        let config: PolicyConfig =
            serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        if config.control == Control::Dense {
            dense.push(dir.clone());
        }
    }
    match dense.len() {
        0 => Ok(None),
        n if n == models.len() => Ok(Some(dense)),
        _ => anyhow::bail!("the models mix dense and keyframe policies; evaluate them apart"),
    }
}

/// A line of `--trace`: the model folder and the step.
#[derive(serde::Serialize)]
struct TraceRow<'a> {
    model: String,
    #[serde(flatten)]
    step: &'a TraceStep,
}

/// Evaluates the dense model folders `dirs` with `settings` on `backend`, with a progress bar
/// unless `quiet`, writing every step to `trace` when given (JSON lines).
pub fn evaluate_dense_with_progress(
    dirs: &[PathBuf],
    settings: &EvalSettings,
    backend: &BackendArg,
    quiet: bool,
    trace: Option<&Path>,
) -> anyhow::Result<DenseEvalReport> {
    let bar = EpisodeBar::new(settings.episodes, quiet);
    let mut file = TraceFile::create(trace)?;
    let report = evaluate_dense(
        dirs,
        settings,
        &backend.device()?,
        |p| bar.show(p),
        |model, episode, step| {
            if let Some(file) = file.as_mut() {
                file.write(model, &TraceStep::dense(episode, step));
            }
        },
    )?;
    bar.0.finish_and_clear();
    file.map_or(Ok(()), TraceFile::finish)?;
    Ok(report)
}

/// `sgrv2 eval` of dense-control model folders.
fn run_dense(dirs: &[PathBuf], settings: &EvalSettings, args: &Args) -> anyhow::Result<()> {
    let r = evaluate_dense_with_progress(
        dirs,
        settings,
        &args.backend,
        args.json,
        args.trace.as_deref(),
    )?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&r)?);
        return Ok(());
    }
    outln!(
        "task {} (dense control): closed-loop success {:.1} % +- {:.1} ({} polic{}, {} colours)",
        r.task,
        100.0 * r.success_rate,
        100.0 * r.success_spread,
        r.policies.len(),
        if r.policies.len() == 1 { "y" } else { "ies" },
        settings.palette.name()
    );
    outln!(
        "{:<48} {:>9} {:>14} {:>13} {:>12} {:>7}",
        "model",
        "success",
        "direction deg",
        "magnitude mm",
        "rotation deg",
        "open"
    );
    for p in &r.policies {
        let o = &p.offline;
        outln!(
            "{:<48} {:>8.1}% {:>14.1} {:>13.2} {:>12.2} {:>6.0}%",
            p.model,
            100.0 * p.closed_loop.success_rate,
            o.direction_error_deg,
            o.magnitude_error_mm,
            o.rotation_error_deg,
            100.0 * o.open_accuracy
        );
    }
    Ok(())
}

/// Runs `sgrv2 eval`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let models: Vec<PolicySource> = match (args.model.source()?, &args.run) {
        (Some(source), _) => vec![source],
        (None, Some(run)) => {
            last_checkpoints(run, args.last)?.into_iter().map(PolicySource::Folder).collect()
        }
        (None, None) => anyhow::bail!("give --model, --weights or --run"),
    };
    let settings = EvalSettings {
        task: args.task.clone(),
        episodes: args.episodes,
        seed: args.seed,
        palette: args.colours,
        heldout: args.heldout,
        heldout_seed: args.heldout_seed,
    };
    if let Some(dirs) = dense_folders(&models)? {
        return run_dense(&dirs, &settings, args);
    }
    let report = evaluate_with_progress(
        &models,
        &settings,
        &args.backend,
        args.json,
        args.trace.as_deref(),
    )?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        table(&report, args.colours);
    }
    Ok(())
}

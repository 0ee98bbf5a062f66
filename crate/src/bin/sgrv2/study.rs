//! `sgrv2 study`: the paper's experiments on the suite, each one command. `ablations` is Table 3 (full
//! SGRv2, no decoder, absolute position, uniform point weights, no dense supervision) at the shipped
//! budget; `demos` is a sample-efficiency curve (5, 10, 20 demonstrations). Runs that are missing are
//! trained by child `sgrv2 train` processes, `--jobs` at a time (separate processes, because burn's
//! seeded RNG is global to a process); evaluation is the paper's protocol, the mean over the last 5
//! checkpoints. Results go to a Markdown table, a JSON file and, for `demos`, an SVG chart. A cell
//! already in that JSON file, measured on the same run with the same episodes and checkpoints, is
//! kept rather than trained and evaluated again, so a study longer than one sitting can be finished
//! in parts, on machines that do not keep the runs (`--remeasure` measures every cell anew).

use crate::options::BackendArg;
use crate::train::{Ablation, shipped, shipped_argv, value_name};
use anyhow::Context;
use serde::{Deserialize, Serialize};
use sgrv2::train::plot::{Series, YAxis, line_chart};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// The studies.
#[derive(clap::Subcommand)]
pub enum Study {
    /// The paper's Table 3 (ablations) on suite tasks.
    Ablations(AblationArgs),
    /// Closed-loop success against the number of demonstrations.
    Demos(DemoArgs),
    /// How well an object's yaw can be read from the points on it, per point count (no network).
    YawCue(crate::yaw_cue::YawCueArgs),
    /// Which points a trained policy's yaw comes from: the object's or the rest, their rotation
    /// weight and how often each reads the yaw itself.
    YawProbe(crate::yaw_probe::YawProbeArgs),
    /// Which MobileNetV2 block tells the scene's objects apart at the points (a linear probe).
    SemanticLayers(crate::semantic_layers::SemanticLayersArgs),
    /// Two demonstrations that differ only in one object's yaw (the two-scene over-fitting test).
    TwinScenes(crate::twin_scenes::TwinScenesArgs),
    /// Where a dense policy's direction weight lies (each scene object, the robot), before the
    /// grasp and while holding, in the episodes that succeed and those that fail.
    DenseWeights(crate::dense_weights::DenseWeightsArgs),
}

/// Options shared by the studies.
#[derive(clap::Args)]
pub struct Common {
    /// Where runs live: the shipped runs are `<runs>/<task>`, the study's below `<runs>/<study>/`.
    #[arg(long, default_value = "runs")]
    runs: PathBuf,
    /// Training processes at a time.
    #[arg(long, default_value_t = 2)]
    jobs: usize,
    /// Closed-loop episodes per checkpoint (fresh seeds from 100,000).
    #[arg(long, default_value_t = 20)]
    episodes: u64,
    /// Checkpoints averaged (the paper: 5).
    #[arg(long, default_value_t = 5)]
    last: usize,
    /// Output prefix: writes `<out>.md`, `<out>.json` (and `<out>.svg`).
    #[arg(long)]
    out: PathBuf,
    /// Train and evaluate every cell, even those `<out>.json` already holds.
    #[arg(long)]
    remeasure: bool,
}

/// Arguments of `sgrv2 study ablations`.
#[derive(clap::Args)]
pub struct AblationArgs {
    /// Suite tasks, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "push_button,slide_block_to_color_target,pick_and_lift"
    )]
    tasks: Vec<String>,
    #[command(flatten)]
    common: Common,
}

/// Arguments of `sgrv2 study demos`.
#[derive(clap::Args)]
pub struct DemoArgs {
    /// Suite tasks, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "pick_and_lift,stack_blocks")]
    tasks: Vec<String>,
    /// Numbers of demonstrations, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "5,10,20")]
    demos: Vec<u64>,
    /// Train every run for its task's shipped steps. Without it a run of n demonstrations trains
    /// n / 5 times as many, as many passes over each demonstration as the shipped run's.
    #[arg(long)]
    fixed_steps: bool,
    #[command(flatten)]
    common: Common,
}

/// The variants of Table 3 with the paper's average success over its 26 RLBench tasks.
const ABLATIONS: [(Ablation, &str, f64); 5] = [
    (Ablation::None, "SGRv2", 53.2),
    (Ablation::NoDecoder, "no decoder", 21.3),
    (Ablation::AbsolutePosition, "absolute position", 21.0),
    (Ablation::UniformWeights, "uniform point weights", 44.2),
    (Ablation::NoDense, "no dense supervision", 40.1),
];

/// One training run of a study.
struct Job {
    /// The run folder.
    run: PathBuf,
    /// `sgrv2 train` arguments.
    argv: Vec<String>,
}

/// One evaluated cell.
#[derive(Serialize, Deserialize)]
struct Cell {
    task: String,
    variant: String,
    run: String,
    success_rate: f64,
    success_spread: f64,
    /// Closed-loop episodes per checkpoint (0 in files written before it was recorded).
    #[serde(default)]
    episodes: u64,
    /// Checkpoints averaged (0 in files written before it was recorded).
    #[serde(default)]
    last: usize,
}

impl Cell {
    /// Whether this cell is `run` evaluated on `task` with `episodes` per checkpoint over the
    /// `last` checkpoints.
    fn measures(&self, run: &Path, task: &str, episodes: u64, last: usize) -> bool {
        self.run == run.display().to_string()
            && self.task == task
            && self.episodes == episodes
            && self.last == last
    }
}

/// One cell to measure: its training run and the task it is evaluated on.
struct Planned {
    job: Job,
    task: String,
}

/// The cells of `<out>.json` (none when there is no such file).
fn measured_before(common: &Common) -> anyhow::Result<Vec<Cell>> {
    let path = common.out.with_extension("json");
    if common.remeasure || !path.is_file() {
        return Ok(Vec::new());
    }
    let text = std::fs::read_to_string(&path).with_context(|| format!("{}", path.display()))?;
    serde_json::from_str(&text).with_context(|| {
        format!("{}: not a study's cells (pass --remeasure to write it anew)", path.display())
    })
}

/// Trains the runs of `planned` that are missing and evaluates them, except the cells `<out>.json`
/// already holds for the same run, task, episodes and checkpoints; returns (mean, spread) per cell.
fn measure(planned: Vec<Planned>, common: &Common) -> anyhow::Result<Vec<(f64, f64)>> {
    let before = measured_before(common)?;
    let kept = |p: &Planned| {
        before.iter().find(|c| c.measures(&p.job.run, &p.task, common.episodes, common.last))
    };
    let out = common.out.with_extension("json");
    let mut results = vec![(f64::NAN, f64::NAN); planned.len()];
    let (mut todo, mut jobs) = (Vec::new(), Vec::new());
    for (i, p) in planned.into_iter().enumerate() {
        if let Some(c) = kept(&p) {
            eprintln!("kept {} on {} from {}", c.run, c.task, out.display());
            results[i] = (c.success_rate, c.success_spread);
        } else {
            todo.push((i, (p.job.run.clone(), p.task)));
            jobs.push(p.job);
        }
    }
    train_missing(jobs, common.jobs)?;
    let runs: Vec<(PathBuf, String)> = todo.iter().map(|(_, run)| run.clone()).collect();
    for ((i, _), r) in todo.iter().zip(evaluate_runs(&runs, common)?) {
        results[*i] = r;
    }
    Ok(results)
}

fn finished(run: &Path) -> bool {
    run.join("model").join("model.safetensors").is_file()
}

fn spawn(argv: &[String], log: &Path) -> anyhow::Result<Child> {
    let file = std::fs::File::create(log).with_context(|| format!("{}", log.display()))?;
    Ok(Command::new(std::env::current_exe()?)
        .args(argv)
        .stdout(file.try_clone()?)
        .stderr(file)
        .stdin(Stdio::null())
        .spawn()?)
}

/// Trains the missing runs of `jobs`, `parallel` at a time, resuming any that were cut off.
fn train_missing(jobs: Vec<Job>, parallel: usize) -> anyhow::Result<()> {
    let mut queue: Vec<Job> = jobs.into_iter().filter(|j| !finished(&j.run)).collect();
    queue.reverse();
    let total = queue.len();
    let mut running: Vec<(Job, Child)> = Vec::new();
    let mut done = 0;
    while !queue.is_empty() || !running.is_empty() {
        while running.len() < parallel.max(1)
            && let Some(mut job) = queue.pop()
        {
            std::fs::create_dir_all(&job.run)?;
            if job.run.join("log.jsonl").is_file() {
                job.argv.push("--resume".into());
            }
            eprintln!("training {} ({} of {total})", job.run.display(), done + running.len() + 1);
            let child = spawn(&job.argv, &job.run.join("train.log"))?;
            running.push((job, child));
        }
        std::thread::sleep(std::time::Duration::from_millis(500));
        let mut still = Vec::new();
        let mut failed = None;
        for (job, mut child) in running {
            match child.try_wait()? {
                Some(status) if !status.success() => {
                    failed = Some(format!(
                        "training {} failed ({status}); see {}",
                        job.run.display(),
                        job.run.join("train.log").display()
                    ));
                }
                Some(_) => done += 1,
                None => still.push((job, child)),
            }
        }
        if let Some(message) = failed {
            for (_, mut child) in still {
                let _ = child.kill();
                let _ = child.wait();
            }
            anyhow::bail!(message);
        }
        running = still;
    }
    Ok(())
}

/// Evaluates the runs, `parallel` child `sgrv2 eval` processes at a time; returns (mean, spread).
fn evaluate_runs(runs: &[(PathBuf, String)], common: &Common) -> anyhow::Result<Vec<(f64, f64)>> {
    let mut results = vec![(f64::NAN, f64::NAN); runs.len()];
    for chunk in (0..runs.len()).collect::<Vec<_>>().chunks(common.jobs.max(1)) {
        let children = chunk
            .iter()
            .map(|&i| {
                let (run, task) = &runs[i];
                eprintln!("evaluating {} on {task}", run.display());
                let argv: Vec<String> = [
                    "eval",
                    "--run",
                    &run.display().to_string(),
                    "--last",
                    &common.last.to_string(),
                    "--task",
                    task,
                    "--episodes",
                    &common.episodes.to_string(),
                    "--heldout",
                    "0",
                    "--json",
                ]
                .iter()
                .map(|s| s.to_string())
                .collect();
                let child = Command::new(std::env::current_exe()?)
                    .args(argv)
                    .stdout(Stdio::piped())
                    .stderr(Stdio::piped())
                    .stdin(Stdio::null())
                    .spawn()?;
                Ok((i, child))
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        for (i, child) in children {
            let out = child.wait_with_output()?;
            if !out.status.success() {
                anyhow::bail!(
                    "evaluating {}: {}",
                    runs[i].0.display(),
                    String::from_utf8_lossy(&out.stderr)
                );
            }
            let report: serde_json::Value = serde_json::from_slice(&out.stdout)?;
            let get = |k: &str| report[k].as_f64().unwrap_or(f64::NAN);
            results[i] = (get("success_rate"), get("success_spread"));
        }
    }
    Ok(results)
}

fn write_outputs(common: &Common, md: &str, cells: &[Cell]) -> anyhow::Result<()> {
    let with = |ext: &str| common.out.with_extension(ext);
    if let Some(dir) = common.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(with("md"), md)?;
    std::fs::write(with("json"), serde_json::to_string_pretty(cells)?)?;
    out!("{md}");
    Ok(())
}

fn ablations(args: &AblationArgs) -> anyhow::Result<()> {
    let c = &args.common;
    let run_of = |variant: &Ablation, task: &str| {
        if *variant == Ablation::None {
            c.runs.join(task)
        } else {
            c.runs.join("ablations").join(value_name(variant)).join(task)
        }
    };
    let mut planned = Vec::new();
    for (variant, _, _) in &ABLATIONS {
        for task in &args.tasks {
            let run = run_of(variant, task);
            let mut train = shipped(task, run.clone(), false, BackendArg::default());
            train.ablation = *variant;
            planned.push(Planned { job: Job { run, argv: train.argv() }, task: task.clone() });
        }
    }
    let results = measure(planned, c)?;
    let mut cells = Vec::new();
    let mut md = String::new();
    writeln!(
        md,
        "| variant | {} | average (ours) | paper (26 RLBench tasks) |",
        args.tasks.join(" | ")
    )?;
    writeln!(md, "|---|{}---|---|", "---|".repeat(args.tasks.len()))?;
    for (k, (variant, label, paper)) in ABLATIONS.iter().enumerate() {
        let row = &results[k * args.tasks.len()..(k + 1) * args.tasks.len()];
        let mean = row.iter().map(|r| r.0).sum::<f64>() / row.len().max(1) as f64;
        let shown: Vec<String> =
            row.iter().map(|(m, s)| format!("{:.0} +- {:.0}", 100.0 * m, 100.0 * s)).collect();
        writeln!(md, "| {label} | {} | **{:.1}** | {paper} |", shown.join(" | "), 100.0 * mean)?;
        for (t, (m, s)) in args.tasks.iter().zip(row) {
            cells.push(Cell {
                task: t.clone(),
                variant: value_name(variant),
                run: run_of(variant, t).display().to_string(),
                success_rate: *m,
                success_spread: *s,
                episodes: c.episodes,
                last: c.last,
            });
        }
    }
    writeln!(
        md,
        "\nClosed-loop success (%), mean +- standard deviation over the last {} checkpoints, {} fresh \
         seeds each; every variant trained with its task's shipped command plus `--ablation`: {}.",
        c.last,
        c.episodes,
        args.tasks
            .iter()
            .map(|t| format!("`{}`", shipped_argv(t, Path::new("RUN")).join(" ")))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    write_outputs(c, &md, &cells)
}

fn demos(args: &DemoArgs) -> anyhow::Result<()> {
    let c = &args.common;
    let folder = if args.fixed_steps { "demos-fixed-steps" } else { "demos" };
    let run_of = |n: u64, task: &str| {
        if n == 5 { c.runs.join(task) } else { c.runs.join(folder).join(n.to_string()).join(task) }
    };
    let train_of = |n: u64, task: &str| {
        let mut train = shipped(task, run_of(n, task), false, BackendArg::default());
        if !args.fixed_steps {
            let scale = |v: usize| (v * n as usize / train.demos as usize).max(1);
            train.steps = train.steps.map(scale);
            train.checkpoint_every = train.checkpoint_every.map(scale);
        }
        train.demos = n;
        train
    };
    let cells_of: Vec<(u64, &String)> =
        args.tasks.iter().flat_map(|t| args.demos.iter().map(move |&n| (n, t))).collect();
    let planned = cells_of
        .iter()
        .map(|&(n, task)| Planned {
            job: Job { run: run_of(n, task), argv: train_of(n, task).argv() },
            task: task.clone(),
        })
        .collect();
    let results = measure(planned, c)?;
    let of_task = |k: usize| &results[k * args.demos.len()..(k + 1) * args.demos.len()];
    let mut md = String::new();
    writeln!(md, "| demonstrations | {} |", args.tasks.join(" success (%) | ") + " success (%)")?;
    writeln!(md, "|---|{}", "---|".repeat(args.tasks.len()))?;
    for (i, n) in args.demos.iter().enumerate() {
        let shown: Vec<String> = (0..args.tasks.len())
            .map(|k| format!("{:.0} +- {:.0}", 100.0 * of_task(k)[i].0, 100.0 * of_task(k)[i].1))
            .collect();
        writeln!(md, "| {n} | {} |", shown.join(" | "))?;
    }
    let steps: Vec<String> = args
        .tasks
        .iter()
        .map(|t| {
            let per: Vec<String> = args
                .demos
                .iter()
                .map(|&n| train_of(n, t).steps.map_or("?".into(), |s| s.to_string()))
                .collect();
            format!("{t} {}", per.join(" / "))
        })
        .collect();
    writeln!(
        md,
        "\nClosed-loop success (%), mean +- standard deviation over the last {} checkpoints, {} fresh \
         seeds each; every run with its task's shipped command, `--demos` (seeds 0..n-1) and {} \
         changed; steps per row: {}.",
        c.last,
        c.episodes,
        if args.fixed_steps { "nothing else" } else { "the steps in proportion" },
        steps.join("; ")
    )?;
    let cells: Vec<Cell> = cells_of
        .iter()
        .zip(&results)
        .map(|(&(n, task), (m, s))| Cell {
            task: task.clone(),
            variant: format!("{n} demonstrations"),
            run: run_of(n, task).display().to_string(),
            success_rate: *m,
            success_spread: *s,
            episodes: c.episodes,
            last: c.last,
        })
        .collect();
    let series: Vec<Series> = args
        .tasks
        .iter()
        .enumerate()
        .map(|(k, task)| Series {
            name: task.clone(),
            points: args
                .demos
                .iter()
                .zip(of_task(k))
                .map(|(&n, r)| (n as f64, 100.0 * r.0))
                .collect(),
        })
        .collect();
    let title = format!(
        "success against demonstrations (tiny, {} steps)",
        if args.fixed_steps { "the shipped" } else { "n / 5 x the shipped" }
    );
    write_outputs(c, &md, &cells)?;
    let svg = c.out.with_extension("svg");
    std::fs::write(
        &svg,
        line_chart(&title, "demonstrations", "success (%)", &series, YAxis::Percent),
    )
    .with_context(|| format!("{}", svg.display()))?;
    Ok(())
}

/// Runs `sgrv2 study`.
pub fn run(study: &Study) -> anyhow::Result<()> {
    match study {
        Study::Ablations(args) => ablations(args),
        Study::Demos(args) => demos(args),
        Study::YawCue(args) => crate::yaw_cue::yaw_cue(args),
        Study::YawProbe(args) => crate::yaw_probe::yaw_probe(args),
        Study::SemanticLayers(args) => crate::semantic_layers::semantic_layers(args),
        Study::TwinScenes(args) => crate::twin_scenes::twin_scenes(args),
        Study::DenseWeights(args) => crate::dense_weights::dense_weights(args),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cell_is_kept_only_for_its_run_task_and_protocol() {
        let cell: Cell = serde_json::from_str(
            r#"{"task": "pick_and_lift", "variant": "10 demonstrations",
                "run": "runs/demos/10/pick_and_lift", "success_rate": 0.9,
                "success_spread": 0.1, "episodes": 10, "last": 5}"#,
        )
        .unwrap();
        let run = Path::new("runs/demos/10/pick_and_lift");
        assert!(cell.measures(run, "pick_and_lift", 10, 5));
        assert!(!cell.measures(run, "pick_and_lift", 20, 5));
        assert!(!cell.measures(run, "pick_and_lift", 10, 3));
        assert!(!cell.measures(run, "stack_blocks", 10, 5));
        assert!(!cell.measures(Path::new("runs/demos/20/pick_and_lift"), "pick_and_lift", 10, 5));
        // A file written before the protocol was recorded is measured anew.
        let old: Cell = serde_json::from_str(
            r#"{"task": "pick_and_lift", "variant": "10 demonstrations",
                "run": "runs/demos/10/pick_and_lift", "success_rate": 0.9, "success_spread": 0.1}"#,
        )
        .unwrap();
        assert!(!old.measures(run, "pick_and_lift", 10, 5));
    }
}

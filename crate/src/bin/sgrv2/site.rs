//! `sgrv2 site --out DIR`: the data of the demo page's static site — every shipped model
//! (`models/<task>/config.json` + `model.safetensors`), one sample episode per task (the suite's
//! expert at a held-out seed, as a zip of RLBench's episode layout, which the page reads with the same
//! importer as a dropped zip), and `manifest.json` listing them with their sizes (the page's download
//! progress) and the shipped closed-loop success.

use crate::eval::HELDOUT_SEED_OFFSET;
use serde_json::{Value, json};
use sgrv2::data::rlbench_writer::{descriptions_pickle, episode_files};
use sgrv2::data::{FileMap, zip_file_map};
use sgrv2::model::PolicyConfig;
use sgrv2::sim::{all_tasks, demonstrate};
use std::error::Error;
use std::path::{Path, PathBuf};

/// Arguments of `sgrv2 site`.
#[derive(clap::Args)]
pub struct Args {
    /// The folder to write (`manifest.json`, `models/`, `episodes/`).
    #[arg(long)]
    out: PathBuf,
    /// Where the shipped models are.
    #[arg(long, default_value = "models")]
    models: PathBuf,
    /// Seed of the sample episodes (held out from training, as `sgrv2 eval --heldout` uses).
    #[arg(long, default_value_t = HELDOUT_SEED_OFFSET)]
    seed: u64,
    /// The task the page opens with.
    #[arg(long, default_value = "push_button")]
    default_task: String,
}

fn read(path: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), String> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("{}: cannot create: {e}", parent.display()))?;
    }
    std::fs::write(path, bytes).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// The shipped closed-loop success of a model folder, from its `eval.json`.
fn shipped_success(dir: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(dir.join("eval.json")).ok()?;
    serde_json::from_str::<Value>(&text).ok()?["model"]["success_rate"].as_f64()
}

/// Runs `sgrv2 site`.
pub fn run(args: &Args) -> Result<(), Box<dyn Error>> {
    let mut tasks = Vec::new();
    let mut bounds = None;
    for task in all_tasks() {
        let dir = args.models.join(task.name());
        if !dir.join("model.safetensors").is_file() {
            eprintln!("{}: no model.safetensors, task left out of the site", dir.display());
            continue;
        }
        let config = read(&dir.join("config.json"))?;
        let parsed: PolicyConfig = serde_json::from_slice(&config)
            .map_err(|e| format!("{}: {e}", dir.join("config.json").display()))?;
        bounds.get_or_insert(parsed.bounds);
        let weights = read(&dir.join("model.safetensors"))?;
        let model = format!("models/{}/", task.name());
        write(&args.out.join(&model).join("config.json"), &config)?;
        write(&args.out.join(&model).join("model.safetensors"), &weights)?;

        let demo = demonstrate(task, args.seed)?;
        let episode = episode_files(&demo.episode)?;
        let root = format!("{}/variation0", task.name());
        let mut files = FileMap::new(root.clone());
        files.insert(
            &format!("{root}/variation_descriptions.pkl"),
            descriptions_pickle(&[task.instruction()]),
        );
        for path in episode.paths() {
            let bytes = episode.get(path).unwrap_or_default().to_vec();
            files.insert(&format!("{root}/episodes/episode0/{path}"), bytes);
        }
        let zip = zip_file_map(&files)?;
        let episode_path = format!("episodes/{}.zip", task.name());
        write(&args.out.join(&episode_path), &zip)?;
        eprintln!(
            "{}: model {:.2} MB, sample episode (seed {}, {} frames) {:.2} MB",
            task.name(),
            weights.len() as f64 / 1e6,
            args.seed,
            demo.episode.frames.len(),
            zip.len() as f64 / 1e6
        );
        tasks.push(json!({
            "task": task.name(),
            "description": task.description(),
            "instruction": task.instruction(),
            "network": parsed.network.name,
            "model": model,
            "modelBytes": weights.len(),
            "episode": episode_path,
            "episodeBytes": zip.len(),
            "episodeSeed": args.seed,
            "shippedSuccess": shipped_success(&dir),
        }));
    }
    let bounds = bounds.ok_or_else(|| format!("{}: no model folders", args.models.display()))?;
    if !tasks.iter().any(|t| t["task"] == args.default_task.as_str()) {
        return Err(
            format!("--default-task {}: not among the site's tasks", args.default_task).into()
        );
    }
    let manifest = json!({
        "defaultTask": args.default_task,
        "bounds": bounds,
        "tasks": tasks,
    });
    write(&args.out.join("manifest.json"), serde_json::to_string_pretty(&manifest)?.as_bytes())?;
    eprintln!("wrote {} ({} tasks)", args.out.join("manifest.json").display(), tasks.len());
    Ok(())
}

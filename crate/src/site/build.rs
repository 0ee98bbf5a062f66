//! Writes the site's data folder: `models/<task>/` (each shipped model's `config.json` and
//! `model.safetensors`, and those of the task's other models, `models/<task>_<suffix>/`: with a
//! semantic branch, or dense-control ones, each with its control mode), `episodes/<task>.zip` (the
//! suite's expert at a held-out seed, as a zip of RLBench's layout, which the page reads with the
//! same importer as a dropped zip), and `manifest.json`.

use super::manifest::{SiteManifest, SiteModel, SiteTask};
use crate::data::rlbench::VariationFolder;
use crate::data::{DataError, zip_file_map};
use crate::eval::{EVAL_SEED_OFFSET, HELDOUT_SEED_OFFSET};
use crate::policy::PolicyConfig;
use crate::sim::{DemoError, all_tasks, demonstrate};
use std::path::Path;

/// Why the site could not be written.
#[derive(Debug, thiserror::Error)]
pub enum SiteError {
    /// A file could not be read or written.
    #[error("{file}: {reason}")]
    File {
        /// The file.
        file: String,
        /// What went wrong.
        reason: String,
    },
    /// No model folder at all.
    #[error("{0}: no model folders")]
    NoModels(String),
    /// The default task has no model.
    #[error("--default-task {0}: not among the site's tasks")]
    DefaultTask(String),
    /// An episode could not be written.
    #[error(transparent)]
    Data(#[from] DataError),
    /// A sample episode could not be demonstrated.
    #[error(transparent)]
    Demo(#[from] DemoError),
}

fn read(path: &Path) -> Result<Vec<u8>, SiteError> {
    std::fs::read(path).map_err(|e| SiteError::File {
        file: path.display().to_string(),
        reason: format!("cannot read: {e}"),
    })
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), SiteError> {
    let fail = |p: &Path, what: &str, e: std::io::Error| SiteError::File {
        file: p.display().to_string(),
        reason: format!("cannot {what}: {e}"),
    };
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| fail(parent, "create", e))?;
    }
    std::fs::write(path, bytes).map_err(|e| fail(path, "write", e))
}

/// The shipped closed-loop success of a model folder, from its `eval.json`: `ship`'s report
/// (`{"model": {"success_rate"}}`) or an evaluation report itself (`{"success_rate"}`).
fn shipped_success(dir: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(dir.join("eval.json")).ok()?;
    let report = serde_json::from_str::<serde_json::Value>(&text).ok()?;
    report["model"]["success_rate"].as_f64().or_else(|| report["success_rate"].as_f64())
}

/// Copies the model folder `models/<name>/` to the site's `models/<name>/`: its parsed config, the
/// folder relative to the data folder, and the size of its weights.
fn copy_model(
    models: &Path,
    out: &Path,
    name: &str,
) -> Result<(PolicyConfig, String, u64), SiteError> {
    let dir = models.join(name);
    let config_path = dir.join("config.json");
    let config = read(&config_path)?;
    let parsed: PolicyConfig = serde_json::from_slice(&config).map_err(|e| SiteError::File {
        file: config_path.display().to_string(),
        reason: e.to_string(),
    })?;
    let weights = read(&dir.join("model.safetensors"))?;
    let model = format!("models/{name}/");
    write(&out.join(&model).join("config.json"), &config)?;
    write(&out.join(&model).join("model.safetensors"), &weights)?;
    Ok((parsed, model, weights.len() as u64))
}

/// The names of `task`'s other model folders in `models` (`<task>_<suffix>/` with weights), sorted.
fn variant_names(models: &Path, task: &str) -> Vec<String> {
    let prefix = format!("{task}_");
    let mut names: Vec<String> = std::fs::read_dir(models)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n.starts_with(&prefix) && models.join(n).join("model.safetensors").is_file())
        .collect();
    names.sort();
    names
}

/// Writes the site's data under `out` from the model folders in `models` (`models/<task>/`), with
/// sample episodes at `seed`; `log` hears one line per task.
pub fn build_site(
    models: &Path,
    out: &Path,
    seed: u64,
    default_task: &str,
    mut log: impl FnMut(&str),
) -> Result<SiteManifest, SiteError> {
    let mut tasks = Vec::new();
    let mut bounds = None;
    for task in all_tasks() {
        let dir = models.join(task.name());
        if !dir.join("model.safetensors").is_file() {
            log(&format!("{}: no model.safetensors, task left out of the site", dir.display()));
            continue;
        }
        let (parsed, model, model_bytes) = copy_model(models, out, task.name())?;
        bounds.get_or_insert(parsed.bounds);
        let mut variants = Vec::new();
        for name in variant_names(models, task.name()) {
            let (config, model, model_bytes) = copy_model(models, out, &name)?;
            log(&format!("{name}: model {:.2} MB", model_bytes as f64 / 1e6));
            variants.push(SiteModel {
                control: config.control,
                semantic: config.network.semantic_encoder.map(|e| e.name().to_string()),
                network: config.network.name.clone(),
                model,
                model_bytes,
                shipped_success: shipped_success(&models.join(&name)),
                name,
            });
        }

        let demo = demonstrate(task, seed)?;
        let mut folder =
            VariationFolder::new(&format!("{}/variation0", task.name()), &[task.instruction()]);
        folder.add_episode(0, &demo.episode)?;
        let zip = zip_file_map(&folder.take_files())?;
        let episode = format!("episodes/{}.zip", task.name());
        write(&out.join(&episode), &zip)?;
        log(&format!(
            "{}: model {:.2} MB, sample episode (seed {seed}, {} frames) {:.2} MB",
            task.name(),
            model_bytes as f64 / 1e6,
            demo.episode.frames.len(),
            zip.len() as f64 / 1e6
        ));
        tasks.push(SiteTask {
            task: task.name().into(),
            description: task.description().into(),
            instruction: task.instruction().into(),
            network: parsed.network.name.clone(),
            model,
            model_bytes,
            episode,
            episode_bytes: zip.len() as u64,
            episode_seed: seed,
            shipped_success: shipped_success(&dir),
            variants,
        });
    }
    let bounds = bounds.ok_or_else(|| SiteError::NoModels(models.display().to_string()))?;
    if !tasks.iter().any(|t| t.task == default_task) {
        return Err(SiteError::DefaultTask(default_task.into()));
    }
    let manifest = SiteManifest {
        default_task: default_task.into(),
        bounds,
        eval_seed_offset: EVAL_SEED_OFFSET,
        heldout_seed_offset: HELDOUT_SEED_OFFSET,
        tasks,
    };
    let text = serde_json::to_string_pretty(&manifest)
        .map_err(|e| SiteError::File { file: "manifest.json".into(), reason: e.to_string() })?;
    write(&out.join("manifest.json"), text.as_bytes())?;
    Ok(manifest)
}

//! `manifest.json`: what the page loads first. Field names are camelCase, as everything that
//! crosses to JavaScript.

use crate::geometry::SceneBounds;
use crate::policy::Control;
use serde::{Deserialize, Serialize};

/// One task of the site: its model and its sample episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct SiteTask {
    /// The suite task's name.
    pub task: String,
    /// What the task is.
    pub description: String,
    /// The language instruction RLBench would give.
    pub instruction: String,
    /// The network preset's name.
    pub network: String,
    /// The model folder, relative to the site's data folder (ends with `/`).
    pub model: String,
    /// Size of its `model.safetensors` (the page's download progress).
    pub model_bytes: u64,
    /// The sample episode's zip, relative to the data folder.
    pub episode: String,
    /// Size of that zip.
    pub episode_bytes: u64,
    /// The sample episode's seed.
    pub episode_seed: u64,
    /// The shipped model's closed-loop success (its `eval.json`), when it was evaluated.
    pub shipped_success: Option<f64>,
    /// The task's other shipped models (`models/<task>_<suffix>/`: those with a semantic branch,
    /// `<task>_mobilenet_v2`, and dense-control ones, `<task>_dense`), which the page offers beside
    /// the task's own.
    #[serde(default)]
    pub variants: Vec<SiteModel>,
}

/// A shipped model beside a task's own.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct SiteModel {
    /// Its name: the folder's (`pick_and_lift_mobilenet_v2`), the name the page loads it under.
    pub name: String,
    /// Its control mode (its `config.json`'s): a keyframe model predicts on the sample episode, a
    /// dense one acts step by step in the page's dense closed loop (manifests written before dense
    /// control read as keyframe).
    #[serde(default)]
    pub control: Control,
    /// The 2-D encoder of its semantic branch (`mobilenet_v2`), `None` without one.
    pub semantic: Option<String>,
    /// The network preset's name.
    pub network: String,
    /// The model folder, relative to the site's data folder (ends with `/`).
    pub model: String,
    /// Size of its `model.safetensors`.
    pub model_bytes: u64,
    /// Its closed-loop success (its `eval.json`), when it was evaluated.
    pub shipped_success: Option<f64>,
}

/// The whole manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct SiteManifest {
    /// The task the page opens with.
    pub default_task: String,
    /// The workspace every model was trained in.
    pub bounds: SceneBounds,
    /// The first seed of closed-loop evaluation episodes ([`crate::eval::EVAL_SEED_OFFSET`]).
    pub eval_seed_offset: u64,
    /// The first seed of held-out demonstrations ([`crate::eval::HELDOUT_SEED_OFFSET`]).
    pub heldout_seed_offset: u64,
    /// Every task with a shipped model.
    pub tasks: Vec<SiteTask>,
}

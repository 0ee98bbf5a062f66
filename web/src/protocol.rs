//! The page's protocol with the engine, in one place: every operation the page may ask for (a
//! [`Request`] variant, its fields the arguments), the reply type each answers with (below), and
//! [`dispatch`], the one entry point the Web Worker forwards every request to.
//!
//! A request is `{<operation>: {<argument>: value, ...}}`, for example
//! `{predictKeyframe: {model: "push_button", episode: "sample:push_button", index: 0}}`; the page's
//! side is one method per operation in `site/engine-client.js`. Everything that crosses is
//! camelCase. Big arrays (weights and episode bytes in, points, colours, weights, votes and camera
//! images out) cross as typed arrays, passed as they are (`serde_wasm_bindgen::preserve`): one JS
//! value per number took seconds per prediction. Dense control's replies are in [`dense`].

mod dense;

pub use dense::{
    DeltaActionRecord, DenseCloudRecord, DenseStartRecord, DenseStepRecord, DenseWeights,
    GripperRecord,
};

use crate::engine;
use js_sys::{Float32Array, Uint8Array};
use serde::{Deserialize, Serialize};
use sgrv2::data::BoundsFit;
use sgrv2::eval::{DenseOfflineReport, KeyframeError, KeyframeMetrics, OfflineReport};
use sgrv2::geometry::SceneBounds;
use sgrv2::policy::{Control, StageTimings};
use sgrv2::sim::{Palette, StepResult};
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;

/// What the page asks of the engine: one variant per operation, with the reply it gets.
#[derive(Deserialize)]
#[serde(rename_all = "camelCase", rename_all_fields = "camelCase")]
pub enum Request {
    /// Sets the engine up on the backend `preference` picks. Reply: [`BackendInfo`].
    InitBackend {
        /// `auto`, `webgpu` or `cpu`.
        preference: BackendPreference,
    },
    /// Switches to `backend`; models are rebuilt on it when next used. Reply: [`BackendInfo`].
    SetBackend {
        /// `webgpu` or `cpu`.
        backend: Backend,
    },
    /// The `config.json` text of a network preset with the authors' bounds and sampling, for a
    /// weights file dropped without one (the authors' PyTorch checkpoints). Reply: a string.
    PresetConfig {
        /// `xl`, `l`, `b`, `s` or `tiny`.
        preset: String,
        /// The semantic branch's 2-D encoder (`clip`, the authors', or `mobilenet_v2`); none when
        /// absent or empty.
        #[serde(default)]
        semantic: Option<String>,
    },
    /// Loads a model onto the active backend, replacing one of the same name. Reply: [`ModelInfo`].
    LoadModel {
        /// The name later requests use for it.
        name: String,
        /// Its `config.json` text.
        config_json: String,
        /// Its weights: `model.safetensors` bytes, or a PyTorch checkpoint's.
        #[serde(with = "serde_wasm_bindgen::preserve")]
        weights: Uint8Array,
    },
    /// Loads an episode from a zip of its RLBench folder. Reply: [`EpisodeInfo`].
    LoadEpisodeZip {
        /// The handle later requests use for it.
        id: String,
        /// The zip's name, for messages.
        name: String,
        /// The zip's bytes.
        #[serde(with = "serde_wasm_bindgen::preserve")]
        bytes: Uint8Array,
    },
    /// Predicts one entry of an episode's keyframe timeline (from the start frame, entry 0, or from
    /// keyframe `index`), beside the demonstrated keyframe. Reply: [`PredictionRecord`].
    PredictKeyframe {
        /// The model's name.
        model: String,
        /// The episode's id.
        episode: String,
        /// The timeline entry.
        index: usize,
    },
    /// Reads dropped files; a scan is kept for [`Request::PredictScan`]. Reply: [`DropResult`].
    ImportFiles {
        /// Every file of the drop.
        files: Vec<DroppedFile>,
        /// The workspace a scan is fitted into (RLBench's when missing).
        bounds: Option<SceneBounds>,
    },
    /// Predicts on the dropped scan. Reply: [`PredictionRecord`].
    PredictScan {
        /// The model's name.
        model: String,
    },
    /// Starts a closed-loop run of a suite task. Reply: [`SimStartRecord`].
    SimReset {
        /// The suite task.
        task: String,
        /// The scene's seed.
        seed: Seed,
        /// The distractors' palette (`training`, the default, or `unseen`).
        #[serde(default)]
        palette: Palette,
    },
    /// One keyframe step of the run: observe, predict, execute. Reply: [`SimStepRecord`].
    SimStep {
        /// The model's name.
        model: String,
    },
    /// Starts a dense-control closed-loop run of a suite task (one delta action per step, up to the
    /// task's step limit). Reply: [`DenseStartRecord`].
    DenseReset {
        /// The suite task.
        task: String,
        /// The scene's seed.
        seed: Seed,
        /// The distractors' palette (`training`, the default, or `unseen`).
        #[serde(default)]
        palette: Palette,
    },
    /// One step of the dense run with a dense-control model: observe (front and wrist cameras),
    /// act, execute the delta. Reply: [`DenseStepRecord`].
    DenseStep {
        /// The model's name.
        model: String,
    },
    /// Offline errors of a keyframe model on a loaded episode (every timeline entry against the
    /// demonstration; a dense model is refused, naming it). Reply: [`OfflineRecord`].
    EvalOffline {
        /// The model's name.
        model: String,
        /// The episode's id.
        episode: String,
    },
    /// A dense-control model's offline errors on the suite's held-out demonstrations of a task
    /// (seeds from 200,000, made by the expert in the page, as `sgrv2 eval` makes them); a
    /// keyframe model is refused, naming it. Reply: [`DenseOfflineRecord`].
    EvalDenseOffline {
        /// The model's name.
        model: String,
        /// The suite task.
        task: String,
        /// Held-out demonstrations, 1 to 20.
        heldout: u64,
    },
    /// One closed-loop episode of a task at a seed, run to its end as `sgrv2 eval` runs it (the
    /// keyframe or the dense closed loop, as the model's control mode says). Reply: [`sgrv2::eval::EpisodeOutcome`] (`{seed, success, steps, blocked}`).
    EvalClosedLoop {
        /// The model's name.
        model: String,
        /// The suite task.
        task: String,
        /// The scene's seed.
        seed: Seed,
        /// The distractors' palette (`training`, the default, or `unseen`).
        #[serde(default)]
        palette: Palette,
    },
}

/// The backend the page asks for at start-up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BackendPreference {
    /// WebGPU when the browser gives a hardware adapter, else the CPU.
    Auto,
    /// WebGPU on any adapter, software ones too; the reply says why when it falls back.
    Webgpu,
    /// burn's flex CPU backend.
    Cpu,
}

/// A backend the policy runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// burn's wgpu backend on the browser's WebGPU adapter.
    Webgpu,
    /// burn's flex CPU backend.
    Cpu,
}

/// A seed from JavaScript (a Number): a whole number from 0 to 2^53.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(try_from = "f64")]
pub struct Seed(pub u64);

impl TryFrom<f64> for Seed {
    type Error = String;

    fn try_from(seed: f64) -> Result<Self, String> {
        if seed.is_finite() && seed >= 0.0 && seed.fract() == 0.0 && seed <= 9_007_199_254_740_992.0
        {
            Ok(Self(seed as u64))
        } else {
            Err(format!("seed {seed}: not a whole number from 0 to 2^53"))
        }
    }
}

/// One dropped (or picked) file.
#[derive(Deserialize)]
pub struct DroppedFile {
    /// Its name, or its path relative to the dropped folder.
    pub path: String,
    /// Its bytes.
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub bytes: Uint8Array,
}

/// The backends of the worker.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct BackendInfo {
    /// The backend in use.
    pub backend: Backend,
    /// Whether WebGPU can be chosen.
    pub webgpu_available: bool,
    /// Why WebGPU is not available, when it was tried.
    pub webgpu_error: Option<String>,
    /// Why `auto` chose the CPU although WebGPU can be chosen (a software adapter).
    pub cpu_reason: Option<String>,
}

/// A loaded model.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ModelInfo {
    /// Its name.
    pub name: String,
    /// The network preset.
    pub network: String,
    /// Points the network takes.
    pub points: usize,
    /// Parameters, a semantic trunk's included and BatchNorm's running statistics not (as
    /// `sgrv2 info` counts them).
    pub parameters: usize,
    /// The backend it was built on.
    pub backend: Backend,
    /// Tensors of the weights file the network does not use.
    pub unused_tensors: usize,
    /// Its control mode (`keyframe` or `dense`), from its `config.json`.
    pub control: Control,
    /// Its semantic branch's 2-D encoder (`clip`, `mobilenet_v2`), if it has one.
    pub semantic: Option<String>,
    /// The engine's WebAssembly memory after building it, in bytes (a linear memory only grows,
    /// so this is the most the engine has held so far).
    pub engine_memory_bytes: f64,
}

/// A sample episode or a dropped one, as the timeline needs it.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct EpisodeInfo {
    /// The page's handle for it.
    pub id: String,
    /// Where it came from.
    pub name: String,
    /// Its task, when the layout says.
    pub task: Option<String>,
    /// Frames.
    pub frames: usize,
    /// Keyframe frame indices (RLBench's heuristic).
    pub keyframes: Vec<usize>,
    /// The input frame of each timeline entry (the start, then each keyframe but the last).
    pub input_frames: Vec<usize>,
    /// Decode time of the whole episode (ms).
    pub decode_ms: f64,
    /// Things the importer accepted but flags.
    pub warnings: Vec<String>,
}

/// A dropped scan (not an episode).
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ScanInfo {
    /// `cloud` or `rgbd`.
    pub kind: &'static str,
    /// A line about it (format, file, points).
    pub summary: String,
    /// Points in the scan.
    pub points: usize,
    /// Points inside the workspace bounds as given.
    pub points_in_bounds: usize,
    /// How the scan was brought into the bounds, when it missed them.
    pub fit: Option<FitRecord>,
    /// Decode time (ms).
    pub decode_ms: f64,
}

/// What a drop turned out to be: `{type: "episodes", episodes}` or `{type: "scan", scan}`.
#[derive(Serialize)]
#[serde(tag = "type", rename_all = "camelCase")]
pub enum DropResult {
    /// One or more RLBench episodes, stored as `drop<n>:<k>` (n counts drops).
    Episodes {
        /// Each of them.
        episodes: Vec<EpisodeInfo>,
    },
    /// A point cloud or an RGB-D scan.
    Scan {
        /// It (boxed: its fit makes it the big variant).
        scan: Box<ScanInfo>,
    },
}

/// A prediction, the one record the viewer draws and `window.sgrv2` shows: the action, the truth
/// and the errors, the stage times, and the points with every head's weights and votes.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct PredictionRecord {
    /// What was predicted on, e.g. `push_button: keyframe 1 of 2 (input frame 0)`.
    pub source: String,
    /// The model's name.
    pub model: String,
    /// The backend it ran on.
    pub backend: Backend,
    /// The predicted keyframe (its fields at the top of the record).
    #[serde(flatten)]
    pub action: ActionRecord,
    /// Aggregated probability that the gripper is open.
    pub gripper_open_probability: f32,
    /// Aggregated probability that collisions are ignored.
    pub ignore_collisions_probability: f32,
    /// The demonstrated keyframe, for an episode.
    pub truth: Option<ActionRecord>,
    /// The prediction against the truth.
    pub error: Option<KeyframeErrorRecord>,
    /// How a scan was brought into the bounds (`None`: no fit).
    pub fit: Option<FitRecord>,
    /// The predicted keyframe in the scan's own frame (the fit undone; `None`: no fit).
    pub in_scene_frame: Option<ActionRecord>,
    /// How many points the network saw.
    pub points: usize,
    /// Stage times.
    pub timings: TimingsRecord,
    /// The points and what each predicts.
    pub cloud: CloudRecord,
    /// The observation's camera images (none for a point cloud).
    pub cameras: Vec<CameraImage>,
}

/// A keyframe action.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ActionRecord {
    /// Gripper tip position (metres, world frame).
    pub position: [f64; 3],
    /// Orientation `[x, y, z, w]`.
    pub quaternion: [f64; 4],
    /// Gripper open at the keyframe.
    pub gripper_open: bool,
    /// The motion ignores collisions.
    pub ignore_collisions: bool,
}

/// A scan's [`BoundsFit`] as it crosses: what was done, and the matrix the view undoes it with.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct FitRecord {
    /// The translation (metres), applied after the turn.
    pub offset: [f64; 3],
    /// The turn `[x, y, z, w]` (the identity when the scan was only moved).
    pub rotation: [f64; 4],
    /// The angle turned (degrees).
    pub turned_degrees: f64,
    /// Points on the supporting plane made the table (`None`: moved only, not levelled).
    pub plane_points: Option<usize>,
    /// What was done, in words.
    pub summary: String,
    /// The workspace frame back to the scan's own: a 4 x 4 matrix, column-major.
    pub undo_matrix: [f64; 16],
}

impl From<&BoundsFit> for FitRecord {
    fn from(fit: &BoundsFit) -> Self {
        Self {
            offset: fit.transform.position,
            rotation: fit.transform.rotation.xyzw(),
            turned_degrees: fit.levelled.map_or(0.0, |l| l.degrees),
            plane_points: fit.levelled.map(|l| l.inliers),
            summary: fit.to_string(),
            undo_matrix: fit.undo_matrix(),
        }
    }
}

/// [`KeyframeError`] as it crosses.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct KeyframeErrorRecord {
    /// Distance between the positions (metres).
    pub position_m: f64,
    /// Geodesic angle between the rotations (degrees).
    pub rotation_deg: f64,
    /// Whether the gripper state is right.
    pub gripper_right: bool,
    /// Whether the collision flag is right.
    pub collision_right: bool,
}

impl From<KeyframeError> for KeyframeErrorRecord {
    fn from(e: KeyframeError) -> Self {
        let KeyframeError { position_m, rotation_deg, gripper_right, collision_right } = e;
        Self { position_m, rotation_deg, gripper_right, collision_right }
    }
}

/// Milliseconds of each stage, the decode of the input included.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct TimingsRecord {
    /// Decoding the input files (PNG / pickle / PLY / PCD / zip), once per episode or scan.
    pub decode_ms: f64,
    /// Unprojection, cropping and down-sampling.
    pub crop_and_sampling_ms: f64,
    /// FPS, ball query and 3-NN of every stage (CPU side).
    pub index_plan_ms: f64,
    /// The network, until its outputs are read back.
    pub network_ms: f64,
    /// Bins to quaternion, un-normalizing.
    pub decode_action_ms: f64,
}

impl TimingsRecord {
    /// The policy's stage times with the input's decode time.
    pub fn new(decode_ms: f64, stages: StageTimings) -> Self {
        let StageTimings { crop_and_sampling_ms, index_plan_ms, network_ms, decode_action_ms } =
            stages;
        Self { decode_ms, crop_and_sampling_ms, index_plan_ms, network_ms, decode_action_ms }
    }
}

/// The network's points and what each predicts, as flat typed arrays.
#[derive(Serialize)]
pub struct CloudRecord {
    /// `[N * 3]` world metres (after the fit, for a fitted scan).
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub xyz: Float32Array,
    /// `[N * 3]` RGB bytes.
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub colors: Uint8Array,
    /// Every point's target vote, `[N * 3]` world metres (one vote without a decoder).
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub targets: Float32Array,
    /// Every head's weight per point.
    pub weights: HeadWeights,
    /// `[N * 3]` the points' semantic features as RGB bytes (their first three principal
    /// components); empty without a semantic branch.
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub semantic: Uint8Array,
}

/// Weights per point, `[N]` each (one without a decoder).
#[derive(Serialize)]
pub struct HeadWeights {
    /// Translation head.
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub translation: Float32Array,
    /// Rotation head.
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub rotation: Float32Array,
    /// Gripper head.
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub gripper: Float32Array,
    /// Collision head.
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub collision: Float32Array,
}

/// One camera's colour image as RGBA, ready for an `ImageData`.
#[derive(Serialize)]
pub struct CameraImage {
    /// `front`, `left_shoulder`, `right_shoulder`, `wrist`, or the scan's name.
    pub name: String,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `width * height * 4` bytes.
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub rgba: Uint8Array,
}

/// A closed-loop run just reset.
#[derive(Serialize)]
pub struct SimStartRecord {
    /// The suite task.
    pub task: &'static str,
    /// The scene's seed.
    pub seed: u64,
    /// The cameras at the start.
    pub cameras: Vec<CameraImage>,
}

/// One closed-loop step.
#[derive(Serialize)]
pub struct SimStepRecord {
    /// The suite task.
    pub task: &'static str,
    /// The scene's seed.
    pub seed: u64,
    /// The prediction, made from the observation before the step.
    pub prediction: PredictionRecord,
    /// What the step did (`{success, done, blocked, steps}`).
    pub result: StepResult,
    /// The cameras after the step.
    pub cameras: Vec<CameraImage>,
}

/// [`OfflineReport`] as it crosses.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct OfflineRecord {
    /// Over all predictions.
    pub overall: MetricsRecord,
    /// By keyframe index (0 = the first keyframe of a demonstration).
    pub per_keyframe: Vec<MetricsRecord>,
}

impl From<OfflineReport> for OfflineRecord {
    fn from(report: OfflineReport) -> Self {
        let OfflineReport { overall, per_keyframe } = report;
        Self {
            overall: overall.into(),
            per_keyframe: per_keyframe.into_iter().map(Into::into).collect(),
        }
    }
}

/// [`DenseOfflineReport`] as it crosses, with the demonstrations' seeds.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct DenseOfflineRecord {
    /// Frames compared.
    pub count: usize,
    /// Mean angle between predicted and demonstrated directions of the frames that move (degrees).
    pub direction_error_deg: f64,
    /// Mean absolute difference of the step lengths (millimetres).
    pub magnitude_error_mm: f64,
    /// Mean angle between the predicted and demonstrated turns (degrees).
    pub rotation_error_deg: f64,
    /// Fraction with the right open state.
    pub open_accuracy: f64,
    /// The held-out demonstrations' seeds.
    pub seeds: Vec<u64>,
}

impl DenseOfflineRecord {
    /// The record of `report`, measured on the demonstrations of `seeds`.
    pub fn new(report: DenseOfflineReport, seeds: Vec<u64>) -> Self {
        let DenseOfflineReport {
            count,
            direction_error_deg,
            magnitude_error_mm,
            rotation_error_deg,
            open_accuracy,
        } = report;
        Self {
            count,
            direction_error_deg,
            magnitude_error_mm,
            rotation_error_deg,
            open_accuracy,
            seeds,
        }
    }
}

/// [`KeyframeMetrics`] as they cross.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct MetricsRecord {
    /// Predictions compared.
    pub count: usize,
    /// Mean distance between predicted and demonstrated positions (metres).
    pub position_error_m: f64,
    /// Mean geodesic angle between predicted and demonstrated rotations (degrees).
    pub rotation_error_deg: f64,
    /// Fraction with the right gripper state.
    pub gripper_accuracy: f64,
    /// Fraction with the right collision flag.
    pub collision_accuracy: f64,
}

impl From<KeyframeMetrics> for MetricsRecord {
    fn from(m: KeyframeMetrics) -> Self {
        let KeyframeMetrics {
            count,
            position_error_m,
            rotation_error_deg,
            gripper_accuracy,
            collision_accuracy,
        } = m;
        Self { count, position_error_m, rotation_error_deg, gripper_accuracy, collision_accuracy }
    }
}

/// Answers one request of the page (a [`Request`] as JavaScript sends it) with its reply, or an
/// error whose message names what is wrong.
#[wasm_bindgen]
pub async fn dispatch(request: JsValue) -> Result<JsValue, JsError> {
    match decode(request)? {
        Request::InitBackend { preference } => reply(&engine::init_backend(preference).await),
        Request::SetBackend { backend } => reply(&engine::set_backend(backend).await?),
        Request::PresetConfig { preset, semantic } => {
            reply(&engine::preset_config(&preset, semantic.as_deref())?)
        }
        Request::LoadModel { name, config_json, weights } => {
            reply(&engine::load_model(name, &config_json, weights.to_vec())?)
        }
        Request::LoadEpisodeZip { id, name, bytes } => {
            reply(&engine::load_episode_zip(id, &name, &bytes.to_vec())?)
        }
        Request::PredictKeyframe { model, episode, index } => {
            reply(&engine::predict_keyframe(&model, &episode, index).await?)
        }
        Request::ImportFiles { files, bounds } => {
            reply(&engine::import_files(files, bounds.unwrap_or(SceneBounds::RLBENCH))?)
        }
        Request::PredictScan { model } => reply(&engine::predict_scan(&model).await?),
        Request::SimReset { task, seed, palette } => {
            reply(&engine::sim_reset(&task, seed.0, palette)?)
        }
        Request::SimStep { model } => reply(&engine::sim_step(&model).await?),
        Request::DenseReset { task, seed, palette } => {
            reply(&engine::dense_reset(&task, seed.0, palette)?)
        }
        Request::DenseStep { model } => reply(&engine::dense_step(&model).await?),
        Request::EvalOffline { model, episode } => {
            reply(&engine::eval_offline(&model, &episode).await?)
        }
        Request::EvalDenseOffline { model, task, heldout } => {
            reply(&engine::eval_dense_offline(&model, &task, heldout).await?)
        }
        Request::EvalClosedLoop { model, task, seed, palette } => {
            reply(&engine::eval_closed_loop(&model, &task, seed.0, palette).await?)
        }
    }
}

/// The request JavaScript sent, or an error naming its operation.
fn decode(request: JsValue) -> Result<Request, JsError> {
    let operation = request
        .dyn_ref::<js_sys::Object>()
        .map(|o| String::from(js_sys::Object::keys(o).join(", ")))
        .unwrap_or_else(|| format!("{request:?}"));
    serde_wasm_bindgen::from_value(request)
        .map_err(|e| JsError::new(&format!("request `{operation}`: {e}")))
}

/// `value` as a JavaScript object (its typed arrays passed as they are).
fn reply<T: Serialize>(value: &T) -> Result<JsValue, JsError> {
    value
        .serialize(&serde_wasm_bindgen::Serializer::new().serialize_maps_as_objects(true))
        .map_err(|e| JsError::new(&format!("passing the reply to the page: {e}")))
}

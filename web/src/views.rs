//! What the engine hands the page: plain, serializable records (camelCase in JavaScript) of a
//! prediction with everything the view draws, an episode's keyframes, a scan, a closed-loop step.
//! The large arrays (points, colours, weights, votes, images) travel as typed arrays, set directly:
//! serde-wasm-bindgen made one JS value per number, which took seconds for a prediction.

use serde::Serialize;
use sgrv2::data::{KeyframeAction, Observation};
use sgrv2::eval::KeyframeError;
use sgrv2::model::{Prediction, StageTimings};
use wasm_bindgen::prelude::*;

/// A keyframe action as the page shows it.
#[derive(Clone, Debug, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ActionView {
    /// Gripper tip position (metres, world frame).
    pub position: [f64; 3],
    /// Orientation `[x, y, z, w]`.
    pub quaternion: [f64; 4],
    /// Gripper open at the keyframe.
    pub gripper_open: bool,
    /// The motion ignores collisions.
    pub ignore_collisions: bool,
}

impl From<&KeyframeAction> for ActionView {
    fn from(a: &KeyframeAction) -> Self {
        Self {
            position: a.position,
            quaternion: a.rotation.0,
            gripper_open: a.gripper_open,
            ignore_collisions: a.ignore_collisions,
        }
    }
}

/// Milliseconds of each stage, the decode of the input included.
#[derive(Clone, Debug, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct TimingsView {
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

impl TimingsView {
    /// The policy's stage times with the input's decode time.
    pub fn new(decode_ms: f64, t: &StageTimings) -> Self {
        Self {
            decode_ms,
            crop_and_sampling_ms: t.crop_and_sampling_ms,
            index_plan_ms: t.index_plan_ms,
            network_ms: t.network_ms,
            decode_action_ms: t.decode_action_ms,
        }
    }
}

/// One camera's colour image as RGBA, ready for an `ImageData`.
#[derive(Clone, Debug, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct CameraImage {
    /// `front`, `left_shoulder`, `right_shoulder`, `wrist`, or the scan's name.
    pub name: String,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `width * height * 4` bytes.
    #[serde(skip)]
    pub rgba: Vec<u8>,
}

fn set(target: &JsValue, key: &str, value: &JsValue) -> Result<(), JsError> {
    js_sys::Reflect::set(target, &key.into(), value)
        .map(|_| ())
        .map_err(|e| JsError::new(&format!("passing `{key}` to the page: {e:?}")))
}

/// `value` as a JavaScript object (camelCase fields).
pub fn to_js<T: Serialize>(value: &T) -> Result<JsValue, JsError> {
    value
        .serialize(&serde_wasm_bindgen::Serializer::new().serialize_maps_as_objects(true))
        .map_err(|e| JsError::new(&format!("passing the result to the page: {e}")))
}

/// Camera images as an array of `{name, width, height, rgba: Uint8Array}`.
pub fn cameras_to_js(cameras: &[CameraImage]) -> Result<JsValue, JsError> {
    let array = js_sys::Array::new();
    for camera in cameras {
        let object = to_js(camera)?;
        set(&object, "rgba", &js_sys::Uint8Array::from(&camera.rgba[..]))?;
        array.push(&object);
    }
    Ok(array.into())
}

/// The colour images of an observation.
pub fn camera_images(obs: &Observation) -> Vec<CameraImage> {
    obs.cameras
        .iter()
        .map(|view| CameraImage {
            name: view.name.clone(),
            width: view.rgb.width,
            height: view.rgb.height,
            rgba: view.rgb.data.chunks_exact(3).flat_map(|c| [c[0], c[1], c[2], 255]).collect(),
        })
        .collect()
}

/// The per-point weights of the four heads.
#[derive(Clone, Debug)]
pub struct WeightsView {
    /// Translation head.
    pub translation: Vec<f32>,
    /// Rotation head.
    pub rotation: Vec<f32>,
    /// Gripper head.
    pub gripper: Vec<f32>,
    /// Collision head.
    pub collision: Vec<f32>,
}

/// A prediction with its inputs, the truth when there is one, and the errors.
#[derive(Clone, Debug, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct PredictionView {
    /// What was predicted on, e.g. `push_button episode0, keyframe 1 of 2`.
    pub source: String,
    /// `webgpu` or `cpu`.
    pub backend: String,
    /// The model's name.
    pub model: String,
    /// The action.
    pub action: ActionView,
    /// Aggregated probability that the gripper is open.
    pub gripper_open_probability: f32,
    /// Aggregated probability that collisions are ignored.
    pub ignore_collisions_probability: f32,
    /// The demonstrated keyframe, for an episode.
    pub truth: Option<ActionView>,
    /// Prediction against truth.
    pub error: Option<KeyframeError>,
    /// The points the network saw, `[N * 3]` world metres (after the fit, for a fitted scan).
    #[serde(skip)]
    pub points: Vec<f32>,
    /// Their colours, `[N * 3]`.
    #[serde(skip)]
    pub colors: Vec<u8>,
    /// Every point's target vote, `[N * 3]` world metres (one entry without a decoder).
    #[serde(skip)]
    pub targets: Vec<f32>,
    /// Weights per point of every head.
    #[serde(skip)]
    pub weights: WeightsView,
    /// The translation added to the scan to bring it into the bounds (`None`: no fit).
    pub fit_offset: Option<[f64; 3]>,
    /// The predicted position in the scan's own frame (the fit undone).
    pub position_in_scan_frame: [f64; 3],
    /// Stage times.
    pub timings: TimingsView,
    /// The observation's camera images (none for a point cloud).
    #[serde(skip)]
    pub cameras: Vec<CameraImage>,
}

/// The parts of a [`PredictionView`] that come from the caller rather than the policy.
pub struct Context<'a> {
    /// What was predicted on.
    pub source: String,
    /// `webgpu` or `cpu`.
    pub backend: &'a str,
    /// The model's name.
    pub model: &'a str,
    /// The demonstrated keyframe.
    pub truth: Option<&'a KeyframeAction>,
    /// The fit's offset.
    pub fit_offset: Option<[f64; 3]>,
    /// Input decode time.
    pub decode_ms: f64,
    /// The observation, for its camera images.
    pub observation: Option<&'a Observation>,
}

impl PredictionView {
    /// The view of `p`.
    pub fn new(p: Prediction, c: Context<'_>) -> Self {
        let offset = c.fit_offset.unwrap_or([0.0; 3]);
        Self {
            source: c.source,
            backend: c.backend.into(),
            model: c.model.into(),
            action: ActionView::from(&p.action),
            gripper_open_probability: p.gripper_open_probability,
            ignore_collisions_probability: p.ignore_collisions_probability,
            truth: c.truth.map(ActionView::from),
            error: c.truth.map(|t| KeyframeError::between(&p.action, t)),
            points: p.points.iter().flatten().copied().collect(),
            colors: p.colors.iter().flatten().copied().collect(),
            targets: p.point_targets.iter().flatten().copied().collect(),
            weights: WeightsView {
                translation: p.weights_translation,
                rotation: p.weights_rotation,
                gripper: p.weights_gripper,
                collision: p.weights_collision,
            },
            fit_offset: c.fit_offset,
            position_in_scan_frame: std::array::from_fn(|i| p.action.position[i] - offset[i]),
            timings: TimingsView::new(c.decode_ms, &p.timings),
            cameras: c.observation.map(camera_images).unwrap_or_default(),
        }
    }
}

impl PredictionView {
    /// The view as a JavaScript object, its arrays typed.
    pub fn to_js(&self) -> Result<JsValue, JsError> {
        let object = to_js(self)?;
        let floats = |v: &[f32]| JsValue::from(js_sys::Float32Array::from(v));
        set(&object, "points", &floats(&self.points))?;
        set(&object, "colors", &js_sys::Uint8Array::from(&self.colors[..]))?;
        set(&object, "targets", &floats(&self.targets))?;
        let weights = js_sys::Object::new();
        let w = &self.weights;
        for (head, values) in [
            ("translation", &w.translation),
            ("rotation", &w.rotation),
            ("gripper", &w.gripper),
            ("collision", &w.collision),
        ] {
            set(&weights, head, &floats(values))?;
        }
        set(&object, "weights", &weights)?;
        set(&object, "cameras", &cameras_to_js(&self.cameras)?)?;
        Ok(object)
    }
}

/// A sample episode or a dropped one, as the timeline needs it.
#[derive(Clone, Debug, Serialize)]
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
    /// The input frame of each prediction on the timeline (the start, then each keyframe but the last).
    pub input_frames: Vec<usize>,
    /// Decode time of the whole episode (ms).
    pub decode_ms: f64,
    /// Things the importer accepted but flags.
    pub warnings: Vec<String>,
}

/// A dropped scan (not an episode).
#[derive(Clone, Debug, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ScanInfo {
    /// `cloud` or `rgbd`.
    pub kind: String,
    /// A line about it (format, file, points).
    pub summary: String,
    /// Points in the scan.
    pub points: usize,
    /// Points inside the workspace bounds as given.
    pub points_in_bounds: usize,
    /// The fit's translation, when the scan misses the bounds.
    pub fit_offset: Option<[f64; 3]>,
    /// Decode time (ms).
    pub decode_ms: f64,
}

/// What a drop turned out to be.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "type", rename_all = "camelCase")]
pub enum DropResult {
    /// One or more RLBench episodes.
    Episodes {
        /// Each of them.
        episodes: Vec<EpisodeInfo>,
    },
    /// A point cloud or an RGB-D scan.
    Scan {
        /// It.
        scan: ScanInfo,
    },
}

//! The replies of dense control's closed loop in the page (requests [`super::Request::DenseReset`]
//! and [`super::Request::DenseStep`]): the run's start and each step, with what the view draws — the
//! step's cloud with its direction weights, every point's vote, the aggregated direction, the
//! gripper after the step and the gripper's path so far.

use super::{Backend, CameraImage};
use js_sys::{Float32Array, Uint8Array};
use serde::Serialize;
use sgrv2::sim::StepResult;

/// A gripper pose as the viewer draws it.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct GripperRecord {
    /// Tip position (metres, world frame).
    pub position: [f64; 3],
    /// Orientation `[x, y, z, w]`.
    pub quaternion: [f64; 4],
    /// Whether it is open.
    pub gripper_open: bool,
}

/// A dense closed-loop run just reset.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct DenseStartRecord {
    /// The suite task.
    pub task: &'static str,
    /// The scene's seed.
    pub seed: u64,
    /// Steps before the run ends without success.
    pub step_limit: usize,
    /// The gripper at the start.
    pub gripper: GripperRecord,
    /// `[P * 3]` the gripper's path so far (world metres): its start.
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub path: Float32Array,
    /// The front and wrist cameras at the start.
    pub cameras: Vec<CameraImage>,
}

/// A delta action as it crosses.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct DeltaActionRecord {
    /// The tip's displacement (metres) in the gripper's frame before the step.
    pub translation: [f64; 3],
    /// The turn (rotation vector, radians) in the gripper's frame before the step.
    pub rotation: [f64; 3],
    /// Whether the gripper is open after the step.
    pub gripper_open: bool,
    /// The displacement's length (metres).
    pub step_m: f64,
    /// The turn's angle (degrees).
    pub turn_deg: f64,
}

/// The step's points and what each says, as flat typed arrays.
#[derive(Serialize)]
pub struct DenseCloudRecord {
    /// `[N * 3]` world metres.
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub xyz: Float32Array,
    /// `[N * 3]` RGB bytes.
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub colors: Uint8Array,
    /// `[N * 3]` every point's vote `p_i + Δp_i` (world metres): where it says the gripper heads.
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub targets: Float32Array,
    /// The per-point weights.
    pub weights: DenseWeights,
}

/// Weights per point, `[N]`.
#[derive(Serialize)]
pub struct DenseWeights {
    /// The direction's weights (sum 1), which aggregate the votes into the direction of motion.
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub direction: Float32Array,
}

/// One dense closed-loop step.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct DenseStepRecord {
    /// The suite task.
    pub task: &'static str,
    /// The scene's seed.
    pub seed: u64,
    /// The model's name.
    pub model: String,
    /// The backend it ran on.
    pub backend: Backend,
    /// The action, as the policy gave it (shortened to the step limits).
    pub action: DeltaActionRecord,
    /// The gripper's position before the step, where its motion starts.
    pub from: [f64; 3],
    /// The motion's direction in the world frame (unit length; zeros when the step only opens or
    /// closes the gripper).
    pub direction: [f64; 3],
    /// The gripper after the step.
    pub gripper: GripperRecord,
    /// `[P * 3]` the gripper's path so far (world metres), the start and the position after each
    /// step.
    #[serde(with = "serde_wasm_bindgen::preserve")]
    pub path: Float32Array,
    /// How many points the network saw.
    pub points: usize,
    /// The network's time (ms), until its outputs were read back.
    pub network_ms: f64,
    /// The engine's time for the whole step (ms): the observation (rendering the cameras, the cloud,
    /// its sampling), the network, executing the action, and the cameras after it.
    pub step_ms: f64,
    /// The points and what each says.
    pub cloud: DenseCloudRecord,
    /// What the step did (`{success, done, blocked, steps}`).
    pub result: StepResult,
    /// The front and wrist cameras after the step.
    pub cameras: Vec<CameraImage>,
}

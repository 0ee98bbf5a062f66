//! A prediction with everything the viewer draws, the time of each stage, and why a prediction fails.

use crate::data::{DataError, KeyframeAction};
use crate::geometry::RotationBins;
use crate::model::ModelError;
use serde::{Deserialize, Serialize};

/// Milliseconds spent in each stage of one prediction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimings {
    /// Unprojection, cropping and down-sampling.
    pub crop_and_sampling_ms: f64,
    /// FPS, ball query and 3-NN of every stage.
    pub index_plan_ms: f64,
    /// The tensor forward, until the results are read back.
    pub network_ms: f64,
    /// Bins to quaternion, un-normalizing.
    pub decode_action_ms: f64,
}

/// A prediction with everything the viewer draws.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Prediction {
    /// The action.
    pub action: KeyframeAction,
    /// The rotation bins behind the quaternion.
    pub rotation_bins: RotationBins,
    /// Aggregated probability that the gripper is open.
    pub gripper_open_probability: f32,
    /// Aggregated probability that collisions are ignored.
    pub ignore_collisions_probability: f32,
    /// The points the network saw (world metres).
    pub points: Vec<[f32; 3]>,
    /// Their colours.
    pub colors: Vec<[u8; 3]>,
    /// Every point's target position (world metres). This and the weights below have one entry per
    /// point, or a single entry with the no-decoder ablation (one prediction from the global feature).
    pub point_targets: Vec<[f32; 3]>,
    /// Translation weights per point.
    pub weights_translation: Vec<f32>,
    /// Rotation weights per point.
    pub weights_rotation: Vec<f32>,
    /// Gripper weights per point.
    pub weights_gripper: Vec<f32>,
    /// Collision weights per point.
    pub weights_collision: Vec<f32>,
    /// Every point's semantic features as a colour, their first three principal components over
    /// the cloud ([`super::semantic_colours::principal_colours`]); empty without a semantic branch.
    pub semantic_colours: Vec<[u8; 3]>,
    /// Stage times.
    pub timings: StageTimings,
}

/// Why a prediction failed.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    /// The observation could not be turned into points.
    #[error(transparent)]
    Data(#[from] DataError),
    /// The network input or weights.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A result could not be read back from the device.
    #[error("reading the network's output failed: {0}")]
    Readback(String),
}

//! The dense step record, made once from the library's [`DenseStep`] and what the run knows (the
//! gripper after the step, its path so far, the cameras after it); the page draws and logs it as it
//! is.

use crate::protocol::{
    Backend, CameraImage, DeltaActionRecord, DenseCloudRecord, DenseStepRecord, DenseWeights,
    GripperRecord,
};
use js_sys::{Float32Array, Uint8Array};
use sgrv2::eval::DenseStep;
use sgrv2::sim::scene::Gripper;

/// A gripper as the viewer draws it.
pub fn gripper_record(gripper: &Gripper) -> GripperRecord {
    GripperRecord {
        position: gripper.pose.position,
        quaternion: gripper.pose.rotation.0,
        gripper_open: gripper.open,
    }
}

/// Positions as one flat array.
///
/// # Shapes
/// `path: [P]` -> `[P * 3]`
pub fn path_array(path: &[[f64; 3]]) -> Float32Array {
    let flat: Vec<f32> = path.iter().flatten().map(|&c| c as f32).collect();
    Float32Array::from(&flat[..])
}

/// `v` scaled to unit length, or zeros when it has none.
fn unit(v: [f64; 3]) -> [f64; 3] {
    let length = v.iter().map(|c| c * c).sum::<f64>().sqrt();
    if length > 1e-9 { v.map(|c| c / length) } else { [0.0; 3] }
}

/// What the run knows of a step beside the library's [`DenseStep`].
pub struct StepContext<'a> {
    /// The suite task.
    pub task: &'static str,
    /// The scene's seed.
    pub seed: u64,
    /// The model's name.
    pub model: &'a str,
    /// The backend it ran on.
    pub backend: Backend,
    /// The engine's time for the whole step (ms).
    pub step_ms: f64,
}

/// The record of `step` of the run `run`: `after` the gripper after it, `path` its path so far,
/// `cameras` what they see after it.
pub fn dense_step_record(
    step: DenseStep,
    after: &Gripper,
    path: Float32Array,
    cameras: Vec<CameraImage>,
    run: StepContext<'_>,
) -> DenseStepRecord {
    let DenseStep { observation, prediction, result } = step;
    let action = prediction.action;
    let before = observation.gripper_pose;
    let cloud = prediction.cloud;
    let targets: Vec<f32> = prediction.targets.iter().flatten().map(|&c| c as f32).collect();
    let turn = action.rotation.iter().map(|c| c * c).sum::<f64>().sqrt();
    DenseStepRecord {
        task: run.task,
        seed: run.seed,
        model: run.model.into(),
        backend: run.backend,
        from: before.position,
        direction: unit(before.rotation.rotate(action.translation)),
        action: DeltaActionRecord {
            translation: action.translation,
            rotation: action.rotation,
            gripper_open: action.gripper_open,
            step_m: action.magnitude(),
            turn_deg: turn.to_degrees(),
        },
        gripper: gripper_record(after),
        path,
        points: cloud.xyz.len(),
        network_ms: prediction.network_ms,
        step_ms: run.step_ms,
        cloud: DenseCloudRecord {
            xyz: Float32Array::from(cloud.xyz.as_flattened()),
            colors: Uint8Array::from(cloud.rgb.as_flattened()),
            targets: Float32Array::from(&targets[..]),
            weights: DenseWeights { direction: Float32Array::from(&prediction.weights[..]) },
        },
        result,
        cameras,
    }
}

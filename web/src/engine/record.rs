//! The prediction record, made once from the policy's [`Prediction`] and what the caller knows (the
//! source, the truth, a scan's fit (and the action in the scan's own frame), the input's decode time and images); the page draws and reports
//! it as it is.

use crate::protocol::{
    ActionRecord, Backend, CameraImage, CloudRecord, FitRecord, HeadWeights, PredictionRecord,
    TimingsRecord,
};
use js_sys::{Float32Array, Uint8Array};
use sgrv2::data::{BoundsFit, KeyframeAction, Observation};
use sgrv2::eval::KeyframeError;
use sgrv2::policy::Prediction;

/// The parts of a [`PredictionRecord`] that come from the caller rather than the policy.
pub struct Context<'a> {
    /// What was predicted on.
    pub source: String,
    /// The backend it ran on.
    pub backend: Backend,
    /// The model's name.
    pub model: &'a str,
    /// The demonstrated keyframe.
    pub truth: Option<&'a KeyframeAction>,
    /// The policy's yaw label period (degrees), against which the error is measured.
    pub yaw_period: Option<f64>,
    /// A scan's fit into the bounds.
    pub fit: Option<&'a BoundsFit>,
    /// Input decode time.
    pub decode_ms: f64,
    /// The observation, for its camera images.
    pub observation: Option<&'a Observation>,
}

fn action_record(a: &KeyframeAction) -> ActionRecord {
    ActionRecord {
        position: a.position,
        quaternion: a.rotation.0,
        gripper_open: a.gripper_open,
        ignore_collisions: a.ignore_collisions,
    }
}

/// The record of `prediction` in `context`.
pub fn prediction_record(prediction: Prediction, context: Context<'_>) -> PredictionRecord {
    let Prediction {
        action,
        rotation_bins: _,
        gripper_open_probability,
        ignore_collisions_probability,
        points,
        colors,
        point_targets,
        weights_translation,
        weights_rotation,
        weights_gripper,
        weights_collision,
        semantic_colours,
        timings,
    } = prediction;
    PredictionRecord {
        source: context.source,
        model: context.model.into(),
        backend: context.backend,
        action: action_record(&action),
        gripper_open_probability,
        ignore_collisions_probability,
        truth: context.truth.map(action_record),
        error: context.truth.map(|t| KeyframeError::between(&action, t, context.yaw_period).into()),
        fit: context.fit.map(FitRecord::from),
        in_scene_frame: context.fit.map(|f| action_record(&f.undo_action(&action))),
        points: points.len(),
        timings: TimingsRecord::new(context.decode_ms, timings),
        cloud: CloudRecord {
            xyz: Float32Array::from(points.as_flattened()),
            colors: Uint8Array::from(colors.as_flattened()),
            targets: Float32Array::from(point_targets.as_flattened()),
            weights: HeadWeights {
                translation: Float32Array::from(&weights_translation[..]),
                rotation: Float32Array::from(&weights_rotation[..]),
                gripper: Float32Array::from(&weights_gripper[..]),
                collision: Float32Array::from(&weights_collision[..]),
            },
            semantic: Uint8Array::from(semantic_colours.as_flattened()),
        },
        cameras: context.observation.map(camera_images).unwrap_or_default(),
    }
}

/// The colour images of an observation, as RGBA.
pub fn camera_images(obs: &Observation) -> Vec<CameraImage> {
    obs.cameras
        .iter()
        .map(|view| {
            let rgba: Vec<u8> =
                view.rgb.data.chunks_exact(3).flat_map(|c| [c[0], c[1], c[2], 255]).collect();
            CameraImage {
                name: view.name.clone(),
                width: view.rgb.width,
                height: view.rgb.height,
                rgba: Uint8Array::from(&rgba[..]),
            }
        })
        .collect()
}

//! A dense-control policy: its model folder (`config.json` with `"control": "dense"`, and
//! `model.safetensors`), and one [`DeltaAction`] from an observation, with the per-point data
//! behind it for the viewer (the cloud, the direction weights, each point's target).

use super::config::{Control, PolicyConfig};
use super::dense_input::{ROTATION_UNIT_RADIANS, dense_points, from_end_effector};
use super::prediction::PolicyError;
use crate::data::{
    DENSE_CAMERAS, DeltaAction, MAX_STEP_METRES, MAX_STEP_RADIANS, Observation, PointCloud,
};
use crate::model::weights::{load_dense_weights, save_dense_weights};
use crate::model::{ModelError, NetworkInput, SgrV2Dense};
use burn::prelude::*;

/// One step's action and what the network saw and said per point.
#[derive(Clone, Debug)]
pub struct DensePrediction {
    /// The action (metres and radians in the gripper's frame, shortened to the step limits).
    pub action: DeltaAction,
    /// The sampled points, world frame.
    pub cloud: PointCloud,
    /// Each point's direction weight (sum 1).
    pub weights: Vec<f32>,
    /// Each point's target `p_i + Δp_i`, back in the world frame (metres): its vote for where the
    /// gripper heads.
    pub targets: Vec<[f64; 3]>,
}

/// A dense-control network with its preprocessing.
pub struct DensePolicy {
    /// The network (inference).
    pub model: SgrV2Dense,
    /// Its configuration (`control` is dense).
    pub config: PolicyConfig,
    device: Device,
}

fn floats(t: Tensor<2>) -> Result<Vec<f32>, PolicyError> {
    t.into_data().try_to_vec::<f32>().map_err(|e| PolicyError::Readback(format!("{e:?}")))
}

impl DensePolicy {
    /// A policy with fresh weights.
    pub fn new(config: PolicyConfig, device: &Device) -> Result<Self, ModelError> {
        config.validate()?;
        config.require_control(Control::Dense)?;
        Ok(Self { model: config.network.init_dense(device)?, config, device: device.clone() })
    }

    /// From a model folder's `config.json` text and `model.safetensors` bytes; `origin` names the
    /// folder in errors.
    pub fn from_bytes(
        config_json: &str,
        weights: Vec<u8>,
        origin: &str,
        device: &Device,
    ) -> Result<Self, ModelError> {
        let config_file = format!("{origin}/config.json");
        let config: PolicyConfig = serde_json::from_str(config_json).map_err(|e| {
            ModelError::Weights { file: config_file.clone(), reason: e.to_string() }
        })?;
        let mut policy = Self::new(config, device)
            .map_err(|e| ModelError::Weights { file: config_file, reason: e.to_string() })?;
        load_dense_weights(&mut policy.model, weights, &format!("{origin}/model.safetensors"))?;
        Ok(policy)
    }

    /// From a model folder.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn load_dir(dir: &std::path::Path, device: &Device) -> Result<Self, ModelError> {
        let (config, weights) = super::folder::read_folder(dir)?;
        Self::from_bytes(&config, weights, &dir.display().to_string(), device)
    }

    /// The weights as `model.safetensors` holds them.
    pub fn weights(&self) -> Result<Vec<u8>, ModelError> {
        save_dense_weights(&self.model)
    }

    /// The next step's action from `obs` (synchronous reads: the CPU backend).
    pub fn act(&self, obs: &Observation) -> Result<DensePrediction, PolicyError> {
        let config = &self.config;
        let points = dense_points(obs, &DENSE_CAMERAS, &config.bounds, &config.sampling)?;
        let input = NetworkInput::from_arrays(
            &config.network,
            1,
            &points.xyz,
            &points.rgb,
            &[0.0; 4],
            None,
            &self.device,
        )?;
        let out = self.model.forward(&input);
        let direction = floats(out.direction)?;
        let magnitude = floats(out.magnitude)?[0].max(0.0) as f64;
        let rotation = floats(out.rotation)?;
        let open = floats(out.open_probs)?;
        let length = direction.iter().map(|c| c * c).sum::<f32>().sqrt().max(1e-9) as f64;
        let metres = magnitude.min(1.0) * MAX_STEP_METRES;
        let action = DeltaAction {
            translation: std::array::from_fn(|i| direction[i] as f64 / length * metres),
            rotation: std::array::from_fn(|i| rotation[i] as f64 * ROTATION_UNIT_RADIANS),
            gripper_open: open[1] > 0.5,
        }
        .clipped(MAX_STEP_METRES, MAX_STEP_RADIANS);
        let [_, n, _] = out.point_targets.dims();
        let targets = floats(out.point_targets.reshape([n, 3]))?;
        let gripper = obs.gripper_pose;
        Ok(DensePrediction {
            action,
            cloud: points.cloud,
            weights: floats(out.weights_direction)?,
            targets: targets
                .chunks(3)
                .map(|t| from_end_effector(&gripper, [t[0] as f64, t[1] as f64, t[2] as f64]))
                .collect(),
        })
    }
}

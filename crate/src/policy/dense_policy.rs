//! A dense-control policy: its model folder (`config.json` with `"control": "dense"`, and
//! `model.safetensors`), and one [`DeltaAction`] from an observation, with the per-point data
//! behind it for the viewer (the cloud, the direction weights, each point's target). As the keyframe
//! [`super::Policy`], one core reads the network back asynchronously ([`DensePolicy::act_async`], as
//! WebGPU in the browser requires) and the synchronous call drives it to its end ([`read_sync`]).
//! With the semantic branch the frozen trunk reads the front and wrist cameras' images each step.

use super::config::{Control, PolicyConfig};
use super::dense_input::{
    dense_cameras, dense_points, from_end_effector, rotation_unit_radians, seen_pixels,
};
use super::predict::read_sync;
use super::prediction::PolicyError;
use super::preprocess::NetworkPoints;
use super::semantic_input::{camera_images, camera_maps};
use crate::data::{
    DENSE_CAMERAS, DeltaAction, MAX_STEP_METRES, MAX_STEP_RADIANS, Observation, PointCloud,
};
use crate::model::semantic::PixelTaps;
use crate::model::weights::{LoadReport, load_dense_weights, save_dense_weights};
use crate::model::{BatchArrays, ModelError, NetworkInput, SemanticSource, SgrV2Dense};
use burn::prelude::*;
use web_time::Instant;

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
    /// The network's time (ms), the semantic trunk's included, until its outputs were read back.
    pub network_ms: f64,
}

/// A dense-control network with its preprocessing.
pub struct DensePolicy {
    /// The network (inference).
    pub model: SgrV2Dense,
    /// Its configuration (`control` is dense).
    pub config: PolicyConfig,
    /// What loading the weights reported (tensors the network did not use), when loaded from a file.
    pub load_report: Option<LoadReport>,
    device: Device,
}

/// A tensor's values, read back without blocking.
async fn floats<const D: usize>(t: Tensor<D>) -> Result<Vec<f32>, PolicyError> {
    let data = t.into_data_async().await.map_err(|e| PolicyError::Readback(format!("{e:?}")))?;
    data.try_into_vec_as::<f32>().map_err(|e| PolicyError::Readback(format!("{e:?}")))
}

impl DensePolicy {
    /// A policy with fresh weights.
    pub fn new(config: PolicyConfig, device: &Device) -> Result<Self, ModelError> {
        config.validate()?;
        config.require_control(Control::Dense)?;
        let model = config.network.init_dense(device)?;
        Ok(Self { model, config, load_report: None, device: device.clone() })
    }

    /// From a model folder's `config.json` text and `model.safetensors` bytes; `origin` names the
    /// folder in errors.
    pub fn from_bytes(
        config_json: &str,
        weights: Vec<u8>,
        origin: &str,
        device: &Device,
    ) -> Result<Self, ModelError> {
        let config = PolicyConfig::from_folder_json(config_json, origin)?;
        let config_file = format!("{origin}/config.json");
        let mut policy = Self::new(config, device)
            .map_err(|e| ModelError::Weights { file: config_file, reason: e.to_string() })?;
        let file = format!("{origin}/model.safetensors");
        policy.load_report = Some(load_dense_weights(&mut policy.model, weights, &file)?);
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

    /// With the semantic branch: the trunk's maps of the dense cameras' images and the taps of
    /// `points`' pixels.
    fn semantic_maps(
        &self,
        obs: &Observation,
        points: &NetworkPoints,
    ) -> Result<Option<(Tensor<4>, PixelTaps)>, PolicyError> {
        if self.config.network.semantic_encoder.is_none() {
            return Ok(None);
        }
        let seen = dense_cameras(obs, &DENSE_CAMERAS)?;
        let images = camera_images(obs, &seen, false, &self.device)?; // [cameras, 3, H, W]
        let [cameras, _, height, width] = images.dims();
        let maps = camera_maps(&self.model, images)?; // [cameras, C, h, w]
        let [_, _, h, w] = maps.dims();
        let pixels = seen_pixels(&points.cloud.pixel, &seen);
        let taps = PixelTaps::new(&pixels, 1, cameras, [height, width], [h, w])?;
        Ok(Some((maps, taps)))
    }

    /// The next step's action from `obs` (synchronous reads: the CPU backend, or native wgpu).
    pub fn act(&self, obs: &Observation) -> Result<DensePrediction, PolicyError> {
        read_sync(self.act_async(obs))
    }

    /// [`DensePolicy::act`] with asynchronous reads, as WebGPU in the browser requires.
    pub async fn act_async(&self, obs: &Observation) -> Result<DensePrediction, PolicyError> {
        let config = &self.config;
        let points = dense_points(obs, &DENSE_CAMERAS, &config.bounds, &config.sampling)?;
        let t = Instant::now();
        let semantic = self.semantic_maps(obs, &points)?;
        let semantic_ms = t.elapsed().as_secs_f64() * 1e3;
        let mut arrays =
            BatchArrays::cloud(&points.xyz, &points.rgb, Some(&points.normal), &[0.0; 4]);
        arrays.semantic =
            semantic.as_ref().map(|(maps, taps)| SemanticSource::Maps(maps.clone(), taps));
        let input = NetworkInput::from_arrays(&config.network, &arrays, &self.device)?;
        let t = Instant::now();
        let out = self.model.forward(&input);
        let direction = floats(out.direction).await?;
        let magnitude =
            floats(out.magnitude).await?.first().copied().unwrap_or(0.0).max(0.0) as f64;
        let rotation = floats(out.rotation).await?;
        let open = floats(out.open_probs).await?;
        let point_weights = floats(out.weights_direction).await?;
        let unit = rotation_unit_radians(config.dense_turn);
        let length = direction.iter().map(|c| c * c).sum::<f32>().sqrt().max(1e-9) as f64;
        let metres = magnitude.min(1.0) * MAX_STEP_METRES;
        let action = DeltaAction {
            translation: std::array::from_fn(|i| direction[i] as f64 / length * metres),
            rotation: std::array::from_fn(|i| rotation[i] as f64 * unit),
            gripper_open: open[1] > 0.5,
        }
        .clipped(MAX_STEP_METRES, MAX_STEP_RADIANS);
        let targets = floats(out.point_targets).await?;
        let network_ms = semantic_ms + t.elapsed().as_secs_f64() * 1e3;
        let gripper = obs.gripper_pose;
        Ok(DensePrediction {
            action,
            cloud: points.cloud,
            weights: point_weights,
            network_ms,
            targets: targets
                .chunks_exact(3)
                .map(|t| from_end_effector(&gripper, [t[0] as f64, t[1] as f64, t[2] as f64]))
                .collect(),
        })
    }
}

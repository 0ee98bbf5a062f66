//! The policy around the network (preprocess -> network -> action): an [`Observation`] in, the next
//! [`KeyframeAction`] out, with the per-point data behind it for the viewer and the time of every stage.
//! The same calls run natively and in wasm; `predict_async` reads results back without blocking, as
//! WebGPU requires.

use super::config::SgrV2Config;
use super::error::ModelError;
use super::heads::SgrV2Output;
use super::input::NetworkInput;
use super::sgrv2::SgrV2;
use crate::data::{
    DataError, KeyframeAction, Observation, PointCloud, PointSampling, proprioception,
};
use crate::geometry::{RotationBins, SceneBounds};
use crate::weights::{LoadReport, load_weights};
use burn::prelude::*;
use serde::{Deserialize, Serialize};
use web_time::Instant;

/// What a model folder's `config.json` holds: the network and the preprocessing it was trained with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyConfig {
    /// The network.
    pub network: SgrV2Config,
    /// The workspace the points are cropped to and normalized by.
    #[serde(default)]
    pub bounds: SceneBounds,
    /// How the cropped cloud is down-sampled.
    #[serde(default)]
    pub sampling: PointSampling,
}

impl PolicyConfig {
    /// Checks the network configuration, the sampling sizes and the bounds.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.network.validate()?;
        let bad = |field: &str, value: String, reason: &str| {
            Err(ModelError::Config { field: field.into(), value, reason: reason.into() })
        };
        if self.sampling.points != self.network.num_points {
            return bad(
                "sampling.points",
                self.sampling.points.to_string(),
                &format!("must equal network.num_points = {}", self.network.num_points),
            );
        }
        if self.sampling.fps_points < self.sampling.points {
            return bad(
                "sampling.fps_points",
                self.sampling.fps_points.to_string(),
                "below sampling.points",
            );
        }
        let b = &self.bounds;
        if (0..3).any(|i| !(b.min[i].is_finite() && b.max[i].is_finite() && b.max[i] > b.min[i])) {
            return bad(
                "bounds",
                format!("{:?} .. {:?}", b.min, b.max),
                "every axis needs finite min < max",
            );
        }
        if self.network.semantic_channels.is_some() {
            // NOTE: the semantic encoder (2-D trunk + back-projection) is not built yet, so a policy
            // cannot produce the semantic features such a network needs.
            return bad(
                "network.semantic_channels",
                format!("{:?}", self.network.semantic_channels),
                "the policy has no semantic encoder yet; use a network without the semantic branch",
            );
        }
        Ok(())
    }

    /// A policy of `network` with the authors' bounds and sampling (`network.num_points` points).
    pub fn new(network: SgrV2Config) -> Self {
        // The authors keep 4800 by FPS for 4096 points; other sizes keep the same ratio.
        let points = network.num_points;
        let sampling = PointSampling { points, fps_points: points * 4800 / 4096, seed: Some(0) };
        Self { network, bounds: SceneBounds::RLBENCH, sampling }
    }
}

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

/// The network's outputs as plain numbers (batch 1).
struct Raw {
    translation: Vec<f32>,
    rotation_probs: Vec<f32>,
    gripper_probs: Vec<f32>,
    collision_probs: Vec<f32>,
    point_targets: Vec<f32>,
    weights: [Vec<f32>; 4],
}

impl SgrV2Output {
    fn tensors(&self) -> [Tensor<1>; 9] {
        let flat = |t: Tensor<2>| t.flatten::<1>(0, 1);
        [
            flat(self.translation.clone()),
            self.rotation_probs.clone().flatten::<1>(0, 2),
            flat(self.gripper_probs.clone()),
            flat(self.collision_probs.clone()),
            self.point_targets.clone().flatten::<1>(0, 2),
            flat(self.point_weights_translation.clone()),
            flat(self.point_weights_rotation.clone()),
            flat(self.point_weights_gripper.clone()),
            flat(self.point_weights_collision.clone()),
        ]
    }
}

fn raw_from(values: Vec<Vec<f32>>) -> Raw {
    let mut v = values.into_iter();
    let mut next = || v.next().unwrap_or_default();
    Raw {
        translation: next(),
        rotation_probs: next(),
        gripper_probs: next(),
        collision_probs: next(),
        point_targets: next(),
        weights: [next(), next(), next(), next()],
    }
}

fn to_vec(data: TensorData) -> Result<Vec<f32>, PolicyError> {
    data.try_into_vec_as::<f32>().map_err(|e| PolicyError::Readback(format!("{e:?}")))
}

/// The policy: a network with its preprocessing, on one device.
#[derive(Debug)]
pub struct Policy {
    /// The network.
    pub model: SgrV2,
    /// Bounds and sampling.
    pub config: PolicyConfig,
    /// What loading the weights reported (tensors the network did not use), when loaded from a file.
    pub load_report: Option<LoadReport>,
    device: Device,
}

/// An observation turned into the network's input.
struct Prepared {
    cloud: PointCloud,
    input: NetworkInput,
    crop_and_sampling_ms: f64,
    index_plan_ms: f64,
}

fn elapsed_ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

impl Policy {
    /// A policy with fresh (untrained) weights.
    pub fn new(config: PolicyConfig, device: &Device) -> Result<Self, ModelError> {
        config.validate()?;
        Ok(Self {
            model: config.network.init(device),
            config,
            load_report: None,
            device: device.clone(),
        })
    }

    /// A policy around a network already built (trained, or loaded by other means) on `device`.
    pub fn from_model(
        model: SgrV2,
        config: PolicyConfig,
        device: &Device,
    ) -> Result<Self, ModelError> {
        config.validate()?;
        Ok(Self { model, config, load_report: None, device: device.clone() })
    }

    /// A policy from a model folder's `config.json` text and `model.safetensors` bytes.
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
        let weights_file = format!("{origin}/model.safetensors");
        policy.load_report = Some(load_weights(&mut policy.model, weights, &weights_file)?);
        Ok(policy)
    }

    /// A policy from a model folder (`config.json` + `model.safetensors`).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn load_dir(dir: &std::path::Path, device: &Device) -> Result<Self, ModelError> {
        let read = |name: &str| {
            let path = dir.join(name);
            std::fs::read(&path).map_err(|e| ModelError::Weights {
                file: path.display().to_string(),
                reason: e.to_string(),
            })
        };
        let config = String::from_utf8_lossy(&read("config.json")?).into_owned();
        Self::from_bytes(&config, read("model.safetensors")?, &dir.display().to_string(), device)
    }

    /// Writes the model folder: `config.json` and `model.safetensors`.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn save_dir(&self, dir: &std::path::Path) -> Result<(), ModelError> {
        let io = |path: &std::path::Path, e: std::io::Error| ModelError::Weights {
            file: path.display().to_string(),
            reason: e.to_string(),
        };
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        let path = dir.join("config.json");
        let config = serde_json::to_string_pretty(&self.config).map_err(|e| {
            ModelError::Weights { file: path.display().to_string(), reason: e.to_string() }
        })?;
        std::fs::write(&path, config).map_err(|e| io(&path, e))?;
        crate::weights::save_weights_file(&self.model, &dir.join("model.safetensors"))
    }

    /// The device the network runs on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    fn prepare(&self, obs: &Observation, step: usize) -> Result<Prepared, PolicyError> {
        let t = Instant::now();
        let cropped = obs.point_cloud(&self.config.bounds)?;
        self.prepare_cropped(cropped, proprioception(obs, step), t)
    }

    /// Down-samples and normalizes a cloud already cropped to the bounds; `t` is when the crop began.
    fn prepare_cropped(
        &self,
        cropped: PointCloud,
        proprio: [f32; 4],
        t: Instant,
    ) -> Result<Prepared, PolicyError> {
        let bounds = &self.config.bounds;
        let cloud = cropped.select(&self.config.sampling.sample(&cropped.xyz));
        let xyz: Vec<f32> =
            cloud.xyz.iter().flat_map(|p| bounds.normalize(p.map(f64::from))).collect();
        let rgb: Vec<f32> =
            cloud.rgb.iter().flatten().map(|&c| f32::from(c) / 255.0 * 2.0 - 1.0).collect();
        let crop_and_sampling_ms = elapsed_ms(t);
        let t = Instant::now();
        let input = NetworkInput::from_arrays(
            &self.config.network,
            1,
            &xyz,
            &rgb,
            &proprio,
            None,
            &self.device,
        )?;
        Ok(Prepared { cloud, input, crop_and_sampling_ms, index_plan_ms: elapsed_ms(t) })
    }

    /// Crops a world-frame point cloud (a scan: PLY, PCD, or fused RGB-D) to the bounds, or names
    /// `source` when no point is inside.
    fn prepare_cloud(
        &self,
        cloud: &PointCloud,
        proprio: [f32; 4],
        source: &str,
    ) -> Result<Prepared, PolicyError> {
        let t = Instant::now();
        let bounds = &self.config.bounds;
        let inside: Vec<u32> = (0..cloud.len() as u32)
            .filter(|&i| bounds.contains(cloud.xyz[i as usize].map(f64::from)))
            .collect();
        if inside.is_empty() {
            return Err(DataError::EmptyCloud {
                source_name: source.into(),
                min: bounds.min,
                max: bounds.max,
                total: cloud.len(),
            }
            .into());
        }
        self.prepare_cropped(cloud.select(&inside), proprio, t)
    }

    fn finish(&self, prepared: Prepared, raw: Raw, network_ms: f64) -> Prediction {
        let t = Instant::now();
        let bounds = &self.config.bounds;
        let bins = self.config.network.rotation_bins;
        let argmax = |v: &[f32]| {
            v.iter().enumerate().fold(0, |best, (i, &p)| if p > v[best] { i } else { best })
        };
        let rotation_bins = RotationBins(std::array::from_fn(|a| {
            argmax(&raw.rotation_probs[a * bins..(a + 1) * bins]) as u8
        }));
        let translation = [raw.translation[0], raw.translation[1], raw.translation[2]];
        let action = KeyframeAction {
            position: bounds.denormalize(translation),
            rotation: rotation_bins.to_quaternion().canonical(),
            gripper_open: argmax(&raw.gripper_probs) == 1,
            ignore_collisions: argmax(&raw.collision_probs) == 1,
        };
        let point_targets = raw
            .point_targets
            .chunks_exact(3)
            .map(|t| bounds.denormalize([t[0], t[1], t[2]]).map(|x| x as f32))
            .collect();
        let [wt, wr, wg, wc] = raw.weights;
        Prediction {
            action,
            rotation_bins,
            gripper_open_probability: raw.gripper_probs.get(1).copied().unwrap_or(0.0),
            ignore_collisions_probability: raw.collision_probs.get(1).copied().unwrap_or(0.0),
            points: prepared.cloud.xyz,
            colors: prepared.cloud.rgb,
            point_targets,
            weights_translation: wt,
            weights_rotation: wr,
            weights_gripper: wg,
            weights_collision: wc,
            timings: StageTimings {
                crop_and_sampling_ms: prepared.crop_and_sampling_ms,
                index_plan_ms: prepared.index_plan_ms,
                network_ms,
                decode_action_ms: elapsed_ms(t),
            },
        }
    }

    /// Predicts the next keyframe from `obs`, `step` keyframes into the episode (synchronous reads:
    /// the CPU backend, or native wgpu).
    pub fn predict(&self, obs: &Observation, step: usize) -> Result<Prediction, PolicyError> {
        let prepared = self.prepare(obs, step)?;
        self.run(prepared)
    }

    /// Predicts from a world-frame point cloud (`source` names it in errors) with the proprioception
    /// `[gripper open, finger 1, finger 2, timestep]` (see [`proprioception`]); synchronous reads.
    pub fn predict_cloud(
        &self,
        cloud: &PointCloud,
        proprio: [f32; 4],
        source: &str,
    ) -> Result<Prediction, PolicyError> {
        let prepared = self.prepare_cloud(cloud, proprio, source)?;
        self.run(prepared)
    }

    /// [`Policy::predict_cloud`] with asynchronous reads.
    pub async fn predict_cloud_async(
        &self,
        cloud: &PointCloud,
        proprio: [f32; 4],
        source: &str,
    ) -> Result<Prediction, PolicyError> {
        let prepared = self.prepare_cloud(cloud, proprio, source)?;
        self.run_async(prepared).await
    }

    /// [`Policy::predict`] with asynchronous reads, as WebGPU in the browser requires.
    pub async fn predict_async(
        &self,
        obs: &Observation,
        step: usize,
    ) -> Result<Prediction, PolicyError> {
        let prepared = self.prepare(obs, step)?;
        self.run_async(prepared).await
    }

    fn run(&self, prepared: Prepared) -> Result<Prediction, PolicyError> {
        let t = Instant::now();
        let out = self.model.forward(&prepared.input);
        let values = out
            .tensors()
            .into_iter()
            .map(|t| to_vec(t.into_data()))
            .collect::<Result<Vec<_>, _>>()?;
        let network_ms = elapsed_ms(t);
        Ok(self.finish(prepared, raw_from(values), network_ms))
    }

    async fn run_async(&self, prepared: Prepared) -> Result<Prediction, PolicyError> {
        let t = Instant::now();
        let out = self.model.forward(&prepared.input);
        let mut values = Vec::with_capacity(9);
        for tensor in out.tensors() {
            let data = tensor
                .into_data_async()
                .await
                .map_err(|e| PolicyError::Readback(format!("{e:?}")))?;
            values.push(to_vec(data)?);
        }
        let network_ms = elapsed_ms(t);
        Ok(self.finish(prepared, raw_from(values), network_ms))
    }
}

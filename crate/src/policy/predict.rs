//! The [`Policy`]: a network with its preprocessing on one device, and its one prediction core
//! (preprocess -> index plan -> forward -> read back -> decode). The same calls run natively and in
//! wasm; the `_async` variants read results back without blocking, as WebGPU requires, and the
//! synchronous ones drive the same future to completion (the CPU backend, or native wgpu).

use super::config::{Control, PolicyConfig};
use super::prediction::{PolicyError, Prediction, StageTimings};
use super::preprocess::{NetworkPoints, Perturb, PointSource, preprocess};
use super::semantic_colours::principal_colours;
use super::semantic_input::{all_cameras, camera_images, camera_maps};
use crate::data::{KeyframeAction, Observation, PointCloud, proprioception};
use crate::geometry::RotationBins;
use crate::model::semantic::PixelTaps;
use crate::model::weights::LoadReport;
use crate::model::yaw_period::decode_bin;
use crate::model::{BatchArrays, ModelError, NetworkInput, SemanticSource, SgrV2, SgrV2Output};
use burn::prelude::*;
use web_time::Instant;

/// The policy: a network with its preprocessing, on one device.
#[derive(Debug)]
pub struct Policy {
    /// The network.
    pub model: SgrV2,
    /// Bounds and sampling.
    pub config: PolicyConfig,
    /// What loading the weights reported (tensors the network did not use), when loaded from a file.
    pub load_report: Option<LoadReport>,
    pub(super) device: Device,
}

/// The network's outputs as plain numbers (batch 1), in [`output_tensors`]' order.
struct Raw {
    translation: Vec<f32>,
    rotation_probs: Vec<f32>,
    gripper_probs: Vec<f32>,
    collision_probs: Vec<f32>,
    point_targets: Vec<f32>,
    weights: [Vec<f32>; 4],
    /// `[S * N]` the per-point semantic features, channel-major (empty without the branch).
    semantic: Vec<f32>,
}

/// Every output the prediction reads, flattened (batch 1), and the semantic features' channels.
fn output_tensors(out: SgrV2Output) -> (Vec<Tensor<1>>, usize) {
    let flat = |t: Tensor<2>| t.flatten::<1>(0, 1);
    let mut tensors = vec![
        flat(out.translation),
        out.rotation_probs.flatten::<1>(0, 2),
        flat(out.gripper_probs),
        flat(out.collision_probs),
        out.point_targets.flatten::<1>(0, 2),
        flat(out.point_weights_translation),
        flat(out.point_weights_rotation),
        flat(out.point_weights_gripper),
        flat(out.point_weights_collision),
    ];
    let channels = out.semantic.as_ref().map_or(0, |s| s.dims()[1]);
    tensors.extend(out.semantic.map(|s| s.flatten::<1>(0, 2)));
    (tensors, channels)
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
        semantic: next(),
    }
}

/// An observation turned into the network's input.
struct Prepared {
    points: NetworkPoints,
    input: NetworkInput,
    crop_and_sampling_ms: f64,
    index_plan_ms: f64,
    /// The semantic trunk's time, part of the network's.
    semantic_ms: f64,
}

/// Drives an asynchronous prediction (or a run of them) to its end, as burn's own synchronous reads
/// do; on wasm only a backend whose reads are ready at once (the CPU) can.
pub fn read_sync<T>(
    prediction: impl Future<Output = Result<T, PolicyError>>,
) -> Result<T, PolicyError> {
    burn::tensor::try_read_sync(prediction).unwrap_or_else(|| {
        Err(PolicyError::Readback(
            "this backend cannot be read synchronously here; use the asynchronous call".into(),
        ))
    })
}

fn elapsed_ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

impl Policy {
    /// A policy with fresh (untrained) weights.
    pub fn new(config: PolicyConfig, device: &Device) -> Result<Self, ModelError> {
        config.validate()?;
        config.require_control(Control::Keyframe)?;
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
        config.require_control(Control::Keyframe)?;
        Ok(Self { model, config, load_report: None, device: device.clone() })
    }

    /// The device the network runs on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Predicts the next keyframe from `obs`, `step` keyframes into the episode (synchronous reads:
    /// the CPU backend, or native wgpu).
    pub fn predict(&self, obs: &Observation, step: usize) -> Result<Prediction, PolicyError> {
        read_sync(self.predict_async(obs, step))
    }

    /// [`Policy::predict`] with asynchronous reads, as WebGPU in the browser requires.
    pub async fn predict_async(
        &self,
        obs: &Observation,
        step: usize,
    ) -> Result<Prediction, PolicyError> {
        self.run(PointSource::Observation(obs), proprioception(obs, step)).await
    }

    /// Predicts from a world-frame point cloud (`source` names it in errors) with the proprioception
    /// `[gripper open, finger 1, finger 2, timestep]` (see [`proprioception`]); synchronous reads.
    pub fn predict_cloud(
        &self,
        cloud: &PointCloud,
        proprio: [f32; 4],
        source: &str,
    ) -> Result<Prediction, PolicyError> {
        read_sync(self.predict_cloud_async(cloud, proprio, source))
    }

    /// [`Policy::predict_cloud`] with asynchronous reads.
    pub async fn predict_cloud_async(
        &self,
        cloud: &PointCloud,
        proprio: [f32; 4],
        source: &str,
    ) -> Result<Prediction, PolicyError> {
        self.run(PointSource::Cloud { cloud, source }, proprio).await
    }

    /// The one prediction core.
    async fn run(
        &self,
        source: PointSource<'_>,
        proprio: [f32; 4],
    ) -> Result<Prediction, PolicyError> {
        let prepared = self.prepare(source, proprio)?;
        let t = Instant::now();
        let out = self.model.forward(&prepared.input);
        let (tensors, semantic_channels) = output_tensors(out);
        let mut values = Vec::with_capacity(tensors.len());
        for tensor in tensors {
            let data = tensor
                .into_data_async()
                .await
                .map_err(|e| PolicyError::Readback(format!("{e:?}")))?;
            values.push(
                data.try_into_vec_as::<f32>()
                    .map_err(|e| PolicyError::Readback(format!("{e:?}")))?,
            );
        }
        let network_ms = prepared.semantic_ms + elapsed_ms(t);
        Ok(self.decode(prepared, raw_from(values), semantic_channels, network_ms))
    }

    fn prepare(&self, source: PointSource<'_>, proprio: [f32; 4]) -> Result<Prepared, PolicyError> {
        let t = Instant::now();
        let points =
            preprocess(source, &self.config.bounds, &self.config.sampling, Perturb::default())?;
        let crop_and_sampling_ms = elapsed_ms(t);
        let t = Instant::now();
        let semantic = self.semantic_maps(source, &points)?;
        let semantic_ms = elapsed_ms(t);
        let t = Instant::now();
        let arrays = BatchArrays {
            semantic: semantic
                .as_ref()
                .map(|(maps, taps)| SemanticSource::Maps(maps.clone(), taps)),
            ..BatchArrays::cloud(&points.xyz, &points.rgb, Some(&points.normal), &proprio)
        };
        let input = NetworkInput::from_arrays(&self.config.network, &arrays, &self.device)?;
        let index_plan_ms = elapsed_ms(t);
        Ok(Prepared { points, input, crop_and_sampling_ms, index_plan_ms, semantic_ms })
    }

    /// The semantic trunk's maps of the observation's cameras and the taps of the sampled points'
    /// pixels, for a network with a semantic encoder. A bare point cloud has no images to run it on.
    fn semantic_maps(
        &self,
        source: PointSource<'_>,
        points: &NetworkPoints,
    ) -> Result<Option<(Tensor<4>, PixelTaps)>, PolicyError> {
        let Some(encoder) = self.config.network.semantic_encoder else {
            return Ok(None);
        };
        let observation = match source {
            PointSource::Observation(observation)
            | PointSource::Cameras { obs: observation, .. } => observation,
            PointSource::Cloud { source, .. } => {
                return Err(PolicyError::Model(ModelError::Config {
                    field: "semantic_encoder".into(),
                    value: encoder.name().into(),
                    reason: format!(
                        "{source}: a point cloud without camera images cannot feed this policy's \
                         semantic branch; use an observation (RGB-D cameras)"
                    ),
                }));
            }
        };
        let images = camera_images(observation, &all_cameras(observation), false, &self.device)?; // [cameras, 3, H, W]
        let [cameras, _, height, width] = images.dims();
        let maps = camera_maps(&self.model, images)?;
        let [_, _, h, w] = maps.dims();
        let taps = PixelTaps::new(&points.cloud.pixel, 1, cameras, [height, width], [h, w])?;
        Ok(Some((maps, taps)))
    }

    fn decode(
        &self,
        prepared: Prepared,
        raw: Raw,
        semantic_channels: usize,
        network_ms: f64,
    ) -> Prediction {
        let t = Instant::now();
        let bounds = &self.config.bounds;
        let bins = self.config.network.rotation_bins;
        let argmax = |v: &[f32]| {
            v.iter().enumerate().fold(0, |best, (i, &p)| if p > v[best] { i } else { best })
        };
        // A period of all the bins is the plain argmax.
        let yaw_period = self.config.network.yaw_period_bins().unwrap_or(bins);
        let rotation_bins = RotationBins(std::array::from_fn(|a| {
            let period = if a == 2 { yaw_period } else { bins };
            decode_bin(&raw.rotation_probs[a * bins..(a + 1) * bins], period) as u8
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
        let cloud = prepared.points.cloud;
        let semantic_colours = principal_colours(&raw.semantic, semantic_channels, cloud.xyz.len());
        Prediction {
            action,
            rotation_bins,
            gripper_open_probability: raw.gripper_probs.get(1).copied().unwrap_or(0.0),
            ignore_collisions_probability: raw.collision_probs.get(1).copied().unwrap_or(0.0),
            points: cloud.xyz,
            colors: cloud.rgb,
            point_targets,
            weights_translation: wt,
            weights_rotation: wr,
            weights_gripper: wg,
            weights_collision: wc,
            semantic_colours,
            timings: StageTimings {
                crop_and_sampling_ms: prepared.crop_and_sampling_ms,
                index_plan_ms: prepared.index_plan_ms,
                network_ms,
                decode_action_ms: elapsed_ms(t),
            },
        }
    }
}

//! The semantic slot that the keyframe and the dense network share: the frozen trunk and the
//! projection of its map (the authors' `semantic_model` and `downsample_layer_list.0`), the
//! per-point features the encoder fuses after stage 2 (the projected maps read at each point's
//! pixel, or given ready-made), and feature drop (the paper's dense-control augmentation: a
//! sample's semantic features zeroed, its colours kept).

use super::encoder::{SemanticEncoder, SemanticTrunk};
use crate::model::config::SgrV2Config;
use crate::model::error::ModelError;
use crate::model::input::{NetworkInput, SemanticInput};
use crate::model::trace::Trace;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;

/// The semantic projection: the frozen 2-D encoder's map, `Conv2d(2048 -> 4 x width, 1 x 1)` + ReLU
/// (the authors' `downsample_layer_list.0`).
#[derive(Module, Debug)]
pub struct SemanticProjection {
    /// The convolution (authors' `conv2d`).
    pub conv2d: Conv2d,
}

impl SemanticProjection {
    /// # Shapes
    /// `map: [B, 2048, H, W]` -> `[B, S, H, W]`.
    pub fn forward(&self, map: Tensor<4>) -> Tensor<4> {
        relu(self.conv2d.forward(map))
    }
}

/// The projection (none, or one) and the frozen trunk `config`'s semantic branch has, fresh.
pub fn semantic_modules(
    config: &SgrV2Config,
    device: &Device,
) -> (Vec<SemanticProjection>, Option<SemanticTrunk>) {
    let projections = config
        .semantic_channels
        .zip(config.semantic_projection)
        .map(|(s, input)| SemanticProjection {
            conv2d: Conv2dConfig::new([input, s], [1, 1]).init(device),
        })
        .into_iter()
        .collect();
    // NOTE: the trunk is frozen (the authors run it under `no_grad` in eval mode): it never reaches
    // the loss (see `SemanticNetwork::semantic_maps`), so it has no gradient and the optimizer
    // leaves it alone.
    let trunk = config.semantic_encoder.map(|e| e.trunk(device).no_grad());
    (projections, trunk)
}

/// A network with the semantic slot: the keyframe network or dense control's.
pub trait SemanticNetwork {
    /// The configuration's 2-D encoder, `None` without one.
    fn semantic_encoder(&self) -> Option<SemanticEncoder>;

    /// The frozen trunk, with a semantic encoder.
    fn semantic_trunk(&self) -> Option<&SemanticTrunk>;

    /// The frozen trunk's maps of the cameras' images, what the projection reads. Run it on a
    /// backend without autodiff (a training run computes them once per sample, with
    /// `model.valid()`): the trunk then stays in eval mode, as the authors run it.
    ///
    /// # Shapes
    /// `images: [B * cameras, 3, H, W]`, the encoder's own input (`policy::clip_input`,
    /// `policy::imagenet`) -> `[B * cameras, C, h, w]`.
    fn semantic_maps(&self, images: Tensor<4>) -> Result<Tensor<4>, ModelError> {
        match self.semantic_trunk() {
            Some(trunk) => trunk.feature_map(images),
            None => Err(ModelError::Config {
                field: "semantic_encoder".into(),
                value: "null".into(),
                reason: "this network has no semantic trunk to run".into(),
            }),
        }
    }
}

/// The per-point semantic features: given, or the maps projected by `projections` and read at each
/// point's pixel (the authors' projection, upsampling and gather); a sample that feature drop takes
/// (`input.semantic_keep`) has them all zero, as the authors' `embs *= feat_mask[b]`.
///
/// # Shapes
/// `-> [B, S, N]`.
pub fn point_semantics(
    projections: &[SemanticProjection],
    input: &NetworkInput,
    trace: &mut Trace,
) -> Option<Tensor<3>> {
    let points = match input.semantic.as_ref()? {
        SemanticInput::Features(features) => features.clone(),
        SemanticInput::Maps { maps, taps } => {
            let projected = projections.first()?.forward(maps.clone()); // [B * cameras, S, h, w]
            let [m, s, h, w] = projected.dims();
            trace.record("sem.proj".into(), &projected.clone().reshape([m, s, h * w]));
            let points = taps.read(projected); // [B, S, N]
            trace.record("semantic".into(), &points);
            points
        }
    };
    Some(match &input.semantic_keep {
        Some(keep) => points * keep.clone(), // [B, S, N] * [B, 1, 1]
        None => points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::BatchArrays;

    #[test]
    fn feature_drop_zeroes_the_dropped_samples_features_and_keeps_the_others() {
        let device = Device::flex();
        let mut config = SgrV2Config::tiny().with_semantic_features();
        config.num_points = 256;
        let (b, n, s) = (3, config.num_points, config.semantic_channels.unwrap());
        let xyz: Vec<f32> = (0..b * n * 3).map(|i| (i * 31 % 97) as f32 / 97.0 - 0.5).collect();
        let rgb = vec![0.3f32; b * n * 3];
        let features: Vec<f32> = (0..b * s * n).map(|i| 1.0 + (i % 7) as f32).collect();
        let arrays = BatchArrays {
            batch: b,
            xyz: &xyz,
            rgb: &rgb,
            normal: None,
            proprio: &[0.0; 12],
            semantic: Some(crate::model::SemanticSource::Features(&features)),
        };
        let mut input = NetworkInput::from_arrays(&config, &arrays, &device).unwrap();
        let all = point_semantics(&[], &input, &mut Trace::off()).unwrap();
        assert_eq!(all.to_data().try_to_vec::<f32>().unwrap(), features);
        let keep = TensorData::new(vec![1.0f32, 0.0, 1.0], [b, 1, 1]);
        input.semantic_keep = Some(Tensor::from_data(keep, &device));
        let kept = point_semantics(&[], &input, &mut Trace::off()).unwrap();
        let kept = kept.into_data().try_to_vec::<f32>().unwrap();
        for (i, (k, f)) in kept.iter().zip(&features).enumerate() {
            let expected = if i / (s * n) == 1 { 0.0 } else { *f };
            assert_eq!(*k, expected, "value {i}");
        }
    }
}

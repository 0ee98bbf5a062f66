//! SGRv2 for dense control (paper, section 3 and appendix A): the keyframe network's RGB embedding
//! and PointNeXt encoder-decoder with its segmentation head, on a cloud in the end-effector frame,
//! without proprioception (the paper: "in dense control, proprioceptive data is not utilized"), and
//! the dense heads ([`super::dense_heads`]).

use super::activation::Activation;
use super::config::SgrV2Config;
use super::decoder::Decoder;
use super::dense::DenseBlock;
use super::dense_heads::{DenseHeads, DenseOutput};
use super::encoder::Encoder;
use super::error::ModelError;
use super::input::NetworkInput;
use super::point_features::{NormalEncoding, normal_embedding, point_features, stem_channels};
use super::seg_head::SegHead;
use super::semantic::slot::{
    SemanticNetwork, SemanticProjection, point_semantics, semantic_modules,
};
use super::semantic::{SemanticEncoder, SemanticTrunk};
use super::sgrv2::{PointNextSeg, RGB_CHANNELS};
use super::trace::Trace;
use burn::prelude::*;

/// The dense-control network.
#[derive(Module, Debug)]
pub struct SgrV2Dense {
    /// `Linear(3 -> 64)` on RGB.
    pub rgb_preprocess: DenseBlock,
    /// `Linear(3 or 7 -> 32)` on the surface normals (end-effector frame), with `point_normals`.
    pub normal_preprocess: Option<DenseBlock>,
    /// Encoder, decoder and segmentation head.
    pub point_network: PointNextSeg,
    /// The dense heads.
    pub heads: DenseHeads,
    /// The semantic projection, with the semantic branch (the keyframe network's names).
    pub downsample_layer_list: Vec<SemanticProjection>,
    /// The frozen 2-D trunk, with a semantic encoder.
    pub semantic_model: Option<SemanticTrunk>,
    /// The configuration this network was built from.
    #[module(skip)]
    pub config: SgrV2Config,
}

impl SgrV2Config {
    /// Builds the dense-control network with fresh parameters on `device` (its frozen trunk too:
    /// load its pretrained weights before training).
    pub fn init_dense(&self, device: &Device) -> Result<SgrV2Dense, ModelError> {
        self.validate()?;
        let (downsample_layer_list, semantic_model) = semantic_modules(self, device);
        let backbone = &self.backbone;
        let channels = backbone.stage_channels();
        let no_decoder = self.ablation.no_decoder;
        let head_input = if no_decoder { channels[channels.len() - 1] } else { channels[0] };
        Ok(SgrV2Dense {
            rgb_preprocess: DenseBlock::new(3, RGB_CHANNELS, Activation::Identity, device),
            normal_preprocess: normal_embedding(self.point_normals, device),
            point_network: PointNextSeg {
                encoder: Encoder::new(
                    backbone,
                    stem_channels(0, self.point_normals),
                    self.semantic_channels,
                    device,
                ),
                decoder: (!no_decoder).then(|| Decoder::new(backbone, device)),
                head: SegHead::new(head_input, self.head_channels, device),
            },
            // NOTE: as in keyframe control, the one prediction of the no-decoder ablation has no
            // point to be relative to, so its target is absolute.
            heads: DenseHeads::new(
                self.head_channels,
                self.ablation.absolute_position || no_decoder,
                self.ablation.uniform_weights,
                self.point_yaw_frame_degrees.is_some() && !no_decoder,
                device,
            ),
            downsample_layer_list,
            semantic_model,
            config: self.clone(),
        })
    }
}

impl SgrV2Dense {
    /// The normals' encoding and embedding, with `point_normals`.
    fn normals(&self) -> Option<(NormalEncoding, &DenseBlock)> {
        self.config.point_normals.zip(self.normal_preprocess.as_ref())
    }

    /// The forward pass (`input.proprio` is not read).
    ///
    /// # Shapes
    /// `input.xyz: [B, N, 3]` (end-effector frame, normalized), `input.rgb: [B, N, 3]`,
    /// `input.normal: [B, N, 3]` (with `point_normals`; each point's turn in its yaw frame with
    /// `point_yaw_frame_degrees`; its offset frame with `point_offset_frame`), `input.semantic`
    /// (the front and wrist cameras' maps `[B * 2, C, h, w]`, with the semantic branch) ->
    /// [`DenseOutput`] with `N` points (1 with no decoder).
    pub fn forward(&self, input: &NetworkInput) -> DenseOutput {
        let mut trace = Trace::off();
        let rgb = self.rgb_preprocess.forward(input.rgb.clone()); // [B, N, 64]
        let features = point_features(vec![rgb], self.normals(), input, &mut trace); // [B, 64 (+ 32), N]
        let semantic = point_semantics(&self.downsample_layer_list, input, &mut trace); // [B, S, N]
        let (head, xyz) = self.point_network.forward(features, semantic, input, &mut trace);
        // With no decoder the one prediction has no point, so no frame of its own.
        let decoder = self.point_network.decoder.as_ref();
        let frame_yaws = decoder.and(input.frame_yaws.clone());
        let offset_frames = decoder.and(input.offset_frames.clone());
        self.heads.forward(head.swap_dims(1, 2), xyz, frame_yaws, offset_frames)
    }

    /// Trainable parameters (BatchNorm's running statistics not counted), the frozen semantic
    /// trunk left out.
    pub fn trainable_params(&self) -> usize {
        let frozen = self.semantic_model.as_ref().map_or(0, super::params::trainable_params);
        super::params::trainable_params(self) - frozen
    }
}

impl SemanticNetwork for SgrV2Dense {
    fn semantic_encoder(&self) -> Option<SemanticEncoder> {
        self.config.semantic_encoder
    }

    fn semantic_trunk(&self) -> Option<&SemanticTrunk> {
        self.semantic_model.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::BatchArrays;
    use rand::{Rng, SeedableRng};

    fn values(t: Tensor<3>) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().unwrap()
    }

    /// The flex device seeded with `seed`, and `tiny` on 256 points.
    fn small(seed: u64) -> (Device, SgrV2Config) {
        let device = Device::flex();
        device.seed(seed);
        let mut config = SgrV2Config::tiny();
        config.num_points = 256;
        (device, config)
    }

    #[test]
    fn a_shifted_cloud_shifts_every_target_and_turns_the_direction_towards_it() {
        let (device, config) = small(5);
        let network = config.init_dense(&device).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let n = config.num_points;
        let xyz: Vec<f32> = (0..3 * n).map(|_| rng.random_range(-0.6..0.6)).collect();
        let rgb: Vec<f32> = (0..3 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let run = |xyz: &[f32]| {
            let input = NetworkInput::from_arrays(
                &config,
                &BatchArrays::cloud(xyz, &rgb, None, &[0.0; 4]),
                &device,
            )
            .unwrap();
            network.forward(&input)
        };
        let shift = [0.1f32, -0.05, 0.2];
        let moved: Vec<f32> = xyz.iter().enumerate().map(|(i, c)| c + shift[i % 3]).collect();
        let (a, b) = (run(&xyz), run(&moved));
        let (wa, wb) = (
            values(a.weights_direction.clone().unsqueeze()),
            values(b.weights_direction.unsqueeze()),
        );
        assert!(wa.iter().zip(&wb).all(|(x, y)| (x - y).abs() < 1e-5), "the weights moved");
        let (ta, tb) = (values(a.point_targets), values(b.point_targets));
        for (i, (x, y)) in ta.iter().zip(&tb).enumerate() {
            assert!((y - x - shift[i % 3]).abs() < 1e-4, "target {i}: {x} -> {y}");
        }
        // The aggregated direction is the weighted mean of the shifted targets' directions.
        let mut expected = [0.0f32; 3];
        for (p, w) in ta.chunks(3).zip(&wa) {
            let t: Vec<f32> = p.iter().zip(shift).map(|(c, s)| c + s).collect();
            let length = t.iter().map(|c| c * c).sum::<f32>().sqrt();
            for k in 0..3 {
                expected[k] += w * t[k] / length;
            }
        }
        let (da, db) = (values(a.direction.unsqueeze()), values(b.direction.unsqueeze()));
        assert!((0..3).all(|k| (db[k] - expected[k]).abs() < 1e-4), "{db:?} vs {expected:?}");
        assert!((0..3).any(|k| (db[k] - da[k]).abs() > 1e-3), "the direction did not turn");
    }

    #[test]
    fn a_turn_frame_moves_the_turn_about_the_axis_at_the_points_with_a_frame_alone() {
        use crate::model::point_features::NormalEncoding;
        let (device, mut config) = small(6);
        config.point_normals = Some(NormalEncoding::Harmonics);
        config.point_yaw_frame_degrees = Some(90.0);
        let network = config.init_dense(&device).unwrap();
        let n = config.num_points;
        let xyz: Vec<f32> = (0..3 * n).map(|i| (i * 37 % 101) as f32 / 101.0 - 0.5).collect();
        let rgb = vec![0.1f32; 3 * n];
        // Every third point on a vertical face looking along (i degrees), the rest level.
        let normal: Vec<f32> = (0..n)
            .flat_map(|i| {
                let (s, c) = (i as f32 + 1.0).to_radians().sin_cos();
                if i % 3 == 0 { [c, s, 0.0] } else { [0.0, 0.0, 1.0] }
            })
            .collect();
        let arrays = BatchArrays::cloud(&xyz, &rgb, Some(&normal), &[0.0; 4]);
        let mut input = NetworkInput::from_arrays(&config, &arrays, &device).unwrap();
        let framed = values(network.forward(&input).point_rotations);
        input.frame_yaws = Some(Tensor::zeros([1, n, 1], &device));
        let unframed = values(network.forward(&input).point_rotations);
        for (i, (f, u)) in framed.chunks(3).zip(unframed.chunks(3)).enumerate() {
            assert!((f[0] - u[0]).abs() < 1e-6 && (f[1] - u[1]).abs() < 1e-6, "point {i}");
            let moved = (f[2] - u[2]).abs() > 1e-6;
            assert_eq!(moved, i % 3 == 0, "point {i}: {} vs {}", f[2], u[2]);
        }
        // The no-decoder ablation's one prediction has no point and no frame.
        config.ablation.no_decoder = true;
        let global = config.init_dense(&device).unwrap();
        let input = NetworkInput::from_arrays(&config, &arrays, &device).unwrap();
        assert_eq!(global.forward(&input).point_rotations.dims(), [1, 1, 3]);
    }

    #[test]
    fn an_offset_frame_turns_the_horizontal_offset_of_the_points_with_a_frame_alone() {
        use crate::model::point_features::NormalEncoding;
        let (device, mut config) = small(7);
        config.point_normals = Some(NormalEncoding::Harmonics);
        config.point_offset_frame = Some(true);
        let network = config.init_dense(&device).unwrap();
        let n = config.num_points;
        let xyz: Vec<f32> = (0..3 * n).map(|i| (i * 53 % 97) as f32 / 97.0 - 0.5).collect();
        let rgb = vec![0.2f32; 3 * n];
        // Every fourth point on a vertical face looking along (2 i degrees), the rest level.
        let azimuth = |i: usize| (2.0 * i as f32).to_radians();
        let normal: Vec<f32> = (0..n)
            .flat_map(|i| {
                let (s, c) = azimuth(i).sin_cos();
                if i % 4 == 0 { [c, s, 0.0] } else { [0.0, 0.0, 1.0] }
            })
            .collect();
        let arrays = BatchArrays::cloud(&xyz, &rgb, Some(&normal), &[0.0; 4]);
        let mut input = NetworkInput::from_arrays(&config, &arrays, &device).unwrap();
        let framed = values(network.forward(&input).point_targets);
        let no_turn: Vec<f32> = (0..n).flat_map(|_| [1.0f32, 0.0]).collect();
        input.offset_frames = Some(Tensor::from_data(TensorData::new(no_turn, [1, n, 2]), &device));
        let unframed = values(network.forward(&input).point_targets);
        let mut turned = 0;
        for i in 0..n {
            let at = |t: &[f32], k: usize| t[3 * i + k] - xyz[3 * i + k];
            let (u, f) = ([at(&unframed, 0), at(&unframed, 1)], [at(&framed, 0), at(&framed, 1)]);
            let (s, c) = if i % 4 == 0 { azimuth(i).sin_cos() } else { (0.0, 1.0) };
            let expected = [c * u[0] - s * u[1], s * u[0] + c * u[1]];
            assert!((0..2).all(|k| (f[k] - expected[k]).abs() < 1e-5), "point {i}: {f:?}");
            assert!((at(&framed, 2) - at(&unframed, 2)).abs() < 1e-6, "point {i}'s height moved");
            turned += usize::from((0..2).any(|k| (f[k] - u[k]).abs() > 1e-4));
        }
        assert!(turned > n / 8, "only {turned} offsets turned");
    }
}

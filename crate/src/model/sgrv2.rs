//! The SGRv2 network (the authors' `SGRNetwork` with `PointNextLangHierachicalEncoder`,
//! `PointNextDecoder` and `SegHeadWithNormAct`): RGB and proprioception embeddings, the semantic
//! branch (the frozen 2-D trunk, the projection of its map, read at each point's pixel), the
//! PointNeXt encoder-decoder with the semantic slot after stage 2, the segmentation head, and the
//! per-point action heads with their aggregation.

use super::activation::Activation;
use super::config::SgrV2Config;
use super::decoder::Decoder;
use super::dense::DenseBlock;
use super::encoder::Encoder;
use super::heads::{PointHeads, PointHeadsConfig, SgrV2Output};
use super::input::NetworkInput;
use super::point_features::{NormalEncoding, normal_embedding, point_features, stem_channels};
use super::seg_head::SegHead;
use super::semantic::slot::{
    SemanticNetwork, SemanticProjection, point_semantics, semantic_modules,
};
use super::semantic::{SemanticEncoder, SemanticTrunk};
use super::trace::Trace;
use super::yaw_frames::PointFrames;
use burn::prelude::*;

/// RGB embedding width.
pub const RGB_CHANNELS: usize = 64;
/// Proprioception embedding width.
pub const PROPRIO_CHANNELS: usize = 32;
/// Proprioception values: `[gripper_open, finger_left, finger_right, time]`.
pub const PROPRIO_VALUES: usize = 4;
/// The PointNeXt segmentation network (the authors' `point_network`).
#[derive(Module, Debug)]
pub struct PointNextSeg {
    /// The encoder.
    pub encoder: Encoder,
    /// The decoder (absent in the no-decoder ablation).
    pub decoder: Option<Decoder>,
    /// The segmentation head.
    pub head: SegHead,
}

impl PointNextSeg {
    /// Encoder, decoder and segmentation head on the embedded point features, with the positions
    /// the heads' per-point targets are relative to (the one global feature's zero with no
    /// decoder).
    ///
    /// # Shapes
    /// `features: [B, C_in, N]`, `semantic: [B, S, N]`, `input.xyz: [B, N, 3]` ->
    /// (`[B, head, N]`, `[B, N, 3]`), or `N = 1` with no decoder.
    pub fn forward(
        &self,
        features: Tensor<3>,
        semantic: Option<Tensor<3>>,
        input: &NetworkInput,
        trace: &mut Trace,
    ) -> (Tensor<3>, Tensor<3>) {
        let stages = self.encoder.forward(features, semantic, &input.plan, trace);
        let (decoded, xyz) = match &self.decoder {
            Some(decoder) => {
                let decoded = decoder.forward(&stages, &input.plan, trace); // [B, C_0, N]
                trace.record("decoder_out".into(), &decoded);
                (decoded, input.xyz.clone())
            }
            None => {
                let last = stages[stages.len() - 1].clone(); // [B, C_last, N_last]
                let global = last.max_dim(2); // [B, C_last, 1]
                let b = global.dims()[0];
                (global, Tensor::zeros([b, 1, 3], &input.xyz.device()))
            }
        };
        let head = self.head.forward(decoded); // [B, 256, N]
        trace.record("head_out".into(), &head);
        (head, xyz)
    }
}

/// The network.
#[derive(Module, Debug)]
pub struct SgrV2 {
    /// `Linear(3 -> 64)` on RGB.
    pub rgb_preprocess: DenseBlock,
    /// `Linear(4 -> 32)` on the proprioception.
    pub proprio_preprocess: DenseBlock,
    /// `Linear(3 or 7 -> 32)` on the surface normals, with `point_normals`.
    pub normal_preprocess: Option<DenseBlock>,
    /// Encoder, decoder and segmentation head.
    pub point_network: PointNextSeg,
    /// The per-point action heads.
    pub heads: PointHeads,
    /// The semantic projection, with the semantic branch.
    pub downsample_layer_list: Vec<SemanticProjection>,
    /// The frozen 2-D trunk, with a semantic encoder (the authors' `semantic_model`).
    pub semantic_model: Option<SemanticTrunk>,
    /// The configuration this network was built from.
    #[module(skip)]
    pub config: SgrV2Config,
}

impl SgrV2Config {
    /// Builds the network with fresh parameters (PyTorch's default initialisation) on `device`.
    pub fn init(&self, device: &Device) -> SgrV2 {
        let backbone = &self.backbone;
        let channels = backbone.stage_channels();
        let no_decoder = self.ablation.no_decoder;
        let head_input = if no_decoder { channels[channels.len() - 1] } else { channels[0] };
        let (downsample_layer_list, semantic_model) = semantic_modules(self, device);
        SgrV2 {
            rgb_preprocess: DenseBlock::new(3, RGB_CHANNELS, Activation::Identity, device),
            proprio_preprocess: DenseBlock::new(
                PROPRIO_VALUES,
                PROPRIO_CHANNELS,
                Activation::Identity,
                device,
            ),
            normal_preprocess: normal_embedding(self.point_normals, device),
            point_network: PointNextSeg {
                encoder: Encoder::new(
                    backbone,
                    stem_channels(PROPRIO_CHANNELS, self.point_normals),
                    self.semantic_channels,
                    device,
                ),
                decoder: (!no_decoder).then(|| Decoder::new(backbone, device)),
                head: SegHead::new(head_input, self.head_channels, device),
            },
            // NOTE: with no decoder there is one prediction, from the global feature, which has no
            // point of its own to be relative to, so its target is absolute.
            heads: PointHeadsConfig {
                channels: self.head_channels,
                rotation_bins: self.rotation_bins,
                absolute_position: self.ablation.absolute_position || no_decoder,
                uniform_weights: self.ablation.uniform_weights,
            }
            .init(device),
            downsample_layer_list,
            semantic_model,
            config: self.clone(),
        }
    }
}

impl SgrV2 {
    /// The forward pass.
    ///
    /// # Shapes
    /// As [`SgrV2::forward_traced`].
    pub fn forward(&self, input: &NetworkInput) -> SgrV2Output {
        self.forward_traced(input, &mut Trace::off())
    }

    /// The forward pass, recording intermediates into `trace`.
    ///
    /// # Shapes
    /// `input.xyz: [B, N, 3]`, `input.rgb: [B, N, 3]`, `input.normal: [B, N, 3]` (with
    /// `point_normals`), `input.proprio: [B, 4]`, `input.semantic`
    /// (per-point `[B, S, N]`, or maps `[B * cameras, C, h, w]`) -> [`SgrV2Output`] with `N`
    /// points (1 with no decoder).
    pub fn forward_traced(&self, input: &NetworkInput, trace: &mut Trace) -> SgrV2Output {
        let [b, n, _] = input.xyz.dims();
        let rgb = self.rgb_preprocess.forward(input.rgb.clone()); // [B, N, 64]
        trace.record("rgb_emb".into(), &rgb);
        let proprio = self.proprio_preprocess.forward(input.proprio.clone().reshape([b, 1, 4]));
        trace.record("proprio_emb".into(), &proprio); // [B, 1, 32]
        let proprio = proprio.expand([b, n, PROPRIO_CHANNELS]); // [B, N, 32]
        let features = point_features(vec![rgb, proprio], self.normals(), input, trace); // [B, 96 (+ 32), N]

        let semantic = point_semantics(&self.downsample_layer_list, input, trace);
        let (head, xyz) = self.point_network.forward(features, semantic.clone(), input, trace);
        // With no decoder the one prediction has no point, so no frame of its own.
        let frames = match self.point_network.decoder {
            Some(_) => {
                PointFrames { yaw: input.yaw_frames.as_ref(), offset: input.offset_frames.as_ref() }
            }
            None => PointFrames::default(),
        };
        SgrV2Output { semantic, ..self.heads.forward(head.swap_dims(1, 2), xyz, frames, trace) }
    }

    /// The normals' encoding and embedding, with `point_normals`.
    fn normals(&self) -> Option<(NormalEncoding, &DenseBlock)> {
        self.config.point_normals.zip(self.normal_preprocess.as_ref())
    }

    /// Trainable parameters (BatchNorm's running statistics are not counted, as in PyTorch), the
    /// frozen semantic trunk left out ([`Self::frozen_params`]).
    pub fn trainable_params(&self) -> usize {
        super::params::trainable_params(&self.without_trunk().0)
    }

    /// The frozen semantic trunk's parameters (0 without one).
    pub fn frozen_params(&self) -> usize {
        self.semantic_model.as_ref().map_or(0, super::params::trainable_params)
    }

    /// Every tensor as `(state-dict name, shape)`: the authors' names, the trunk's under
    /// `semantic_model.` with its own (the authors' for CLIP, torchvision's for MobileNetV2).
    pub fn state_dict_shapes(&self) -> Vec<(String, Vec<usize>)> {
        let (network, trunk) = self.without_trunk();
        let mut shapes = super::params::state_dict_shapes(&network);
        if let Some(trunk) = trunk {
            shapes.extend(super::params::shapes_named(&trunk, |p| trunk.file_name(p)));
        }
        shapes
    }

    /// The network without its semantic trunk, and the trunk (tensors are shared, not copied).
    pub fn without_trunk(&self) -> (Self, Option<SemanticTrunk>) {
        let mut network = self.clone();
        let trunk = network.semantic_model.take();
        (network, trunk)
    }
}

impl SemanticNetwork for SgrV2 {
    fn semantic_encoder(&self) -> Option<SemanticEncoder> {
        self.config.semantic_encoder
    }

    fn semantic_trunk(&self) -> Option<&SemanticTrunk> {
        self.semantic_model.as_ref()
    }
}

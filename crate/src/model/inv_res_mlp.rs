//! PointNeXt's inverted residual MLP block (openpoints `InvResMLP`): local aggregation, then
//! `Conv1d(C -> 4C)` + BN + ReLU, `Conv1d(4C -> C)` + BN, plus the block input, then ReLU.

use super::activation::Activation;
use super::conv_bn::ConvBn1d;
use super::local_aggregation::LocalAggregation;
use burn::prelude::*;
use burn::tensor::activation::relu;

/// An InvResMLP block `C -> C`.
#[derive(Module, Debug)]
pub struct InvResMlp {
    /// The local aggregation (authors' `convs`).
    pub convs: LocalAggregation,
    /// The point-wise expansion and projection (authors' `pwconv`).
    pub pwconv: Vec<ConvBn1d>,
}

impl InvResMlp {
    /// A block over `channels`, expanding to `expansion x channels`.
    pub fn new(channels: usize, expansion: usize, device: &Device) -> Self {
        let mid = channels * expansion;
        Self {
            convs: LocalAggregation::new(channels, device),
            pwconv: vec![
                ConvBn1d::new(channels, mid, Activation::Relu, device),
                ConvBn1d::new(mid, channels, Activation::Identity, device),
            ],
        }
    }

    /// # Shapes
    /// `features: [B, C, M]`, `neighbours: [B * M * K]`, `offsets: [B, 3, M, K]` -> `[B, C, M]`.
    pub fn forward(
        &self,
        features: Tensor<3>,
        neighbours: Tensor<1, Int>,
        offsets: Tensor<4>,
    ) -> Tensor<3> {
        let identity = features.clone();
        let mut x = self.convs.forward(features, neighbours, offsets); // [B, C, M]
        for conv in &self.pwconv {
            x = conv.forward(x); // [B, 4C or C, M]
        }
        relu(x + identity)
    }
}

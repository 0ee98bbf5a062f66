//! PointNeXt's local aggregation (openpoints `LocalAggregation`): a ball query over the stage's own
//! points, `[(p_j - c) / r, f_j]` per neighbour, `Conv2d(C + 3 -> C)` + BN + ReLU, max over neighbours.

use super::activation::Activation;
use super::conv_bn::{ConvBn2d, grouped_convs};
use burn::prelude::*;

/// Local aggregation `C -> C` over the stage's own points.
#[derive(Module, Debug)]
pub struct LocalAggregation {
    /// The convolution block over `[dp, f_j]` (authors' `convs`).
    pub convs: Vec<ConvBn2d>,
}

impl LocalAggregation {
    /// Aggregation of `channels`-wide features.
    pub fn new(channels: usize, device: &Device) -> Self {
        Self { convs: vec![ConvBn2d::new(channels + 3, channels, Activation::Relu, device)] }
    }

    /// # Shapes
    /// `features: [B, C, M]`, `neighbours: [B * M * K]`, `offsets: [B, 3, M, K]` -> `[B, C, M]`.
    pub fn forward(
        &self,
        features: Tensor<3>,
        neighbours: Tensor<1, Int>,
        offsets: Tensor<4>,
    ) -> Tensor<3> {
        let [b, _, m, _] = offsets.dims();
        let x = grouped_convs(&self.convs, features, neighbours, offsets); // [B, C, M, K]
        let c_out = x.dims()[1];
        x.max_dim(3).reshape([b, c_out, m]) // [B, C, M]
    }
}

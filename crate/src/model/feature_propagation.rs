//! PointNeXt's feature propagation (openpoints `FeaturePropagation`): the coarser stage's features are
//! interpolated onto the finer stage's points by their 3 nearest neighbours (inverse-distance
//! weights), concatenated after the finer stage's skip features, and passed through two
//! `Conv1d` + BN + ReLU layers.

use super::activation::Activation;
use super::conv_bn::ConvBn1d;
use super::plan::gather_points;
use burn::prelude::*;

/// One decoder stage `C_skip + C_coarse -> C_out`.
#[derive(Module, Debug)]
pub struct FeaturePropagation {
    /// The two point-wise layers (authors' `convs`).
    pub convs: Vec<ConvBn1d>,
}

impl FeaturePropagation {
    /// A stage reading `skip + coarse` channels and writing `output`.
    pub fn new(skip: usize, coarse: usize, output: usize, device: &Device) -> Self {
        Self {
            convs: vec![
                ConvBn1d::new(skip + coarse, output, Activation::Relu, device),
                ConvBn1d::new(output, output, Activation::Relu, device),
            ],
        }
    }

    /// # Shapes
    /// `skip: [B, C_skip, N]`, `coarse: [B, C_coarse, M]`, `indices: [B * N * 3]` (into `[B * M]`),
    /// `weights: [B, 1, N, 3]` -> `[B, C_out, N]`.
    pub fn forward(
        &self,
        skip: Tensor<3>,
        coarse: Tensor<3>,
        indices: Tensor<1, Int>,
        weights: Tensor<4>,
    ) -> Tensor<3> {
        let [b, _, n, _] = weights.dims();
        let c = coarse.dims()[1];
        let neighbours = gather_points(coarse, indices).reshape([b, c, n, 3]); // [B, C, N, 3]
        let interpolated = (neighbours * weights).sum_dim(3).reshape([b, c, n]); // [B, C, N]
        let mut x = Tensor::cat(vec![skip, interpolated], 1); // [B, C_skip + C, N]
        for conv in &self.convs {
            x = conv.forward(x); // [B, C_out, N]
        }
        x
    }
}

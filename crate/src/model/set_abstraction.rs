//! PointNeXt's set abstraction (openpoints `SetAbstraction`, stride > 1): FPS picks the new centres,
//! a ball query groups the previous stage's points around each, every neighbour contributes
//! `[(p_j - c) / r, f_j]`, convolutions + BN (+ ReLU) run per neighbour, and a max over the neighbours
//! gives the centre's feature. With `sa_use_res` (PointNeXt-S), a `Conv1d` of the centre's own feature
//! is added before a final ReLU, and the last convolution has no ReLU of its own.

use super::activation::Activation;
use super::conv_bn::{Conv1dBias, ConvBn2d, grouped_convs};
use super::plan::gather_points;
use burn::prelude::*;
use burn::tensor::activation::relu;

/// A strided set abstraction `C_in -> C_out`.
#[derive(Module, Debug)]
pub struct SetAbstraction {
    /// `sa_layers` convolution blocks over `[dp, f_j]` (authors' `convs`).
    pub convs: Vec<ConvBn2d>,
    /// The residual branch on the centres' features (authors' `skipconv`), with `sa_use_res`.
    pub skipconv: Option<Conv1dBias>,
}

/// How a set abstraction is built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SetAbstractionConfig {
    /// Channels of the previous stage.
    pub input: usize,
    /// Channels of this stage.
    pub output: usize,
    /// Convolution layers over the grouped neighbours (`sa_layers`); the intermediate width is
    /// `output / 2` for two or more, as openpoints builds it.
    pub layers: usize,
    /// With the residual branch on the centres' features (`sa_use_res`).
    pub residual: bool,
}

impl SetAbstractionConfig {
    /// The block on `device`.
    pub fn init(self, device: &Device) -> SetAbstraction {
        let Self { input, output, layers, residual } = self;
        let mid = if layers > 1 { output / 2 } else { output };
        let mut channels = vec![input + 3];
        channels.extend(std::iter::repeat_n(mid, layers.saturating_sub(1)));
        channels.push(output);
        let convs = (0..layers)
            .map(|i| {
                let last = i + 1 == layers;
                let activation =
                    if last && residual { Activation::Identity } else { Activation::Relu };
                ConvBn2d::new(channels[i], channels[i + 1], activation, device)
            })
            .collect();
        let skipconv = residual.then(|| Conv1dBias::new(input, output, device));
        SetAbstraction { convs, skipconv }
    }
}

impl SetAbstraction {
    /// # Shapes
    /// `features: [B, C_in, N]`, `fps: [B * M]`, `neighbours: [B * M * K]`, `offsets: [B, 3, M, K]`
    /// -> `[B, C_out, M]`.
    pub fn forward(
        &self,
        features: Tensor<3>,
        fps: Tensor<1, Int>,
        neighbours: Tensor<1, Int>,
        offsets: Tensor<4>,
    ) -> Tensor<3> {
        let [b, _, m, _] = offsets.dims();
        let identity = self.skipconv.as_ref().map(|skip| {
            skip.forward(gather_points(features.clone(), fps)) // [B, C_out, M]
        });
        let x = grouped_convs(&self.convs, features, neighbours, offsets); // [B, C, M, K]
        let c_out = x.dims()[1];
        let pooled = x.max_dim(3).reshape([b, c_out, m]); // [B, C_out, M]
        match identity {
            Some(identity) => relu(pooled + identity),
            None => pooled,
        }
    }
}

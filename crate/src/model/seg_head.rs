//! The segmentation head SGRv2 puts on the decoder (openpoints `SegHeadWithNormAct`, `mlps [256]`):
//! two `Conv1d` + BN + ReLU layers giving every point a 256-channel feature for the action heads.

use super::activation::Activation;
use super::conv_bn::ConvBn1d;
use burn::prelude::*;

/// `C -> 256 -> 256`, BN + ReLU after both.
#[derive(Module, Debug)]
pub struct SegHead {
    /// The two layers (authors' `head.{0,1}`).
    pub head: Vec<ConvBn1d>,
}

impl SegHead {
    /// A head reading `input` channels and writing `output`.
    pub fn new(input: usize, output: usize, device: &Device) -> Self {
        Self {
            head: vec![
                ConvBn1d::new(input, output, Activation::Relu, device),
                ConvBn1d::new(output, output, Activation::Relu, device),
            ],
        }
    }

    /// # Shapes
    /// `x: [B, C, N]` -> `[B, 256, N]`.
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        self.head.iter().fold(x, |x, layer| layer.forward(x))
    }
}

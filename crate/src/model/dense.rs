//! The authors' `DenseBlock`: a per-point linear layer, optionally followed by ReLU.

use super::activation::Activation;
use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;

/// `Linear(in -> out)` (+ ReLU), applied to every point.
#[derive(Module, Debug)]
pub struct DenseBlock {
    /// The layer (authors' `.linear`).
    pub linear: Linear,
    /// What follows the layer.
    #[module(skip)]
    pub activation: Activation,
}

impl DenseBlock {
    /// A layer `in -> out` followed by `activation`.
    pub fn new(input: usize, output: usize, activation: Activation, device: &Device) -> Self {
        Self { linear: LinearConfig::new(input, output).init(device), activation }
    }

    /// # Shapes
    /// `x: [B, N, in]` -> `[B, N, out]`.
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        self.activation.apply(self.linear.forward(x))
    }
}

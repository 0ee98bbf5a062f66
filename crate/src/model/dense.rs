//! The authors' `DenseBlock`: a per-point linear layer, optionally followed by ReLU.

use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;

/// `Linear(in -> out)` (+ ReLU), applied to every point.
#[derive(Module, Debug)]
pub struct DenseBlock {
    /// The layer (authors' `.linear`).
    pub linear: Linear,
    /// Whether ReLU follows.
    pub relu: bool,
}

impl DenseBlock {
    /// A layer `in -> out`, with or without the ReLU.
    pub fn new(input: usize, output: usize, relu: bool, device: &Device) -> Self {
        Self { linear: LinearConfig::new(input, output).init(device), relu }
    }

    /// # Shapes
    /// `x: [B, N, in]` -> `[B, N, out]`.
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let y = self.linear.forward(x);
        if self.relu { relu(y) } else { y }
    }
}

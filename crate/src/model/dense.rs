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

    /// The outputs `start .. start + len` alone, from the matching columns of the weights: the same
    /// numbers as narrowing [`Self::forward`]'s output, without the full-width tensor whose slices'
    /// backward would each allocate it again.
    ///
    /// # Shapes
    /// `x: [B, N, in]` -> `[B, N, len]`.
    pub fn forward_outputs(&self, x: Tensor<3>, start: usize, len: usize) -> Tensor<3> {
        let weight = self.linear.weight.val().narrow(1, start, len); // [in, len]
        let bias = self.linear.bias.as_ref().map(|b| b.val().narrow(0, start, len)); // [len]
        self.activation.apply(burn::tensor::module::linear(x, weight, bias))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn some_outputs_equal_the_slice_of_all_outputs() {
        let device = Device::flex();
        device.seed(3);
        let block = DenseBlock::new(16, 220, Activation::Identity, &device);
        let x = Tensor::<3>::random([8, 1024, 16], burn::tensor::Distribution::Default, &device);
        for (start, len) in [(0, 72), (72, 72), (144, 72), (216, 2), (218, 2)] {
            let all = block.forward(x.clone()).narrow(2, start, len);
            let some = block.forward_outputs(x.clone(), start, len);
            let diff: f32 = (all - some).abs().max().into_scalar();
            assert!(diff < 1e-5, "outputs {start}..{}: differ by {diff}", start + len);
        }
    }
}

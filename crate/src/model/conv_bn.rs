//! The convolution blocks of openpoints (`create_convblock1d` / `create_convblock2d`): a 1 x 1
//! convolution, then BatchNorm, then optionally ReLU — and the bare convolution with a bias that the
//! stride-1 head and the residual branches use. Field names follow the authors' `nn.Sequential`
//! indices through the key table in `weights.rs` (`.0` = `conv`, `.1` = `bn`).

use burn::nn::conv::{Conv1d, Conv1dConfig, Conv2d, Conv2dConfig};
use burn::nn::{BatchNorm, BatchNormConfig};
use burn::prelude::*;

use super::activation::Activation;
use super::batch_norm::batch_norm;
use super::plan::gather_points;

/// A 1 x 1 convolution's weight `[out, in, 1(, 1)]` applied as a matrix product.
///
/// # Shapes
/// `weight: [out, in, ..1]`, `x: [B, in, L]` -> `[B, out, L]`.
fn pointwise<const W: usize>(weight: Tensor<W>, x: Tensor<3>) -> Tensor<3> {
    let [out, input] = [weight.dims()[0], weight.dims()[1]];
    let w = weight.reshape([1, out, input]); // [1, out, in]
    w.matmul(x) // [B, out, L]
}

/// `Conv1d(in -> out, 1)` (no bias) + BatchNorm (+ ReLU): a point-wise MLP layer.
#[derive(Module, Debug)]
pub struct ConvBn1d {
    /// The convolution (authors' `.0`).
    pub conv: Conv1d,
    /// The norm (authors' `.1`).
    pub bn: BatchNorm,
    /// What follows the norm.
    #[module(skip)]
    pub activation: Activation,
}

impl ConvBn1d {
    /// A block `in -> out`, followed by `activation`.
    pub fn new(input: usize, output: usize, activation: Activation, device: &Device) -> Self {
        Self {
            conv: Conv1dConfig::new(input, output, 1).with_bias(false).init(device),
            bn: BatchNormConfig::new(output).init(device),
            activation,
        }
    }

    /// # Shapes
    /// `x: [B, in, N]` -> `[B, out, N]`.
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let y = batch_norm(&self.bn, pointwise(self.conv.weight.val(), x)); // [B, out, N]
        self.activation.apply(y)
    }
}

/// `Conv2d(in -> out, 1 x 1)` (no bias) + BatchNorm (+ ReLU), over grouped neighbours.
#[derive(Module, Debug)]
pub struct ConvBn2d {
    /// The convolution (authors' `.0`).
    pub conv: Conv2d,
    /// The norm (authors' `.1`).
    pub bn: BatchNorm,
    /// What follows the norm.
    #[module(skip)]
    pub activation: Activation,
}

impl ConvBn2d {
    /// A block `in -> out`, followed by `activation`.
    pub fn new(input: usize, output: usize, activation: Activation, device: &Device) -> Self {
        Self {
            conv: Conv2dConfig::new([input, output], [1, 1]).with_bias(false).init(device),
            bn: BatchNormConfig::new(output).init(device),
            activation,
        }
    }

    /// # Shapes
    /// `x: [B, in, M, K]` -> `[B, out, M, K]`.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let [b, c, m, k] = x.dims();
        let flat = x.reshape([b, c, m * k]); // [B, in, M * K]
        let y = pointwise(self.conv.weight.val(), flat); // [B, out, M * K]
        let out = y.dims()[1];
        let y = batch_norm(&self.bn, y.reshape([b, out, m, k])); // [B, out, M, K]
        self.activation.apply(y)
    }
}

impl ConvBn2d {
    /// The block applied to grouped neighbours `[dp, f_j]` without materialising them: the 1 x 1
    /// convolution is linear, so `W [dp; f_j] = W_dp dp + (W_f f)_j`; the feature part is computed
    /// once per support point and then gathered, `K` times less work than convolving every
    /// neighbour's copy. BN and ReLU then act per neighbour as before.
    ///
    /// # Shapes
    /// `support: [B, C, N]`, `neighbours: [B * M * K]` (into `[B * N]`), `offsets: [B, 3, M, K]`
    /// -> `[B, out, M, K]`, equal to `forward(cat([offsets, gather(support)], 1))`.
    pub fn forward_grouped(
        &self,
        support: Tensor<3>,
        neighbours: Tensor<1, Int>,
        offsets: Tensor<4>,
    ) -> Tensor<4> {
        let [b, _, m, k] = offsets.dims();
        let [out, input, _, _] = self.conv.weight.dims();
        let w = self.conv.weight.val().reshape([out, input]); // [out, 3 + C]
        let w_dp = w.clone().narrow(1, 0, 3); // [out, 3]
        let w_f = w.narrow(1, 3, input - 3); // [out, C]
        let features = pointwise(w_f, support); // [B, out, N]
        let grouped = gather_points(features, neighbours); // [B, out, M * K]
        let dp = pointwise(w_dp, offsets.reshape([b, 3, m * k])); // [B, out, M * K]
        let y = batch_norm(&self.bn, (dp + grouped).reshape([b, out, m, k])); // [B, out, M, K]
        self.activation.apply(y)
    }
}

/// A stack of blocks over grouped neighbours `[dp, f_j]`: the first through
/// [`ConvBn2d::forward_grouped`], the rest per neighbour (an empty stack gives `[dp, f_j]` itself).
///
/// # Shapes
/// `support: [B, C, N]`, `neighbours: [B * M * K]`, `offsets: [B, 3, M, K]` -> `[B, out, M, K]`.
pub fn grouped_convs(
    convs: &[ConvBn2d],
    support: Tensor<3>,
    neighbours: Tensor<1, Int>,
    offsets: Tensor<4>,
) -> Tensor<4> {
    let Some((first, rest)) = convs.split_first() else {
        let [b, _, m, k] = offsets.dims();
        let c = support.dims()[1];
        let grouped = gather_points(support, neighbours).reshape([b, c, m, k]); // [B, C, M, K]
        return Tensor::cat(vec![offsets, grouped], 1); // [B, 3 + C, M, K]
    };
    let x = first.forward_grouped(support, neighbours, offsets); // [B, C', M, K]
    rest.iter().fold(x, |x, conv| conv.forward(x))
}

/// A bare `Conv1d(in -> out, 1)` with bias, no norm, no activation (the stage-0 head and the
/// set abstraction's residual branch).
#[derive(Module, Debug)]
pub struct Conv1dBias {
    /// The convolution (authors' `.0`).
    pub conv: Conv1d,
}

impl Conv1dBias {
    /// A layer `in -> out`.
    pub fn new(input: usize, output: usize, device: &Device) -> Self {
        Self { conv: Conv1dConfig::new(input, output, 1).init(device) }
    }

    /// # Shapes
    /// `x: [B, in, N]` -> `[B, out, N]`.
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let y = pointwise(self.conv.weight.val(), x); // [B, out, N]
        match &self.conv.bias {
            Some(bias) => {
                let out = y.dims()[1];
                y + bias.val().reshape([1, out, 1])
            }
            None => y,
        }
    }
}

//! CLIP's `Bottleneck` (OpenAI's `clip/model.py`): 1 x 1, 3 x 3 and 1 x 1 bias-free convolutions
//! with BatchNorm (eps 1e-5), the stride taken by an `AvgPool2d` before the last convolution, and a
//! shortcut that average-pools before its own 1 x 1 convolution.

use burn::nn::conv::Conv2d;
use burn::nn::pool::AvgPool2d;
use burn::nn::{BatchNorm, BatchNormConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;

use super::{EXPANSION, avg_pool, conv};

/// The shortcut of a block that changes the stride or the channels: `AvgPool2d(stride)` (the
/// authors' `downsample.-1`, absent at stride 1), a 1 x 1 convolution (`.0`) and its norm (`.1`).
#[derive(Module, Debug)]
pub struct Downsample {
    /// The pool, when the stride is above 1.
    pub avgpool: Option<AvgPool2d>,
    /// `in -> 4 planes`, 1 x 1.
    pub conv: Conv2d,
    /// The norm.
    pub bn: BatchNorm,
}

impl Downsample {
    /// # Shapes
    /// `x: [B, in, H, W]` -> `[B, 4 planes, H / stride, W / stride]`.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let x = match &self.avgpool {
            Some(pool) => pool.forward(x),
            None => x,
        }; // [B, in, H / stride, W / stride]
        self.bn.forward(self.conv.forward(x))
    }
}

/// One residual block `in -> 4 planes` at `stride`.
#[derive(Module, Debug)]
pub struct Bottleneck {
    /// `in -> planes`, 1 x 1.
    pub conv1: Conv2d,
    /// `conv1`'s norm.
    pub bn1: BatchNorm,
    /// `planes -> planes`, 3 x 3.
    pub conv2: Conv2d,
    /// `conv2`'s norm.
    pub bn2: BatchNorm,
    /// `AvgPool2d(stride)`, when the stride is above 1.
    pub avgpool: Option<AvgPool2d>,
    /// `planes -> 4 planes`, 1 x 1.
    pub conv3: Conv2d,
    /// `conv3`'s norm.
    pub bn3: BatchNorm,
    /// The shortcut's projection, when the stride is above 1 or the channels change.
    pub downsample: Option<Downsample>,
}

impl Bottleneck {
    /// A block reading `input` channels, with `planes` inner channels, at `stride`.
    pub fn new(input: usize, planes: usize, stride: usize, device: &Device) -> Self {
        let output = planes * EXPANSION;
        let pool = || (stride > 1).then(|| avg_pool(stride));
        let downsample = (stride > 1 || input != output).then(|| Downsample {
            avgpool: pool(),
            conv: conv([input, output], 1, 1, device),
            bn: BatchNormConfig::new(output).init(device),
        });
        Self {
            conv1: conv([input, planes], 1, 1, device),
            bn1: BatchNormConfig::new(planes).init(device),
            conv2: conv([planes, planes], 3, 1, device),
            bn2: BatchNormConfig::new(planes).init(device),
            avgpool: pool(),
            conv3: conv([planes, output], 1, 1, device),
            bn3: BatchNormConfig::new(output).init(device),
            downsample,
        }
    }

    /// `relu(bn3(conv3(pool(relu(bn2(conv2(relu(bn1(conv1(x))))))))) + shortcut(x))`.
    ///
    /// # Shapes
    /// `x: [B, in, H, W]` -> `[B, 4 planes, H / stride, W / stride]`.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let out = relu(self.bn1.forward(self.conv1.forward(x.clone()))); // [B, planes, H, W]
        let out = relu(self.bn2.forward(self.conv2.forward(out))); // [B, planes, H, W]
        let out = match &self.avgpool {
            Some(pool) => pool.forward(out),
            None => out,
        }; // [B, planes, H / stride, W / stride]
        let out = self.bn3.forward(self.conv3.forward(out)); // [B, 4 planes, H / stride, W / stride]
        let identity = match &self.downsample {
            Some(downsample) => downsample.forward(x),
            None => x,
        };
        relu(out + identity)
    }
}

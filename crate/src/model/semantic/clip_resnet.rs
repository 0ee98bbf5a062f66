//! CLIP's ResNet-50 image trunk (OpenAI's `ModifiedResNet` in `clip/model.py`, layers
//! `[3, 4, 6, 3]`, width 64), in eval mode, as the authors' SGRv2 runs it (`prepool_im`): a stem of
//! three 3 x 3 convolutions (the first at stride 2), each with BatchNorm and ReLU, then
//! `AvgPool2d(2)`; then `layer1` ... `layer4` of [`Bottleneck`]s, whose stride is an average pool
//! (anti-aliased downsampling) rather than a strided convolution. CLIP's attention pool, which the
//! authors' branch never runs, is not built.
//!
//! Fields carry the authors' state-dict names (`semantic_model.conv1`, `layer2.0.downsample`, ...);
//! [`weights`] loads them, float16 or float32. The preprocessing CLIP was trained with is the
//! policy's (`crate::policy::clip_input`).

pub mod bottleneck;
pub mod weights;

pub use bottleneck::{Bottleneck, Downsample};

use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::{AvgPool2d, AvgPool2dConfig};
use burn::nn::{BatchNorm, BatchNormConfig, PaddingConfig2d};
use burn::prelude::*;
use burn::tensor::activation::relu;

/// `ModifiedResNet`'s `width`: the stem's output channels and `layer1`'s planes.
pub const WIDTH: usize = 64;
/// Bottlenecks per layer.
pub const LAYERS: [usize; 4] = [3, 4, 6, 3];
/// A [`Bottleneck`]'s output channels per plane.
pub const EXPANSION: usize = 4;
/// Channels of `layer4`'s map, what the semantic projection reads.
pub const OUTPUT_CHANNELS: usize = 8 * WIDTH * EXPANSION;

/// A bias-free `k x k` convolution padded by `(k - 1) / 2` (CLIP's are all bias-free).
pub(crate) fn conv(
    [input, output]: [usize; 2],
    kernel: usize,
    stride: usize,
    device: &Device,
) -> Conv2d {
    let pad = (kernel - 1) / 2;
    Conv2dConfig::new([input, output], [kernel, kernel])
        .with_stride([stride, stride])
        .with_padding(PaddingConfig2d::Explicit(pad, pad, pad, pad))
        .with_bias(false)
        .init(device)
}

/// `AvgPool2d(stride)`: the mean over `stride x stride` tiles.
pub(crate) fn avg_pool(stride: usize) -> AvgPool2d {
    AvgPool2dConfig::new([stride, stride]).init()
}

/// The trunk (23,527,264 parameters).
#[derive(Module, Debug)]
pub struct ClipResNet {
    /// `3 -> width / 2`, 3 x 3, stride 2.
    pub conv1: Conv2d,
    /// `conv1`'s norm.
    pub bn1: BatchNorm,
    /// `width / 2 -> width / 2`, 3 x 3.
    pub conv2: Conv2d,
    /// `conv2`'s norm.
    pub bn2: BatchNorm,
    /// `width / 2 -> width`, 3 x 3.
    pub conv3: Conv2d,
    /// `conv3`'s norm.
    pub bn3: BatchNorm,
    /// The stem's `AvgPool2d(2)`.
    pub avgpool: AvgPool2d,
    /// 3 Bottlenecks, `width -> 4 width`, stride 1.
    pub layer1: Vec<Bottleneck>,
    /// 4 Bottlenecks, `-> 8 width`, the first at stride 2.
    pub layer2: Vec<Bottleneck>,
    /// 6 Bottlenecks, `-> 16 width`, the first at stride 2.
    pub layer3: Vec<Bottleneck>,
    /// 3 Bottlenecks, `-> 32 width`, the first at stride 2.
    pub layer4: Vec<Bottleneck>,
}

/// Every intermediate of the authors' `prepool_im`.
#[derive(Debug, Clone)]
pub struct ClipResNetOutput {
    /// The stem's last ReLU, before its average pool (the authors' `layer_dict[1]`):
    /// `[B, 64, H / 2, W / 2]`.
    pub stem_conv: Tensor<4>,
    /// The stem's output, after the pool: `[B, 64, H / 4, W / 4]`.
    pub stem: Tensor<4>,
    /// `layer1` ... `layer4` (`layer_dict[2 ..= 5]`): `[B, 256, H / 4, W / 4]`,
    /// `[B, 512, H / 8, W / 8]`, `[B, 1024, H / 16, W / 16]`, `[B, 2048, H / 32, W / 32]`.
    pub layers: [Tensor<4>; 4],
}

impl ClipResNet {
    /// The trunk with freshly initialized weights (load CLIP's with [`weights::load_clip_weights`]).
    pub fn new(device: &Device) -> Self {
        let half = WIDTH / 2;
        let mut input = WIDTH;
        let [layer1, layer2, layer3, layer4]: [Vec<Bottleneck>; 4] = std::array::from_fn(|index| {
            let planes = WIDTH << index;
            (0..LAYERS[index])
                .map(|i| {
                    let stride = if index > 0 && i == 0 { 2 } else { 1 };
                    let block = Bottleneck::new(input, planes, stride, device);
                    input = planes * EXPANSION;
                    block
                })
                .collect()
        });
        Self {
            conv1: conv([3, half], 3, 2, device),
            bn1: BatchNormConfig::new(half).init(device),
            conv2: conv([half, half], 3, 1, device),
            bn2: BatchNormConfig::new(half).init(device),
            conv3: conv([half, WIDTH], 3, 1, device),
            bn3: BatchNormConfig::new(WIDTH).init(device),
            avgpool: avg_pool(2),
            layer1,
            layer2,
            layer3,
            layer4,
        }
    }

    /// The authors' `prepool_im`: the stem and the four layers, every intermediate kept.
    ///
    /// # Shapes
    /// `images: [B, 3, H, W]` (CLIP-normalized; the authors' 256 x 256) -> see
    /// [`ClipResNetOutput`]; at 256 x 256 `layer4` is `[B, 2048, 8, 8]`.
    pub fn forward(&self, images: Tensor<4>) -> ClipResNetOutput {
        let x = relu(self.bn1.forward(self.conv1.forward(images))); // [B, 32, H / 2, W / 2]
        let x = relu(self.bn2.forward(self.conv2.forward(x))); // [B, 32, H / 2, W / 2]
        let stem_conv = relu(self.bn3.forward(self.conv3.forward(x))); // [B, 64, H / 2, W / 2]
        let stem = self.avgpool.forward(stem_conv.clone()); // [B, 64, H / 4, W / 4]
        let run = |blocks: &[Bottleneck], x: Tensor<4>| blocks.iter().fold(x, |x, b| b.forward(x));
        let layer1 = run(&self.layer1, stem.clone()); // [B, 256, H / 4, W / 4]
        let layer2 = run(&self.layer2, layer1.clone()); // [B, 512, H / 8, W / 8]
        let layer3 = run(&self.layer3, layer2.clone()); // [B, 1024, H / 16, W / 16]
        let layer4 = run(&self.layer4, layer3.clone()); // [B, 2048, H / 32, W / 32]
        ClipResNetOutput { stem_conv, stem, layers: [layer1, layer2, layer3, layer4] }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_trunk_has_clips_parameter_count_and_map_shapes() {
        let device = Device::flex();
        let model = ClipResNet::new(&device);
        assert_eq!(crate::model::params::trainable_params(&model), 23_527_264);
        let out = model.forward(Tensor::zeros([1, 3, 64, 64], &device));
        assert_eq!(out.stem_conv.dims(), [1, 64, 32, 32]);
        assert_eq!(out.stem.dims(), [1, 64, 16, 16]);
        let shapes = out.layers.iter().map(Tensor::dims).collect::<Vec<_>>();
        assert_eq!(shapes, [[1, 256, 16, 16], [1, 512, 8, 8], [1, 1024, 4, 4], [1, 2048, 2, 2]]);
        assert_eq!(shapes[3][1], OUTPUT_CHANNELS);
    }
}

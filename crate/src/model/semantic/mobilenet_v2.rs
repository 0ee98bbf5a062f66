//! torchvision's MobileNetV2 (`torchvision/models/mobilenetv2.py`, width 1.0, 1000 ImageNet classes),
//! in eval mode: `features` is a stem `ConvBNReLU6` 3 -> 32 at stride 2, 17 inverted residual blocks
//! from [`INVERTED_RESIDUAL_SETTING`], and a 1 x 1 `ConvBNReLU6` 320 -> 1280; then global average
//! pooling and the classifier (dropout, the identity in eval mode, and `Linear` 1280 -> 1000).
//!
//! The blocks keep torchvision's indices in `features`, so [`MobileNetV2::features`] taps them by the
//! numbers torchvision's forward hooks use; inside a block the layers have names
//! (`expand`, `depthwise`, `project`) that `torchvision_weights.rs` maps to the `conv.<i>` indices.

use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{BatchNorm, BatchNormConfig, Linear, LinearConfig, PaddingConfig2d};
use burn::prelude::*;
use burn::tensor::activation::relu6;

use crate::model::ModelError;

/// torchvision's `inverted_residual_setting`: per stage, the expansion factor `t`, the output
/// channels `c`, the number of blocks `n` and the first block's stride `s`.
pub const INVERTED_RESIDUAL_SETTING: [(usize, usize, usize, usize); 7] = [
    (1, 16, 1, 1),
    (6, 24, 2, 2),
    (6, 32, 3, 2),
    (6, 64, 4, 2),
    (6, 96, 3, 1),
    (6, 160, 3, 2),
    (6, 320, 1, 1),
];

/// Channels out of the stem (`features[0]`).
pub const STEM_CHANNELS: usize = 32;
/// Channels out of the last block (`features[18]`), what the classifier sees.
pub const LAST_CHANNELS: usize = 1280;
/// ImageNet's classes.
pub const CLASSES: usize = 1000;
/// Blocks in `features` (indices `0 ..= 18`).
pub const FEATURE_BLOCKS: usize = 19;

/// torchvision's `Conv2dNormActivation` with ReLU6: a bias-free convolution (torchvision's `.0`)
/// padded by `(k - 1) / 2`, BatchNorm (`.1`, eps 1e-5), ReLU6.
#[derive(Module, Debug)]
pub struct ConvBnRelu6 {
    /// The convolution.
    pub conv: Conv2d,
    /// The norm.
    pub bn: BatchNorm,
}

impl ConvBnRelu6 {
    /// A `kernel x kernel` block `input -> output` at `stride`, over `groups` channel groups.
    pub fn new(
        [input, output]: [usize; 2],
        kernel: usize,
        stride: usize,
        groups: usize,
        device: &Device,
    ) -> Self {
        let pad = (kernel - 1) / 2;
        let conv = Conv2dConfig::new([input, output], [kernel, kernel])
            .with_stride([stride, stride])
            .with_groups(groups)
            .with_padding(PaddingConfig2d::Explicit(pad, pad, pad, pad))
            .with_bias(false)
            .init(device);
        Self { conv, bn: BatchNormConfig::new(output).init(device) }
    }

    /// # Shapes
    /// `x: [B, in, H, W]` -> `[B, out, H / stride, W / stride]` (rounded up).
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        relu6(self.bn.forward(self.conv.forward(x)))
    }
}

/// torchvision's `InvertedResidual`: a 1 x 1 expansion to `t` times the channels (absent when
/// `t = 1`), a 3 x 3 depthwise convolution carrying the stride, a linear 1 x 1 projection with its
/// norm, and the skip connection when the block keeps both stride 1 and the channel count.
#[derive(Module, Debug)]
pub struct InvertedResidual {
    /// `in -> t * in`, 1 x 1.
    pub expand: Option<ConvBnRelu6>,
    /// `t * in -> t * in`, 3 x 3, one group per channel.
    pub depthwise: ConvBnRelu6,
    /// `t * in -> out`, 1 x 1, no activation.
    pub project: Conv2d,
    /// The projection's norm.
    pub project_bn: BatchNorm,
    /// Whether the input is added to the output.
    #[module(skip)]
    pub residual: bool,
}

impl InvertedResidual {
    /// A block `input -> output` with expansion `t` and `stride`.
    pub fn new([input, output]: [usize; 2], t: usize, stride: usize, device: &Device) -> Self {
        let hidden = input * t;
        Self {
            expand: (t != 1).then(|| ConvBnRelu6::new([input, hidden], 1, 1, 1, device)),
            depthwise: ConvBnRelu6::new([hidden, hidden], 3, stride, hidden, device),
            project: Conv2dConfig::new([hidden, output], [1, 1]).with_bias(false).init(device),
            project_bn: BatchNormConfig::new(output).init(device),
            residual: stride == 1 && input == output,
        }
    }

    /// # Shapes
    /// `x: [B, in, H, W]` -> `[B, out, H / stride, W / stride]` (rounded up).
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let hidden = match &self.expand {
            Some(expand) => expand.forward(x.clone()),
            None => x.clone(),
        }; // [B, t * in, H, W]
        let hidden = self.depthwise.forward(hidden); // [B, t * in, H', W']
        let y = self.project_bn.forward(self.project.forward(hidden)); // [B, out, H', W']
        if self.residual { x + y } else { y }
    }
}

/// One entry of torchvision's `features` Sequential.
#[derive(Module, Debug)]
#[expect(
    clippy::large_enum_variant,
    reason = "19 blocks built once; burn has no `Module` for `Box`, so the block sits inline"
)]
pub enum FeatureBlock {
    /// The stem (`features[0]`) or the last 1 x 1 block (`features[18]`).
    Conv(ConvBnRelu6),
    /// `features[1 ..= 17]`.
    InvertedResidual(InvertedResidual),
}

impl FeatureBlock {
    /// # Shapes
    /// `x: [B, in, H, W]` -> `[B, out, H / stride, W / stride]` (rounded up).
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        match self {
            Self::Conv(block) => block.forward(x),
            Self::InvertedResidual(block) => block.forward(x),
        }
    }
}

/// torchvision's MobileNetV2 (3,504,872 parameters), or the first blocks of its `features` alone
/// (a trunk, [`MobileNetV2::trunk`]).
#[derive(Module, Debug)]
pub struct MobileNetV2 {
    /// torchvision's `features`, at its indices (all 19, or a trunk's first ones).
    pub features: Vec<FeatureBlock>,
    /// torchvision's `classifier[1]` (`classifier[0]` is dropout); a trunk has none.
    pub classifier: Option<Linear>,
}

/// The channels out of `features[block]`.
pub fn block_channels(block: usize) -> Option<usize> {
    let mut channels = vec![STEM_CHANNELS];
    for (_, c, n, _) in INVERTED_RESIDUAL_SETTING {
        channels.extend(std::iter::repeat_n(c, n));
    }
    channels.push(LAST_CHANNELS);
    channels.get(block).copied()
}

/// The feature maps asked for, and the class scores.
#[derive(Debug, Clone)]
pub struct MobileNetV2Output {
    /// The output of `features[i]` for each tap `i`, in the order asked: `[B, C_i, H_i, W_i]`.
    pub features: Vec<Tensor<4>>,
    /// ImageNet logits `[B, 1000]` (before softmax).
    pub logits: Tensor<2>,
}

impl MobileNetV2 {
    /// The network with freshly initialized weights (load torchvision's with
    /// [`super::torchvision_weights`]).
    pub fn new(device: &Device) -> Self {
        let mut model = Self::trunk(FEATURE_BLOCKS - 1, device);
        model.classifier = Some(LinearConfig::new(LAST_CHANNELS, CLASSES).init(device));
        model
    }

    /// `features[0 ..= through]` alone (`through` at most 18), freshly initialized: the semantic
    /// branch's frozen encoder, without the blocks and the classifier it never runs.
    pub fn trunk(through: usize, device: &Device) -> Self {
        let stem = ConvBnRelu6::new([3, STEM_CHANNELS], 3, 2, 1, device);
        let mut features = vec![FeatureBlock::Conv(stem)];
        let mut input = STEM_CHANNELS;
        for (t, c, n, s) in INVERTED_RESIDUAL_SETTING {
            for i in 0..n {
                let stride = if i == 0 { s } else { 1 };
                let block = InvertedResidual::new([input, c], t, stride, device);
                features.push(FeatureBlock::InvertedResidual(block));
                input = c;
            }
        }
        let last = ConvBnRelu6::new([input, LAST_CHANNELS], 1, 1, 1, device);
        features.push(FeatureBlock::Conv(last));
        features.truncate(through + 1);
        Self { features, classifier: None }
    }

    /// Runs `features[0 ..= through]` (`through` at least every tap), keeping the outputs of the
    /// blocks in `taps` (in their order); fails if a tap lies beyond `features`.
    ///
    /// # Shapes
    /// `images: [B, 3, H, W]` -> (the taps' `[B, C_i, H_i, W_i]`, `features[through]`'s output).
    fn run(
        &self,
        images: Tensor<4>,
        taps: &[usize],
        through: usize,
    ) -> Result<(Vec<Tensor<4>>, Tensor<4>), ModelError> {
        let blocks = self.features.len();
        if let Some(tap) = taps.iter().chain([&through]).find(|&&tap| tap >= blocks) {
            return Err(ModelError::Config {
                field: "taps".into(),
                value: tap.to_string(),
                reason: format!("this MobileNetV2's `features` has blocks 0 ..= {}", blocks - 1),
            });
        }
        let mut maps: Vec<Option<Tensor<4>>> = vec![None; taps.len()];
        let mut x = images;
        for (i, block) in self.features.iter().enumerate().take(through + 1) {
            x = block.forward(x);
            for (map, _) in maps.iter_mut().zip(taps).filter(|(_, tap)| **tap == i) {
                *map = Some(x.clone());
            }
        }
        Ok((maps.into_iter().flatten().collect(), x))
    }

    /// The outputs of the `features` blocks `taps` (torchvision's indices, `0 ..= 18`), running the
    /// network only as far as the last of them: the frozen encoder of the semantic branch.
    ///
    /// # Shapes
    /// `images: [B, 3, H, W]` (ImageNet-normalized) -> per tap `[B, C_i, H_i, W_i]`; e.g. at
    /// 128 x 128, `features[6]` is `[B, 32, 16, 16]` and `features[13]` `[B, 96, 8, 8]`.
    pub fn features(
        &self,
        images: Tensor<4>,
        taps: &[usize],
    ) -> Result<Vec<Tensor<4>>, ModelError> {
        let Some(&through) = taps.iter().max() else {
            return Ok(Vec::new());
        };
        Ok(self.run(images, taps, through)?.0)
    }

    /// The whole network: the `features` taps and the ImageNet logits. A trunk has no classifier,
    /// and refuses.
    ///
    /// # Shapes
    /// `images: [B, 3, H, W]` (ImageNet-normalized) -> `features` per tap `[B, C_i, H_i, W_i]`,
    /// `logits: [B, 1000]`.
    pub fn forward(
        &self,
        images: Tensor<4>,
        taps: &[usize],
    ) -> Result<MobileNetV2Output, ModelError> {
        let Some(classifier) = &self.classifier else {
            return Err(ModelError::Config {
                field: "classifier".into(),
                value: "none".into(),
                reason: format!(
                    "a trunk of `features[0 ..= {}]` has no classifier",
                    self.features.len() - 1
                ),
            });
        };
        let (features, last) = self.run(images, taps, FEATURE_BLOCKS - 1)?; // last: [B, 1280, h, w]
        let [b, c, _, _] = last.dims();
        let pooled = last.mean_dim(3).mean_dim(2).reshape([b, c]); // [B, 1280]
        Ok(MobileNetV2Output { features, logits: classifier.forward(pooled) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_network_has_torchvisions_parameter_count_and_feature_shapes() {
        let device = Device::flex();
        let model = MobileNetV2::new(&device);
        assert_eq!(model.features.len(), FEATURE_BLOCKS);
        assert_eq!(crate::model::params::trainable_params(&model), 3_504_872);
        let images = Tensor::<4>::zeros([1, 3, 64, 64], &device);
        let out = model.forward(images, &[3, 6, 13, 18]).expect("valid taps");
        let shapes: Vec<[usize; 4]> = out.features.iter().map(Tensor::dims).collect();
        assert_eq!(shapes, [[1, 24, 16, 16], [1, 32, 8, 8], [1, 96, 4, 4], [1, 1280, 2, 2]]);
        assert_eq!(out.logits.dims(), [1, CLASSES]);
        let images = Tensor::<4>::zeros([1, 3, 64, 64], &device);
        let taps = model.features(images, &[13, 6]).expect("valid taps");
        assert_eq!(
            taps.iter().map(Tensor::dims).collect::<Vec<_>>(),
            [[1, 96, 4, 4], [1, 32, 8, 8]]
        );
    }

    #[test]
    fn a_tap_beyond_the_last_block_is_refused() {
        let device = Device::flex();
        let model = MobileNetV2::new(&device);
        let images = Tensor::<4>::zeros([1, 3, 32, 32], &device);
        let error = model.features(images, &[19]).expect_err("no block 19");
        assert!(error.to_string().contains("0 ..= 18"), "{error}");
    }

    #[test]
    fn a_trunk_has_its_blocks_alone_and_the_blocks_channels() {
        let device = Device::flex();
        let trunk = MobileNetV2::trunk(13, &device);
        assert_eq!(trunk.features.len(), 14);
        let images = Tensor::<4>::zeros([1, 3, 128, 128], &device);
        let maps = trunk.features(images.clone(), &[13]).expect("block 13 is there");
        assert_eq!(maps[0].dims(), [1, block_channels(13).unwrap(), 8, 8]);
        assert!(trunk.features(images.clone(), &[14]).is_err());
        let error = trunk.forward(images, &[6]).expect_err("no classifier");
        assert!(error.to_string().contains("no classifier"), "{error}");
        let channels: Vec<_> = [0, 1, 3, 6, 13, 17, 18, 19].map(block_channels).to_vec();
        assert_eq!(
            channels,
            [Some(32), Some(16), Some(24), Some(32), Some(96), Some(320), Some(1280), None]
        );
    }
}

//! The one bilinear resize of the semantic branch: torchvision's tensor `T.Resize`, which the
//! authors' CLIP input goes through (128 -> 256). Their projected feature maps go through it too (8
//! -> the image's side); the network reads the same values at the points' pixels alone
//! (`semantic::taps`, tested against this resize).

use burn::prelude::*;
use burn::tensor::module::interpolate;
use burn::tensor::ops::{InterpolateMode, InterpolateOptions};

/// torchvision's `T.Resize(side)` on a square tensor image, which is `F.interpolate(size=[side,
/// side], mode='bilinear', align_corners=False, antialias=False)`: source coordinate
/// `max((dst + 0.5) * h / side - 0.5, 0)`, the upper neighbour clamped to the last row (column).
/// The authors' `resize_transforms` brings the projected map to the camera image's side with it,
/// and their CLIP input is the image brought to 256 with it.
///
/// # Shapes
/// `map: [B, C, h, h]` -> `[B, C, side, side]`.
pub fn bilinear_resize(map: Tensor<4>, side: usize) -> Tensor<4> {
    let options = InterpolateOptions::new(InterpolateMode::Bilinear)
        .with_align_corners(false)
        .with_output_size([side, side]);
    interpolate(map, options)
}

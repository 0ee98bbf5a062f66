//! The CLIP trunk's input as the authors' `get_semantic_feature` makes it, from the camera image
//! their `PreprocessAgent` gives the network (`u8 / 255 * 2 - 1`, on `[-1, 1]`): back to `[0, 1]`
//! (`(x + 1) / 2`), CLIP's `Normalize` (subtract the mean, then divide by the standard deviation, in
//! float32), and `T.Resize(256)` on a tensor, which is `F.interpolate(bilinear,
//! align_corners=False, antialias=False)`.

use burn::prelude::*;

use crate::model::semantic::resize::bilinear_resize;

/// CLIP's per-channel mean (RGB, on `[0, 1]`), as the authors write it (Python floats, which
/// `Normalize` casts to float32).
pub const MEAN: [f64; 3] = [0.481_454_66, 0.457_827_5, 0.408_210_73];
/// CLIP's per-channel standard deviation, likewise.
pub const STD: [f64; 3] = [0.268_629_54, 0.261_302_58, 0.275_777_11];
/// The side the authors resize to (`network_input_image_size`).
pub const SIDE: usize = 256;

/// The trunk's input from the authors' (square) images on `[-1, 1]`.
///
/// # Shapes
/// `images: [B, 3, H, H]` -> `[B, 3, 256, 256]`.
pub fn clip_input(images: Tensor<4>) -> Tensor<4> {
    let device = images.device();
    let per_channel = |values: [f64; 3]| {
        Tensor::<1>::from_floats(values.map(|v| v as f32), &device).reshape([1, 3, 1, 1])
    };
    let unit = images.add_scalar(1.0).div_scalar(2.0); // [B, 3, H, W] on [0, 1]
    let normalized = (unit - per_channel(MEAN)) / per_channel(STD); // [B, 3, H, W]
    bilinear_resize(normalized, SIDE) // [B, 3, 256, 256]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_image_gives_clips_normalized_value_of_each_channel_at_256() {
        let device = Device::flex();
        // 0 on [-1, 1] is grey 0.5, what colour drop leaves the encoder.
        let out = clip_input(Tensor::zeros([2, 3, 128, 128], &device));
        assert_eq!(out.dims(), [2, 3, SIDE, SIDE]);
        let values = out.into_data().try_to_vec::<f32>().unwrap();
        for (c, plane) in values.chunks_exact(SIDE * SIDE).enumerate() {
            let expected = (0.5 - MEAN[c % 3] as f32) / STD[c % 3] as f32;
            // The bilinear weights sum to 1 up to float32 rounding.
            let error = plane.iter().map(|v| (v - expected).abs()).fold(0.0, f32::max);
            assert!(error <= 1e-6, "channel {c}: {error:e}");
        }
    }
}

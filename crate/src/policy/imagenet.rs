//! torchvision's ImageNet preprocessing, on our [`RgbImage`]s: `ToTensor` (`x / 255`) and
//! `Normalize(mean, std)` ([`normalize`]), and for classification `Resize(256)` (shorter side, PIL
//! bilinear) and `CenterCrop(224)` before them ([`classification_input`]).

use burn::prelude::*;

use super::resample::resize_bilinear;
use crate::data::RgbImage;

/// ImageNet's per-channel mean (RGB, on `[0, 1]`).
pub const MEAN: [f32; 3] = [0.485, 0.456, 0.406];
/// ImageNet's per-channel standard deviation.
pub const STD: [f32; 3] = [0.229, 0.224, 0.225];
/// The shorter side before the crop, for classification.
pub const RESIZE: u32 = 256;
/// The classification crop's side.
pub const CROP: u32 = 224;

/// `T.Resize(side)` on a PIL image: the shorter side to `side`, the longer to
/// `int(side * long / short)`, PIL bilinear.
pub fn resize_shorter_side(image: &RgbImage, side: u32) -> RgbImage {
    let (short, long) = (image.width.min(image.height), image.width.max(image.height));
    let scaled = (u64::from(side) * u64::from(long) / u64::from(short.max(1))) as u32;
    let (width, height) = if image.width <= image.height { (side, scaled) } else { (scaled, side) };
    resize_bilinear(image, width, height)
}

/// torchvision's `CenterCrop` offset, `int(round((size - crop) / 2))` (Python's round: half to even).
fn crop_offset(size: u32, crop: u32) -> u32 {
    let excess = size.saturating_sub(crop);
    let half = excess / 2;
    if excess % 2 == 1 && half % 2 == 1 { half + 1 } else { half }
}

/// `T.CenterCrop(side)` of an image at least `side` on each side (a smaller side is kept whole).
pub fn centre_crop(image: &RgbImage, side: u32) -> RgbImage {
    let (width, height) = (side.min(image.width), side.min(image.height));
    let (top, left) = (crop_offset(image.height, side), crop_offset(image.width, side));
    let row_bytes = image.width as usize * 3;
    let data = image
        .data
        .chunks_exact(row_bytes.max(1))
        .skip(top as usize)
        .take(height as usize)
        .flat_map(|row| &row[left as usize * 3..(left + width) as usize * 3])
        .copied()
        .collect();
    RgbImage { width, height, data }
}

/// `ToTensor` then `Normalize(MEAN, STD)`, in float32 as torchvision computes it.
///
/// # Shapes
/// `image: H x W RGB` -> `[1, 3, H, W]`.
pub fn normalize(image: &RgbImage, device: &Device) -> Tensor<4> {
    let pixels = image.width as usize * image.height as usize;
    let values: Vec<f32> = (0..3)
        .flat_map(|c| {
            image
                .data
                .iter()
                .skip(c)
                .step_by(3)
                .take(pixels)
                .map(move |&v| (f32::from(v) / 255.0 - MEAN[c]) / STD[c])
        })
        .collect();
    let shape = [1, 3, image.height as usize, image.width as usize];
    Tensor::from_data(TensorData::new(values, shape), device)
}

/// [`normalize`] of images already on the network's colour scale, `[-1, 1]` (`u8 / 255 * 2 - 1`,
/// as the authors' `PreprocessAgent` gives the cameras to the network): back to `[0, 1]`, then
/// `Normalize(MEAN, STD)`. A colour-dropped image (all 0) becomes ImageNet's grey 0.5.
///
/// # Shapes
/// `images: [B, 3, H, W]` -> `[B, 3, H, W]`.
pub fn normalize_signed(images: Tensor<4>) -> Tensor<4> {
    let device = images.device();
    let per_channel =
        |values: [f32; 3]| Tensor::<1>::from_floats(values, &device).reshape([1, 3, 1, 1]);
    let unit = images.add_scalar(1.0).div_scalar(2.0); // [B, 3, H, W] on [0, 1]
    (unit - per_channel(MEAN)) / per_channel(STD)
}

/// The ImageNet classification input: [`resize_shorter_side`] to [`RESIZE`], [`centre_crop`] to
/// [`CROP`], [`normalize`].
///
/// # Shapes
/// `image: H x W RGB` (both at least 1) -> `[1, 3, 224, 224]`.
pub fn classification_input(image: &RgbImage, device: &Device) -> Tensor<4> {
    normalize(&centre_crop(&resize_shorter_side(image, RESIZE), CROP), device)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_images_normalize_as_their_bytes_do() {
        let device = Device::flex();
        let image = RgbImage { width: 2, height: 1, data: vec![0, 128, 255, 10, 20, 30] };
        let signed: Vec<f32> = (0..3)
            .flat_map(|c| {
                image.data.iter().skip(c).step_by(3).map(|&v| f32::from(v) / 255.0 * 2.0 - 1.0)
            })
            .collect();
        let signed = Tensor::<1>::from_floats(signed.as_slice(), &device).reshape([1, 3, 1, 2]);
        let a = normalize_signed(signed).into_data().try_to_vec::<f32>().unwrap();
        let b = normalize(&image, &device).into_data().try_to_vec::<f32>().unwrap();
        let error = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max);
        assert!(error < 1e-5, "{error}");
    }

    #[test]
    fn the_shorter_side_goes_to_the_size_and_the_longer_side_is_truncated() {
        // scikit-image's chelsea, 451 x 300: torchvision resizes it to 384 x 256.
        let image = RgbImage { width: 451, height: 300, data: vec![0; 451 * 300 * 3] };
        let resized = resize_shorter_side(&image, RESIZE);
        assert_eq!((resized.width, resized.height), (384, 256));
        let cropped = centre_crop(&resized, CROP);
        assert_eq!((cropped.width, cropped.height, cropped.data.len()), (224, 224, 224 * 224 * 3));
    }

    #[test]
    fn the_crop_offsets_round_half_to_even_as_python_does() {
        assert_eq!(crop_offset(384, 224), 80);
        assert_eq!(crop_offset(227, 224), 2); // round(1.5) = 2
        assert_eq!(crop_offset(229, 224), 2); // round(2.5) = 2
        assert_eq!(crop_offset(224, 224), 0);
    }

    #[test]
    fn the_crop_keeps_the_centre_pixels() {
        let data: Vec<u8> = (0..4 * 4).flat_map(|i| [i as u8; 3]).collect();
        let image = RgbImage { width: 4, height: 4, data };
        let crop = centre_crop(&image, 2);
        assert_eq!(crop.data.iter().step_by(3).copied().collect::<Vec<_>>(), [5, 6, 9, 10]);
    }

    #[test]
    fn normalization_is_channel_planar_and_uses_imagenet_statistics() {
        let image = RgbImage { width: 2, height: 1, data: vec![255, 0, 124, 0, 255, 124] };
        let values = normalize(&image, &Device::flex()).into_data().try_to_vec::<f32>().unwrap();
        let expected = [
            (1.0 - MEAN[0]) / STD[0],
            -MEAN[0] / STD[0],
            -MEAN[1] / STD[1],
            (1.0 - MEAN[1]) / STD[1],
            (124.0 / 255.0 - MEAN[2]) / STD[2],
            (124.0 / 255.0 - MEAN[2]) / STD[2],
        ];
        assert_eq!(values, expected);
    }
}

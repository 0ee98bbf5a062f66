//! PIL's `Image.resize(size, Image.BILINEAR)` on 8-bit RGB, as Pillow's `Resample.c` computes it: a
//! triangle filter whose support grows with the downscale factor (so it antialiases), weights
//! normalized per output pixel and rounded to 22-bit fixed point, a horizontal pass and then a
//! vertical one, each rounded back to 8 bits. torchvision's `T.Resize` on a PIL image is this.

use crate::data::RgbImage;

/// Pillow's fixed-point precision for 8-bit images (`32 - 8 - 2`).
const PRECISION_BITS: u32 = 22;

/// The bilinear (triangle) filter, support 1.
fn triangle(x: f64) -> f64 {
    (1.0 - x.abs()).max(0.0)
}

/// One output pixel of a pass: its first source pixel and the fixed-point weights from there on.
struct Taps {
    first: usize,
    weights: Vec<i32>,
}

impl Taps {
    /// The weighted sum of `source(first + i)`, rounded and clipped to 8 bits.
    fn apply(&self, source: impl Fn(usize) -> u8) -> u8 {
        let sum = self.weights.iter().enumerate().fold(1 << (PRECISION_BITS - 1), |sum, (i, w)| {
            sum + i32::from(source(self.first + i)) * w
        });
        (sum >> PRECISION_BITS).clamp(0, 255) as u8
    }
}

/// Pillow's `precompute_coeffs` and `normalize_coeffs_8bpc` for resizing `input` pixels to `output`.
fn coefficients(input: usize, output: usize) -> Vec<Taps> {
    let scale = input as f64 / output as f64;
    let filter_scale = scale.max(1.0);
    let support = filter_scale; // the triangle's support, 1, scaled
    let inverse = 1.0 / filter_scale;
    (0..output)
        .map(|out| {
            let centre = (out as f64 + 0.5) * scale;
            // C's `(int)` truncates toward zero, as `as` does.
            let first = ((centre - support + 0.5) as i64).max(0) as usize;
            let end = ((centre + support + 0.5) as i64).min(input as i64).max(0) as usize;
            let raw: Vec<f64> =
                (first..end).map(|x| triangle((x as f64 - centre + 0.5) * inverse)).collect();
            let total: f64 = raw.iter().sum();
            let fixed = |k: f64| {
                let k = if total != 0.0 { k / total } else { k };
                let scaled = k * f64::from(1u32 << PRECISION_BITS);
                (if k < 0.0 { scaled - 0.5 } else { scaled + 0.5 }) as i32
            };
            Taps { first, weights: raw.into_iter().map(fixed).collect() }
        })
        .collect()
}

/// Resizes `image` to `width x height` as PIL's bilinear filter does.
pub fn resize_bilinear(image: &RgbImage, width: u32, height: u32) -> RgbImage {
    let (w_in, h_in) = (image.width as usize, image.height as usize);
    let (w, h) = (width as usize, height as usize);
    // Horizontal pass: every row to `w` pixels.
    let columns = coefficients(w_in, w);
    let mut wide = Vec::with_capacity(h_in * w * 3);
    for row in image.data.chunks_exact((w_in * 3).max(1)).take(h_in) {
        for taps in &columns {
            wide.extend((0..3).map(|c| taps.apply(|x| row[x * 3 + c])));
        }
    }
    // Vertical pass: every column to `h` pixels.
    let stride = w * 3;
    let mut data = Vec::with_capacity(h * stride);
    for taps in &coefficients(h_in, h) {
        data.extend((0..stride).map(|i| taps.apply(|y| wide[y * stride + i])));
    }
    RgbImage { width, height, data }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_size_is_the_identity() {
        let data: Vec<u8> = (0..5 * 4 * 3).map(|i| (i * 37 % 256) as u8).collect();
        let image = RgbImage { width: 5, height: 4, data: data.clone() };
        assert_eq!(resize_bilinear(&image, 5, 4).data, data);
    }

    #[test]
    fn halving_averages_pixel_pairs_with_their_neighbours() {
        // Downscaling by 2 widens the triangle to 4 source pixels: weights 1/8, 3/8, 3/8, 1/8
        // (clipped at the border and renormalized).
        let row: Vec<u8> = [0u8, 80, 160, 240].iter().flat_map(|&v| [v; 3]).collect();
        let image = RgbImage { width: 4, height: 1, data: row };
        let out = resize_bilinear(&image, 2, 1);
        // (0 * 3 + 80 * 3 + 160) / 7 = 57.1; (80 + 160 * 3 + 240 * 3) / 7 = 182.9.
        assert_eq!(out.data, [57, 57, 57, 183, 183, 183]);
    }

    #[test]
    fn a_constant_image_stays_constant_at_any_size() {
        let image = RgbImage { width: 7, height: 3, data: vec![200; 7 * 3 * 3] };
        let out = resize_bilinear(&image, 3, 5);
        assert_eq!((out.width, out.height), (3, 5));
        assert!(out.data.iter().all(|&v| v == 200), "{:?}", out.data);
    }
}

//! PNG images: 8-bit RGB colour, and depth in RLBench's 24-bit encoding
//! (`d = (R * 65536 + G * 256 + B) / (2^24 - 1)`, metric `near + d * (far - near)`) or as 16-bit
//! millimetres (the common RGB-D scanner format).

use crate::data::{DataError, DepthImage, RgbImage};
use png::{BitDepth, ColorType, Transformations};
use std::io::Cursor;

/// Largest image side accepted, so a hostile header cannot make the decoder allocate gigabytes.
pub const MAX_IMAGE_SIDE: u32 = 4096;

/// How a depth PNG encodes distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DepthEncoding {
    /// RLBench: 24 bits over the RGB channels, normalized between the camera's `near` and `far`.
    Rlbench24 {
        /// Near distance (metres).
        near: f64,
        /// Far distance (metres).
        far: f64,
    },
    /// 16-bit grey in millimetres (0 means "no reading").
    Millimetres16,
}

/// Decoded PNG pixels with their layout.
struct Decoded {
    width: u32,
    height: u32,
    color: ColorType,
    depth: BitDepth,
    data: Vec<u8>,
}

fn decode(
    bytes: &[u8],
    file: &str,
    transformations: Transformations,
) -> Result<Decoded, DataError> {
    let png_error =
        |e: png::DecodingError| DataError::Png { file: file.into(), reason: e.to_string() };
    let mut decoder = png::Decoder::new(Cursor::new(bytes));
    decoder.set_transformations(transformations);
    let header = decoder.read_header_info().map_err(png_error)?;
    if header.width > MAX_IMAGE_SIDE || header.height > MAX_IMAGE_SIDE {
        return Err(DataError::Png {
            file: file.into(),
            reason: format!(
                "{} x {} is larger than {MAX_IMAGE_SIDE} x {MAX_IMAGE_SIDE}",
                header.width, header.height
            ),
        });
    }
    let mut reader = decoder.read_info().map_err(png_error)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| DataError::Png { file: file.into(), reason: "image too large".into() })?;
    let mut data = vec![0; size];
    let info = reader.next_frame(&mut data).map_err(png_error)?;
    data.truncate(info.buffer_size());
    Ok(Decoded {
        width: info.width,
        height: info.height,
        color: info.color_type,
        depth: info.bit_depth,
        data,
    })
}

fn check_size(d: &Decoded, file: &str, expected: Option<(u32, u32)>) -> Result<(), DataError> {
    match expected {
        Some((w, h)) if (d.width, d.height) != (w, h) => Err(DataError::ImageSize {
            file: file.into(),
            width: d.width,
            height: d.height,
            expected_width: w,
            expected_height: h,
        }),
        _ => Ok(()),
    }
}

fn format_error(d: &Decoded, file: &str, expected: &str) -> DataError {
    DataError::PngFormat {
        file: file.into(),
        found: format!("{:?} at {} bits", d.color, d.depth as u8),
        expected: expected.into(),
    }
}

/// Decodes a colour PNG (RGB, RGBA, grey or palette; 8-bit after expansion) to RGB8, optionally
/// requiring a size `(width, height)`.
pub fn decode_rgb_png(
    bytes: &[u8],
    file: &str,
    expected: Option<(u32, u32)>,
) -> Result<RgbImage, DataError> {
    let d = decode(bytes, file, Transformations::EXPAND | Transformations::STRIP_16)?;
    check_size(&d, file, expected)?;
    let data = match d.color {
        ColorType::Rgb => d.data,
        ColorType::Rgba => d.data.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect(),
        ColorType::Grayscale => d.data.iter().flat_map(|&g| [g, g, g]).collect(),
        ColorType::GrayscaleAlpha => d.data.chunks_exact(2).flat_map(|p| [p[0]; 3]).collect(),
        ColorType::Indexed => return Err(format_error(&d, file, "RGB, RGBA or grey")),
    };
    Ok(RgbImage { width: d.width, height: d.height, data })
}

/// Decodes a depth PNG to metres, optionally requiring a size `(width, height)`.
///
/// Every depth must come out finite (`near` / `far` that are NaN or infinite make it fail, naming the
/// first bad pixel).
pub fn decode_depth_png(
    bytes: &[u8],
    file: &str,
    encoding: DepthEncoding,
    expected: Option<(u32, u32)>,
) -> Result<DepthImage, DataError> {
    let d = decode(bytes, file, Transformations::IDENTITY)?;
    check_size(&d, file, expected)?;
    let metres: Vec<f32> = match encoding {
        DepthEncoding::Rlbench24 { near, far } => {
            let stride = match (d.color, d.depth) {
                (ColorType::Rgb, BitDepth::Eight) => 3,
                (ColorType::Rgba, BitDepth::Eight) => 4,
                _ => return Err(format_error(&d, file, "8-bit RGB (RLBench's 24-bit depth)")),
            };
            let scale = far - near;
            d.data
                .chunks_exact(stride)
                .map(|p| {
                    let code = u32::from(p[0]) << 16 | u32::from(p[1]) << 8 | u32::from(p[2]);
                    (near + f64::from(code) / f64::from((1u32 << 24) - 1) * scale) as f32
                })
                .collect()
        }
        DepthEncoding::Millimetres16 => {
            if (d.color, d.depth) != (ColorType::Grayscale, BitDepth::Sixteen) {
                return Err(format_error(&d, file, "16-bit grey (millimetres)"));
            }
            d.data
                .chunks_exact(2)
                .map(|p| f32::from(u16::from_be_bytes([p[0], p[1]])) / 1000.0)
                .collect()
        }
    };
    finite(DepthImage { width: d.width, height: d.height, metres }, file)
}

/// Checks that every depth is finite, naming the first pixel that is not.
pub fn finite(image: DepthImage, file: &str) -> Result<DepthImage, DataError> {
    match image.metres.iter().position(|z| !z.is_finite()) {
        None => Ok(image),
        Some(i) => Err(DataError::NonFiniteDepth {
            file: file.into(),
            column: (i % image.width.max(1) as usize) as u32,
            row: (i / image.width.max(1) as usize) as u32,
            value: image.metres[i],
        }),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Encodes 8-bit RGB pixels as a PNG.
    pub fn encode_rgb(width: u32, height: u32, data: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(ColorType::Rgb);
        enc.set_depth(BitDepth::Eight);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(data).unwrap();
        w.finish().unwrap();
        out
    }

    #[test]
    fn rlbench_depth_decodes_with_near_and_far() {
        // Codes 0, 2^24 - 1 and one in the middle.
        let data = [0, 0, 0, 255, 255, 255, 0x80, 0, 0];
        let png = encode_rgb(3, 1, &data);
        let d = decode_depth_png(
            &png,
            "d.png",
            DepthEncoding::Rlbench24 { near: 0.01, far: 4.5 },
            Some((3, 1)),
        )
        .unwrap();
        assert_eq!(d.metres[0], 0.01);
        assert_eq!(d.metres[1], 4.5);
        let mid = 0.01 + f64::from(0x80_0000u32) / f64::from(0xff_ffffu32) * 4.49;
        assert_eq!(d.metres[2], mid as f32);
    }

    #[test]
    fn non_finite_near_is_an_error_naming_the_pixel() {
        let png = encode_rgb(2, 1, &[0, 0, 0, 1, 2, 3]);
        let enc = DepthEncoding::Rlbench24 { near: f64::NAN, far: 3.0 };
        let err = decode_depth_png(&png, "x/front_depth/3.png", enc, None).unwrap_err();
        assert!(matches!(err, DataError::NonFiniteDepth { column: 0, row: 0, .. }), "{err}");
        assert!(err.to_string().starts_with("x/front_depth/3.png: depth at pixel"));
    }

    #[test]
    fn wrong_size_and_garbage_are_errors() {
        let png = encode_rgb(2, 1, &[0; 6]);
        let err = decode_rgb_png(&png, "a.png", Some((128, 128))).unwrap_err();
        assert_eq!(err.to_string(), "a.png: image is 2 x 1, expected 128 x 128");
        let err = decode_rgb_png(b"GIF89a....", "b.png", None).unwrap_err();
        assert!(matches!(err, DataError::Png { .. }), "{err}");
        let err = decode_rgb_png(&png[..png.len() / 2], "c.png", None).unwrap_err();
        assert!(matches!(err, DataError::Png { .. }), "{err}");
    }

    #[test]
    fn millimetre_depth() {
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, 2, 1);
        enc.set_color(ColorType::Grayscale);
        enc.set_depth(BitDepth::Sixteen);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&[0x03, 0xE8, 0x00, 0x00]).unwrap();
        w.finish().unwrap();
        let d = decode_depth_png(&out, "m.png", DepthEncoding::Millimetres16, None).unwrap();
        assert_eq!(d.metres, vec![1.0, 0.0]);
        let rgb = encode_rgb(1, 1, &[1, 2, 3]);
        let err = decode_depth_png(&rgb, "m.png", DepthEncoding::Millimetres16, None).unwrap_err();
        assert!(matches!(err, DataError::PngFormat { .. }), "{err}");
    }
}

//! JPEG colour images (how most RGB-D datasets and camera tools store the colour beside a 16-bit PNG
//! depth: Open3D's samples, Redwood, ScanNet, RealSense dumps), decoded to RGB with `zune-jpeg`.

use crate::data::{DataError, RgbImage};
use zune_jpeg::JpegDecoder;
use zune_jpeg::zune_core::bytestream::ZCursor;
use zune_jpeg::zune_core::colorspace::ColorSpace;
use zune_jpeg::zune_core::options::DecoderOptions;

/// The file extensions of a JPEG (compared without regard to case).
pub const JPEG_EXTENSIONS: [&str; 2] = ["jpg", "jpeg"];

/// The largest side accepted (a declared size beyond it is refused before any allocation).
const MAX_SIDE: usize = 16_384;

/// Decodes a JPEG (baseline or progressive; grey, YCbCr or CMYK) to 8-bit RGB; `file` names it in
/// errors.
pub fn decode_rgb_jpeg(bytes: &[u8], file: &str) -> Result<RgbImage, DataError> {
    let error = |reason: String| DataError::Jpeg { file: file.into(), reason };
    let options = DecoderOptions::default()
        .jpeg_set_out_colorspace(ColorSpace::RGB)
        .set_max_width(MAX_SIDE)
        .set_max_height(MAX_SIDE);
    let mut decoder = JpegDecoder::new_with_options(ZCursor::new(bytes), options);
    let data = decoder.decode().map_err(|e| error(format!("{e:?}")))?;
    let info = decoder.info().ok_or_else(|| error("no image header".into()))?;
    let (width, height) = (u32::from(info.width), u32::from(info.height));
    if data.len() != 3 * width as usize * height as usize {
        return Err(error(format!("{} bytes decoded for {width} x {height} RGB", data.len())));
    }
    Ok(RgbImage { width, height, data })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_solid_colour_decodes_to_it_and_garbage_is_named() {
        let image = decode_rgb_jpeg(include_bytes!("testdata/colour_4x4.jpg"), "c.jpg").unwrap();
        assert_eq!((image.width, image.height), (4, 4));
        for pixel in image.data.chunks_exact(3) {
            let off =
                pixel.iter().zip([200, 40, 30]).map(|(&a, b): (&u8, i32)| (i32::from(a) - b).abs());
            assert!(off.max().unwrap_or(0) <= 3, "{pixel:?}");
        }
        let err = decode_rgb_jpeg(b"\xff\xd8 not really", "bad.jpg").unwrap_err();
        assert!(err.to_string().starts_with("bad.jpg: not a readable JPEG image: "), "{err}");
        let truncated = &include_bytes!("testdata/colour_4x4.jpg")[..100];
        assert!(decode_rgb_jpeg(truncated, "cut.jpg").is_err());
    }
}

//! Contact sheets: the four cameras of chosen frames of an episode in one picture (cameras across,
//! frames down), for people to look at.

use crate::data::{Episode, RgbImage};

/// A sheet of `frames` of `episode`, every image scaled `scale` times (nearest neighbour), with a
/// 2-pixel white gap between images.
pub fn contact_sheet(episode: &Episode, frames: &[usize], scale: u32) -> RgbImage {
    let cameras = episode.frames.first().map_or(0, |f| f.cameras.len()) as u32;
    let side =
        episode.frames.first().and_then(|f| f.cameras.first()).map_or(0, |c| c.rgb.width) * scale;
    let gap = 2;
    let width = cameras * (side + gap) + gap;
    let height = frames.len() as u32 * (side + gap) + gap;
    let mut data = vec![255u8; (width * height * 3) as usize];
    for (row, &t) in frames.iter().enumerate() {
        let Some(frame) = episode.frames.get(t) else { continue };
        for (col, view) in frame.cameras.iter().enumerate() {
            let (x0, y0) = (gap + col as u32 * (side + gap), gap + row as u32 * (side + gap));
            for y in 0..side {
                for x in 0..side {
                    let src = ((y / scale) * view.rgb.width + x / scale) as usize;
                    let dst = (((y0 + y) * width + x0 + x) * 3) as usize;
                    data[dst..dst + 3].copy_from_slice(&view.rgb.pixel(src));
                }
            }
        }
    }
    RgbImage { width, height, data }
}

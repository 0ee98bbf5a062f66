//! What the point-cloud file readers (PLY, PCD) share: colour channels from integer or float storage,
//! the grey of points without colour, and the rule that points with a coordinate that is NaN or
//! infinite (how organized clouds mark pixels without a reading) are dropped, each kept point
//! remembering its index in the file.

use crate::data::{DataError, PointCloud};

/// The colour (on every channel) of points from a file that stores none.
pub const GREY: u8 = 128;

/// A colour channel stored as a float, taken as `0..1` (clamped; NaN is 0).
pub(crate) fn channel_from_float(v: f64) -> u8 {
    if v.is_nan() { 0 } else { (v.clamp(0.0, 1.0) * 255.0).round() as u8 }
}

/// A colour channel stored as an integer of `bits` bits: 8 bits as they are, 16 bits scaled down to 8
/// (`v >> 8`), wider ones clamped to `0..255`.
pub(crate) fn channel_from_int(v: i64, bits: u32) -> u8 {
    let v = if bits == 16 { v >> 8 } else { v };
    v.clamp(0, 255) as u8
}

/// The points of a cloud file, and how many of the file's points were dropped because a coordinate
/// is NaN or infinite.
#[derive(Clone, Debug, PartialEq)]
pub struct CloudFile {
    /// The kept points; `pixel` is `(0, index in the file)`.
    pub cloud: PointCloud,
    /// Points of the file that were dropped.
    pub dropped: usize,
}

/// Collects the points of a file in file order.
pub(crate) struct CloudBuilder {
    cloud: PointCloud,
    total: usize,
}

impl CloudBuilder {
    /// An empty builder with room for `capacity` points.
    pub(crate) fn with_capacity(capacity: usize) -> Self {
        let mut cloud = PointCloud::default();
        cloud.xyz.reserve(capacity);
        cloud.rgb.reserve(capacity);
        cloud.pixel.reserve(capacity);
        Self { cloud, total: 0 }
    }

    /// Adds the file's next point; it is kept if its position is finite in f32. Its pixel is
    /// `(0, index in the file)`.
    pub(crate) fn push(&mut self, xyz: [f64; 3], rgb: [u8; 3]) {
        let index = u32::try_from(self.total).unwrap_or(u32::MAX);
        self.total += 1;
        let p = xyz.map(|c| c as f32);
        if p.iter().all(|c| c.is_finite()) {
            self.cloud.xyz.push(p);
            self.cloud.rgb.push(rgb);
            self.cloud.pixel.push((0, index));
        }
    }

    /// The cloud, or an error naming `file` when no point is finite.
    pub(crate) fn finish(self, file: &str) -> Result<CloudFile, DataError> {
        if self.cloud.is_empty() {
            return Err(DataError::NoPoints { file: file.into(), total: self.total });
        }
        let dropped = self.total - self.cloud.len();
        Ok(CloudFile { cloud: self.cloud, dropped })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channels() {
        assert_eq!(channel_from_float(1.0), 255);
        assert_eq!(channel_from_float(0.5), 128);
        assert_eq!(channel_from_float(-3.0), 0);
        assert_eq!(channel_from_float(f64::NAN), 0);
        assert_eq!(channel_from_int(200, 8), 200);
        assert_eq!(channel_from_int(0xff00, 16), 255);
        assert_eq!(channel_from_int(300, 32), 255);
        assert_eq!(channel_from_int(-1, 8), 0);
    }

    #[test]
    fn non_finite_points_are_dropped_but_keep_their_neighbours_indices() {
        let mut b = CloudBuilder::with_capacity(3);
        b.push([0.0, 1.0, 2.0], [1, 2, 3]);
        b.push([f64::NAN, 0.0, 0.0], [4, 5, 6]);
        b.push([1e300, 0.0, 0.0], [4, 5, 6]);
        b.push([3.0, 4.0, 5.0], [7, 8, 9]);
        let CloudFile { cloud, dropped } = b.finish("a.pcd").unwrap();
        assert_eq!(dropped, 2);
        assert_eq!(cloud.xyz, vec![[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]]);
        assert_eq!(cloud.rgb, vec![[1, 2, 3], [7, 8, 9]]);
        assert_eq!(cloud.pixel, vec![(0, 0), (0, 3)]);
        let mut b = CloudBuilder::with_capacity(0);
        b.push([f64::INFINITY; 3], [0; 3]);
        let err = b.finish("b.ply").unwrap_err();
        assert_eq!(err.to_string(), "b.ply: no finite point (of 1 in the file)");
    }
}

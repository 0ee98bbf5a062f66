//! The fused, cropped point cloud of an observation: every camera's pixels unprojected to the world,
//! concatenated camera by camera in pixel order, and kept where they fall inside the scene bounds.

use super::{DataError, Observation};
use crate::geometry::{Point, SceneBounds};

/// Points with their colours and the pixel each came from.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PointCloud {
    /// World positions (metres).
    pub xyz: Vec<Point>,
    /// 8-bit colours.
    pub rgb: Vec<[u8; 3]>,
    /// For every point, its camera's index in the observation and its pixel index (row-major) in that
    /// camera's image: what a per-pixel feature map (the semantic branch) is gathered with.
    pub pixel: Vec<(u8, u32)>,
}

impl PointCloud {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.xyz.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.xyz.is_empty()
    }

    /// The points at `indices`, in that order.
    pub fn select(&self, indices: &[u32]) -> Self {
        let pick = |i: &u32| *i as usize;
        Self {
            xyz: indices.iter().map(|i| self.xyz[pick(i)]).collect(),
            rgb: indices.iter().map(|i| self.rgb[pick(i)]).collect(),
            pixel: indices.iter().map(|i| self.pixel[pick(i)]).collect(),
        }
    }

    /// The mean position, in f64.
    pub fn mean(&self) -> Option<[f64; 3]> {
        if self.xyz.is_empty() {
            return None;
        }
        let mut sum = [0.0f64; 3];
        for p in &self.xyz {
            for a in 0..3 {
                sum[a] += f64::from(p[a]);
            }
        }
        Some(sum.map(|s| s / self.xyz.len() as f64))
    }
}

impl Observation {
    /// The points of the cameras `cameras` (indices into `self.cameras`, in that order) inside `bounds`.
    /// Unprojection and cropping are done in f64, as RLBench's numpy pipeline does; positions are
    /// stored in f32. Pixels beyond the shorter of a view's depth and colour images are skipped.
    pub fn camera_points(&self, cameras: &[usize], bounds: &SceneBounds) -> PointCloud {
        let mut cloud = PointCloud::default();
        for &c in cameras {
            let Some(view) = self.cameras.get(c) else {
                continue;
            };
            let world = view.camera.unproject_depth(&view.depth.metres);
            for (i, (p, colour)) in world.into_iter().zip(view.rgb.data.chunks_exact(3)).enumerate()
            {
                if bounds.contains(p) {
                    cloud.xyz.push(p.map(|x| x as f32));
                    cloud.rgb.push([colour[0], colour[1], colour[2]]);
                    cloud.pixel.push((c as u8, i as u32));
                }
            }
        }
        cloud
    }

    /// All cameras' points inside `bounds`, or an error naming the observation when none are.
    pub fn point_cloud(&self, bounds: &SceneBounds) -> Result<PointCloud, DataError> {
        let all: Vec<usize> = (0..self.cameras.len()).collect();
        let cloud = self.camera_points(&all, bounds);
        if cloud.is_empty() {
            return Err(DataError::EmptyCloud {
                source_name: self.label.clone(),
                min: bounds.min,
                max: bounds.max,
                total: self.cameras.iter().map(|v| v.depth.metres.len()).sum(),
            });
        }
        Ok(cloud)
    }
}

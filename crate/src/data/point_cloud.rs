//! The fused, cropped point cloud of an observation: every camera's pixels unprojected to the world,
//! concatenated camera by camera in pixel order, and kept where they fall inside the scene bounds.
//! [`PointCloud::crop`] is the one crop and [`PointCloud::non_empty`] the one "no point inside" error;
//! the policy's preprocessing (`crate::policy::preprocess`) chains them with the down-sampling.

use super::{DataError, Observation};
use crate::geometry::{Point, SceneBounds};

/// One point before cropping: its world position in f64 (as RLBench's numpy pipeline unprojects),
/// its colour, and its camera's index and pixel (see [`PointCloud::pixel`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SourcePoint {
    /// World position (metres).
    pub xyz: [f64; 3],
    /// 8-bit colour.
    pub rgb: [u8; 3],
    /// Camera index and row-major pixel index.
    pub pixel: (u8, u32),
}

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

    /// The points of `points` inside `bounds`, in order, positions stored in f32. The one crop: the
    /// policy's preprocessing, training (after its perturbation) and [`Observation::camera_points`]
    /// all crop with it.
    pub fn crop(points: impl IntoIterator<Item = SourcePoint>, bounds: &SceneBounds) -> Self {
        let mut cloud = Self::default();
        for p in points {
            if bounds.contains(p.xyz) {
                cloud.xyz.push(p.xyz.map(|x| x as f32));
                cloud.rgb.push(p.rgb);
                cloud.pixel.push(p.pixel);
            }
        }
        cloud
    }

    /// Every point as a [`SourcePoint`] (positions widened to f64), ready to be cropped again.
    pub fn source_points(&self) -> impl Iterator<Item = SourcePoint> + '_ {
        (0..self.len()).map(|i| SourcePoint {
            xyz: self.xyz[i].map(f64::from),
            rgb: self.rgb[i],
            pixel: self.pixel[i],
        })
    }

    /// The cloud, or the error naming `source` when a crop to `bounds` of `total` points left none.
    pub fn non_empty(
        self,
        source: &str,
        bounds: &SceneBounds,
        total: usize,
    ) -> Result<Self, DataError> {
        if self.is_empty() {
            return Err(DataError::EmptyCloud {
                source_name: source.into(),
                min: bounds.min,
                max: bounds.max,
                total,
            });
        }
        Ok(self)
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
    /// Every pixel of the cameras `cameras` (indices into `self.cameras`, in that order) unprojected
    /// to the world in f64, camera by camera in pixel order. Pixels beyond the shorter of a view's
    /// depth and colour images are skipped.
    pub fn source_points<'a>(
        &'a self,
        cameras: &[usize],
    ) -> impl Iterator<Item = SourcePoint> + use<'a> {
        let views: Vec<(usize, &'a super::CameraView)> =
            cameras.iter().filter_map(|&c| self.cameras.get(c).map(|v| (c, v))).collect();
        views.into_iter().flat_map(|(c, view)| {
            let world = view.camera.unproject_depth(&view.depth.metres);
            world.into_iter().zip(view.rgb.data.chunks_exact(3)).enumerate().map(
                move |(i, (xyz, colour))| SourcePoint {
                    xyz,
                    rgb: [colour[0], colour[1], colour[2]],
                    pixel: (c as u8, i as u32),
                },
            )
        })
    }

    /// Number of depth pixels over all cameras (the points before cropping).
    pub fn pixel_count(&self) -> usize {
        self.cameras.iter().map(|v| v.depth.metres.len()).sum()
    }

    /// The points of the cameras `cameras` inside `bounds` (see [`Observation::source_points`]).
    pub fn camera_points(&self, cameras: &[usize], bounds: &SceneBounds) -> PointCloud {
        PointCloud::crop(self.source_points(cameras), bounds)
    }

    /// An error naming the observation when it has no camera views (a frame whose images were not
    /// decoded).
    pub fn require_images(&self) -> Result<(), DataError> {
        if self.cameras.is_empty() {
            return Err(DataError::NoImages { source_name: self.label.clone() });
        }
        Ok(())
    }

    /// All cameras' points inside `bounds`, or an error naming the observation when none are (or it
    /// has no camera views).
    pub fn point_cloud(&self, bounds: &SceneBounds) -> Result<PointCloud, DataError> {
        self.require_images()?;
        let all: Vec<usize> = (0..self.cameras.len()).collect();
        self.camera_points(&all, bounds).non_empty(&self.label, bounds, self.pixel_count())
    }
}

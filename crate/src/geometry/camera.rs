//! Pinhole cameras and depth unprojection.
//!
//! RLBench (PyRep) stores intrinsics with **negative** focal lengths, `fx = fy = -res / (2 tan(fov / 2))`,
//! and camera-to-world extrinsics whose camera frame matches that sign. The usual convention (OpenCV,
//! Open3D) has positive focal lengths. Both unproject with the same formula,
//! `((u - cx) z / fx, (v - cy) z / fy, z)`, then `world = extrinsics * camera point`; a camera can be
//! converted from one convention to the other without changing a single world point.

use nalgebra::{Matrix4, Vector4};
use serde::{Deserialize, Serialize};

/// The sign convention of the focal lengths.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FocalConvention {
    /// RLBench / PyRep: `fx, fy < 0`.
    Negative,
    /// OpenCV / Open3D: `fx, fy > 0`, camera x to the right and y down in the image.
    Positive,
}

/// Pinhole intrinsics in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PinholeIntrinsics {
    /// Focal length along image columns (negative in RLBench).
    pub fx: f64,
    /// Focal length along image rows (negative in RLBench).
    pub fy: f64,
    /// Principal point, column.
    pub cx: f64,
    /// Principal point, row.
    pub cy: f64,
}

impl PinholeIntrinsics {
    /// Reads a 3 x 3 matrix `[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]` (row-major).
    pub fn from_matrix(k: &[[f64; 3]; 3]) -> Self {
        Self { fx: k[0][0], fy: k[1][1], cx: k[0][2], cy: k[1][2] }
    }

    /// The 3 x 3 matrix, row-major.
    pub fn to_matrix(&self) -> [[f64; 3]; 3] {
        [[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]]
    }

    /// A square-pixel camera of `width x height` with the given vertical = horizontal field of view,
    /// principal point at the image centre, as RLBench builds it for square images.
    pub fn from_fov(width: u32, height: u32, fov_rad: f64, convention: FocalConvention) -> Self {
        let res = f64::from(width.max(height));
        let magnitude = res / (2.0 * (fov_rad / 2.0).tan());
        let f = match convention {
            FocalConvention::Negative => -magnitude,
            FocalConvention::Positive => magnitude,
        };
        Self { fx: f, fy: f, cx: f64::from(width) / 2.0, cy: f64::from(height) / 2.0 }
    }

    /// Which sign convention these focal lengths follow (by the sign of `fx`).
    pub fn convention(&self) -> FocalConvention {
        if self.fx < 0.0 { FocalConvention::Negative } else { FocalConvention::Positive }
    }

    /// The camera-frame point seen at pixel (column `u`, row `v`) at depth `z`.
    #[inline]
    pub fn unproject(&self, u: f64, v: f64, z: f64) -> [f64; 3] {
        [(u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z]
    }

    /// The pixel (column, row) and depth of a camera-frame point.
    #[inline]
    pub fn project(&self, p: [f64; 3]) -> (f64, f64, f64) {
        (p[0] * self.fx / p[2] + self.cx, p[1] * self.fy / p[2] + self.cy, p[2])
    }
}

/// A calibrated camera: image size, intrinsics, and the camera-to-world pose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Image width in pixels (columns).
    pub width: u32,
    /// Image height in pixels (rows).
    pub height: u32,
    /// Pinhole intrinsics.
    pub intrinsics: PinholeIntrinsics,
    /// Camera-to-world transform, row-major 4 x 4.
    pub extrinsics: [[f64; 4]; 4],
}

impl Camera {
    /// The extrinsics as a matrix.
    pub fn extrinsics_matrix(&self) -> Matrix4<f64> {
        let e = &self.extrinsics;
        Matrix4::from_fn(|r, c| e[r][c])
    }

    /// The same camera in the other focal-length convention: focal lengths negated and the camera
    /// frame turned 180 degrees about its optical axis, so every pixel still sees the same world point.
    pub fn with_convention(&self, convention: FocalConvention) -> Self {
        if self.intrinsics.convention() == convention {
            return self.clone();
        }
        let flip = Matrix4::from_diagonal(&Vector4::new(-1.0, -1.0, 1.0, 1.0));
        let e = self.extrinsics_matrix() * flip;
        Self {
            width: self.width,
            height: self.height,
            intrinsics: PinholeIntrinsics {
                fx: -self.intrinsics.fx,
                fy: -self.intrinsics.fy,
                ..self.intrinsics
            },
            extrinsics: std::array::from_fn(|r| std::array::from_fn(|c| e[(r, c)])),
        }
    }

    /// The world point seen at pixel (`u`, `v`) at metric depth `z`.
    #[inline]
    pub fn pixel_to_world(&self, u: f64, v: f64, z: f64) -> [f64; 3] {
        let c = self.intrinsics.unproject(u, v, z);
        let e = &self.extrinsics;
        std::array::from_fn(|r| e[r][0] * c[0] + e[r][1] * c[1] + e[r][2] * c[2] + e[r][3])
    }

    /// Unprojects a metric depth image (row-major, `height x width`) to world points, one per pixel,
    /// in pixel order (row by row). Pixel `(u, v)` is looked up at its integer coordinates, as PyRep does.
    ///
    /// # Shapes
    /// `depth: [H * W]` metres -> `[H * W]` world points (metres).
    pub fn unproject_depth(&self, depth: &[f32]) -> Vec<[f64; 3]> {
        let width = self.width.max(1) as usize;
        depth
            .iter()
            .enumerate()
            .map(|(i, &z)| {
                let (v, u) = (i / width, i % width);
                self.pixel_to_world(u as f64, v as f64, f64::from(z))
            })
            .collect()
    }

    /// The world-to-camera transform, for projecting world points into this camera.
    pub fn world_to_camera(&self) -> Option<Matrix4<f64>> {
        self.extrinsics_matrix().try_inverse()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rlbench_front() -> Camera {
        Camera {
            width: 128,
            height: 128,
            intrinsics: PinholeIntrinsics { fx: -175.838_56, fy: -175.838_56, cx: 64.0, cy: 64.0 },
            extrinsics: [
                [0.0, -0.42262, -0.90631, 1.35],
                [-1.0, 0.0, 0.0, 0.0],
                [0.0, 0.90631, -0.42262, 1.58],
                [0.0, 0.0, 0.0, 1.0],
            ],
        }
    }

    #[test]
    fn fov_gives_rlbench_focal_length() {
        // RLBench's front camera: 40 degrees field of view at 128 px.
        let k =
            PinholeIntrinsics::from_fov(128, 128, 40f64.to_radians(), FocalConvention::Negative);
        assert!((k.fx + 175.838_56).abs() < 1e-4, "{}", k.fx);
        assert_eq!((k.cx, k.cy), (64.0, 64.0));
        let p =
            PinholeIntrinsics::from_fov(128, 128, 40f64.to_radians(), FocalConvention::Positive);
        assert!((p.fx - 175.838_56).abs() < 1e-4);
    }

    #[test]
    fn project_inverts_unproject() {
        let k = rlbench_front().intrinsics;
        let p = k.unproject(10.0, 100.0, 1.7);
        let (u, v, z) = k.project(p);
        assert!((u - 10.0).abs() < 1e-9 && (v - 100.0).abs() < 1e-9 && (z - 1.7).abs() < 1e-12);
    }

    #[test]
    fn both_conventions_see_the_same_world_points() {
        let neg = rlbench_front();
        let pos = neg.with_convention(FocalConvention::Positive);
        assert!(pos.intrinsics.fx > 0.0);
        for (u, v, z) in [(0.0, 0.0, 1.0), (127.0, 3.0, 2.5), (64.0, 64.0, 0.8)] {
            let a = neg.pixel_to_world(u, v, z);
            let b = pos.pixel_to_world(u, v, z);
            for i in 0..3 {
                assert!((a[i] - b[i]).abs() < 1e-12, "{a:?} vs {b:?}");
            }
        }
        assert_eq!(pos.with_convention(FocalConvention::Negative), neg);
    }

    #[test]
    fn centre_pixel_lies_on_the_optical_axis() {
        let cam = rlbench_front();
        let p = cam.pixel_to_world(64.0, 64.0, 1.0);
        // The optical axis is the third column of the rotation.
        let expected = [1.35 - 0.90631, 0.0, 1.58 - 0.42262];
        for i in 0..3 {
            assert!((p[i] - expected[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn unproject_depth_keeps_pixel_order() {
        let mut cam = rlbench_front();
        cam.width = 3;
        cam.height = 2;
        let depth = [1.0, 1.1, 1.2, 1.3, 1.4, 1.5];
        let pts = cam.unproject_depth(&depth);
        assert_eq!(pts.len(), 6);
        assert_eq!(pts[5], cam.pixel_to_world(2.0, 1.0, 1.5_f32.into()));
        assert_eq!(pts[1], cam.pixel_to_world(1.0, 0.0, 1.1_f32.into()));
    }
}

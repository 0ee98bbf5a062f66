//! Geometry of the policy's input and output: cameras and unprojection, scene bounds, the point
//! samplers and neighbour searches the network calls (as index computations in plain Rust), and poses
//! with the rotation bins of the action.

pub mod ball_query;
pub mod bounds;
pub mod camera;
pub mod fps;
mod fps_tree;
pub mod normals;
pub mod pose;
pub mod rotation_bins;
pub mod three_nn;

pub use ball_query::ball_query;
pub use bounds::SceneBounds;
pub use camera::{Camera, FocalConvention, PinholeIntrinsics};
pub use fps::{farthest_point_sample, farthest_point_sample_brute_force};
pub use normals::pixel_normal;
pub use pose::{Pose, Quaternion};
pub use rotation_bins::{ROTATION_BINS, ROTATION_RESOLUTION_DEG, RotationBins};
pub use three_nn::{ThreeNearest, three_nearest};

/// A point in 3-D, as the network sees it (metres or normalized units, by context).
pub type Point = [f32; 3];

/// The squared distance of the authors' kernels as the parity fixtures define it:
/// `((dx*dx) + (dy*dy)) + (dz*dz)` in float32, in this order (Rust does not fuse it into
/// multiply-adds), so that ties and radius tests decide the same way on every platform.
#[inline(always)]
pub fn squared_distance(a: &Point, b: &Point) -> f32 {
    let dx = a[0] - b[0];
    let dy = a[1] - b[1];
    let dz = a[2] - b[2];
    dx * dx + dy * dy + dz * dz
}

//! Instance transforms for the view's solids, from world-frame numbers: a ball per point, a rod per
//! line segment (bounds edges, votes, the gripper's path), a box per gripper part, a shaft and a
//! cone for an arrow. three-d's unit meshes are a sphere of
//! radius 1, a cube `[-1, 1]^3` and a cylinder along x over `[0, 1]` of radius 1.

use sgrv2::geometry::{Pose, Quaternion};
use sgrv2::sim::robot::gripper_boxes;
use sgrv2::sim::scene::{Gripper, MAX_GAP};
use three_d::{InnerSpace, Mat3, Mat4, Srgba, Vec3};

/// The finger gap drawn for a closed gripper (the fingers stay visible).
const CLOSED_GAP: f64 = 0.012;

fn vec3(p: [f64; 3]) -> Vec3 {
    Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)
}

/// One ball of `radius` at each point.
///
/// # Shapes
/// `xyz: [N * 3]` -> `N` transforms
pub fn balls(xyz: &[f32], radius: f32) -> Vec<Mat4> {
    xyz.chunks_exact(3)
        .map(|p| Mat4::from_translation(Vec3::new(p[0], p[1], p[2])) * Mat4::from_scale(radius))
        .collect()
}

/// A rod of `radius` from `a` to `b`, or `None` when they coincide.
pub fn rod(a: Vec3, b: Vec3, radius: f32) -> Option<Mat4> {
    let d = b - a;
    let length = d.magnitude();
    if length.is_nan() || length <= 1e-6 {
        return None;
    }
    let x = d / length;
    let helper = if x.z.abs() < 0.9 { Vec3::unit_z() } else { Vec3::unit_x() };
    let y = x.cross(helper).normalize();
    let z = x.cross(y);
    let rotation = Mat4::from(Mat3::from_cols(x, y, z));
    Some(Mat4::from_translation(a) * rotation * Mat4::from_nonuniform_scale(length, radius, radius))
}

/// Rods along segments given as `[ax, ay, az, bx, by, bz]` sixes.
///
/// # Shapes
/// `segments: [M * 6]` -> up to `M` transforms
pub fn rods(segments: &[f32], radius: f32) -> Vec<Mat4> {
    segments
        .chunks_exact(6)
        .filter_map(|s| rod(Vec3::new(s[0], s[1], s[2]), Vec3::new(s[3], s[4], s[5]), radius))
        .collect()
}

/// The segments joining consecutive points of a path.
///
/// # Shapes
/// `xyz: [P * 3]` -> `[(P - 1) * 6]` (empty for fewer than 2 points)
pub fn polyline(xyz: &[f32]) -> Vec<f32> {
    let points: Vec<&[f32]> = xyz.chunks_exact(3).collect();
    points.windows(2).flat_map(|w| w[0].iter().chain(w[1]).copied()).collect()
}

/// An arrow of `length` from `from` along `direction` (any length but zero): its shaft (a rod) and
/// its head (a cone, for three-d's unit cone along x over `[0, 1]`), or `None` for a zero direction.
pub fn arrow(from: [f64; 3], direction: [f64; 3], length: f32) -> Option<[Mat4; 2]> {
    let d = vec3(direction);
    if d.magnitude().is_nan() || d.magnitude() <= 1e-9 {
        return None;
    }
    let d = d.normalize();
    let a = vec3(from);
    let neck = a + d * (length * 0.75);
    let shaft = rod(a, neck, 0.004)?;
    let head = rod(neck, a + d * length, 0.012)?;
    Some([shaft, head])
}

/// The 12 edges of the box `min .. max` as segments.
pub fn box_edges(min: [f64; 3], max: [f64; 3]) -> Vec<f32> {
    let corner =
        |i: usize| [0, 1, 2].map(|a| if i >> a & 1 == 1 { max[a] as f32 } else { min[a] as f32 });
    let mut segments = Vec::with_capacity(72);
    for i in 0..8 {
        for a in 0..3 {
            let j = i | (1 << a);
            if j != i {
                segments.extend(corner(i));
                segments.extend(corner(j));
            }
        }
    }
    segments
}

/// A gripper pose as the page sends it: `[x, y, z, qx, qy, qz, qw, open]`.
pub fn gripper_from(values: &[f64]) -> Option<Gripper> {
    let [x, y, z, qx, qy, qz, qw, open] = *values else {
        return None;
    };
    let open = open > 0.5;
    Some(Gripper {
        pose: Pose { position: [x, y, z], rotation: Quaternion([qx, qy, qz, qw]) },
        open,
        gap: if open { MAX_GAP } else { CLOSED_GAP },
    })
}

/// The gripper's hand and two fingers as box transforms, with the suite's own dimensions.
pub fn gripper_parts(gripper: &Gripper) -> Vec<Mat4> {
    gripper_boxes(gripper)
        .iter()
        .map(|b| {
            let col = |c: usize| {
                Vec3::new(b.axes[(0, c)] as f32, b.axes[(1, c)] as f32, b.axes[(2, c)] as f32)
            };
            Mat4::from_translation(vec3([b.centre.x, b.centre.y, b.centre.z]))
                * Mat4::from(Mat3::from_cols(col(0), col(1), col(2)))
                * Mat4::from_nonuniform_scale(b.half.x as f32, b.half.y as f32, b.half.z as f32)
        })
        .collect()
}

/// The gripper's approach axis as a rod from 6 cm behind the tip to the tip, so its direction reads
/// at a glance.
pub fn approach_axis(gripper: &Gripper) -> Option<Mat4> {
    let tip = vec3(gripper.pose.position);
    let r = gripper.pose.rotation.to_matrix();
    let z = Vec3::new(r[0][2] as f32, r[1][2] as f32, r[2][2] as f32);
    rod(tip - z * 0.12, tip, 0.003)
}

/// 8-bit RGB triples as three-d colours.
///
/// # Shapes
/// `rgb: [N * 3]` -> `N` colours
pub fn colours(rgb: &[u8]) -> Vec<Srgba> {
    rgb.chunks_exact(3).map(|c| Srgba::new(c[0], c[1], c[2], 255)).collect()
}

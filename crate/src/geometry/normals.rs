//! Surface normals of a depth image's points, from the pixel's neighbours in the image: the dense
//! local geometry of the full-resolution image (a 5 cm cube covers about a hundred pixels of a
//! 128 x 128 camera) carried to each of the few points the network samples (about 8 of 1,024 lie
//! on such a cube).

use super::Camera;

/// The largest step (metres) from a pixel's point to a neighbour's for both to lie on one surface.
pub const SAME_SURFACE_STEP: f64 = 0.05;

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The unit normal (world frame) of the surface seen at row-major pixel `pixel` of `depth`
/// (metres, `camera.height x camera.width`), turned towards the camera; `[0, 0, 0]` where the
/// pixel has no neighbour on its own surface along one of the image's axes.
///
/// Along each axis the tangent is the step to the nearer of the two neighbours (so at an object's
/// edge it follows the object, not the jump to what lies behind it), at most
/// [`SAME_SURFACE_STEP`] long.
pub fn pixel_normal(camera: &Camera, depth: &[f32], pixel: usize) -> [f64; 3] {
    let width = camera.width.max(1) as usize;
    let height = depth.len() / width;
    let (v, u) = (pixel / width, pixel % width);
    if v >= height {
        return [0.0; 3];
    }
    let point = |u: usize, v: usize| {
        let z = f64::from(depth[v * width + u]);
        (z.is_finite() && z > 0.0).then(|| camera.pixel_to_world(u as f64, v as f64, z))
    };
    let Some(here) = point(u, v) else {
        return [0.0; 3];
    };
    let tangent = |before: Option<[f64; 3]>, after: Option<[f64; 3]>| {
        let steps = [after.map(|p| sub(p, here)), before.map(|p| sub(here, p))];
        steps
            .into_iter()
            .flatten()
            .map(|t| (dot(t, t), t))
            .filter(|(len2, _)| *len2 > 0.0 && *len2 <= SAME_SURFACE_STEP * SAME_SURFACE_STEP)
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, t)| t)
    };
    let along_u = tangent(
        u.checked_sub(1).and_then(|l| point(l, v)),
        (u + 1 < width).then(|| point(u + 1, v)).flatten(),
    );
    let along_v = tangent(
        v.checked_sub(1).and_then(|t| point(u, t)),
        (v + 1 < height).then(|| point(u, v + 1)).flatten(),
    );
    let (Some(a), Some(b)) = (along_u, along_v) else {
        return [0.0; 3];
    };
    let n = cross(a, b);
    let len = dot(n, n).sqrt();
    if len <= 0.0 || !len.is_finite() {
        return [0.0; 3];
    }
    let eye = std::array::from_fn(|r| camera.extrinsics[r][3]);
    let sign = if dot(n, sub(eye, here)) < 0.0 { -1.0 } else { 1.0 };
    n.map(|c| sign * c / len)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::PinholeIntrinsics;

    /// A camera 1 m above the origin looking straight down (RLBench's negative focal lengths).
    fn down_camera(size: u32) -> Camera {
        let f = -f64::from(size);
        Camera {
            width: size,
            height: size,
            intrinsics: PinholeIntrinsics {
                fx: f,
                fy: f,
                cx: f64::from(size) / 2.0,
                cy: f64::from(size) / 2.0,
            },
            extrinsics: [
                [1.0, 0.0, 0.0, 0.0],
                [0.0, -1.0, 0.0, 0.0],
                [0.0, 0.0, -1.0, 1.0],
                [0.0, 0.0, 0.0, 1.0],
            ],
        }
    }

    #[test]
    fn a_flat_floor_faces_the_camera_and_a_box_top_too() {
        let camera = down_camera(32);
        let mut depth = vec![1.0f32; 32 * 32];
        // A box 10 cm tall under pixels 10..20 x 10..20.
        for v in 10..20 {
            for u in 10..20 {
                depth[v * 32 + u] = 0.9;
            }
        }
        for pixel in [0, 5 * 32 + 5, 15 * 32 + 15, 10 * 32 + 10, 19 * 32 + 19, 31 * 32 + 31] {
            let n = pixel_normal(&camera, &depth, pixel);
            assert!((n[2] - 1.0).abs() < 1e-9 && n[0].abs() < 1e-9, "pixel {pixel}: {n:?}");
        }
    }

    #[test]
    fn a_slope_tilts_the_normal_and_a_lone_pixel_has_none() {
        let camera = down_camera(32);
        // A plane z = 0.5 x seen from above: the normal is (-0.5, 0, 1) normalized. Each pixel's
        // depth is where its ray from the eye (0, 0, 1) meets the plane.
        let depth: Vec<f32> = (0..32 * 32)
            .map(|i| {
                let at_one = camera.pixel_to_world((i % 32) as f64, (i / 32) as f64, 1.0);
                let ray = [at_one[0], at_one[1], at_one[2] - 1.0];
                (1.0 / (0.5 * ray[0] - ray[2])) as f32
            })
            .collect();
        let n = pixel_normal(&camera, &depth, 16 * 32 + 16);
        let expected = [-0.5 / 1.25f64.sqrt(), 0.0, 1.0 / 1.25f64.sqrt()];
        assert!((0..3).all(|a| (n[a] - expected[a]).abs() < 1e-3), "{n:?}");
        let mut lone = vec![1.0f32; 32 * 32];
        lone[16 * 32 + 16] = 0.5;
        assert_eq!(pixel_normal(&camera, &lone, 16 * 32 + 16), [0.0; 3]);
        lone[16 * 32 + 16] = 0.0;
        assert_eq!(pixel_normal(&camera, &lone, 16 * 32 + 16), [0.0; 3]);
    }
}

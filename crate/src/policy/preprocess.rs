//! The one preprocessing step between an observation and the network, for inference and training
//! alike: crop the points to the workspace bounds (after training's perturbation, when there is one),
//! down-sample them (FPS, then a seeded random subset, as the authors do), and normalize positions to
//! the bounds' `[-1, 1]` cube and colours to `[-1, 1]`; each sampled point's surface normal is read
//! from its camera's depth image.

use crate::data::{DataError, Observation, PointCloud, PointSampling, SourcePoint};
use crate::geometry::{SceneBounds, pixel_normal};

/// Where the points come from.
#[derive(Clone, Copy, Debug)]
pub enum PointSource<'a> {
    /// Every camera of an observation, unprojected in f64.
    Observation(&'a Observation),
    /// Some cameras of an observation (indices into its `cameras`), unprojected in f64.
    Cameras {
        /// The observation.
        obs: &'a Observation,
        /// Which of its cameras.
        cameras: &'a [usize],
    },
    /// A world-frame cloud (a scan: PLY, PCD, or fused RGB-D); `source` names it in errors.
    Cloud {
        /// The points.
        cloud: &'a PointCloud,
        /// The file or drop it came from.
        source: &'a str,
    },
}

/// What training changes on the way in; the default changes nothing (inference).
#[derive(Clone, Copy, Default)]
pub struct Perturb<'a> {
    /// Moves every point before the crop (the SE(3) perturbation about the keyframe): a rigid
    /// motion, whose rotation turns the normals too.
    pub move_point: Option<&'a dyn Fn([f64; 3]) -> [f64; 3]>,
    /// Sets every colour to 0 (the authors' colour drop).
    pub drop_colour: bool,
}

/// The network's points: the sampled cloud (world metres, after any perturbation) and its
/// normalized arrays.
#[derive(Clone, Debug, PartialEq)]
pub struct NetworkPoints {
    /// The sampled points, in the world frame (the viewer draws these).
    pub cloud: PointCloud,
    /// `[N, 3]` positions normalized to the bounds.
    pub xyz: Vec<f32>,
    /// `[N, 3]` colours in `[-1, 1]` (0 when dropped).
    pub rgb: Vec<f32>,
    /// `[N, 3]` unit surface normals in the frame of `cloud` (`geometry::pixel_normal`); zero
    /// where the depth image does not give one, and for a cloud that came without its images.
    pub normal: Vec<f32>,
}

/// The cameras `cameras` of `obs`, moved by `moved` and cropped to `bounds`; the error names the
/// observation when no point is inside (or it has no images).
fn crop_cameras(
    obs: &Observation,
    cameras: &[usize],
    bounds: &SceneBounds,
    moved: impl FnMut(SourcePoint) -> SourcePoint,
) -> Result<PointCloud, DataError> {
    obs.require_images()?;
    let pixels = cameras.iter().filter_map(|&c| obs.cameras.get(c)).map(|v| v.depth.metres.len());
    let total = pixels.sum();
    PointCloud::crop(obs.source_points(cameras).map(moved), bounds)
        .non_empty(&obs.label, bounds, total)
}

/// Crops `source` to `bounds` (after `perturb` moves the points), samples `sampling.points` of them
/// and normalizes them; the error names the source when no point is inside.
///
/// # Shapes
/// `source: [M points]` -> `xyz, rgb, normal: [sampling.points * 3]`, `cloud: [sampling.points]`.
pub fn preprocess(
    source: PointSource<'_>,
    bounds: &SceneBounds,
    sampling: &PointSampling,
    perturb: Perturb<'_>,
) -> Result<NetworkPoints, DataError> {
    let moved = |mut p: SourcePoint| {
        if let Some(move_point) = perturb.move_point {
            p.xyz = move_point(p.xyz);
        }
        p
    };
    let cropped = match source {
        PointSource::Observation(obs) => {
            let all: Vec<usize> = (0..obs.cameras.len()).collect();
            crop_cameras(obs, &all, bounds, moved)?
        }
        PointSource::Cameras { obs, cameras } => crop_cameras(obs, cameras, bounds, moved)?,
        PointSource::Cloud { cloud, source } => PointCloud::crop(
            cloud.source_points().map(moved),
            bounds,
        )
        .non_empty(source, bounds, cloud.len())?,
    };
    let cloud = cropped.select(&sampling.sample(&cropped.xyz));
    let xyz = cloud.xyz.iter().flat_map(|p| bounds.normalize(p.map(f64::from))).collect();
    let rgb = cloud
        .rgb
        .iter()
        .flatten()
        .map(|&c| if perturb.drop_colour { 0.0 } else { f32::from(c) / 255.0 * 2.0 - 1.0 })
        .collect();
    let normal = sampled_normals(source, &cloud, perturb);
    Ok(NetworkPoints { cloud, xyz, rgb, normal })
}

/// `[N * 3]` the surface normal of each point of `cloud` (sampled from `source`) at its pixel,
/// turned by the rotation of `perturb`'s motion; zeros for a cloud without its images.
fn sampled_normals(source: PointSource<'_>, cloud: &PointCloud, perturb: Perturb<'_>) -> Vec<f32> {
    let obs = match source {
        PointSource::Observation(obs) | PointSource::Cameras { obs, .. } => Some(obs),
        PointSource::Cloud { .. } => None,
    };
    let turn = |n: [f64; 3]| match perturb.move_point {
        Some(move_point) => {
            let (origin, tip) = (move_point([0.0; 3]), move_point(n));
            std::array::from_fn(|a| tip[a] - origin[a])
        }
        None => n,
    };
    cloud
        .pixel
        .iter()
        .flat_map(|&(camera, pixel)| {
            let view = obs.and_then(|o| o.cameras.get(usize::from(camera)));
            let n =
                view.map_or([0.0; 3], |v| pixel_normal(&v.camera, &v.depth.metres, pixel as usize));
            if n == [0.0; 3] { [0.0; 3] } else { turn(n).map(|c| c as f32) }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{CameraView, DepthImage, RgbImage};
    use crate::geometry::{Camera, PinholeIntrinsics, Pose, Quaternion};

    /// `n` points on a line through the RLBench workspace, coloured by their index.
    fn line_cloud(n: usize) -> PointCloud {
        let b = SceneBounds::RLBENCH;
        let mut cloud = PointCloud::default();
        for i in 0..n {
            let t = (i as f64 + 0.5) / n as f64;
            cloud.xyz.push(std::array::from_fn(|a| (b.min[a] + t * (b.max[a] - b.min[a])) as f32));
            cloud.rgb.push([i as u8, 255, 0]);
            cloud.pixel.push((0, i as u32));
        }
        cloud
    }

    #[test]
    fn crops_samples_and_normalizes() {
        let cloud = line_cloud(100);
        let source = PointSource::Cloud { cloud: &cloud, source: "line.ply" };
        let sampling = PointSampling::deterministic(16);
        let points =
            preprocess(source, &SceneBounds::RLBENCH, &sampling, Perturb::default()).unwrap();
        assert_eq!(points.cloud.len(), 16);
        assert_eq!((points.xyz.len(), points.rgb.len(), points.normal.len()), (48, 48, 48));
        assert!(points.normal.iter().all(|&c| c == 0.0), "a cloud without images has no normals");
        assert!(points.xyz.iter().all(|x| (-1.0..=1.0).contains(x)), "{:?}", points.xyz);
        assert!(points.rgb.chunks(3).all(|c| c[1] == 1.0 && c[2] == -1.0));
        let back = SceneBounds::RLBENCH.normalize(points.cloud.xyz[0].map(f64::from));
        assert_eq!(&points.xyz[..3], &back);
    }

    /// A camera 0.6 m above (0.2, 0, 1.0) looking straight down on the plane z = 1 + 0.5 (x - 0.2).
    fn slope_observation() -> Observation {
        let size = 32u32;
        let camera = Camera {
            width: size,
            height: size,
            intrinsics: PinholeIntrinsics { fx: -40.0, fy: -40.0, cx: 16.0, cy: 16.0 },
            extrinsics: [
                [1.0, 0.0, 0.0, 0.2],
                [0.0, -1.0, 0.0, 0.0],
                [0.0, 0.0, -1.0, 1.6],
                [0.0, 0.0, 0.0, 1.0],
            ],
        };
        let metres = (0..size * size)
            .map(|i| {
                let at_one = camera.pixel_to_world(f64::from(i % size), f64::from(i / size), 1.0);
                let ray = [at_one[0] - 0.2, at_one[1], at_one[2] - 1.6];
                // 1.6 + d ray_z = 1 + 0.5 d ray_x.
                (0.6 / (0.5 * ray[0] - ray[2])) as f32
            })
            .collect();
        Observation {
            label: "slope".into(),
            cameras: vec![CameraView {
                name: "front".into(),
                camera,
                near: 0.01,
                far: 4.0,
                rgb: RgbImage {
                    width: size,
                    height: size,
                    data: vec![128; (size * size * 3) as usize],
                },
                depth: DepthImage { width: size, height: size, metres },
            }],
            gripper_pose: Pose { position: [0.0, 0.0, 1.2], rotation: Quaternion::IDENTITY },
            gripper_open: 1.0,
            gripper_joint_positions: [0.04; 2],
            joint_positions: Vec::new(),
            joint_velocities: Vec::new(),
            ignore_collisions: false,
            task_low_dim_state: Vec::new(),
        }
    }

    #[test]
    fn normals_come_from_the_depth_image_and_turn_with_the_points() {
        let obs = slope_observation();
        let sampling = PointSampling::deterministic(16);
        let bounds = SceneBounds::RLBENCH;
        let source = PointSource::Observation(&obs);
        let points = preprocess(source, &bounds, &sampling, Perturb::default()).unwrap();
        let k = 1.25f32.sqrt();
        let close = |n: &[f32], e: [f32; 3]| (0..3).all(|a| (n[a] - e[a]).abs() < 1e-3);
        // Some points lie on the image's rim, where one neighbour still gives the tangent.
        assert!(
            points.normal.chunks(3).all(|n| close(n, [-0.5 / k, 0.0, 1.0 / k])),
            "{:?}",
            points.normal
        );
        // A quarter turn about the vertical through (0.2, 0): x -> y, y -> -x.
        let turn = |p: [f64; 3]| [0.2 - p[1], p[0] - 0.2, p[2]];
        let perturb = Perturb { move_point: Some(&turn), drop_colour: false };
        let turned = preprocess(source, &bounds, &sampling, perturb).unwrap();
        assert!(
            turned.normal.chunks(3).all(|n| close(n, [0.0, -0.5 / k, 1.0 / k])),
            "{:?}",
            turned.normal
        );
    }

    #[test]
    fn training_moves_points_before_the_crop_and_drops_colour() {
        let cloud = line_cloud(100);
        let source = PointSource::Cloud { cloud: &cloud, source: "line.ply" };
        let sampling = PointSampling::deterministic(8);
        let bounds = SceneBounds::RLBENCH;
        // Half the line moved out of the workspace: only the other half is sampled.
        let half_out = |p: [f64; 3]| if p[0] > bounds.centre()[0] { [9.0, p[1], p[2]] } else { p };
        let perturb = Perturb { move_point: Some(&half_out), drop_colour: true };
        let points = preprocess(source, &bounds, &sampling, perturb).unwrap();
        assert!(points.cloud.xyz.iter().all(|p| f64::from(p[0]) <= bounds.centre()[0]));
        assert!(points.rgb.iter().all(|&c| c == 0.0));
        // Everything moved out: the error names the source and the count.
        let away = |p: [f64; 3]| [p[0] + 10.0, p[1], p[2]];
        let perturb = Perturb { move_point: Some(&away), drop_colour: false };
        let err = preprocess(source, &bounds, &sampling, perturb).unwrap_err().to_string();
        assert!(
            err.starts_with("line.ply: no points inside") && err.contains("of 100 points"),
            "{err}"
        );
    }
}

//! One RGB-D scan — a colour PNG, a depth PNG and a camera JSON ([`super::camera_json`]) — as an
//! [`Observation`] with one camera view, and its points.
//!
//! - Colour: 8-bit RGB, RGBA or grey PNG (16-bit is reduced to 8).
//! - Depth: a 16-bit grey PNG of `depth_scale` units per metre (default 1000: millimetres), 0 meaning
//!   "no reading"; or, with `"depth_encoding": "rlbench"`, RLBench's 24-bit RGB encoding between the
//!   JSON's `near` and `far`.
//! - The colour image, the depth image and the JSON's `width` x `height` must all agree; depth pixel
//!   `(u, v)` is the colour pixel `(u, v)` (registered depth, as RGB-D cameras deliver it aligned).
//!
//! A scan has no robot: the observation gets neutral proprioception — gripper open (`1.0`, fingers
//! at [`FINGER_JOINT_MAX`]), no arm joints, `ignore_collisions` true (the importer's default for RLBench
//! pickles without the flag) — and a placeholder gripper pose, the identity rotation at the centre
//! of [`SceneBounds::RLBENCH`]. The network reads none of that but the gripper state.
//!
//! **Pixels without a reading.** [`Observation::point_cloud`] unprojects every pixel, so a depth of 0
//! would become a point at the camera's centre (kept whenever the camera lies inside the bounds). Take
//! a scan's points with [`rgbd_points`], which drops them.

use super::camera_json::{ScanDepth, parse_camera_json};
use super::import_scan::has_extension;
use super::jpeg::{JPEG_EXTENSIONS, decode_rgb_jpeg};
use crate::data::rlbench::images::{decode_depth_png, decode_rgb_png};
use crate::data::samples::FINGER_JOINT_MAX;
use crate::data::{CameraView, DataError, FileMap, Observation, PointCloud};
use crate::geometry::{Pose, Quaternion, SceneBounds};

/// The name of a scan's one camera view.
pub const SCAN_CAMERA: &str = "scan";

/// Reads the scan of the colour image `rgb` (PNG, or JPEG when its name ends in `.jpg` / `.jpeg`), the
/// depth PNG `depth` and the camera JSON `camera` (paths in `files`).
pub fn import_rgbd(
    files: &FileMap,
    rgb: &str,
    depth: &str,
    camera: &str,
) -> Result<Observation, DataError> {
    let camera_file = files.display(camera);
    let scan = parse_camera_json(files.require(camera)?, &camera_file)?;
    let (width, height) = (scan.camera.width, scan.camera.height);
    let rgb_file = files.display(rgb);
    let colour = if JPEG_EXTENSIONS.iter().any(|e| has_extension(rgb, e)) {
        decode_rgb_jpeg(files.require(rgb)?, &rgb_file)?
    } else {
        decode_rgb_png(files.require(rgb)?, &rgb_file, None)?
    };
    if (colour.width, colour.height) != (width, height) {
        return Err(DataError::SizeMismatch {
            file: rgb_file,
            width: colour.width,
            height: colour.height,
            other: format!("{camera_file} (`width`, `height`)"),
            other_width: width,
            other_height: height,
        });
    }
    let depth_file = files.display(depth);
    let mut metric =
        decode_depth_png(files.require(depth)?, &depth_file, scan.depth.encoding(), None)?;
    if (metric.width, metric.height) != (width, height) {
        return Err(DataError::SizeMismatch {
            file: depth_file,
            width: metric.width,
            height: metric.height,
            other: rgb_file,
            other_width: width,
            other_height: height,
        });
    }
    let (near, far) = match scan.depth {
        ScanDepth::Scaled { units_per_metre } => {
            if units_per_metre != 1000.0 {
                // The decoder divided the 16-bit value by 1000 in f32; that is exact enough to recover it.
                for z in &mut metric.metres {
                    *z = ((f64::from(*z) * 1000.0).round() / units_per_metre) as f32;
                }
            }
            (0.0, f64::from(u16::MAX) / units_per_metre)
        }
        ScanDepth::Rlbench { near, far } => (near, far),
    };
    Ok(Observation {
        label: format!("RGB-D scan {rgb_file}"),
        cameras: vec![CameraView {
            name: SCAN_CAMERA.into(),
            camera: scan.camera,
            near,
            far,
            rgb: colour,
            depth: metric,
        }],
        gripper_pose: Pose {
            position: SceneBounds::RLBENCH.centre(),
            rotation: Quaternion::IDENTITY,
        },
        gripper_open: 1.0,
        gripper_joint_positions: [FINGER_JOINT_MAX; 2],
        joint_positions: Vec::new(),
        joint_velocities: Vec::new(),
        ignore_collisions: true,
        task_low_dim_state: Vec::new(),
    })
}

/// Every camera's pixels with a depth reading (`> 0`) unprojected to the world, camera by camera in
/// pixel order, uncropped; `pixel` is `(camera index, pixel index)` as in [`Observation::camera_points`].
pub fn rgbd_points(obs: &Observation) -> PointCloud {
    let mut cloud = PointCloud::default();
    for (c, view) in obs.cameras.iter().enumerate() {
        let width = view.camera.width.max(1) as usize;
        let pixels = view.depth.metres.iter().zip(view.rgb.data.chunks_exact(3));
        for (i, (&z, colour)) in pixels.enumerate() {
            if !(z > 0.0 && z.is_finite()) {
                continue;
            }
            let (u, v) = ((i % width) as f64, (i / width) as f64);
            let p = view.camera.pixel_to_world(u, v, f64::from(z));
            cloud.xyz.push(p.map(|x| x as f32));
            cloud.rgb.push([colour[0], colour[1], colour[2]]);
            cloud.pixel.push((c as u8, i as u32));
        }
    }
    cloud
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::rlbench::images::tests::encode_rgb;

    /// A 16-bit grey PNG.
    fn encode_grey16(width: u32, height: u32, values: &[u16]) -> Vec<u8> {
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        let mut w = enc.write_header().unwrap();
        let data: Vec<u8> = values.iter().flat_map(|v| v.to_be_bytes()).collect();
        w.write_image_data(&data).unwrap();
        w.finish().unwrap();
        out
    }

    const CAMERA: &str = r#"{"width": 4, "height": 4, "intrinsics": [[2, 0, 2], [0, 2, 2], [0, 0, 1]],
        "extrinsics": [[1, 0, 0, 0.1], [0, 1, 0, 0.2], [0, 0, 1, 0.3], [0, 0, 0, 1]]}"#;

    fn scan(depth: Vec<u8>, camera: &str) -> FileMap {
        let mut files = FileMap::new("drop");
        let rgb: Vec<u8> = (0..16u8).flat_map(|i| [i, 2 * i, 3 * i]).collect();
        files.insert("color.png", encode_rgb(4, 4, &rgb));
        files.insert("depth.png", depth);
        files.insert("camera.json", camera.as_bytes().to_vec());
        files
    }

    #[test]
    fn millimetre_depth_gives_known_world_points_and_drops_missing_readings() {
        let mut mm = [1000u16; 16];
        mm[7] = 1500; // pixel (u = 3, v = 1)
        mm[0] = 0; // no reading
        let files = scan(encode_grey16(4, 4, &mm), CAMERA);
        let obs = import_rgbd(&files, "color.png", "depth.png", "camera.json").unwrap();
        assert_eq!(obs.label, "RGB-D scan drop/color.png");
        assert_eq!(obs.cameras.len(), 1);
        assert_eq!(obs.cameras[0].name, SCAN_CAMERA);
        assert_eq!(obs.gripper_open, 1.0);
        let cloud = rgbd_points(&obs);
        assert_eq!(cloud.len(), 15);
        assert_eq!(cloud.pixel[0], (0, 1));
        // Pixel 7: ((3 - 2) 1.5 / 2, (1 - 2) 1.5 / 2, 1.5) in the camera, plus the translation.
        let k = cloud.pixel.iter().position(|&p| p == (0, 7)).unwrap();
        let expected = [0.85f32, -0.55, 1.8];
        let close = cloud.xyz[k].iter().zip(expected).all(|(p, e)| (p - e).abs() < 1e-6);
        assert!(close, "{:?}", cloud.xyz[k]);
        assert_eq!(cloud.rgb[k], [7, 14, 21]);
        // The caveat the module documents: the plain observation cloud keeps the missing pixel, at the
        // camera centre.
        let everything = SceneBounds { min: [-10.0; 3], max: [10.0; 3] };
        let plain = obs.camera_points(&[0], &everything);
        assert_eq!(plain.len(), 16);
        assert_eq!(plain.xyz[0], [0.1, 0.2, 0.3]);
    }

    #[test]
    fn depth_scale_and_rlbench_depth() {
        let camera = CAMERA.replace("\"width\"", "\"depth_scale\": 5000, \"width\"");
        let files = scan(encode_grey16(4, 4, &[5000; 16]), &camera);
        let obs = import_rgbd(&files, "color.png", "depth.png", "camera.json").unwrap();
        assert_eq!(obs.cameras[0].depth.metres, vec![1.0; 16]);
        assert_eq!(obs.cameras[0].far, 65535.0 / 5000.0);

        let camera = CAMERA.replace(
            "\"width\"",
            "\"depth_encoding\": \"rlbench\", \"near\": 1, \"far\": 3, \"width\"",
        );
        let files = scan(encode_rgb(4, 4, &[0xff; 48]), &camera);
        let obs = import_rgbd(&files, "color.png", "depth.png", "camera.json").unwrap();
        assert_eq!(obs.cameras[0].depth.metres, vec![3.0; 16]);
        assert_eq!((obs.cameras[0].near, obs.cameras[0].far), (1.0, 3.0));
    }

    #[test]
    fn a_jpeg_colour_image_reads_like_a_png() {
        let mut files = scan(encode_grey16(4, 4, &[1000; 16]), CAMERA);
        files.insert("color.jpg", include_bytes!("testdata/colour_4x4.jpg").to_vec());
        let obs = import_rgbd(&files, "color.jpg", "depth.png", "camera.json").unwrap();
        let from_png = import_rgbd(&files, "color.png", "depth.png", "camera.json").unwrap();
        assert_eq!(obs.cameras[0].depth, from_png.cameras[0].depth);
        assert!(obs.cameras[0].rgb.data.chunks_exact(3).all(|p| p[0] > 190 && p[1] < 50));
    }

    #[test]
    fn mismatched_sizes_name_both_files() {
        let files = scan(encode_grey16(2, 2, &[1000; 4]), CAMERA);
        let err = import_rgbd(&files, "color.png", "depth.png", "camera.json").unwrap_err();
        assert_eq!(err.to_string(), "drop/depth.png is 2 x 2, but drop/color.png is 4 x 4");
        let files = scan(
            encode_grey16(4, 4, &[1000; 16]),
            &CAMERA.replace("\"height\": 4", "\"height\": 5"),
        );
        let err = import_rgbd(&files, "color.png", "depth.png", "camera.json").unwrap_err();
        assert_eq!(
            err.to_string(),
            "drop/color.png is 4 x 4, but drop/camera.json (`width`, `height`) is 4 x 5"
        );
        // An 8-bit depth image is named with what is expected.
        let files = scan(encode_rgb(4, 4, &[0; 48]), CAMERA);
        let err = import_rgbd(&files, "color.png", "depth.png", "camera.json").unwrap_err();
        assert!(
            err.to_string().starts_with("drop/depth.png: Rgb at 8 bits is not supported here"),
            "{err}"
        );
    }
}

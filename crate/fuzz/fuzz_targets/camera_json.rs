//! Fuzzes the RGB-D camera JSON (sgrv2's layout and Open3D's), alone and as part of a scan with valid
//! 2 x 2 images: any bytes give a camera or a `DataError`, never a panic.

#![no_main]

use libfuzzer_sys::fuzz_target;
use sgrv2::data::rlbench::writer::{encode_depth_24, encode_rgb_png};
use sgrv2::data::{FileMap, import_rgbd, parse_camera_json, rgbd_points};

fuzz_target!(|data: &[u8]| {
    let _ = parse_camera_json(data, "fuzz/camera.json");
    let mut files = FileMap::new("fuzz");
    if let (Ok(rgb), Ok(depth)) = (
        encode_rgb_png(2, 2, &[90; 12], "rgb.png"),
        encode_rgb_png(2, 2, &encode_depth_24(&[0.5, 1.0, 1.5, 2.0], 0.1, 3.0), "depth.png"),
    ) {
        files.insert("rgb.png", rgb);
        files.insert("depth.png", depth);
        files.insert("camera.json", data.to_vec());
        if let Ok(obs) = import_rgbd(&files, "rgb.png", "depth.png", "camera.json") {
            assert!(rgbd_points(&obs).len() <= 4);
        }
    }
});

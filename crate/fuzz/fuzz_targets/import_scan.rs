//! Fuzzes the scan importer's recognition and every reader behind it: the same bytes dropped as a PLY, a
//! PCD, a zip, an RGB-D scan's depth PNG and its colour PNG, and under a name it does not read; each
//! gives a scan (with a summary and, but for episodes, a cloud) or a `DataError`, never a panic.

#![no_main]

use libfuzzer_sys::fuzz_target;
use sgrv2::data::rlbench::writer::encode_rgb_png;
use sgrv2::data::{FileMap, FitMode, fit_into_bounds, import_scan};
use sgrv2::geometry::SceneBounds;

const CAMERA: &[u8] =
    br#"{"width": 2, "height": 2, "intrinsics": [[2, 0, 1], [0, 2, 1], [0, 0, 1]],
    "extrinsics": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.5], [0, 0, 0, 1]]}"#;

fn check(files: &FileMap) {
    if let Ok(scan) = import_scan(files) {
        let _ = scan.summary();
        if let Some(cloud) = scan.cloud() {
            assert_eq!(cloud.xyz.len(), cloud.rgb.len());
            assert_eq!(cloud.xyz.len(), cloud.pixel.len());
            for mode in [FitMode::Level, FitMode::Move] {
                if let Some(fit) = fit_into_bounds(&cloud.xyz, &SceneBounds::RLBENCH, mode) {
                    let mut moved = cloud.xyz.clone();
                    fit.apply(&mut moved);
                }
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    for name in ["scan.ply", "scan.pcd", "scan.zip", "scan.bin"] {
        let mut files = FileMap::new("fuzz");
        files.insert(name, data.to_vec());
        check(&files);
    }
    let Ok(rgb) = encode_rgb_png(2, 2, &[200; 12], "rgb.png") else {
        return;
    };
    let mut files = FileMap::new("fuzz");
    files.insert("rgb.png", rgb.clone());
    files.insert("depth.png", data.to_vec());
    files.insert("camera.json", CAMERA.to_vec());
    check(&files);
    let mut files = FileMap::new("fuzz");
    files.insert("colour.png", data.to_vec());
    files.insert("scan_depth.png", rgb);
    files.insert("camera.json", CAMERA.to_vec());
    check(&files);
});

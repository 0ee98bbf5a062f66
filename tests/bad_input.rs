//! Bad input gets a typed error that names the file and the reason, never a panic. Each case starts from
//! a real RLBench episode read into memory (never written into the project) and breaks one thing.

use sgrv2::data::{DataError, FileMap, find_episodes, import_episode};
use sgrv2::geometry::SceneBounds;
use sgrv2_tests::rlbench_episode;

const ORIGIN: &str = "drop/episode0";

fn real_episode() -> FileMap {
    let on_disk = FileMap::from_dir(&rlbench_episode(0)).unwrap();
    let mut files = FileMap::new(ORIGIN);
    for path in on_disk.paths() {
        files.insert(path, on_disk.get(path).unwrap().to_vec());
    }
    files
}

fn import(files: &FileMap) -> Result<sgrv2::data::Episode, DataError> {
    let at = find_episodes(files).into_iter().next().unwrap();
    import_episode(files, &at)
}

/// A copy of `files` without the files whose path satisfies `drop`.
fn without(files: &FileMap, drop: impl Fn(&str) -> bool) -> FileMap {
    let mut out = FileMap::new(ORIGIN);
    for p in files.paths().filter(|p| !drop(p)) {
        out.insert(p, files.get(p).unwrap().to_vec());
    }
    out
}

#[test]
fn the_untouched_episode_imports() {
    assert_eq!(import(&real_episode()).unwrap().frames.len(), 70);
}

#[test]
fn truncated_png() {
    let mut files = real_episode();
    let bytes = files.get("front_rgb/5.png").unwrap().to_vec();
    files.insert("front_rgb/5.png", bytes[..bytes.len() / 2].to_vec());
    let err = import(&files).unwrap_err();
    assert!(matches!(err, DataError::Png { .. }), "{err}");
    assert!(
        err.to_string().starts_with("drop/episode0/front_rgb/5.png: not a readable PNG"),
        "{err}"
    );
}

#[test]
fn not_a_png() {
    let mut files = real_episode();
    files.insert("wrist_depth/0.png", b"\xff\xd8\xff\xe0 this is a JPEG".to_vec());
    let err = import(&files).unwrap_err();
    assert!(matches!(err, DataError::Png { .. }), "{err}");
    assert!(err.to_string().contains("drop/episode0/wrist_depth/0.png"), "{err}");
}

#[test]
fn wrong_image_size() {
    let mut files = real_episode();
    // Frame 7 of the left shoulder camera replaced by a 64 x 64 image.
    let mut png = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png, 64, 64);
        enc.set_color(png::ColorType::Rgb);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&[128; 64 * 64 * 3]).unwrap();
    }
    files.insert("left_shoulder_rgb/7.png", png);
    let err = import(&files).unwrap_err();
    assert_eq!(
        err.to_string(),
        "drop/episode0/left_shoulder_rgb/7.png: image is 64 x 64, expected 128 x 128"
    );
}

#[test]
fn missing_camera_folder() {
    let files = without(&real_episode(), |p| p.starts_with("right_shoulder_depth/"));
    let err = import(&files).unwrap_err();
    assert!(
        matches!(&err, DataError::MissingCamera { folder, .. } if folder == "right_shoulder_depth"),
        "{err}"
    );
    assert!(err.to_string().starts_with("drop/episode0: camera folder `right_shoulder_depth`"));
}

#[test]
fn missing_frame() {
    let files = without(&real_episode(), |p| p == "front_depth/69.png");
    let err = import(&files).unwrap_err();
    assert_eq!(
        err.to_string(),
        "drop/episode0/front_depth/69.png: missing (the pickle has 70 frames, so frames 0 to 69 \
         are needed)"
    );
}

#[test]
fn truncated_pickle() {
    let mut files = real_episode();
    let bytes = files.get("low_dim_obs.pkl").unwrap().to_vec();
    for cut in [10, bytes.len() / 3, bytes.len() - 1] {
        files.insert("low_dim_obs.pkl", bytes[..cut].to_vec());
        let err = import(&files).unwrap_err();
        assert!(matches!(err, DataError::Pickle { .. }), "cut at {cut}: {err}");
        assert!(
            err.to_string().starts_with("drop/episode0/low_dim_obs.pkl: not a readable pickle")
        );
    }
}

#[test]
fn pickle_with_unexpected_types() {
    let mut files = real_episode();
    let bytes = files.get("low_dim_obs.pkl").unwrap().to_vec();
    // Rename the first `gripper_pose` key to a same-length name: the field is then missing.
    let needle = b"gripper_pose";
    let at = bytes.windows(needle.len()).position(|w| w == needle).unwrap();
    let mut renamed = bytes.clone();
    renamed[at..at + needle.len()].copy_from_slice(b"gripper_posX");
    files.insert("low_dim_obs.pkl", renamed);
    let err = import(&files).unwrap_err();
    assert_eq!(
        err.to_string(),
        "drop/episode0/low_dim_obs.pkl: field `_observations[0].gripper_pose`: missing"
    );
    // A pickle of the wrong shape altogether: a plain list of numbers.
    files.insert("low_dim_obs.pkl", b"\x80\x03]q\x00(K\x01K\x02e.".to_vec());
    let err = import(&files).unwrap_err();
    assert!(err.to_string().contains("field `_observations[0]`"), "{err}");
    assert!(err.to_string().contains("expected an Observation, found int 1"), "{err}");
}

/// Replaces the 8 bytes of the first float64 equal to `value` after `key` in a pickle.
fn patch_float_after(bytes: &mut [u8], key: &[u8], value: f64, new: f64) {
    let start = bytes.windows(key.len()).position(|w| w == key).unwrap();
    let pattern = value.to_be_bytes();
    let at = start + bytes[start..].windows(8).position(|w| w == pattern).unwrap();
    bytes[at..at + 8].copy_from_slice(&new.to_be_bytes());
}

#[test]
fn non_finite_near_or_far() {
    for bad in [f64::NAN, f64::INFINITY] {
        let mut files = real_episode();
        let mut bytes = files.get("low_dim_obs.pkl").unwrap().to_vec();
        // Python floats are pickled big-endian after the BINFLOAT opcode.
        patch_float_after(&mut bytes, b"front_camera_far", 4.5, bad);
        files.insert("low_dim_obs.pkl", bytes);
        let err = import(&files).unwrap_err();
        assert_eq!(
            err.to_string(),
            format!(
                "drop/episode0/low_dim_obs.pkl: field `_observations[0].misc.front_camera_far`: \
                 is {bad}, not a finite number"
            )
        );
    }
}

#[test]
fn non_finite_depth() {
    let mut episode = import(&real_episode()).unwrap();
    let view = &mut episode.frames[3].cameras[1];
    view.depth.metres[130] = f32::NAN;
    let err = sgrv2::data::rlbench::images::finite(view.depth.clone(), "left_shoulder_depth/3.png");
    let err = err.unwrap_err();
    assert_eq!(
        err.to_string(),
        "left_shoulder_depth/3.png: depth at pixel (column 2, row 1) is NaN, not a finite distance"
    );
}

#[test]
fn empty_cloud_after_cropping() {
    let episode = import(&real_episode()).unwrap();
    let far_away = SceneBounds { min: [10.0, 10.0, 10.0], max: [11.0, 11.0, 11.0] };
    let err = episode.frames[0].point_cloud(&far_away).unwrap_err();
    assert_eq!(
        err.to_string(),
        "drop/episode0 frame 0: no points inside the scene bounds [10.0, 10.0, 10.0] .. \
         [11.0, 11.0, 11.0] (of 65536 points)"
    );
}

#[test]
fn no_episode_in_a_folder() {
    let dir = std::env::temp_dir().join(format!("sgrv2-empty-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let err = sgrv2::data::rlbench::import_episode_dir(&dir).unwrap_err();
    assert!(matches!(err, DataError::NoEpisode { .. }), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

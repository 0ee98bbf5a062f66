//! The RLBench importer on the two real `reach_target` episodes in `../shared/rlbench`: every value of
//! their independently computed `expected.json` is reproduced.

use serde_json::Value;
use sgrv2::data::rlbench::import_episode_dir;
use sgrv2::data::{Episode, FileMap, RLBENCH_CAMERAS, discover_keyframes, find_episodes};
use sgrv2::geometry::SceneBounds;
use sgrv2_tests::rlbench_episode;

fn expected(k: usize) -> Value {
    let text = std::fs::read_to_string(rlbench_episode(k).join("expected.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

/// Equal to the last printed digit: `expected.json` holds shortest round-trip decimals.
fn assert_close(ours: &[f64], theirs: &[f64], what: &str) {
    assert_eq!(ours.len(), theirs.len(), "{what}");
    for (a, b) in ours.iter().zip(theirs) {
        assert!(
            (a - b).abs() <= 1e-15 * b.abs().max(1e-300) * 8.0,
            "{what}: {ours:?} vs {theirs:?}"
        );
    }
}

fn load(k: usize) -> Episode {
    import_episode_dir(&rlbench_episode(k)).unwrap()
}

fn check_episode(k: usize) {
    let e = expected(k);
    let episode = load(k);
    assert_eq!(episode.frames.len() as u64, e["num_frames"].as_u64().unwrap());
    assert_eq!(episode.task.as_deref(), Some("reach_target"));
    assert_eq!(episode.variation, Some(0));

    let keyframes: Vec<u64> = discover_keyframes(&episode).iter().map(|&k| k as u64).collect();
    let want: Vec<u64> =
        e["keyframes"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect();
    assert_eq!(keyframes, want);

    let first = episode.frames.first().unwrap();
    let last = episode.frames.last().unwrap();
    assert_close(&first.gripper_pose.to_array(), &floats(&e["gripper_pose_first"]), "first pose");
    assert_close(&last.gripper_pose.to_array(), &floats(&e["gripper_pose_last"]), "last pose");
    assert_eq!(first.gripper_open, e["gripper_open_first"].as_f64().unwrap());

    let front = &first.cameras[0];
    let fe = &e["front_camera_frame0"];
    assert_eq!(front.name, "front");
    let k_rows: Vec<Vec<f64>> = fe["intrinsics"].as_array().unwrap().iter().map(floats).collect();
    let k_ours = front.camera.intrinsics.to_matrix();
    for r in 0..3 {
        assert_close(&k_ours[r], &k_rows[r], "front intrinsics");
    }
    let e_rows: Vec<Vec<f64>> = fe["extrinsics"].as_array().unwrap().iter().map(floats).collect();
    for (ours, theirs) in front.camera.extrinsics.iter().zip(&e_rows) {
        assert_close(ours, theirs, "front extrinsics");
    }
    assert_eq!(front.near, fe["near"].as_f64().unwrap());
    assert_eq!(front.far, fe["far"].as_f64().unwrap());

    let bounds = SceneBounds::RLBENCH;
    let pc = &e["point_cloud_frame0"];
    let mut total = 0;
    for (c, name) in RLBENCH_CAMERAS.iter().enumerate() {
        let want = &pc[*name];
        let cloud = first.camera_points(&[c], &bounds);
        assert_eq!(cloud.len() as u64, want["points_in_bounds"].as_u64().unwrap(), "{name}");
        let mean = cloud.mean().unwrap();
        for (a, b) in mean.iter().zip(floats(&want["mean_in_bounds"])) {
            assert!((a - b).abs() <= 1e-4, "{name}: mean {mean:?}");
        }
        let view = &first.cameras[c];
        let p00 = view.camera.pixel_to_world(0.0, 0.0, f64::from(view.depth.metres[0]));
        for (a, b) in p00.iter().zip(floats(&want["pixel_0_0_world"])) {
            assert!((a - b).abs() <= 1e-4, "{name}: pixel (0, 0) at {p00:?}");
        }
        let rgb: Vec<u64> = view.rgb.pixel(0).iter().map(|&x| u64::from(x)).collect();
        let want_rgb: Vec<u64> =
            want["rgb_0_0"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect();
        assert_eq!(rgb, want_rgb, "{name}");
        let centre = f64::from(view.depth.metres[64 * 128 + 64]);
        assert!((centre - want["depth_m_64_64"].as_f64().unwrap()).abs() <= 1e-6, "{name}");
        total += cloud.len();
    }
    let fused = first.point_cloud(&bounds).unwrap();
    assert_eq!(fused.len(), total);
    assert_eq!(fused.len() as u64, pc["all"]["points_in_bounds"].as_u64().unwrap());
    for a in 0..3 {
        let lo = fused.xyz.iter().map(|p| f64::from(p[a])).fold(f64::INFINITY, f64::min);
        let hi = fused.xyz.iter().map(|p| f64::from(p[a])).fold(f64::NEG_INFINITY, f64::max);
        assert!((lo - floats(&pc["all"]["min"])[a]).abs() <= 1e-4, "min axis {a}: {lo}");
        assert!((hi - floats(&pc["all"]["max"])[a]).abs() <= 1e-4, "max axis {a}: {hi}");
    }
}

#[test]
fn episode0_reproduces_expected_json() {
    check_episode(0);
}

#[test]
fn episode1_reproduces_expected_json() {
    check_episode(1);
}

#[test]
fn old_pickle_without_ignore_collisions_is_read_with_a_warning() {
    let episode = load(0);
    assert_eq!(episode.warnings.len(), 1, "{:?}", episode.warnings);
    assert!(episode.warnings[0].contains("ignore_collisions"));
    assert!(episode.frames.iter().all(|f| f.ignore_collisions));
}

#[test]
fn in_memory_import_equals_directory_import() {
    // The dataset folder as the web page would see a dropped folder: paths relative to the drop.
    let mut files = FileMap::new("drop");
    for k in 0..2 {
        let dir = rlbench_episode(k);
        let on_disk = FileMap::from_dir(&dir).unwrap();
        for path in on_disk.paths() {
            let relative = format!("reach_target/variation0/episodes/episode{k}/{path}");
            files.insert(&relative, on_disk.get(path).unwrap().to_vec());
        }
    }
    let found = find_episodes(&files);
    assert_eq!(found.len(), 2);
    assert_eq!(found[1].index, Some(1));
    let mut from_memory = sgrv2::data::import_episode(&files, &found[0]).unwrap();
    let from_disk = load(0);
    assert_eq!(from_memory.frames.len(), from_disk.frames.len());
    for (m, d) in from_memory.frames.iter_mut().zip(&from_disk.frames) {
        assert!(m.label.starts_with("drop/reach_target/variation0/episodes/episode0 frame"));
        m.label.clone_from(&d.label);
        assert!(m == d, "{} differs", d.label);
    }
    assert_eq!(from_memory.name, "drop/reach_target/variation0/episodes/episode0");
}

#[test]
fn fps_on_a_real_frame_equals_the_kernel_loop() {
    // The fused cloud of frame 0 holds exact distance ties (at sample 362, points 2018 and 2019 are
    // equally far): the lowest index must win in both.
    let cloud = load(0).frames[0].point_cloud(&SceneBounds::RLBENCH).unwrap();
    let fast = sgrv2::geometry::farthest_point_sample(&cloud.xyz, 4800);
    let slow = sgrv2::geometry::farthest_point_sample_brute_force(&cloud.xyz, 4800);
    assert_eq!(fast, slow);
    assert_eq!(fast[362], 2018);
}

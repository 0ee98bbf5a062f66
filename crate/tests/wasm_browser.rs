//! The geometry and data code compiled to WebAssembly and run in headless Chromium
//! (`wasm-pack test --headless --chrome --release crate --test wasm_browser`): the RLBench importer on a
//! real episode held as bytes in memory (as a dropped folder is), FPS, poses, the policy on that
//! episode, the task suite, and a dense policy with the semantic branch on a suite scene.
//!
//! The episode's files are embedded at build time from `../shared/rlbench` (read from there, never
//! copied into the project).

#![cfg(target_arch = "wasm32")]
#![allow(clippy::unwrap_used)]

use sgrv2::data::{FileMap, RLBENCH_CAMERAS, discover_keyframes, find_episodes, import_episode};
use sgrv2::geometry::{
    Quaternion, RotationBins, SceneBounds, farthest_point_sample, farthest_point_sample_brute_force,
};
use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

macro_rules! episode1 {
    ($($file:literal)*) => {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../shared/rlbench/reach_target/variation0/episodes/episode1/",
            $($file),*
        )
    };
}

/// `(relative path, bytes)` of one camera folder's 64 frames.
macro_rules! camera_folder {
    ($folder:literal; $($t:literal)*) => {
        [$((concat!($folder, "/", $t, ".png"), &include_bytes!(episode1!($folder "/" $t ".png"))[..])),*]
    };
}

fn episode_files() -> FileMap {
    let mut files = FileMap::new("drop/reach_target/variation0/episodes/episode1");
    files.insert("low_dim_obs.pkl", include_bytes!(episode1!("low_dim_obs.pkl")).to_vec());
    let folders: [&[(&str, &[u8])]; 8] = [
        &camera_folder!("front_rgb"; 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63),
        &camera_folder!("front_depth"; 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63),
        &camera_folder!("left_shoulder_rgb"; 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63),
        &camera_folder!("left_shoulder_depth"; 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63),
        &camera_folder!("right_shoulder_rgb"; 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63),
        &camera_folder!("right_shoulder_depth"; 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63),
        &camera_folder!("wrist_rgb"; 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63),
        &camera_folder!("wrist_depth"; 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63),
    ];
    for folder in folders {
        for (path, bytes) in folder {
            files.insert(path, bytes.to_vec());
        }
    }
    files
}

#[wasm_bindgen_test]
fn importer_reads_a_real_episode_from_bytes() {
    let expected: serde_json::Value =
        serde_json::from_str(include_str!(episode1!("expected.json"))).unwrap();
    let files = episode_files();
    let at = find_episodes(&files).into_iter().next().unwrap();
    assert_eq!(at.variation, Some(0));
    let episode = import_episode(&files, &at).unwrap();
    assert_eq!(episode.frames.len() as u64, expected["num_frames"].as_u64().unwrap());
    let keyframes: Vec<u64> = discover_keyframes(&episode).iter().map(|&k| k as u64).collect();
    let want: Vec<u64> =
        expected["keyframes"].as_array().unwrap().iter().map(|k| k.as_u64().unwrap()).collect();
    assert_eq!(keyframes, want);
    let frame = &episode.frames[0];
    for (c, name) in RLBENCH_CAMERAS.iter().enumerate() {
        let cloud = frame.camera_points(&[c], &SceneBounds::RLBENCH);
        let want = &expected["point_cloud_frame0"][*name];
        assert_eq!(cloud.len() as u64, want["points_in_bounds"].as_u64().unwrap(), "{name}");
        let mean = cloud.mean().unwrap();
        for (a, w) in mean.iter().zip(want["mean_in_bounds"].as_array().unwrap()) {
            assert!((a - w.as_f64().unwrap()).abs() <= 1e-4, "{name}");
        }
    }
}

#[wasm_bindgen_test]
fn fps_matches_the_kernel_loop() {
    let files = episode_files();
    let at = find_episodes(&files).into_iter().next().unwrap();
    let episode = import_episode(&files, &at).unwrap();
    let cloud = episode.frames[0].point_cloud(&SceneBounds::RLBENCH).unwrap();
    let fast = farthest_point_sample(&cloud.xyz, 1200);
    assert_eq!(fast, farthest_point_sample_brute_force(&cloud.xyz, 1200));
    assert_eq!(fast[0], 0);
}

#[wasm_bindgen_test]
fn poses_and_rotation_bins() {
    assert_eq!(RotationBins::from_quaternion(&Quaternion::IDENTITY), RotationBins([36, 36, 36]));
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert_eq!(
        RotationBins::from_quaternion(&Quaternion([0.0, 0.0, h, h])),
        RotationBins([36, 36, 54])
    );
    assert_eq!(RotationBins::from_quaternion(&Quaternion([1.0, 0.0, 0.0, 0.0])).0[0], 0);
    for bins in [[0u8, 20, 71], [35, 40, 2], [60, 50, 36]] {
        let q = RotationBins(bins).to_quaternion();
        assert_eq!(RotationBins::from_quaternion(&q), RotationBins(bins));
        assert!(Quaternion::from_matrix(&q.to_matrix()).angle_to(&q) < 1e-9);
    }
}

#[wasm_bindgen_test]
fn policy_predicts_from_a_real_observation() {
    use burn::prelude::*;
    use sgrv2::model::SgrV2Config;
    use sgrv2::policy::{Policy, PolicyConfig};
    let files = episode_files();
    let at = find_episodes(&files).into_iter().next().unwrap();
    let episode = import_episode(&files, &at).unwrap();
    let policy = Policy::new(PolicyConfig::new(SgrV2Config::tiny()), &Device::flex()).unwrap();
    let p = policy.predict(&episode.frames[0], 0).unwrap();
    assert_eq!(p.points.len(), 1024);
    assert!(SceneBounds::RLBENCH.contains(p.action.position));
    assert!((p.weights_rotation.iter().sum::<f32>() - 1.0).abs() < 1e-4);
    assert!(p.timings.network_ms > 0.0);
}

#[wasm_bindgen_test]
fn the_task_suite_runs_in_the_browser() {
    use sgrv2::data::KeyframeAction;
    use sgrv2::sim::{Env, Palette, task_by_name};
    let task = task_by_name("stack_blocks").unwrap();
    let mut env = Env::new(task, 3, Palette::Training);
    assert_eq!(env.observe().cameras.len(), 4);
    let mut last = None;
    for w in task.expert(env.scene()) {
        last = Some(env.step(&KeyframeAction {
            position: w.pose.position,
            rotation: w.pose.rotation,
            gripper_open: w.gripper_open,
            ignore_collisions: w.ignore_collisions,
        }));
    }
    assert!(last.unwrap().success);
}

#[wasm_bindgen_test]
fn a_dense_policy_with_the_semantic_branch_acts_in_the_browser() {
    use burn::prelude::*;
    use sgrv2::model::SgrV2Config;
    use sgrv2::model::semantic::{MOBILENET_V2_LAYER, SemanticEncoder};
    use sgrv2::policy::{DensePolicy, PolicyConfig};
    use sgrv2::sim::{demonstrate, task_by_name};
    let encoder = SemanticEncoder::MobileNetV2 { layer: MOBILENET_V2_LAYER };
    let config = PolicyConfig::dense(SgrV2Config::tiny().with_semantic(encoder));
    let policy = DensePolicy::new(config, &Device::flex()).unwrap();
    let task = task_by_name("pick_and_lift").unwrap();
    let observation = &demonstrate(task, 0).unwrap().episode.frames[0];
    let step = policy.act(observation).unwrap();
    assert_eq!(step.weights.len(), 1200);
    assert!((step.weights.iter().sum::<f32>() - 1.0).abs() < 1e-3);
    assert!(step.action.translation.iter().all(|c| c.is_finite()));
    assert!(step.network_ms > 0.0);
}

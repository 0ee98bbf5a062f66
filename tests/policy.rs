//! The policy end to end on a real RLBench observation: crop, sample, normalize, forward, decode.

use burn::prelude::*;
use sgrv2::data::rlbench::import_episode_dir;
use sgrv2::geometry::SceneBounds;
use sgrv2::model::SgrV2Config;
use sgrv2::policy::{Policy, PolicyConfig};
use sgrv2_tests::rlbench_episode;

fn policy() -> Policy {
    let device = Device::flex();
    device.seed(3);
    Policy::new(PolicyConfig::new(SgrV2Config::tiny()), &device).unwrap()
}

#[test]
fn predicts_a_keyframe_from_a_real_observation() {
    let episode = import_episode_dir(&rlbench_episode(0)).unwrap();
    let policy = policy();
    let p = policy.predict(&episode.frames[0], 0).unwrap();
    assert_eq!(p.points.len(), 1024);
    assert_eq!(p.point_targets.len(), 1024);
    let b = SceneBounds::RLBENCH;
    assert!(b.contains(p.action.position), "{:?}", p.action.position);
    assert!(p.points.iter().all(|q| b.contains(q.map(f64::from))));
    assert!((p.action.rotation.norm() - 1.0).abs() < 1e-9 && p.action.rotation.0[3] >= 0.0);
    assert!((p.weights_translation.iter().sum::<f32>() - 1.0).abs() < 1e-4);
    assert!(p.timings.network_ms > 0.0 && p.timings.crop_and_sampling_ms > 0.0);
    // Seeded sampling: the same observation gives the same prediction.
    let again = policy.predict(&episode.frames[0], 0).unwrap();
    assert_eq!(again.action, p.action);
    assert_eq!(again.points, p.points);
    // The time feature matters.
    assert_ne!(policy.predict(&episode.frames[0], 5).unwrap().point_targets, p.point_targets);
}

#[test]
fn async_prediction_equals_the_synchronous_one() {
    let episode = import_episode_dir(&rlbench_episode(1)).unwrap();
    let policy = policy();
    let sync = policy.predict(&episode.frames[10], 0).unwrap();
    let asynchronous = futures_lite::future::block_on(policy.predict_async(&episode.frames[10], 0));
    assert_eq!(asynchronous.unwrap().action, sync.action);
}

#[test]
fn model_folder_round_trip_and_errors() {
    let dir = std::env::temp_dir().join(format!("sgrv2-policy-{}", std::process::id()));
    let policy = policy();
    policy.save_dir(&dir).unwrap();
    let loaded = Policy::load_dir(&dir, &Device::flex()).unwrap();
    assert_eq!(loaded.config, policy.config);
    let episode = import_episode_dir(&rlbench_episode(0)).unwrap();
    assert_eq!(
        loaded.predict(&episode.frames[0], 0).unwrap().action,
        policy.predict(&episode.frames[0], 0).unwrap().action
    );
    let err =
        Policy::from_bytes("{ not json", Vec::new(), "models/x", &Device::flex()).unwrap_err();
    assert!(err.to_string().starts_with("models/x/config.json: "), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

//! Properties the paper rests on, checked on a real RLBench cloud with seeded random weights:
//! translation equivariance of the relative-position network (and its absence in the absolute-position
//! ablation), point weights that sum to 1, BatchNorm on running statistics in inference, the
//! ablations' shapes, and the weights round trip with its errors.

use burn::prelude::*;
use sgrv2::data::PointSampling;
use sgrv2::data::rlbench::import_episode_dir;
use sgrv2::geometry::SceneBounds;
use sgrv2::model::tensor_file::to_array;
use sgrv2::model::weights::{load_weights, save_weights};
use sgrv2::model::{BatchArrays, NetworkInput, SgrV2, SgrV2Config, SgrV2Output};
use sgrv2_tests::rlbench_episode;

/// A real cloud: frame 0 of the sample episode, 4096 points by FPS, normalized and shrunk to 80 %
/// about the centre so that it can be shifted without leaving the bounds.
fn cloud() -> (Vec<f32>, Vec<f32>) {
    let episode = import_episode_dir(&rlbench_episode(0)).unwrap();
    let full = episode.frames[0].point_cloud(&SceneBounds::RLBENCH).unwrap();
    let cloud = full.select(&PointSampling::deterministic(4096).sample(&full.xyz));
    let xyz = cloud
        .xyz
        .iter()
        .flat_map(|p| SceneBounds::RLBENCH.normalize(p.map(f64::from)).map(|x| x * 0.8))
        .collect();
    let rgb = cloud.rgb.iter().flatten().map(|&c| f32::from(c) / 255.0 * 2.0 - 1.0).collect();
    (xyz, rgb)
}

const PROPRIO: [f32; 4] = [1.0, 0.04, 0.04, 1.0];

fn run(model: &SgrV2, xyz: &[f32], rgb: &[f32], batch: usize) -> SgrV2Output {
    let proprio: Vec<f32> = PROPRIO.repeat(batch);
    let arrays = BatchArrays { batch, xyz, rgb, normal: None, proprio: &proprio, semantic: None };
    let input = NetworkInput::from_arrays(&model.config, &arrays, &Device::flex()).unwrap();
    model.forward(&input)
}

fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    to_array(t).unwrap().values
}

fn seeded(config: &SgrV2Config) -> SgrV2 {
    let device = Device::flex();
    device.seed(7);
    config.init(&device)
}

#[test]
fn shifting_the_cloud_shifts_the_prediction_by_the_same_amount() {
    let (xyz, rgb) = cloud();
    let shift = [0.1f32, -0.08, 0.05];
    let shifted: Vec<f32> = xyz.iter().enumerate().map(|(i, x)| x + shift[i % 3]).collect();
    assert!(shifted.iter().all(|x| x.abs() <= 1.0), "the shifted cloud stays inside the bounds");

    let relative = seeded(&SgrV2Config::s());
    let a = values(run(&relative, &xyz, &rgb, 1).translation);
    let b = values(run(&relative, &shifted, &rgb, 1).translation);
    for axis in 0..3 {
        let moved = b[axis] - a[axis];
        assert!(
            (moved - shift[axis]).abs() <= 1e-4,
            "axis {axis}: moved {moved}, shift {}",
            shift[axis]
        );
    }

    let mut config = SgrV2Config::s();
    config.ablation.absolute_position = true;
    let absolute = seeded(&config);
    let a = values(run(&absolute, &xyz, &rgb, 1).translation);
    let b = values(run(&absolute, &shifted, &rgb, 1).translation);
    let error: f32 = (0..3).map(|i| (b[i] - a[i] - shift[i]).abs()).fold(0.0, f32::max);
    assert!(error > 0.04, "the absolute-position network must not follow the shift ({error})");
}

#[test]
fn point_weights_of_every_head_sum_to_one() {
    let (xyz, rgb) = cloud();
    let out = run(&seeded(&SgrV2Config::s()), &xyz, &rgb, 1);
    for (head, w) in [
        ("translation", out.point_weights_translation),
        ("rotation", out.point_weights_rotation),
        ("gripper", out.point_weights_gripper),
        ("collision", out.point_weights_collision),
    ] {
        let w = values(w);
        let sum: f32 = w.iter().sum();
        assert!((sum - 1.0).abs() < 1e-4 && w.iter().all(|&x| x >= 0.0), "{head}: {sum}");
    }
    for (probs, groups) in [(values(out.rotation_probs), 3), (values(out.gripper_probs), 1)] {
        for g in probs.chunks(probs.len() / groups) {
            assert!((g.iter().sum::<f32>() - 1.0).abs() < 1e-4);
        }
    }
}

#[test]
fn batch_norm_uses_running_statistics_in_inference() {
    // With batch statistics, a cloud's output would depend on the other clouds of its batch.
    let (xyz, rgb) = cloud();
    let mut model = seeded(&SgrV2Config::s());
    let fixture = std::fs::read(
        sgrv2_tests::repo_root().join("../shared/reference/parity/sgrv2_s_nosem.safetensors"),
    )
    .unwrap();
    load_weights(&mut model, fixture, "fixture").unwrap();
    let other_xyz: Vec<f32> = xyz.iter().map(|x| x * 0.5).collect();
    let other_rgb: Vec<f32> = rgb.iter().map(|x| -x).collect();
    let alone = values(run(&model, &xyz, &rgb, 1).point_targets);
    let batch_xyz = [xyz.clone(), other_xyz].concat();
    let batch_rgb = [rgb.clone(), other_rgb].concat();
    let together = values(run(&model, &batch_xyz, &batch_rgb, 2).point_targets);
    let diff = alone.iter().zip(&together).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
    assert!(diff < 1e-5, "{diff}");
}

#[test]
fn ablations_run_and_keep_their_meaning() {
    let (xyz, rgb) = cloud();
    let mut uniform = SgrV2Config::s();
    uniform.ablation.uniform_weights = true;
    let w = values(run(&seeded(&uniform), &xyz, &rgb, 1).point_weights_rotation);
    assert!(w.iter().all(|&x| (x - 1.0 / 4096.0).abs() < 1e-9));

    let mut global = SgrV2Config::s();
    global.ablation.no_decoder = true;
    let model = seeded(&global);
    assert!(model.point_network.decoder.is_none());
    let out = run(&model, &xyz, &rgb, 1);
    assert_eq!(out.point_targets.dims(), [1, 1, 3]);
    assert_eq!(out.rotation_probs.dims(), [1, 3, 72]);
    assert_eq!(values(out.point_weights_translation), vec![1.0]);
}

#[test]
fn weights_round_trip_and_load_errors_name_the_tensor() {
    let (xyz, rgb) = cloud();
    let model = seeded(&SgrV2Config::s());
    let bytes = save_weights(&model).unwrap();
    let mut fresh = {
        let device = Device::flex();
        device.seed(99);
        SgrV2Config::s().init(&device)
    };
    let before = values(run(&fresh, &xyz, &rgb, 1).translation);
    let report = load_weights(&mut fresh, bytes.clone(), "saved.safetensors").unwrap();
    assert_eq!(report.applied, 150 - 18, "every tensor but num_batches_tracked: {report:?}");
    let a = values(run(&model, &xyz, &rgb, 1).point_targets);
    let b = values(run(&fresh, &xyz, &rgb, 1).point_targets);
    assert_eq!(a, b, "identical outputs after the round trip");
    assert_ne!(before, values(run(&fresh, &xyz, &rgb, 1).translation));

    // Drop one tensor and reshape another.
    let file = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let mut kept: Vec<(String, Vec<u8>, Vec<usize>)> = Vec::new();
    for (name, view) in file.tensors() {
        match name.as_str() {
            "point_network.head.head.1.1.running_var" => {}
            "f_trans2.linear.weight" => {
                kept.push((name, view.data()[..4 * 256 * 2].to_vec(), vec![2, 256]))
            }
            _ => kept.push((name, view.data().to_vec(), view.shape().to_vec())),
        }
    }
    let views: Vec<(String, safetensors::tensor::TensorView)> = kept
        .iter()
        .map(|(n, d, s)| {
            (
                n.clone(),
                safetensors::tensor::TensorView::new(safetensors::Dtype::F32, s.clone(), d)
                    .unwrap(),
            )
        })
        .collect();
    let broken = safetensors::serialize(views, None).unwrap();
    let err = load_weights(&mut fresh, broken, "broken.safetensors").unwrap_err().to_string();
    assert!(err.starts_with("broken.safetensors: "), "{err}");
    assert!(err.contains("missing 1 tensor(s): point_network.head.head.1.1.running_var"), "{err}");
    assert!(err.contains("tensor `f_trans2.linear.weight` has shape"), "{err}");
}

#[test]
fn a_wrapper_prefix_is_tolerated() {
    let model = seeded(&SgrV2Config::s());
    let bytes = save_weights(&model).unwrap();
    let file = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let renamed: Vec<(String, safetensors::tensor::TensorView)> =
        file.tensors().into_iter().map(|(n, v)| (format!("_sgr_net.module.{n}"), v)).collect();
    let prefixed = safetensors::serialize(renamed, None).unwrap();
    let mut fresh = SgrV2Config::s().init(&Device::flex());
    let report = load_weights(&mut fresh, prefixed, "checkpoint.safetensors").unwrap();
    assert_eq!(report.applied, 132);
    assert!(report.unexpected.is_empty(), "{:?}", report.unexpected);
}

//! The golden `tiny()` forward (`tests/golden/tiny_forward.safetensors`): seeded weights under the
//! authors' names, a synthetic table-top cloud, and the outputs of this crate's native forward. The
//! wasm test (`wasm_network.rs`) runs the same forward in Chromium and compares with these outputs.
//!
//! Regenerate it with `SGRV2_WRITE_GOLDEN=1 cargo test --release -p sgrv2 --test golden`, then run
//! the test once more without the variable (the comparison reads the file compiled in).

#![cfg(not(target_arch = "wasm32"))]
#![allow(clippy::unwrap_used)]

use burn::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sgrv2::model::tensor_file::{Array, TensorFile, output_arrays, write_floats};
use sgrv2::model::weights::save_weights;
use sgrv2::model::{BatchArrays, NetworkInput, SgrV2Config};

#[path = "common/golden.rs"]
mod golden;

const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/tiny_forward.safetensors");

/// A synthetic table-top in normalized units: a table plane, two boxes and a sphere, in random order,
/// with random colours.
fn synthetic_scene(n: usize) -> (Vec<f32>, Vec<f32>) {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut xyz = Vec::with_capacity(3 * n);
    for i in 0..n {
        let (u, v): (f32, f32) = (rng.random(), rng.random());
        let p = match i % 4 {
            0 | 1 => [u * 1.6 - 0.8, v * 1.6 - 0.8, -0.7],
            2 => [0.2 + 0.2 * u, -0.3 + 0.2 * v, -0.7 + 0.3 * rng.random::<f32>()],
            _ => {
                let (theta, phi) = (u * std::f32::consts::TAU, v * std::f32::consts::PI);
                [
                    -0.3 + 0.1 * theta.cos() * phi.sin(),
                    0.4 + 0.1 * theta.sin() * phi.sin(),
                    -0.5 + 0.1 * phi.cos(),
                ]
            }
        };
        xyz.extend(p);
    }
    let rgb = (0..3 * n).map(|_| rng.random::<f32>() * 2.0 - 1.0).collect();
    (xyz, rgb)
}

#[test]
fn native_forward_equals_the_golden_file() {
    let config = SgrV2Config::tiny();
    let device = Device::flex();
    if std::env::var_os("SGRV2_WRITE_GOLDEN").is_some() {
        device.seed(11);
        let model = config.init(&device);
        let (xyz, rgb) = synthetic_scene(config.num_points);
        let proprio = vec![1.0, 0.039, 0.04, 0.5];
        let input = NetworkInput::from_arrays(
            &config,
            &BatchArrays::cloud(&xyz, &rgb, None, &proprio),
            &device,
        )
        .unwrap();
        let mut arrays: Vec<(String, Array<f32>)> = output_arrays(&model.forward(&input))
            .unwrap()
            .into_iter()
            .map(|(n, a)| (format!("output.{n}"), a))
            .collect();
        let n = config.num_points;
        arrays.push(("input.xyz".into(), Array { shape: vec![1, n, 3], values: xyz }));
        arrays.push(("input.rgb".into(), Array { shape: vec![1, n, 3], values: rgb }));
        arrays.push(("input.proprio".into(), Array { shape: vec![1, 4], values: proprio }));
        let weights = save_weights(&model).unwrap();
        let weights = TensorFile::parse(&weights, "weights").unwrap();
        for name in weights.names() {
            arrays.push((name.clone(), weights.floats(&name, &[]).unwrap().unwrap()));
        }
        std::fs::write(GOLDEN, write_floats(&arrays).unwrap()).unwrap();
    }
    for (name, diff) in golden::golden_differences(&device) {
        assert!(diff <= 1e-6, "{name}: {diff:e}");
    }
}

//! The `tiny()` network on native wgpu (Vulkan; Mesa's lavapipe on a machine without a GPU): its
//! outputs match the native CPU forward stored in `tests/golden/tiny_forward.safetensors` within 1e-4.
//! Run with `cargo test --release -p sgrv2 --features wgpu --test wgpu_network`.

#![allow(clippy::unwrap_used)]

use burn::prelude::*;
use burn::tensor::DeviceKind;
use sgrv2::model::{NetworkInput, SgrV2Config};
use sgrv2::tensor_file::{TensorFile, output_arrays};
use sgrv2::weights::load_weights;

const GOLDEN: &[u8] = include_bytes!("golden/tiny_forward.safetensors");

#[test]
fn tiny_forward_on_wgpu_matches_the_cpu_output() {
    let config = SgrV2Config::tiny();
    let device = Device::wgpu(DeviceKind::DefaultDevice);
    let file = TensorFile::parse(GOLDEN, "golden").unwrap();
    let get = |n: &str| file.floats(n, &[]).unwrap().unwrap();
    let mut model = config.init(&device);
    load_weights(&mut model, GOLDEN.to_vec(), "golden").unwrap();
    let input = NetworkInput::from_arrays(
        &config,
        1,
        &get("input.xyz").values,
        &get("input.rgb").values,
        &get("input.proprio").values,
        None,
        &device,
    )
    .unwrap();
    for (name, ours) in output_arrays(&model.forward(&input)).unwrap() {
        let want = get(&format!("output.{name}"));
        let diff =
            ours.values.iter().zip(&want.values).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
        assert!(diff <= 1e-4, "{name}: {diff:e}");
    }
}

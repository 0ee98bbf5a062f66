//! The `tiny()` network on the CPU backend (flex) compiled to WebAssembly, in headless Chromium
//! (`wasm-pack test --headless --chrome --release crate --test wasm_network`): its outputs match the
//! native forward stored in `tests/golden/tiny_forward.safetensors` within 1e-4.

#![cfg(target_arch = "wasm32")]
#![allow(clippy::unwrap_used)]

use burn::prelude::*;
use sgrv2::model::{NetworkInput, SgrV2Config};
use sgrv2::tensor_file::{TensorFile, output_arrays};
use sgrv2::weights::load_weights;
use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

const GOLDEN: &[u8] = include_bytes!("golden/tiny_forward.safetensors");

#[wasm_bindgen_test]
fn tiny_forward_matches_the_native_output() {
    let config = SgrV2Config::tiny();
    let device = Device::flex();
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
    let outputs = output_arrays(&model.forward(&input)).unwrap();
    assert_eq!(outputs.len(), 9);
    for (name, ours) in outputs {
        let want = get(&format!("output.{name}"));
        assert_eq!(ours.shape, want.shape, "{name}");
        let diff =
            ours.values.iter().zip(&want.values).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
        assert!(diff <= 1e-4, "{name}: {diff:e}");
    }
}

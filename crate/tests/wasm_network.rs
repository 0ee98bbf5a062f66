//! The `tiny()` network on the CPU backend (flex) compiled to WebAssembly, in headless Chromium
//! (`wasm-pack test --headless --chrome --release crate --test wasm_network`): its outputs match the
//! native forward stored in `tests/golden/tiny_forward.safetensors` within 1e-4.

#![cfg(target_arch = "wasm32")]
#![allow(clippy::unwrap_used)]

use burn::prelude::*;
use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

#[path = "common/golden.rs"]
mod golden;

wasm_bindgen_test_configure!(run_in_browser);

#[wasm_bindgen_test]
fn tiny_forward_matches_the_native_output() {
    let differences = golden::golden_differences(&Device::flex());
    assert_eq!(differences.len(), 9);
    for (name, diff) in differences {
        assert!(diff <= 1e-4, "{name}: {diff:e}");
    }
}

//! The `tiny()` network on native wgpu (Vulkan; Mesa's lavapipe on a machine without a GPU): its
//! outputs match the native CPU forward stored in `tests/golden/tiny_forward.safetensors` within 1e-4.
//! Run with `cargo test --release -p sgrv2 --features wgpu --test wgpu_network`.

#![allow(clippy::unwrap_used)]

use burn::prelude::*;
use burn::tensor::DeviceKind;

#[path = "common/golden.rs"]
mod golden;

#[test]
fn tiny_forward_on_wgpu_matches_the_cpu_output() {
    let differences = golden::golden_differences(&Device::wgpu(DeviceKind::DefaultDevice));
    assert_eq!(differences.len(), 9);
    for (name, diff) in differences {
        assert!(diff <= 1e-4, "{name}: {diff:e}");
    }
}

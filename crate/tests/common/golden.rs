//! The golden `tiny()` forward shared by the native, wasm and wgpu tests: load its weights and input,
//! run the network on a device, and compare every output with the stored native one.

use burn::prelude::*;
use sgrv2::model::tensor_file::{TensorFile, output_arrays};
use sgrv2::model::weights::load_weights;
use sgrv2::model::{BatchArrays, NetworkInput, SgrV2Config};

/// The golden file (see `golden.rs` for how it is made).
pub const GOLDEN: &[u8] = include_bytes!("../golden/tiny_forward.safetensors");

/// Runs the golden forward on `device`: `(output name, largest absolute difference)` for all nine.
pub fn golden_differences(device: &Device) -> Vec<(String, f32)> {
    let config = SgrV2Config::tiny();
    let file = TensorFile::parse(GOLDEN, "golden").unwrap();
    let get = |n: &str| file.floats(n, &[]).unwrap().unwrap();
    let mut model = config.init(device);
    load_weights(&mut model, GOLDEN.to_vec(), "golden").unwrap();
    let (xyz, rgb, proprio) = (get("input.xyz"), get("input.rgb"), get("input.proprio"));
    let arrays = BatchArrays::cloud(&xyz.values, &rgb.values, None, &proprio.values);
    let input = NetworkInput::from_arrays(&config, &arrays, device).unwrap();
    output_arrays(&model.forward(&input))
        .unwrap()
        .into_iter()
        .map(|(name, ours)| {
            let want = get(&format!("output.{name}"));
            assert_eq!(ours.shape, want.shape, "{name}");
            let diff = ours
                .values
                .iter()
                .zip(&want.values)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f32::max);
            (name, diff)
        })
        .collect()
}

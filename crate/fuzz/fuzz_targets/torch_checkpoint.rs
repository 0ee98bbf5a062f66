//! Fuzzes the PyTorch checkpoint reader: any bytes, as a whole checkpoint or as its `data.pkl`,
//! give tensors or an error, never a panic.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sgrv2::model::torch_checkpoint::torch_to_safetensors(data, "fuzz/checkpoint.pth");
    let _ = sgrv2::model::torch_pickle::read_pickle(data);
});

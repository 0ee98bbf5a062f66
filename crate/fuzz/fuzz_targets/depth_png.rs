//! Fuzzes the depth decoder (RLBench's 24-bit encoding and 16-bit millimetres) and the colour decoder:
//! any bytes give an image or a `DataError`, never a panic.

#![no_main]

use libfuzzer_sys::fuzz_target;
use sgrv2::data::rlbench::images::{DepthEncoding, decode_depth_png, decode_rgb_png};

fuzz_target!(|data: &[u8]| {
    let rlbench = DepthEncoding::Rlbench24 { near: 0.01, far: 4.5 };
    let _ = decode_depth_png(data, "fuzz/front_depth/0.png", rlbench, None);
    let _ = decode_depth_png(data, "fuzz/front_depth/0.png", rlbench, Some((128, 128)));
    let _ = decode_depth_png(data, "fuzz/depth.png", DepthEncoding::Millimetres16, None);
    let _ = decode_rgb_png(data, "fuzz/front_rgb/0.png", None);
});

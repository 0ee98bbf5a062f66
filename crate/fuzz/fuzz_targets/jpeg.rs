//! Fuzzes the JPEG colour decoder (through `zune-jpeg`): any bytes give an RGB image or a
//! `DataError`, never a panic.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sgrv2::data::scan::decode_rgb_jpeg(data, "fuzz/colour.jpg");
});

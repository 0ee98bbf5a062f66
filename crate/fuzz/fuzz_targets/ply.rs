//! Fuzzes the PLY reader (ascii and both binary byte orders, through `ply-rs-bw`): any bytes give a
//! point cloud or a `DataError`, never a panic.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sgrv2::data::read_ply(data, "fuzz/scan.ply");
});

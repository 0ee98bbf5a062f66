//! Fuzzes the PCD reader (header, ascii, binary and LZF-compressed data): any bytes give a point cloud
//! or a `DataError`, never a panic.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sgrv2::data::read_pcd(data, "fuzz/scan.pcd");
});

//! Fuzzes the `low_dim_obs.pkl` reader: any bytes give observations or a `DataError`, never a panic.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sgrv2::data::rlbench::low_dim::parse_low_dim(data, "fuzz/low_dim_obs.pkl");
    let _ = sgrv2::data::rlbench::low_dim::parse_variation_number(data, "fuzz/variation_number.pkl");
});

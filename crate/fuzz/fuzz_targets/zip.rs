//! Fuzzes the zip expansion and what the scan importer does with an archive's files: any bytes give a
//! file map (which writes back to a zip and reads back the same) or a `DataError`, never a panic.

#![no_main]

use libfuzzer_sys::fuzz_target;
use sgrv2::data::{FileMap, files_from_zip, import_scan, zip_file_map};

fuzz_target!(|data: &[u8]| {
    if let Ok(files) = files_from_zip(data, "fuzz.zip") {
        let Ok(bytes) = zip_file_map(&files) else {
            panic!("a map read from a zip must write back");
        };
        let Ok(back) = files_from_zip(&bytes, "again.zip") else {
            panic!("a written zip must read back");
        };
        assert!(files.paths().eq(back.paths()));
        assert!(files.paths().all(|p| files.get(p) == back.get(p)));
    }
    let mut dropped = FileMap::new("fuzz");
    dropped.insert("scan.zip", data.to_vec());
    let _ = import_scan(&dropped);
});

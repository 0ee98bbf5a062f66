//! Zip archives as file maps: a dropped `.zip` expanded in memory (the web page's "your own data"), and a
//! [`FileMap`] written back as a zip (how the command-line tool bundles sample episodes).
//!
//! Reading takes the archive's files by their paths inside it (normalized as [`FileMap`] does: `\` to `/`,
//! no leading `/`, `..` cannot climb above the archive); folders, symbolic links and macOS's
//! `__MACOSX/` resource forks are skipped. Entries must be stored or deflated (what every zip tool
//! writes by default). An archive whose files add up to more than [`MAX_ZIP_EXPANDED_BYTES`] is refused,
//! by its directory's sizes before anything is inflated and again while inflating, so a lying directory
//! (a zip bomb) is stopped at the limit too.
//!
//! Writing deflates every file, in path order, with the zip format's fixed 1980-01-01 timestamp, so the
//! same map always gives the same bytes.

use crate::data::{DataError, FileMap};
use std::io::{Cursor, Read, Write};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipArchive, ZipWriter};

/// The most a zip may expand to, all files together: 512 MiB.
pub const MAX_ZIP_EXPANDED_BYTES: u64 = 512 * 1024 * 1024;

/// Expands the zip `bytes` into a map whose origin is `name` and whose paths are the entries' paths.
pub fn files_from_zip(bytes: &[u8], name: &str) -> Result<FileMap, DataError> {
    let mut files = FileMap::new(name);
    expand_zip_into(bytes, name, &mut files, "")?;
    Ok(files)
}

/// Expands the zip `bytes` (named `name` in errors) into `files`, every path under the folder `prefix`
/// (empty for none). Returns the number of files added.
pub(crate) fn expand_zip_into(
    bytes: &[u8],
    name: &str,
    files: &mut FileMap,
    prefix: &str,
) -> Result<usize, DataError> {
    let zip_error =
        |file: String, e: &dyn std::fmt::Display| DataError::Zip { file, reason: e.to_string() };
    let mut archive =
        ZipArchive::new(Cursor::new(bytes)).map_err(|e| zip_error(name.into(), &e))?;
    let declared = archive.decompressed_size().unwrap_or(0);
    if declared > u128::from(MAX_ZIP_EXPANDED_BYTES) {
        return Err(DataError::ArchiveTooLarge {
            file: name.into(),
            size: u64::try_from(declared).unwrap_or(u64::MAX),
            limit: MAX_ZIP_EXPANDED_BYTES,
        });
    }
    let mut total = 0u64;
    let mut added = 0;
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).map_err(|e| zip_error(name.into(), &e))?;
        if !entry.is_file() {
            continue;
        }
        let path = entry.name().map_err(|e| zip_error(name.into(), &e))?.into_owned();
        if path.replace('\\', "/").split('/').any(|part| part == "__MACOSX") {
            continue;
        }
        let room = MAX_ZIP_EXPANDED_BYTES - total;
        // The directory's size, but never more than 64 MiB up front: it may lie.
        let mut data = Vec::with_capacity(entry.size().min(room).min(64 << 20) as usize);
        (&mut entry)
            .take(room + 1)
            .read_to_end(&mut data)
            .map_err(|e| zip_error(format!("{name}/{path}"), &e))?;
        total += data.len() as u64;
        if total > MAX_ZIP_EXPANDED_BYTES {
            return Err(DataError::ArchiveTooLarge {
                file: name.into(),
                size: total,
                limit: MAX_ZIP_EXPANDED_BYTES,
            });
        }
        let inside = if prefix.is_empty() { path } else { format!("{prefix}/{path}") };
        files.insert(&inside, data);
        added += 1;
    }
    Ok(added)
}

/// Writes every file of `files` into a zip (deflated, paths as the map has them).
pub fn zip_file_map(files: &FileMap) -> Result<Vec<u8>, DataError> {
    let zip_error = |file: String, e: &dyn std::fmt::Display| DataError::Zip {
        file,
        reason: format!("cannot write: {e}"),
    };
    let mut writer = ZipWriter::new(Cursor::new(Vec::new()));
    let options = SimpleFileOptions::default().compression_method(CompressionMethod::Deflated);
    for path in files.paths() {
        let Some(bytes) = files.get(path) else {
            continue;
        };
        writer.start_file(path, options).map_err(|e| zip_error(files.display(path), &e))?;
        writer.write_all(bytes).map_err(|e| zip_error(files.display(path), &e))?;
    }
    let out = writer.finish().map_err(|e| zip_error(files.origin.clone(), &e))?;
    Ok(out.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> FileMap {
        let mut files = FileMap::new("bundle");
        files.insert("episode0/low_dim_obs.pkl", b"pickle bytes".to_vec());
        files.insert("episode0/front_rgb/0.png", vec![7; 10_000]);
        files.insert("README.txt", b"hello".to_vec());
        files
    }

    #[test]
    fn a_map_round_trips_through_a_zip() {
        let files = sample();
        let bytes = zip_file_map(&files).unwrap();
        // Deflated: 10,000 equal bytes take far less than that.
        assert!(bytes.len() < 2_000, "{}", bytes.len());
        assert_eq!(zip_file_map(&files).unwrap(), bytes, "the same map gives the same bytes");
        let back = files_from_zip(&bytes, "drop/bundle.zip").unwrap();
        assert_eq!(back.origin, "drop/bundle.zip");
        assert_eq!(back.paths().collect::<Vec<_>>(), files.paths().collect::<Vec<_>>());
        for path in files.paths() {
            assert_eq!(back.get(path), files.get(path), "{path}");
        }
    }

    #[test]
    fn folders_and_macos_forks_are_skipped_and_a_prefix_applies() {
        let mut writer = ZipWriter::new(Cursor::new(Vec::new()));
        let options = SimpleFileOptions::default();
        writer.add_directory("scan/", options).unwrap();
        writer.start_file("scan/cloud.ply", options).unwrap();
        writer.write_all(b"ply").unwrap();
        writer.start_file("__MACOSX/scan/._cloud.ply", options).unwrap();
        writer.write_all(b"resource fork").unwrap();
        let bytes = writer.finish().unwrap().into_inner();
        let mut files = FileMap::new("drop");
        assert_eq!(expand_zip_into(&bytes, "drop/x.zip", &mut files, "x.zip").unwrap(), 1);
        assert_eq!(files.paths().collect::<Vec<_>>(), ["x.zip/scan/cloud.ply"]);
        assert_eq!(files.display("x.zip/scan/cloud.ply"), "drop/x.zip/scan/cloud.ply");
    }

    #[test]
    fn garbage_and_truncated_archives_are_errors_naming_the_file() {
        let err = files_from_zip(b"PK\x03\x04 not really", "a.zip").unwrap_err();
        assert!(matches!(&err, DataError::Zip { file, .. } if file == "a.zip"), "{err}");
        assert!(err.to_string().starts_with("a.zip: not a readable zip archive: "), "{err}");
        let bytes = zip_file_map(&sample()).unwrap();
        let err = files_from_zip(&bytes[..bytes.len() - 30], "b.zip").unwrap_err();
        assert!(matches!(err, DataError::Zip { .. }), "{err}");
    }

    #[test]
    fn a_corrupt_entry_names_the_entry() {
        let mut files = FileMap::new("");
        files.insert("data.bin", vec![3; 5_000]);
        let mut bytes = zip_file_map(&files).unwrap();
        // Flip a byte of the deflated data (right after the 30-byte local header and the name).
        let at = 30 + "data.bin".len() + 4;
        bytes[at] ^= 0xff;
        let err = files_from_zip(&bytes, "c.zip").unwrap_err();
        assert!(matches!(&err, DataError::Zip { file, .. } if file == "c.zip/data.bin"), "{err}");
    }

    #[test]
    fn an_archive_declaring_too_much_is_refused_before_inflating() {
        // A stored entry whose directory claims more than the limit: patch the central directory's
        // uncompressed size of the only entry.
        let mut files = FileMap::new("");
        files.insert("big.bin", vec![0; 16]);
        let mut bytes = zip_file_map(&files).unwrap();
        let central = bytes.windows(4).rposition(|w| w == b"PK\x01\x02").unwrap();
        bytes[central + 24..central + 28].copy_from_slice(&u32::MAX.to_le_bytes());
        let err = files_from_zip(&bytes, "bomb.zip").unwrap_err();
        assert_eq!(
            err,
            DataError::ArchiveTooLarge {
                file: "bomb.zip".into(),
                size: u64::from(u32::MAX),
                limit: MAX_ZIP_EXPANDED_BYTES
            }
        );
        assert!(err.to_string().contains("expands to more than 536870912 bytes"), "{err}");
    }
}

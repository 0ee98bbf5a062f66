//! A user's own data, as the page takes it dropped and the command line takes it named: the one
//! entry point [`import_scan`] that recognizes what a file map holds, the readers behind it (PLY, PCD,
//! an RGB-D image pair with its camera JSON, zip archives), and the visible, reversible fit of a scan
//! into the workspace ([`fit`], levelling it on its supporting [`plane`]).

pub mod camera_json;
mod cloud_file;
pub mod fit;
pub mod import_scan;
pub mod jpeg;
mod lzf;
pub mod pcd;
pub mod plane;
pub mod ply;
pub mod rgbd;
pub mod zip_archive;

pub use camera_json::{ScanCamera, ScanDepth, parse_camera_json};
pub use cloud_file::{CloudFile, GREY};
pub use fit::{BoundsFit, FitMode, FittedScan, Levelled, fit_into_bounds, fit_scan};
pub use import_scan::{ACCEPTED_SCANS, Scan, import_scan, import_scan_with};
pub use jpeg::decode_rgb_jpeg;
pub use pcd::read_pcd;
pub use plane::{Plane, supporting_plane};
pub use ply::read_ply;
pub use rgbd::{import_rgbd, rgbd_points};
pub use zip_archive::{MAX_ZIP_EXPANDED_BYTES, files_from_zip, zip_file_map};

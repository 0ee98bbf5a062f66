//! Episodes, observations and keyframe actions; reading (and writing) RLBench episodes (from a directory natively, or
//! from file bytes in memory as the web page has them); keyframe discovery; and the training samples a
//! demonstration implies. Also the importers of a user's own scans ([`scan`]): zip archives, PLY and PCD
//! point clouds, RGB-D images with a camera JSON, and the fit of a scan into the workspace bounds.

pub mod camera_json;
mod cloud_file;
pub mod episode;
pub mod error;
pub mod files;
pub mod fit;
pub mod image;
pub mod keyframes;
pub mod low_dim;
mod lzf;
pub mod pcd;
pub mod pickle_writer;
pub mod ply;
pub mod point_cloud;
pub mod rgbd_scan;
pub mod rlbench;
pub mod rlbench_writer;
pub mod samples;
pub mod sampling;
pub mod scan;
pub mod zip_files;

pub use camera_json::{ScanCamera, ScanDepth, parse_camera_json};
pub use cloud_file::GREY;
pub use episode::{CameraView, DepthImage, Episode, KeyframeAction, Observation, RgbImage};
pub use error::DataError;
pub use files::FileMap;
pub use fit::{BoundsFit, fit_into_bounds};
pub use keyframes::discover_keyframes;
pub use pcd::read_pcd;
pub use ply::read_ply;
pub use point_cloud::PointCloud;
pub use rgbd_scan::{import_rgbd, rgbd_points};
pub use rlbench::{EpisodeLocation, RLBENCH_CAMERAS, find_episodes, import_episode};
pub use samples::{
    DEMO_AUGMENTATION_EVERY, EPISODE_LENGTH, TrainingSample, keyframe_action, proprioception,
    training_samples,
};
pub use sampling::PointSampling;
pub use scan::{Scan, import_scan};
pub use zip_files::{MAX_ZIP_EXPANDED_BYTES, files_from_zip, zip_file_map};

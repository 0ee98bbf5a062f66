//! Episodes, observations, keyframe actions and dense control's delta actions, keyframe discovery and the training samples a
//! demonstration implies, the fused point cloud of an observation and its down-sampling: the types
//! every other room shares. Reading (and writing) RLBench episodes is [`rlbench`]; a user's own scans
//! (zip, PLY, PCD, RGB-D with a camera JSON, the fit into the workspace) are [`scan`]. Every importer
//! reads a [`FileMap`] of bytes, so the web page and the native tools share one code path.

pub mod delta;
pub mod episode;
pub mod error;
pub mod files;
pub mod keyframes;
pub mod point_cloud;
pub mod rlbench;
pub mod samples;
pub mod sampling;
pub mod scan;

pub use delta::{
    DENSE_CAMERAS, DeltaAction, DenseTurn, MAX_STEP_METRES, MAX_STEP_RADIANS, dense_actions,
    dense_labels,
};
pub use episode::{CameraView, DepthImage, Episode, KeyframeAction, Observation, RgbImage};
pub use error::DataError;
pub use files::FileMap;
pub use keyframes::discover_keyframes;
pub use point_cloud::{PointCloud, SourcePoint};
pub use rlbench::{EpisodeLocation, RLBENCH_CAMERAS, find_episodes, import_episode};
pub use samples::{
    DEMO_AUGMENTATION_EVERY, EPISODE_LENGTH, SCAN_PROPRIOCEPTION, TrainingSample, keyframe_action,
    proprioception, training_samples,
};
pub use sampling::PointSampling;
pub use scan::{
    BoundsFit, CloudFile, FitMode, FittedScan, GREY, MAX_ZIP_EXPANDED_BYTES, Scan, ScanCamera,
    ScanDepth, files_from_zip, fit_into_bounds, fit_scan, import_rgbd, import_scan,
    parse_camera_json, read_pcd, read_ply, rgbd_points, zip_file_map,
};

//! Episodes, observations and keyframe actions; reading (and writing) RLBench episodes (from a directory natively, or
//! from file bytes in memory as the web page has them); keyframe discovery; and the training samples a
//! demonstration implies.

pub mod episode;
pub mod error;
pub mod files;
pub mod image;
pub mod keyframes;
pub mod low_dim;
pub mod pickle_writer;
pub mod point_cloud;
pub mod rlbench;
pub mod rlbench_writer;
pub mod samples;
pub mod sampling;

pub use episode::{CameraView, DepthImage, Episode, KeyframeAction, Observation, RgbImage};
pub use error::DataError;
pub use files::FileMap;
pub use keyframes::discover_keyframes;
pub use point_cloud::PointCloud;
pub use rlbench::{EpisodeLocation, RLBENCH_CAMERAS, find_episodes, import_episode};
pub use samples::{
    DEMO_AUGMENTATION_EVERY, EPISODE_LENGTH, TrainingSample, keyframe_action, proprioception,
    training_samples,
};
pub use sampling::PointSampling;

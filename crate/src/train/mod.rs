//! Training (native only): the authors' recipe — losses with dense supervision, AdamW with warm-up and
//! a cosine schedule, SE(3) augmentation about the keyframe, colour drop, demo augmentation, FPS
//! resampling — with logs, checkpoints, resumption and loss-curve pictures.

pub mod augment;
pub mod dataset;
pub mod loss;
pub mod plot;
pub mod trainer;

pub use augment::Augmentation;
pub use dataset::TrainingSet;
pub use trainer::{StepLog, TrainConfig, TrainError, TrainedRun, train};

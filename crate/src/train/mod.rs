//! Training (native only): the authors' recipe — losses with dense supervision, AdamW with warm-up and
//! a cosine schedule, SE(3) augmentation about the keyframe, colour drop, demo augmentation, FPS
//! resampling — and dense control's loss, with logs, checkpoints, resumption and loss-curve pictures.

pub mod augment;
pub mod config;
pub mod dagger;
pub mod dataset;
pub mod dense_dataset;
pub mod dense_loss;
pub mod dense_trainer;
pub mod error;
pub mod loss;
pub mod plot;
mod replica;
pub mod run_folder;
mod run_loop;
pub mod semantic_cache;
pub mod trainer;

pub use augment::Augmentation;
pub use config::TrainConfig;
pub use dataset::TrainingSet;
pub use dense_dataset::DenseTrainingSet;
pub use dense_trainer::{DenseStepLog, DenseTrainedRun, train_dense};
pub use error::TrainError;
pub use run_folder::{StepLog, checkpoints, last_checkpoints, read_log, wall_seconds};
pub use trainer::{TrainedRun, train, train_on};

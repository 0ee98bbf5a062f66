//! Why training stops: the data, the network, the run's files, settings that cannot train, a resume
//! with other settings, divergence.

use crate::model::ModelError;
use std::path::Path;

/// Why training stopped.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The data.
    #[error(transparent)]
    Data(#[from] crate::data::DataError),
    /// The network or weights.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Files of the run.
    #[error("{file}: {reason}")]
    Io {
        /// The path.
        file: String,
        /// What failed.
        reason: String,
    },
    /// Nothing to train on.
    #[error("no training samples: no demonstrations, or none with a keyframe")]
    NoSamples,
    /// A setting that cannot train.
    #[error("training configuration: {field} = {value}: {reason}")]
    Config {
        /// The field.
        field: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// `--resume` with other settings than the run was started with.
    #[error(
        "{file}: the run was started with other settings ({field} differs); resume with the same options, or use a new --out"
    )]
    ResumeMismatch {
        /// The run's `train_config.json`.
        file: String,
        /// The first top-level field that differs.
        field: String,
    },
    /// The loss stopped being a number.
    #[error("step {step}: the loss is {value} (diverged); lower --lr")]
    Diverged {
        /// The step.
        step: usize,
        /// The loss.
        value: f64,
    },
    /// The thread that builds the next batch stopped without handing one over (it panicked).
    #[error("the batch-building thread stopped unexpectedly")]
    BatchBuilder,
    /// The second replica's thread stopped without handing its gradients back (it panicked).
    #[error("the second replica's thread stopped unexpectedly")]
    Replica,
}

pub(crate) fn io(path: &Path, e: impl std::fmt::Display) -> TrainError {
    TrainError::Io { file: path.display().to_string(), reason: e.to_string() }
}

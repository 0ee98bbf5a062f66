//! Errors of building the network's input and of loading its weights.

use thiserror::Error;

/// An error of the model layer, naming the tensor or field at fault.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// An input array of the wrong size.
    #[error("input `{field}` has {got} values, expected {expected} ({shape})")]
    InputShape {
        /// The input.
        field: String,
        /// Values found.
        got: usize,
        /// Values expected.
        expected: usize,
        /// The expected shape.
        shape: String,
    },
    /// Fewer points than the backbone's total stride.
    #[error("the cloud has {points} points; the network needs at least {minimum}")]
    TooFewPoints {
        /// Points given.
        points: usize,
        /// The product of the strides.
        minimum: usize,
    },
    /// A NaN or infinite input value.
    #[error("input `{field}` value {index} is {value}, not a finite number")]
    NonFinite {
        /// The input.
        field: String,
        /// Its flat index.
        index: usize,
        /// The value.
        value: f32,
    },
    /// A network with `point_normals` run without the points' normals.
    #[error("this network reads each point's surface normal (point_normals), and none were given")]
    NormalsMissing,
    /// Semantic features given to a network built without the semantic branch.
    #[error("semantic features were given, but this network has no semantic branch")]
    SemanticWithoutBranch,
    /// A network with a semantic slot run without semantic features.
    #[error(
        "this network fuses {channels} channels of semantic features after stage 2, and none were given"
    )]
    SemanticMissing {
        /// The slot's channels.
        channels: usize,
    },
    /// A configuration value the network cannot be built with.
    #[error("configuration field `{field}` = {value}: {reason}")]
    Config {
        /// The field.
        field: String,
        /// Its value.
        value: String,
        /// What is wrong.
        reason: String,
    },
    /// A weights file that does not fit the network.
    #[error("{file}: {reason}")]
    Weights {
        /// The weights file.
        file: String,
        /// Missing, unexpected or mis-shaped tensors, by name.
        reason: String,
    },
}

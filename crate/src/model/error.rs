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
    #[error("an input value is {value}, not a finite number")]
    NonFinite {
        /// The value.
        value: f32,
    },
    /// Semantic features given to a network built without the semantic branch.
    #[error("semantic features were given, but this network has no semantic branch")]
    SemanticWithoutBranch,
    /// A weights file that does not fit the network.
    #[error("{file}: {reason}")]
    Weights {
        /// The weights file.
        file: String,
        /// Missing, unexpected or mis-shaped tensors, by name.
        reason: String,
    },
}

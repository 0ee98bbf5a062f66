//! What follows a layer of the network: ReLU or nothing. The one switch every convolution and dense
//! block takes, by name rather than as a positional `bool`.

use burn::prelude::*;
use burn::tensor::activation::relu;

/// The activation after a layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activation {
    /// `max(x, 0)`.
    Relu,
    /// The layer's output as it is.
    Identity,
}

impl Activation {
    /// Applies it.
    ///
    /// # Shapes
    /// `x: [..]` -> the same shape.
    pub fn apply<const D: usize>(self, x: Tensor<D>) -> Tensor<D> {
        match self {
            Self::Relu => relu(x),
            Self::Identity => x,
        }
    }
}

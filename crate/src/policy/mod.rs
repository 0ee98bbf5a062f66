//! The policy around the network (preprocess -> network -> action): an [`Observation`] (or a scan's
//! world-frame cloud) in, the next [`KeyframeAction`] out, with the per-point data behind it for the
//! viewer and the time of every stage.
//!
//! - [`config`]: what a model folder's `config.json` holds (network, bounds, sampling).
//! - [`preprocess`]: the one crop -> sample -> normalize, which training calls too.
//! - [`dense_input`]: dense control's cloud (front and wrist cameras, the end-effector frame).
//! - [`dense_policy`]: a dense-control policy, its model folder and one delta action.
//! - [`prediction`]: the prediction, its stage timings, and why one fails.
//! - [`predict`]: the [`Policy`] and its one prediction core, read back synchronously or not.
//! - [`imagenet`]: a camera image -> a 2-D encoder's input, torchvision's ImageNet way (resizing as
//!   PIL does in [`resample`]).
//! - [`clip_input`]: the authors' camera image (on `[-1, 1]`) -> the CLIP trunk's input, CLIP's
//!   normalization and the 128 -> 256 bilinear resize.
//! - [`semantic_input`]: an observation's cameras -> the semantic trunk's input, by encoder.
//! - [`semantic_colours`]: the per-point semantic features as colours (principal components).
//! - [`folder`]: the model folder (`config.json` + `model.safetensors`), from bytes or a directory.
//!
//! [`Observation`]: crate::data::Observation
//! [`KeyframeAction`]: crate::data::KeyframeAction

pub mod clip_input;
pub mod config;
pub mod dense_input;
pub mod dense_policy;
pub mod folder;
pub mod imagenet;
pub mod predict;
pub mod prediction;
pub mod preprocess;
pub mod resample;
pub mod semantic_colours;
pub mod semantic_input;

pub use config::{Control, PolicyConfig};
pub use dense_policy::{DensePolicy, DensePrediction};
#[cfg(not(target_arch = "wasm32"))]
pub use folder::PolicySource;
pub use predict::{Policy, read_sync};
pub use prediction::{PolicyError, Prediction, StageTimings};
pub use preprocess::{NetworkPoints, Perturb, PointSource, preprocess};

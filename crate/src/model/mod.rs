//! The SGRv2 network in burn: presets, the PointNeXt blocks (one file each), the action heads (keyframe
//! and dense control's), the
//! index plan that FPS / ball query / 3-NN compute in plain Rust before the tensor forward, and its
//! weights under the authors' state-dict names ([`weights`], and their PyTorch checkpoints,
//! [`torch_checkpoint`] on [`torch_pickle`]); the semantic branch's 2-D encoders
//! ([`semantic`]). Uses [`crate::geometry`] alone; the policy around the network (preprocessing,
//! decoding, the model folder) is [`crate::policy`].

pub mod activation;
pub mod batch_norm;
pub mod config;
pub mod conv_bn;
pub mod decoder;
pub mod dense;
pub mod dense_heads;
pub mod encoder;
pub mod error;
pub mod feature_propagation;
pub mod heads;
pub mod input;
pub mod inv_res_mlp;
pub mod local_aggregation;
pub mod params;
pub mod plan;
pub mod point_features;
pub mod seg_head;
pub mod semantic;
pub mod set_abstraction;
pub mod sgrv2;
pub mod sgrv2_dense;
#[cfg(feature = "parity")]
pub mod tensor_file;
pub mod torch_checkpoint;
pub mod torch_pickle;
pub mod trace;
pub mod weights;
pub mod yaw_frames;
pub mod yaw_period;

pub use config::{AblationConfig, PointNextConfig, SgrV2Config};
pub use dense_heads::DenseOutput;
pub use error::ModelError;
pub use heads::SgrV2Output;
pub use input::{BatchArrays, NetworkInput, SemanticInput, SemanticSource};
pub use sgrv2::SgrV2;
pub use sgrv2_dense::SgrV2Dense;
pub use trace::Trace;

//! The SGRv2 network in burn: presets, the PointNeXt blocks (one file each), the action heads, and the
//! index plan that FPS / ball query / 3-NN compute in plain Rust before the tensor forward.

pub mod config;
pub mod conv_bn;
pub mod decoder;
pub mod dense;
pub mod encoder;
pub mod error;
pub mod feature_propagation;
pub mod heads;
pub mod input;
pub mod inv_res_mlp;
pub mod local_aggregation;
pub mod params;
pub mod plan;
pub mod policy;
pub mod seg_head;
pub mod set_abstraction;
pub mod sgrv2;
pub mod trace;

pub use config::{AblationConfig, PointNextConfig, SgrV2Config};
pub use error::ModelError;
pub use heads::SgrV2Output;
pub use input::NetworkInput;
pub use policy::{Policy, PolicyConfig, PolicyError, Prediction, StageTimings};
pub use sgrv2::SgrV2;
pub use trace::Trace;

//! SGRv2 — the sample-efficient keyframe manipulation policy of "Leveraging Locality to Boost Sample
//! Efficiency in Robotic Manipulation" (Zhang et al., CoRL 2024) — in Rust, natively and in WebAssembly.
//!
//! - [`geometry`]: cameras, RGB-D to points, scene bounds, farthest point sampling, ball query, 3-NN,
//!   poses and rotation bins. Plain functions over plain data.
//! - [`data`]: episodes, observations and keyframe actions; the RLBench importer (from a directory or from
//!   bytes in memory); keyframe discovery and the training samples it implies.
//! - [`model`]: the SGRv2 network in burn, on whatever device it is given.
//! - [`sim`]: the RLBench-style task suite: scenes, rendering, experts, closed-loop execution.
//! - [`weights`]: safetensors under the authors' state-dict names.

pub mod data;
#[cfg(feature = "network")]
pub mod eval;
pub mod geometry;
#[cfg(feature = "network")]
pub mod model;
pub mod sim;
#[cfg(feature = "network")]
pub mod tensor_file;
#[cfg(all(feature = "network", not(target_arch = "wasm32")))]
pub mod train;
#[cfg(feature = "network")]
pub mod weights;

//! SGRv2 — the sample-efficient keyframe manipulation policy of "Leveraging Locality to Boost Sample
//! Efficiency in Robotic Manipulation" (Zhang et al., CoRL 2024) — in Rust, natively and in WebAssembly.
//!
//! - [`geometry`]: cameras, RGB-D to points, scene bounds, farthest point sampling, ball query, 3-NN,
//!   poses and rotation bins. Plain functions over plain data.
//! - [`data`]: episodes, observations and keyframe actions; the RLBench importer (from a directory or from
//!   bytes in memory); keyframe discovery and the training samples it implies.
//! - [`model`]: the SGRv2 network in burn, on whatever device it is given, and its weights under the
//!   authors' state-dict names.
//! - [`policy`]: observation -> network input (the one crop -> sample -> normalize) -> keyframe
//!   action; the model folder.
//! - [`sim`]: the RLBench-style task suite: scenes, rendering, experts, keyframe execution.
//! - [`train`] (native): losses, augmentation, the training loop, checkpoints.
//! - [`eval`]: metrics, offline evaluation, the one closed loop, reports.
//! - [`site`]: the demo page's data (the typed manifest, and its builder).
//!
//! A room uses only the rooms above it in this list (`sim` needs geometry and data alone).

pub mod data;
#[cfg(feature = "network")]
pub mod eval;
pub mod geometry;
#[cfg(feature = "network")]
pub mod model;
#[cfg(feature = "network")]
pub mod policy;
pub mod sim;
#[cfg(feature = "network")]
pub mod site;
#[cfg(all(feature = "network", not(target_arch = "wasm32")))]
pub mod train;

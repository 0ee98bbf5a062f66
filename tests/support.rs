//! Shared helpers of the integration tests: where the real RLBench episodes in `../shared` are.

use std::path::PathBuf;

/// The repository root.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A real RLBench `reach_target` episode (`0` or `1`) in `../shared/rlbench`.
pub fn rlbench_episode(k: usize) -> PathBuf {
    repo_root().join(format!("../shared/rlbench/reach_target/variation0/episodes/episode{k}"))
}

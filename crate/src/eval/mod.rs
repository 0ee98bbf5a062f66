//! Evaluation: closed-loop success in the task suite on fresh seeds, offline errors against held-out
//! demonstrations, and reports (a table for the terminal, JSON for the page).

pub mod closed_loop;
pub mod offline;

pub use closed_loop::{ClosedLoopReport, EpisodeOutcome, closed_loop};
pub use offline::{KeyframeError, KeyframeMetrics, OfflineReport, offline};

/// The first seed of evaluation episodes: far from the training seeds (0, 1, ...).
pub const EVAL_SEED_OFFSET: u64 = 100_000;

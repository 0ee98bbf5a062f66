//! Evaluation: closed-loop success in the task suite on fresh seeds (the one closed loop every driver
//! steps, and dense control's), offline errors against held-out demonstrations and a run's fit to its own, and the reports (a table for the terminal,
//! JSON for the page and the model cards).

pub mod closed_loop;
pub mod dense_closed_loop;
pub mod dense_offline;
#[cfg(not(target_arch = "wasm32"))]
pub mod evaluate;
#[cfg(not(target_arch = "wasm32"))]
pub mod evaluate_dense;
#[cfg(not(target_arch = "wasm32"))]
pub mod fit;
pub mod offline;
pub mod trace;

pub use closed_loop::{
    ClosedLoopEpisode, ClosedLoopReport, ClosedLoopStep, EpisodeOutcome, closed_loop, run_episode,
};
pub use dense_closed_loop::{DenseEpisode, DenseStep, dense_closed_loop, run_dense_episode_async};
pub use dense_offline::{DenseOfflineReport, dense_offline, dense_offline_async};
#[cfg(not(target_arch = "wasm32"))]
pub use evaluate::{EvalError, EvalProgress, EvalReport, EvalSettings, PolicyReport, evaluate};
#[cfg(not(target_arch = "wasm32"))]
pub use evaluate_dense::{DenseEvalReport, DensePolicyReport, evaluate_dense};
#[cfg(not(target_arch = "wasm32"))]
pub use fit::{FIT_LIMIT_M, TrainingFit, training_fit};
pub use offline::{KeyframeError, KeyframeMetrics, OfflineReport, offline, offline_async};
pub use trace::{TraceStep, TracedAction, TracedObject};

/// The first seed of evaluation episodes: far from the training seeds (0, 1, ...).
pub const EVAL_SEED_OFFSET: u64 = 100_000;

/// The first seed of held-out demonstrations (offline errors, the page's sample episodes): apart
/// from the training and the closed-loop seeds.
pub const HELDOUT_SEED_OFFSET: u64 = 200_000;

//! Closed-loop evaluation: the policy drives a task of the suite from its own observations, one
//! keyframe at a time, until success, a failed action, or 25 steps — as RLBench's evaluation does.

use crate::model::{Policy, PolicyError};
use crate::sim::{Env, StepResult, Task};
use serde::{Deserialize, Serialize};

/// How one episode went.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeOutcome {
    /// The scene's seed.
    pub seed: u64,
    /// Whether the task was done.
    pub success: bool,
    /// Keyframe steps taken.
    pub steps: usize,
    /// Why the last action could not be carried out, if so.
    pub blocked: Option<String>,
}

impl EpisodeOutcome {
    /// The outcome of the episode at `seed` once `result` ends it, `None` while it goes on. The one
    /// rule for every closed-loop driver (this module's, and the web page's with asynchronous reads).
    pub fn when_done(seed: u64, result: StepResult) -> Option<Self> {
        result.done.then_some(Self {
            seed,
            success: result.success,
            steps: result.steps,
            blocked: result.blocked,
        })
    }
}

/// Closed-loop results over a set of seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClosedLoopReport {
    /// The task.
    pub task: String,
    /// Fraction of successful episodes.
    pub success_rate: f64,
    /// Every episode.
    pub episodes: Vec<EpisodeOutcome>,
}

/// Runs `policy` on `task` for every seed in `seeds`, calling `progress(done, total)` after each.
pub fn closed_loop(
    policy: &Policy,
    task: &'static dyn Task,
    seeds: &[u64],
    mut progress: impl FnMut(usize, usize),
) -> Result<ClosedLoopReport, PolicyError> {
    let mut episodes = Vec::with_capacity(seeds.len());
    for (i, &seed) in seeds.iter().enumerate() {
        let mut env = Env::new(task, seed);
        let outcome = loop {
            let prediction = policy.predict(&env.observe(), env.steps())?;
            if let Some(outcome) = EpisodeOutcome::when_done(seed, env.step(&prediction.action)) {
                break outcome;
            }
        };
        episodes.push(outcome);
        progress(i + 1, seeds.len());
    }
    let successes = episodes.iter().filter(|e| e.success).count();
    Ok(ClosedLoopReport {
        task: task.name().into(),
        success_rate: successes as f64 / episodes.len().max(1) as f64,
        episodes,
    })
}

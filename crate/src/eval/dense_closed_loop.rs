//! Dense control's closed loop: the policy drives a task of the suite one delta action per step,
//! from its own observations (front and wrist cameras), until success or the task's step limit
//! ([`crate::sim::dense_env`]). The same outcome and report as keyframe control's closed loop.

use super::closed_loop::{ClosedLoopReport, EpisodeOutcome};
use crate::data::Observation;
use crate::policy::{DensePolicy, DensePrediction, PolicyError};
use crate::sim::{DenseEnv, Palette, StepResult, Task};

/// One step: what the policy saw and did, and what executing it did.
#[derive(Clone, Debug)]
pub struct DenseStep {
    /// The observation the action was computed from.
    pub observation: Observation,
    /// The action and the per-point data behind it.
    pub prediction: DensePrediction,
    /// What executing it did.
    pub result: StepResult,
}

/// A dense closed-loop episode of a task at a seed, stepped by its driver.
pub struct DenseEpisode {
    env: DenseEnv,
    seed: u64,
    outcome: Option<EpisodeOutcome>,
}

impl DenseEpisode {
    /// The episode of `task` at `seed`, its distractors coloured from `palette`.
    pub fn new(task: &'static dyn Task, seed: u64, palette: Palette) -> Self {
        Self { env: DenseEnv::new(task, seed, palette), seed, outcome: None }
    }

    /// The environment as it is now.
    pub fn env(&self) -> &DenseEnv {
        &self.env
    }

    /// How the episode ended, once it has.
    pub fn outcome(&self) -> Option<&EpisodeOutcome> {
        self.outcome.as_ref()
    }

    /// One step: observe, act with `policy`, execute. After the end the environment repeats its
    /// last result.
    pub fn step(&mut self, policy: &DensePolicy) -> Result<DenseStep, PolicyError> {
        let observation = self.env.observe();
        let prediction = policy.act(&observation)?;
        let result = self.env.step(&prediction.action);
        if self.outcome.is_none() {
            self.outcome = EpisodeOutcome::when_done(self.seed, &result);
        }
        Ok(DenseStep { observation, prediction, result })
    }
}

/// Runs the dense episode of `task` at `seed` to its end.
pub fn run_dense_episode(
    policy: &DensePolicy,
    task: &'static dyn Task,
    seed: u64,
    palette: Palette,
) -> Result<EpisodeOutcome, PolicyError> {
    let mut episode = DenseEpisode::new(task, seed, palette);
    loop {
        episode.step(policy)?;
        if let Some(outcome) = episode.outcome.take() {
            return Ok(outcome);
        }
    }
}

/// Runs `policy` on `task` for every seed of `seeds`, calling `progress(done, total)` after each.
pub fn dense_closed_loop(
    policy: &DensePolicy,
    task: &'static dyn Task,
    seeds: &[u64],
    palette: Palette,
    mut progress: impl FnMut(usize, usize),
) -> Result<ClosedLoopReport, PolicyError> {
    let mut episodes = Vec::with_capacity(seeds.len());
    for (i, &seed) in seeds.iter().enumerate() {
        episodes.push(run_dense_episode(policy, task, seed, palette)?);
        progress(i + 1, seeds.len());
    }
    Ok(ClosedLoopReport::new(task, palette, episodes))
}

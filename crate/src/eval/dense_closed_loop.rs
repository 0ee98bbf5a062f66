//! Dense control's closed loop: the policy drives a task of the suite one delta action per step,
//! from its own observations (front and wrist cameras), until success or the task's step limit
//! ([`crate::sim::dense_env`]). The same outcome and report as keyframe control's closed loop, and
//! the same drivers: [`DenseEpisode::step_async`] is the one observe -> act -> execute step (`sgrv2
//! eval` through [`dense_closed_loop`], the page's evaluator through [`run_dense_episode_async`], the
//! page's stepwise run one step per click), its synchronous form driving it with [`read_sync`].

use super::closed_loop::{ClosedLoopReport, EpisodeOutcome};
use crate::data::Observation;
use crate::policy::{DensePolicy, DensePrediction, PolicyError, read_sync};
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
    /// The observation of the current state, once rendered (the next step acts from it).
    observation: Option<Observation>,
}

impl DenseEpisode {
    /// The episode of `task` at `seed`, its distractors coloured from `palette`.
    pub fn new(task: &'static dyn Task, seed: u64, palette: Palette) -> Self {
        Self { env: DenseEnv::new(task, seed, palette), seed, outcome: None, observation: None }
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The environment as it is now.
    pub fn env(&self) -> &DenseEnv {
        &self.env
    }

    /// How the episode ended, once it has.
    pub fn outcome(&self) -> Option<&EpisodeOutcome> {
        self.outcome.as_ref()
    }

    /// What the front and wrist cameras and the robot's sensors see now. Rendered once per state: a
    /// driver that shows it (the page, after every step) and the next step share the one rendering.
    pub fn observation(&mut self) -> &Observation {
        self.observation.get_or_insert_with(|| self.env.observe())
    }

    /// One step: observe, act with `policy`, execute (synchronous reads: the CPU backend, or
    /// native wgpu). After the end the environment repeats its last result.
    pub fn step(&mut self, policy: &DensePolicy) -> Result<DenseStep, PolicyError> {
        read_sync(self.step_async(policy))
    }

    /// [`DenseEpisode::step`] with asynchronous reads, as WebGPU in the browser requires.
    pub async fn step_async(&mut self, policy: &DensePolicy) -> Result<DenseStep, PolicyError> {
        let observation = self.observation.take().unwrap_or_else(|| self.env.observe());
        let prediction = policy.act_async(&observation).await?;
        let result = self.env.step(&prediction.action);
        if self.outcome.is_none() {
            self.outcome = EpisodeOutcome::when_done(self.seed, &result);
        }
        Ok(DenseStep { observation, prediction, result })
    }
}

/// Runs the dense episode of `task` at `seed` to its end (asynchronous reads: the page's
/// evaluator), calling `on_step` with the episode and each step after the step.
pub async fn run_dense_episode_async(
    policy: &DensePolicy,
    task: &'static dyn Task,
    seed: u64,
    palette: Palette,
    mut on_step: impl FnMut(&DenseEpisode, &DenseStep),
) -> Result<EpisodeOutcome, PolicyError> {
    let mut episode = DenseEpisode::new(task, seed, palette);
    loop {
        let step = episode.step_async(policy).await?;
        on_step(&episode, &step);
        if let Some(outcome) = episode.outcome.take() {
            return Ok(outcome);
        }
    }
}

/// Runs `policy` on `task` for every seed of `seeds` (synchronous reads), calling `on_step` after
/// every step and `progress(done, total)` after each episode.
pub fn dense_closed_loop(
    policy: &DensePolicy,
    task: &'static dyn Task,
    seeds: &[u64],
    palette: Palette,
    mut on_step: impl FnMut(&DenseEpisode, &DenseStep),
    mut progress: impl FnMut(usize, usize),
) -> Result<ClosedLoopReport, PolicyError> {
    let mut episodes = Vec::with_capacity(seeds.len());
    for (i, &seed) in seeds.iter().enumerate() {
        episodes.push(read_sync(run_dense_episode_async(
            policy,
            task,
            seed,
            palette,
            &mut on_step,
        ))?);
        progress(i + 1, seeds.len());
    }
    Ok(ClosedLoopReport::new(task, palette, episodes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::SgrV2Config;
    use crate::policy::PolicyConfig;
    use crate::sim::task_by_name;
    use burn::prelude::Device;

    #[test]
    fn a_step_acts_from_the_observation_shown_and_the_next_is_of_the_state_after_it() {
        let config = PolicyConfig::dense(SgrV2Config::tiny());
        let policy = DensePolicy::new(config, &Device::flex()).unwrap();
        let task = task_by_name("reach_target").unwrap();
        let mut episode = DenseEpisode::new(task, 3, Palette::Training);
        let shown = episode.observation().clone();
        let step = episode.step(&policy).unwrap();
        assert_eq!(step.observation.label, shown.label);
        assert_eq!(step.observation.gripper_pose, shown.gripper_pose);
        assert_eq!(step.result.steps, 1);
        assert_eq!(step.prediction.weights.len(), step.prediction.cloud.xyz.len());
        assert_eq!(step.prediction.targets.len(), step.prediction.cloud.xyz.len());
        let moved = episode.env().scene().gripper.pose;
        let after = episode.observation();
        assert!(after.label.ends_with("dense step 1"), "{}", after.label);
        assert_eq!(after.gripper_pose, moved);
    }
}

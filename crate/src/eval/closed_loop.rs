//! The closed loop: the policy drives a task of the suite from its own observations, one keyframe at a
//! time, until success, a failed action, or 25 steps — as RLBench's evaluation does. One
//! implementation: [`ClosedLoopEpisode::step`] is the observe -> predict -> execute step every driver
//! takes (`sgrv2 eval` through [`closed_loop`], the page's evaluator through [`run_episode`], the page's
//! stepwise run one step per click), and [`EpisodeOutcome::when_done`] the one rule of when it ends.

use crate::data::Observation;
use crate::policy::{Policy, PolicyError, Prediction, read_sync};
use crate::sim::{Env, Palette, StepResult, Task};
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
    /// The outcome of the episode at `seed` once `result` ends it, `None` while it goes on.
    pub fn when_done(seed: u64, result: &StepResult) -> Option<Self> {
        result.done.then(|| Self {
            seed,
            success: result.success,
            steps: result.steps,
            blocked: result.blocked.clone(),
        })
    }
}

/// One closed-loop step: what the policy saw and predicted, and what executing it did.
#[derive(Clone, Debug)]
pub struct ClosedLoopStep {
    /// The observation the prediction was made from.
    pub observation: Observation,
    /// Keyframe steps taken before this one (the policy's time feature).
    pub step: usize,
    /// The prediction.
    pub prediction: Prediction,
    /// What executing its action did.
    pub result: StepResult,
}

/// A closed-loop episode of a task at a seed, stepped by its driver.
pub struct ClosedLoopEpisode {
    env: Env,
    seed: u64,
    outcome: Option<EpisodeOutcome>,
    /// The observation of the current state, once rendered (the next step predicts from it).
    observation: Option<Observation>,
}

impl ClosedLoopEpisode {
    /// The episode of `task` at `seed`, its distractors coloured from `palette`, before its first
    /// step.
    pub fn new(task: &'static dyn Task, seed: u64, palette: Palette) -> Self {
        Self { env: Env::new(task, seed, palette), seed, outcome: None, observation: None }
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The environment as it is now (the scene, its cameras, the steps taken).
    pub fn env(&self) -> &Env {
        &self.env
    }

    /// What the cameras and the robot's sensors see now. Rendered once per state: a driver that
    /// shows it (the page, after every step) and the next step share the one rendering.
    pub fn observation(&mut self) -> &Observation {
        self.observation.get_or_insert_with(|| self.env.observe())
    }

    /// How the episode ended, once it has.
    pub fn outcome(&self) -> Option<&EpisodeOutcome> {
        self.outcome.as_ref()
    }

    /// One step: observe, predict with `policy` (asynchronous reads), execute. After the episode
    /// has ended, the environment repeats its last result.
    pub async fn step(&mut self, policy: &Policy) -> Result<ClosedLoopStep, PolicyError> {
        let observation = self.observation.take().unwrap_or_else(|| self.env.observe());
        let step = self.env.steps();
        let prediction = policy.predict_async(&observation, step).await?;
        let result = self.env.step(&prediction.action);
        if self.outcome.is_none() {
            self.outcome = EpisodeOutcome::when_done(self.seed, &result);
        }
        Ok(ClosedLoopStep { observation, step, prediction, result })
    }
}

/// Runs the episode of `task` at `seed` (distractors from `palette`) to its end, calling `on_step`
/// with the episode and each step after the step.
pub async fn run_episode(
    policy: &Policy,
    task: &'static dyn Task,
    seed: u64,
    palette: Palette,
    mut on_step: impl FnMut(&ClosedLoopEpisode, &ClosedLoopStep),
) -> Result<EpisodeOutcome, PolicyError> {
    let mut episode = ClosedLoopEpisode::new(task, seed, palette);
    loop {
        let step = episode.step(policy).await?;
        on_step(&episode, &step);
        if let Some(outcome) = episode.outcome.take() {
            return Ok(outcome);
        }
    }
}

/// Closed-loop results over a set of seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClosedLoopReport {
    /// The task.
    pub task: String,
    /// The palette of the scenes' distractors (reports written before palettes read as training).
    #[serde(default)]
    pub palette: Palette,
    /// Fraction of successful episodes.
    pub success_rate: f64,
    /// Every episode.
    pub episodes: Vec<EpisodeOutcome>,
}

/// Runs `policy` on `task` for every seed in `seeds` (distractors from `palette`) with synchronous
/// reads (the CPU backend, or native wgpu), calling `on_step` after every step and
/// `progress(done, total)` after each episode.
pub fn closed_loop(
    policy: &Policy,
    task: &'static dyn Task,
    seeds: &[u64],
    palette: Palette,
    mut on_step: impl FnMut(&ClosedLoopEpisode, &ClosedLoopStep),
    mut progress: impl FnMut(usize, usize),
) -> Result<ClosedLoopReport, PolicyError> {
    let mut episodes = Vec::with_capacity(seeds.len());
    for (i, &seed) in seeds.iter().enumerate() {
        episodes.push(read_sync(run_episode(policy, task, seed, palette, &mut on_step))?);
        progress(i + 1, seeds.len());
    }
    Ok(ClosedLoopReport::new(task, palette, episodes))
}

impl ClosedLoopReport {
    /// The report of `episodes` of `task` (distractors from `palette`).
    pub fn new(task: &dyn Task, palette: Palette, episodes: Vec<EpisodeOutcome>) -> Self {
        let successes = episodes.iter().filter(|e| e.success).count();
        Self {
            task: task.name().into(),
            palette,
            success_rate: successes as f64 / episodes.len().max(1) as f64,
            episodes,
        }
    }
}

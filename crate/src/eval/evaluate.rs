//! The evaluation `sgrv2 eval` prints and `sgrv2 ship` records: policy folders on a suite task —
//! closed-loop success over fresh seeds (disjoint from the training seeds) and offline errors on
//! held-out demonstrations — with the success's mean and spread over the policies.

use super::closed_loop::{ClosedLoopEpisode, ClosedLoopReport, ClosedLoopStep, closed_loop};
use super::offline::{OfflineReport, offline};
use super::{EVAL_SEED_OFFSET, HELDOUT_SEED_OFFSET};
use crate::data::Episode;
use crate::model::ModelError;
use crate::policy::{PolicyError, PolicySource};
use crate::sim::{DemoError, Palette, Task, demonstration_episodes, task_by_name};
use burn::prelude::Device;
use serde::Serialize;
use std::path::Path;

/// What to evaluate on.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalSettings {
    /// The suite task.
    pub task: String,
    /// Closed-loop episodes.
    pub episodes: u64,
    /// Seed of the first closed-loop episode.
    pub seed: u64,
    /// The palette of the closed-loop scenes' distractors (the held-out demonstrations keep the
    /// training colours).
    pub palette: Palette,
    /// Held-out demonstrations for the offline errors.
    pub heldout: u64,
    /// Seed of the first of them: [`HELDOUT_SEED_OFFSET`], or a training's `--demo-seed` to measure
    /// how well the policy fits its own demonstrations.
    pub heldout_seed: u64,
}

impl EvalSettings {
    /// `episodes` closed-loop episodes of `task` from [`EVAL_SEED_OFFSET`] in the training colours,
    /// 5 held-out demonstrations from [`HELDOUT_SEED_OFFSET`].
    pub fn new(task: &str, episodes: u64) -> Self {
        Self {
            task: task.into(),
            episodes,
            seed: EVAL_SEED_OFFSET,
            palette: Palette::Training,
            heldout: 5,
            heldout_seed: HELDOUT_SEED_OFFSET,
        }
    }
}

/// Why an evaluation could not run.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// Not a suite task.
    #[error("task `{0}`: unknown (see sgrv2 generate --list)")]
    UnknownTask(String),
    /// Nothing to run.
    #[error("{0}")]
    Empty(&'static str),
    /// A held-out demonstration failed.
    #[error(transparent)]
    Demo(#[from] DemoError),
    /// A policy folder did not load.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A prediction failed.
    #[error(transparent)]
    Policy(#[from] PolicyError),
}

/// One policy's results.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PolicyReport {
    /// The policy folder.
    pub model: String,
    /// Closed loop.
    pub closed_loop: ClosedLoopReport,
    /// Offline.
    pub offline: OfflineReport,
}

/// The whole evaluation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvalReport {
    /// The task.
    pub task: String,
    /// Mean closed-loop success over the policies.
    pub success_rate: f64,
    /// Its spread: the standard deviation over checkpoints, or for one policy the binomial standard
    /// error `sqrt(p (1 - p) / n)`.
    pub success_spread: f64,
    /// Every policy evaluated.
    pub policies: Vec<PolicyReport>,
}

/// How far an evaluation is: `policy` of `policies`, `episode` of `episodes` done.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvalProgress<'a> {
    /// The policy folder being evaluated.
    pub model: &'a std::path::Path,
    /// Closed-loop episodes done for it.
    pub episode: usize,
    /// Closed-loop episodes per policy.
    pub episodes: usize,
}

/// Evaluates the policy folders `models` with `settings` on `device`, reporting `progress` and
/// calling `on_step` with the policy's path, the episode and each closed-loop step after the step.
pub fn evaluate(
    models: &[PolicySource],
    settings: &EvalSettings,
    device: &Device,
    mut progress: impl FnMut(EvalProgress<'_>),
    mut on_step: impl FnMut(&Path, &ClosedLoopEpisode, &ClosedLoopStep),
) -> Result<EvalReport, EvalError> {
    let (task, heldout, seeds) = evaluation_inputs(settings, models.len())?;
    let mut policies = Vec::new();
    for source in models {
        let policy = source.load(device)?;
        let closed = closed_loop(
            &policy,
            task,
            &seeds,
            settings.palette,
            |episode, step| on_step(source.path(), episode, step),
            |done, total| {
                progress(EvalProgress { model: source.path(), episode: done, episodes: total })
            },
        )?;
        let offline = offline(&policy, &heldout)?;
        policies.push(PolicyReport {
            model: source.path().display().to_string(),
            closed_loop: closed,
            offline,
        });
    }
    let rates: Vec<f64> = policies.iter().map(|p| p.closed_loop.success_rate).collect();
    let (mean, spread) = success_and_spread(&rates, seeds.len());
    Ok(EvalReport {
        task: task.name().into(),
        success_rate: mean,
        success_spread: spread,
        policies,
    })
}

/// The mean success of `rates` (one per policy) and its spread: the standard deviation over the
/// policies, or for one policy the binomial standard error over its `episodes`.
pub(crate) fn success_and_spread(rates: &[f64], episodes: usize) -> (f64, f64) {
    let mean = rates.iter().sum::<f64>() / rates.len().max(1) as f64;
    let spread = if rates.len() > 1 {
        (rates.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (rates.len() - 1) as f64).sqrt()
    } else {
        (mean * (1.0 - mean) / episodes.max(1) as f64).sqrt()
    };
    (mean, spread)
}

/// The task, its held-out demonstrations and the closed-loop seeds an evaluation runs on.
pub(crate) type EvaluationInputs = (&'static dyn Task, Vec<Episode>, Vec<u64>);

/// What `settings` evaluate `models` policies on; an error for an unknown task, no episodes or no
/// policy.
pub(crate) fn evaluation_inputs(
    settings: &EvalSettings,
    models: usize,
) -> Result<EvaluationInputs, EvalError> {
    let task = task_by_name(&settings.task)
        .ok_or_else(|| EvalError::UnknownTask(settings.task.clone()))?;
    if settings.episodes == 0 {
        return Err(EvalError::Empty("--episodes 0: evaluate at least one closed-loop episode"));
    }
    if models == 0 {
        return Err(EvalError::Empty("no policy to evaluate"));
    }
    let heldout = demonstration_episodes(
        task,
        settings.heldout_seed..settings.heldout_seed + settings.heldout,
    )?;
    let seeds: Vec<u64> = (0..settings.episodes).map(|k| settings.seed + k).collect();
    Ok((task, heldout, seeds))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::demonstrate;

    #[test]
    fn the_offline_demonstrations_start_at_the_heldout_seed() {
        let settings = EvalSettings { heldout: 2, ..EvalSettings::new("reach_target", 3) };
        let demos = |from: u64| -> Vec<Episode> {
            let task = task_by_name("reach_target").unwrap();
            (from..from + 2).map(|seed| demonstrate(task, seed).unwrap().episode).collect()
        };
        let (_, heldout, seeds) = evaluation_inputs(&settings, 1).unwrap();
        assert_eq!(seeds, [EVAL_SEED_OFFSET, EVAL_SEED_OFFSET + 1, EVAL_SEED_OFFSET + 2]);
        assert_eq!(heldout, demos(HELDOUT_SEED_OFFSET));
        let training = EvalSettings { heldout_seed: 0, ..settings };
        let (_, own, _) = evaluation_inputs(&training, 1).unwrap();
        assert_eq!(own, demos(0));
        assert_ne!(own, heldout);
    }
}

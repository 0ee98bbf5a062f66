//! `sgrv2 eval` for dense-control policies: closed-loop success over fresh seeds and offline errors
//! on held-out demonstrations ([`super::dense_offline`]), for one model folder or a run's last
//! checkpoints (the paper's protocol), with the same settings and spread as keyframe evaluation.

use super::closed_loop::ClosedLoopReport;
use super::dense_closed_loop::{DenseEpisode, DenseStep, dense_closed_loop};
use super::dense_offline::{DenseOfflineReport, dense_offline};
use super::evaluate::{
    EvalError, EvalProgress, EvalSettings, evaluation_inputs, success_and_spread,
};
use crate::policy::DensePolicy;
use burn::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One dense policy's results.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DensePolicyReport {
    /// The model folder.
    pub model: String,
    /// Closed loop.
    pub closed_loop: ClosedLoopReport,
    /// Offline.
    pub offline: DenseOfflineReport,
}

/// Dense evaluation of one or more model folders of a task.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DenseEvalReport {
    /// The task.
    pub task: String,
    /// Mean closed-loop success over the policies.
    pub success_rate: f64,
    /// Its spread (standard deviation over policies, or the binomial standard error of one).
    pub success_spread: f64,
    /// Every policy.
    pub policies: Vec<DensePolicyReport>,
}

/// Evaluates the dense model folders `models` with `settings` on `device`, reporting `progress`
/// and giving `on_step` every closed-loop step of every model.
pub fn evaluate_dense(
    models: &[PathBuf],
    settings: &EvalSettings,
    device: &Device,
    mut progress: impl FnMut(EvalProgress<'_>),
    mut on_step: impl FnMut(&Path, &DenseEpisode, &DenseStep),
) -> Result<DenseEvalReport, EvalError> {
    let (task, heldout, seeds) = evaluation_inputs(settings, models.len())?;
    let mut policies = Vec::new();
    for dir in models {
        let policy = DensePolicy::load_dir(dir, device)?;
        let closed = dense_closed_loop(
            &policy,
            task,
            &seeds,
            settings.palette,
            |episode, step| on_step(dir, episode, step),
            |done, total| progress(EvalProgress { model: dir, episode: done, episodes: total }),
        )?;
        let offline = dense_offline(&policy, &heldout)?;
        policies.push(DensePolicyReport {
            model: dir.display().to_string(),
            closed_loop: closed,
            offline,
        });
    }
    let rates: Vec<f64> = policies.iter().map(|p| p.closed_loop.success_rate).collect();
    let (success_rate, success_spread) = success_and_spread(&rates, seeds.len());
    Ok(DenseEvalReport { task: task.name().into(), success_rate, success_spread, policies })
}

//! A run's folder: `train_config.json` (resumed only with the same settings), `log.jsonl` (one
//! [`StepLog`] per step), and `checkpoints/step_NNNNNN/` (model and optimizer records, the data RNG's
//! position, and a policy folder for evaluation), written atomically.

use super::config::TrainConfig;
use super::error::{TrainError, io};
use burn::module::Module;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One line of the log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepLog {
    /// The step (from 0).
    pub step: usize,
    /// Learning rate used.
    pub lr: f64,
    /// Total loss.
    pub total: f64,
    /// `300 * L1` translation.
    pub translation: f64,
    /// Rotation cross-entropy (3 axes).
    pub rotation: f64,
    /// Gripper cross-entropy.
    pub gripper: f64,
    /// Collision cross-entropy.
    pub collision: f64,
    /// Dense translation term.
    pub dense_translation: f64,
    /// Dense rotation / gripper / collision term.
    pub dense_others: f64,
    /// Seconds since the run (or its resumption) started.
    pub seconds: f64,
}

/// Refuses to resume a run whose saved settings (`saved`) differ from `ours`, naming the first field.
pub(crate) fn check_same_settings(saved: &str, ours: &str, file: &Path) -> Result<(), TrainError> {
    let saved: serde_json::Value = serde_json::from_str(saved).map_err(|e| io(file, e))?;
    let ours: serde_json::Value = serde_json::from_str(ours).map_err(|e| io(file, e))?;
    let (Some(a), Some(b)) = (saved.as_object(), ours.as_object()) else {
        return Err(io(file, "not a JSON object"));
    };
    match b.iter().find(|(k, v)| a.get(*k) != Some(v)) {
        Some((field, _)) => Err(TrainError::ResumeMismatch {
            file: file.display().to_string(),
            field: field.clone(),
        }),
        None => Ok(()),
    }
}

/// The resumable state saved with a checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct CheckpointState {
    pub(crate) step: usize,
    pub(crate) rng_seed: [u8; 32],
    pub(crate) rng_word_pos: u128,
}

/// The folder of checkpoint `step` of a run.
pub fn checkpoint_dir(run: &Path, step: usize) -> PathBuf {
    run.join("checkpoints").join(format!("step_{step:06}"))
}

/// The steps of the checkpoints a run has, in order.
pub fn checkpoints(run: &Path) -> Vec<usize> {
    let mut steps: Vec<usize> = std::fs::read_dir(run.join("checkpoints"))
        .map(|d| {
            d.filter_map(Result::ok)
                .filter_map(|e| e.file_name().to_str()?.strip_prefix("step_")?.parse().ok())
                .collect()
        })
        .unwrap_or_default();
    steps.sort_unstable();
    steps
}

/// A run's `log.jsonl`, one line per step ([`StepLog`] for keyframe runs,
/// [`super::DenseStepLog`] for dense ones; lines that do not parse are skipped).
pub fn read_log<L: serde::de::DeserializeOwned>(run: &Path) -> Result<Vec<L>, TrainError> {
    let path = run.join("log.jsonl");
    let text = std::fs::read_to_string(&path).map_err(|e| io(&path, e))?;
    Ok(text.lines().filter_map(|l| serde_json::from_str(l).ok()).collect())
}

/// The training time of a log from its lines' `seconds`, which restart at every resumption, so the
/// segments are summed.
pub fn wall_seconds(seconds: impl IntoIterator<Item = f64>) -> f64 {
    let (mut wall, mut previous) = (0.0, 0.0);
    for s in seconds {
        if s < previous {
            wall += previous;
        }
        previous = s;
    }
    wall + previous
}

/// The policy folders of a run's last `n` checkpoints (at least 1), oldest first; an error naming the
/// run when it has none.
pub fn last_checkpoints(run: &Path, n: usize) -> Result<Vec<PathBuf>, TrainError> {
    let steps = checkpoints(run);
    if steps.is_empty() {
        return Err(io(&run.join("checkpoints"), "no checkpoints (step_*) in this run"));
    }
    Ok(steps[steps.len().saturating_sub(n.max(1))..]
        .iter()
        .map(|&s| checkpoint_dir(run, s))
        .collect())
}

/// Writes checkpoint `step` of a run: the model's and the optimizer's records, the data RNG's
/// position, and a policy folder (`config.json` of `config.policy`, `weights` as
/// `model.safetensors`, which also carries BatchNorm's running statistics for a resume).
pub(crate) fn save_checkpoint<M: Module>(
    run: &Path,
    step: usize,
    model: &M,
    optim: &burn::optim::ModuleOptimizer,
    rng: &ChaCha8Rng,
    config: &TrainConfig,
    weights: Vec<u8>,
) -> Result<(), TrainError> {
    // Written under a temporary name and renamed when complete, so a run killed mid-save leaves no
    // half checkpoint for --resume or eval --run to trip on.
    let done = checkpoint_dir(run, step);
    let dir = done.with_extension("partial");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
    model.clone().save_file(dir.join("model.bpk")).map_err(|e| io(&dir.join("model.bpk"), e))?;
    optim.save(dir.join("optimizer.bpk")).map_err(|e| io(&dir.join("optimizer.bpk"), e))?;
    let state =
        CheckpointState { step, rng_seed: rng.get_seed(), rng_word_pos: rng.get_word_pos() };
    let json = serde_json::to_string_pretty(&state).map_err(|e| io(&dir, e))?;
    std::fs::write(dir.join("state.json"), json).map_err(|e| io(&dir.join("state.json"), e))?;
    // The policy folder of this checkpoint, for evaluation.
    let policy = serde_json::to_string_pretty(&config.policy).map_err(|e| io(&dir, e))?;
    std::fs::write(dir.join("config.json"), policy).map_err(|e| io(&dir.join("config.json"), e))?;
    let path = dir.join("model.safetensors");
    std::fs::write(&path, weights).map_err(|e| io(&path, e))?;
    let _ = std::fs::remove_dir_all(&done);
    std::fs::rename(&dir, &done).map_err(|e| io(&done, e))
}

/// A resumed run's start: the checkpoint's step, its data RNG, and the log lines before it.
pub(crate) fn resume_state<L: serde::de::DeserializeOwned>(
    run: &Path,
    step: usize,
    line_step: impl Fn(&L) -> usize,
) -> Result<(ChaCha8Rng, Vec<L>), TrainError> {
    let dir = checkpoint_dir(run, step);
    let text = std::fs::read_to_string(dir.join("state.json")).map_err(|e| io(&dir, e))?;
    let state: CheckpointState = serde_json::from_str(&text).map_err(|e| io(&dir, e))?;
    let mut rng = ChaCha8Rng::from_seed(state.rng_seed);
    rng.set_word_pos(state.rng_word_pos);
    let path = run.join("log.jsonl");
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    let log = text
        .lines()
        .filter_map(|l| serde_json::from_str::<L>(l).ok())
        .filter(|l| line_step(l) < state.step)
        .collect();
    Ok((rng, log))
}

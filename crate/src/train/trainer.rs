//! The training loop: batches of augmented examples, the loss, AdamW with a linear warm-up and a cosine
//! schedule, on burn's autodiff over the CPU backend; a JSON-lines log of every loss term,
//! checkpoints at intervals (resumable: model and optimizer state with their parameter identities,
//! the data RNG's position), and the trained policy folder at the end.

use super::augment::Augmentation;
use super::dataset::{Example, TrainingSet};
use super::loss::{Targets, loss};
use crate::data::PointSampling;
use crate::model::{ModelError, NetworkInput, Policy, PolicyConfig, SgrV2};
use crate::weights::{load_weights_file, save_weights_file};
use burn::module::Module;
use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use burn::store::ModuleRecord;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use web_time::Instant;

/// Everything a training run is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// The policy (network, bounds, sampling).
    pub policy: PolicyConfig,
    /// Optimizer steps.
    pub steps: usize,
    /// Examples per step.
    pub batch: usize,
    /// Peak learning rate.
    pub lr: f64,
    /// AdamW weight decay.
    pub weight_decay: f64,
    /// Linear warm-up steps.
    pub warmup: usize,
    /// Steps between checkpoints.
    pub checkpoint_every: usize,
    /// Seed of the weights and of the data order.
    pub seed: u64,
    /// Dense supervision.
    pub dense: bool,
    /// Demo augmentation (every 10th frame a start).
    pub demo_augmentation: bool,
    /// SE(3) perturbation and colour drop.
    pub augmentation: Augmentation,
}

impl TrainConfig {
    /// The authors' recipe for `policy`: 20,000 steps of batch 16, lr 0.003, weight decay 1e-6, 200
    /// warm-up steps, a checkpoint every 800, dense supervision, demo augmentation, the SE(3)
    /// perturbation and colour drop.
    pub fn authors(policy: PolicyConfig) -> Self {
        Self {
            policy,
            steps: 20_000,
            batch: 16,
            lr: 0.003,
            weight_decay: 1e-6,
            warmup: 200,
            checkpoint_every: 800,
            seed: 0,
            dense: true,
            demo_augmentation: true,
            augmentation: Augmentation::default(),
        }
    }

    /// Refuses settings that cannot train, naming the field and value.
    pub fn validate(&self) -> Result<(), TrainError> {
        let bad = |field, value: String, reason| Err(TrainError::Config { field, value, reason });
        let a = &self.augmentation;
        if self.steps == 0 {
            return bad("steps", "0".into(), "must be at least 1");
        }
        if self.batch == 0 {
            return bad("batch", "0".into(), "must be at least 1");
        }
        if self.checkpoint_every == 0 {
            return bad("checkpoint_every", "0".into(), "must be at least 1");
        }
        if !(self.lr.is_finite() && self.lr > 0.0) {
            return bad("lr", self.lr.to_string(), "must be a positive number");
        }
        if !(self.weight_decay.is_finite() && self.weight_decay >= 0.0) {
            return bad("weight_decay", self.weight_decay.to_string(), "must be >= 0");
        }
        if !(0.0..=1.0).contains(&a.colour_drop) {
            return bad("augmentation.colour_drop", a.colour_drop.to_string(), "must be in [0, 1]");
        }
        if !(a.translation.is_finite() && a.translation >= 0.0) {
            return bad("augmentation.translation", a.translation.to_string(), "must be >= 0");
        }
        if !(a.yaw_degrees.is_finite() && a.yaw_degrees >= 0.0) {
            return bad("augmentation.yaw_degrees", a.yaw_degrees.to_string(), "must be >= 0");
        }
        if !(a.yaw_step_degrees.is_finite() && a.yaw_step_degrees > 0.0) {
            return bad(
                "augmentation.yaw_step_degrees",
                a.yaw_step_degrees.to_string(),
                "must be > 0",
            );
        }
        Ok(())
    }

    /// The learning rate at `step`: linear warm-up to `lr`, then a cosine down to 0.
    pub fn learning_rate(&self, step: usize) -> f64 {
        if step < self.warmup {
            return self.lr * (step + 1) as f64 / self.warmup as f64;
        }
        let span = (self.steps.saturating_sub(self.warmup)).max(1) as f64;
        let progress = ((step - self.warmup) as f64 / span).min(1.0);
        self.lr * 0.5 * (1.0 + (std::f64::consts::PI * progress).cos())
    }
}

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

/// Why training stopped.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The data.
    #[error(transparent)]
    Data(#[from] crate::data::DataError),
    /// The network or weights.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Files of the run.
    #[error("{file}: {reason}")]
    Io {
        /// The path.
        file: String,
        /// What failed.
        reason: String,
    },
    /// Nothing to train on.
    #[error("no training samples: no demonstrations, or none with a keyframe")]
    NoSamples,
    /// A setting that cannot train.
    #[error("training configuration: {field} = {value}: {reason}")]
    Config {
        /// The field.
        field: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// `--resume` with other settings than the run was started with.
    #[error(
        "{file}: the run was started with other settings ({field} differs); resume with the same options, or use a new --out"
    )]
    ResumeMismatch {
        /// The run's `train_config.json`.
        file: String,
        /// The first top-level field that differs.
        field: String,
    },
    /// The loss stopped being a number.
    #[error("step {step}: the loss is {value} (diverged); lower --lr")]
    Diverged {
        /// The step.
        step: usize,
        /// The loss.
        value: f64,
    },
}

fn io(path: &Path, e: impl std::fmt::Display) -> TrainError {
    TrainError::Io { file: path.display().to_string(), reason: e.to_string() }
}

/// Refuses to resume a run whose saved settings (`saved`) differ from `ours`, naming the first field.
fn check_same_settings(saved: &str, ours: &str, file: &Path) -> Result<(), TrainError> {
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
struct CheckpointState {
    step: usize,
    rng_seed: [u8; 32],
    rng_word_pos: u128,
}

/// A finished run: the trained policy and the log.
pub struct TrainedRun {
    /// The policy (inference mode).
    pub policy: Policy,
    /// Every step's losses.
    pub log: Vec<StepLog>,
    /// Seconds of training in this process.
    pub seconds: f64,
    /// The step this process started from (0, or the checkpoint resumed).
    pub start: usize,
}

fn scalar(t: Tensor<1>) -> f64 {
    t.into_data().try_into_vec_as::<f64>().ok().and_then(|v| v.first().copied()).unwrap_or(f64::NAN)
}

/// Stacks examples into the network's input and the targets.
fn batch_tensors(
    examples: &[Example],
    policy: &PolicyConfig,
    device: &Device,
) -> Result<(NetworkInput, Targets), ModelError> {
    let b = examples.len();
    let xyz: Vec<f32> = examples.iter().flat_map(|e| e.xyz.iter().copied()).collect();
    let rgb: Vec<f32> = examples.iter().flat_map(|e| e.rgb.iter().copied()).collect();
    let proprio: Vec<f32> = examples.iter().flat_map(|e| e.proprio).collect();
    let input = NetworkInput::from_arrays(&policy.network, b, &xyz, &rgb, &proprio, None, device)?;
    let ints = |v: Vec<i32>, shape: Vec<usize>| TensorData::new(v, shape);
    let targets = Targets {
        translation: Tensor::from_data(
            TensorData::new(
                examples.iter().flat_map(|e| e.translation).collect::<Vec<f32>>(),
                [b, 3],
            ),
            device,
        ),
        bins: Tensor::from_data(
            ints(examples.iter().flat_map(|e| e.bins.map(i32::from)).collect(), vec![b, 3]),
            device,
        ),
        gripper: Tensor::from_data(
            ints(examples.iter().map(|e| i32::from(e.gripper)).collect(), vec![b]),
            device,
        ),
        collision: Tensor::from_data(
            ints(examples.iter().map(|e| i32::from(e.collision)).collect(), vec![b]),
            device,
        ),
    };
    Ok((input, targets))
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

/// A run's `log.jsonl`, one [`StepLog`] per line (lines that do not parse are skipped).
pub fn read_log(run: &Path) -> Result<Vec<StepLog>, TrainError> {
    let path = run.join("log.jsonl");
    let text = std::fs::read_to_string(&path).map_err(|e| io(&path, e))?;
    Ok(text.lines().filter_map(|l| serde_json::from_str(l).ok()).collect())
}

/// The training time of a log: its `seconds` restart at every resumption, so the segments are summed.
pub fn wall_seconds(log: &[StepLog]) -> f64 {
    let (mut wall, mut previous) = (0.0, 0.0);
    for line in log {
        if line.seconds < previous {
            wall += previous;
        }
        previous = line.seconds;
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

fn save_checkpoint(
    run: &Path,
    step: usize,
    model: &SgrV2,
    optim: &burn::optim::ModuleOptimizer,
    rng: &ChaCha8Rng,
    config: &TrainConfig,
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
    let inference = model.valid();
    let policy = serde_json::to_string_pretty(&config.policy).map_err(|e| io(&dir, e))?;
    std::fs::write(dir.join("config.json"), policy).map_err(|e| io(&dir.join("config.json"), e))?;
    save_weights_file(&inference, &dir.join("model.safetensors"))?;
    let _ = std::fs::remove_dir_all(&done);
    std::fs::rename(&dir, &done).map_err(|e| io(&done, e))
}

/// Trains on `set` and writes the run to `run`: `train_config.json`, `log.jsonl`, checkpoints, and the
/// policy folder `model/`. With `resume`, continues from the run's last checkpoint. `on_step` sees
/// every step's log line. Runs on flex, the backend chosen by measurement (see the README).
pub fn train(
    config: &TrainConfig,
    set: &TrainingSet,
    run: &Path,
    resume: bool,
    on_step: impl FnMut(&StepLog),
) -> Result<TrainedRun, TrainError> {
    train_on(&Device::flex(), config, set, run, resume, on_step)
}

/// [`train`] on autodiff over `backend` (a CPU device; `sgrv2 bench train` compares them).
pub fn train_on(
    backend: &Device,
    config: &TrainConfig,
    set: &TrainingSet,
    run: &Path,
    resume: bool,
    mut on_step: impl FnMut(&StepLog),
) -> Result<TrainedRun, TrainError> {
    if set.is_empty() {
        return Err(TrainError::NoSamples);
    }
    config.validate()?;
    config.policy.validate()?;
    std::fs::create_dir_all(run).map_err(|e| io(run, e))?;
    let config_path = run.join("train_config.json");
    let config_json = serde_json::to_string_pretty(config).map_err(|e| io(run, e))?;
    if resume && let Ok(text) = std::fs::read_to_string(&config_path) {
        check_same_settings(&text, &config_json, &config_path)?;
    }
    std::fs::write(&config_path, config_json).map_err(|e| io(&config_path, e))?;
    let device = backend.clone().autodiff();
    device.seed(config.seed);
    let mut model = config.policy.network.init(&device);
    let mut optim =
        AdamWConfig::new().with_weight_decay(config.weight_decay as f32).with_epsilon(1e-8).init();
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let mut start = 0;
    let mut log: Vec<StepLog> = Vec::new();
    let log_path = run.join("log.jsonl");
    if resume && let Some(&step) = checkpoints(run).last() {
        let dir = checkpoint_dir(run, step);
        let record = ModuleRecord::load(dir.join("model.bpk")).map_err(|e| io(&dir, e))?;
        model = model.try_load_record(record).map_err(|e| io(&dir, e))?;
        // NOTE: the record restores the parameters but not BatchNorm's running statistics; those come
        // from the checkpoint's weights file, so a resumed run equals an uninterrupted one.
        load_weights_file(&mut model, &dir.join("model.safetensors"))?;
        optim = optim.load(dir.join("optimizer.bpk")).map_err(|e| io(&dir, e))?;
        let text = std::fs::read_to_string(dir.join("state.json")).map_err(|e| io(&dir, e))?;
        let state: CheckpointState = serde_json::from_str(&text).map_err(|e| io(&dir, e))?;
        rng = ChaCha8Rng::from_seed(state.rng_seed);
        rng.set_word_pos(state.rng_word_pos);
        start = state.step;
        log = read_log(run).unwrap_or_default();
        log.retain(|l| l.step < start);
    }
    let mut log_file = std::fs::File::create(&log_path).map_err(|e| io(&log_path, e))?;
    for line in &log {
        let json = serde_json::to_string(line).map_err(|e| io(&log_path, e))?;
        writeln!(log_file, "{json}").map_err(|e| io(&log_path, e))?;
    }
    let sampling = PointSampling { seed: None, ..config.policy.sampling };
    let bins = config.policy.network.rotation_bins;
    let started = Instant::now();
    for step in start..config.steps {
        let examples = (0..config.batch)
            .map(|_| {
                let i = rng.random_range(0..set.len());
                set.example(i, &config.augmentation, &sampling, &mut rng)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let (input, targets) = batch_tensors(&examples, &config.policy, &device)?;
        let out = model.forward(&input);
        let l = loss(&out, &targets, bins, config.dense);
        let lr = config.learning_rate(step);
        let line = StepLog {
            step,
            lr,
            total: scalar(l.total.clone()),
            translation: scalar(l.translation),
            rotation: scalar(l.rotation),
            gripper: scalar(l.gripper),
            collision: scalar(l.collision),
            dense_translation: scalar(l.dense_translation),
            dense_others: scalar(l.dense_others),
            seconds: started.elapsed().as_secs_f64(),
        };
        if !line.total.is_finite() {
            return Err(TrainError::Diverged { step, value: line.total });
        }
        let grads = GradientsParams::from_grads(l.total.backward(), &model);
        model = optim.step(lr, model, grads);
        let json = serde_json::to_string(&line).map_err(|e| io(&log_path, e))?;
        writeln!(log_file, "{json}").map_err(|e| io(&log_path, e))?;
        on_step(&line);
        log.push(line);
        if (step + 1) % config.checkpoint_every == 0 || step + 1 == config.steps {
            save_checkpoint(run, step + 1, &model, &optim, &rng, config)?;
        }
    }
    let inference = model.valid();
    let policy = Policy::from_model(inference, config.policy.clone(), backend)?;
    policy.save_dir(&run.join("model"))?;
    Ok(TrainedRun { policy, log, seconds: started.elapsed().as_secs_f64(), start })
}

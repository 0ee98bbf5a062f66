//! The training loop: batches of augmented examples, the loss, AdamW with a linear warm-up and a cosine
//! schedule, on burn's autodiff over a CPU backend, resuming from the run's last checkpoint when asked;
//! the run's files are [`super::run_folder`]'s. The next batch (its examples and index plans, plain
//! CPU work) is built on a second thread while the network steps, from the same random stream in the
//! same order, so the weights do not depend on the overlap.

use super::config::TrainConfig;
use super::dataset::{Example, TrainingSet};
use super::error::{TrainError, io};
use super::loss::{RotationClasses, Targets, loss};
use super::run_folder::{StepLog, checkpoint_dir, checkpoints, resume_state, save_checkpoint};
use super::run_loop::{RunLog, prefetch, write_settings};
use super::semantic_cache::{CachedCloud, SemanticCache};
use crate::data::PointSampling;
use crate::model::plan::CloudPlan;
use crate::model::weights::{load_weights_file, save_weights};
use crate::model::{BatchArrays, ModelError, NetworkInput, SemanticSource};
use crate::policy::semantic_input::all_cameras;
use crate::policy::{Policy, PolicyConfig};
use burn::module::Module;
use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use burn::store::ModuleRecord;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use web_time::Instant;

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

pub(super) fn scalar(t: Tensor<1>) -> f64 {
    t.into_data().try_into_vec_as::<f64>().ok().and_then(|v| v.first().copied()).unwrap_or(f64::NAN)
}

/// One step's batch as the builder thread hands it over: the examples, their index plans, and the
/// random state right after drawing them (what a checkpoint at this step saves).
struct Batch {
    examples: Vec<Example>,
    xyz: Vec<f32>,
    plans: Vec<CloudPlan>,
    rng: ChaCha8Rng,
}

/// Draws one step's batch from `rng`: `batch` random samples of `set`, augmented, and their plans.
fn draw_batch(
    config: &TrainConfig,
    set: &TrainingSet,
    sampling: &PointSampling,
    rng: &mut ChaCha8Rng,
) -> Result<Batch, TrainError> {
    let examples = (0..config.batch)
        .map(|_| {
            let i = rng.random_range(0..set.len());
            set.example(i, &config.augmentation, sampling, rng)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let xyz: Vec<f32> = examples.iter().flat_map(|e| e.xyz.iter().copied()).collect();
    let plans = NetworkInput::plans(&config.policy.network, examples.len(), &xyz)?;
    Ok(Batch { examples, xyz, plans, rng: rng.clone() })
}

/// Stacks a batch into the network's input and the targets (with the semantic trunk's cached maps
/// for a network with the semantic branch).
fn batch_tensors(
    batch: &Batch,
    policy: &PolicyConfig,
    semantic: Option<&SemanticCache>,
    device: &Device,
) -> Result<(NetworkInput, Targets), ModelError> {
    let examples = &batch.examples;
    let b = examples.len();
    let rgb: Vec<f32> = examples.iter().flat_map(|e| e.rgb.iter().copied()).collect();
    let normal: Vec<f32> = examples.iter().flat_map(|e| e.normal.iter().copied()).collect();
    let proprio: Vec<f32> = examples.iter().flat_map(|e| e.proprio).collect();
    let clouds: Vec<CachedCloud<'_>> = examples
        .iter()
        .map(|e| CachedCloud { sample: e.sample, blank: e.colour_dropped, pixels: &e.pixels })
        .collect();
    let semantic = semantic.map(|cache| cache.batch(&clouds, device)).transpose()?;
    let arrays = BatchArrays {
        batch: b,
        xyz: &batch.xyz,
        rgb: &rgb,
        normal: Some(&normal),
        proprio: &proprio,
        semantic: semantic.as_ref().map(|(maps, taps)| SemanticSource::Maps(maps.clone(), taps)),
    };
    let input = NetworkInput::with_plans(&policy.network, &arrays, &batch.plans, device)?;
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
    write_settings(config, run, resume)?;
    let device = backend.clone().autodiff();
    device.seed(config.seed);
    let mut model = config.policy.network.init(&device);
    let resuming = resume && checkpoints(run).last().is_some();
    // A resumed run's trunk comes with the checkpoint's weights (the trunk never trains).
    if let (false, Some(trunk), Some(path)) =
        (resuming, model.semantic_model.as_mut(), &config.semantic_weights)
    {
        trunk.load_file(path)?;
    }
    let mut optim =
        AdamWConfig::new().with_weight_decay(config.weight_decay as f32).with_epsilon(1e-8).init();
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let mut start = 0;
    let mut log: Vec<StepLog> = Vec::new();
    if resume && let Some(&step) = checkpoints(run).last() {
        let dir = checkpoint_dir(run, step);
        let record = ModuleRecord::load(dir.join("model.bpk")).map_err(|e| io(&dir, e))?;
        model = model.try_load_record(record).map_err(|e| io(&dir, e))?;
        // NOTE: the record restores the parameters but not BatchNorm's running statistics; those come
        // from the checkpoint's weights file, so a resumed run equals an uninterrupted one.
        load_weights_file(&mut model, &dir.join("model.safetensors"))?;
        optim = optim.load(dir.join("optimizer.bpk")).map_err(|e| io(&dir, e))?;
        let (resumed_rng, resumed_log) = resume_state(run, step, |l: &StepLog| l.step)?;
        (rng, log, start) = (resumed_rng, resumed_log, step);
    }
    let mut log_file = RunLog::create(run, &log)?;
    // NOTE: the trunk's maps come from the weights just loaded (or resumed, which are the same:
    // the trunk never trains), computed once on the inner backend, in eval mode.
    let semantic = match config.policy.network.semantic_encoder {
        Some(_) => {
            let frames = set.samples().iter().map(|(e, sample)| {
                let observation = &set.episodes()[*e].frames[sample.frame];
                (observation, all_cameras(observation))
            });
            Some(SemanticCache::new(&model.valid(), frames, backend)?)
        }
        None => None,
    };
    let sampling = PointSampling { seed: None, ..config.policy.sampling };
    let network = &config.policy.network;
    let classes =
        RotationClasses { bins: network.rotation_bins, yaw_period: network.yaw_period_bins() };
    let started = Instant::now();
    let model = std::thread::scope(|scope| -> Result<_, TrainError> {
        let mut model = model;
        let sampling = &sampling;
        let batches = prefetch(scope, config.steps - start, move || {
            draw_batch(config, set, sampling, &mut rng)
        });
        for step in start..config.steps {
            let batch = batches.recv().map_err(|_| TrainError::BatchBuilder)??;
            let (input, targets) =
                batch_tensors(&batch, &config.policy, semantic.as_ref(), &device)?;
            let out = model.forward(&input);
            let l = loss(&out, &targets, classes, config.dense_loss());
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
            log_file.write(&line)?;
            on_step(&line);
            log.push(line);
            if (step + 1) % config.checkpoint_every == 0 || step + 1 == config.steps {
                let weights = save_weights(&model.valid())?;
                save_checkpoint(run, step + 1, &model, &optim, &batch.rng, config, weights)?;
            }
        }
        Ok(model)
    })?;
    let inference = model.valid();
    let policy = Policy::from_model(inference, config.policy.clone(), backend)?;
    policy.save_dir(&run.join("model"))?;
    Ok(TrainedRun { policy, log, seconds: started.elapsed().as_secs_f64(), start })
}

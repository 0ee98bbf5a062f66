//! The training loop: batches of augmented examples, the loss, AdamW with a linear warm-up and a cosine
//! schedule, on burn's autodiff over a CPU backend, resuming from the run's last checkpoint when asked;
//! the run's files are [`super::run_folder`]'s. The next batch (its examples and index plans, plain
//! CPU work) is built on a second thread while the network steps, from the same random stream in the
//! same order, so the weights do not depend on the overlap.

use super::config::TrainConfig;
use super::dataset::{Example, TrainingSet};
use super::error::{TrainError, io};
use super::loss::{Dense, RotationClasses, Targets, loss};
use super::replica::{self, Replica};
use super::run_folder::{StepLog, checkpoint_dir, checkpoints, resume_state, save_checkpoint};
use super::run_loop::{RunLog, prefetch, write_settings};
use super::semantic_cache::{CachedCloud, SemanticCache};
use crate::data::PointSampling;
use crate::model::batch_norm::{self, sharing};
use crate::model::plan::CloudPlan;
use crate::model::weights::{load_weights_file, save_weights};
use crate::model::{BatchArrays, ModelError, NetworkInput, SemanticSource, SgrV2};
use crate::policy::semantic_input::all_cameras;
use crate::policy::{Policy, PolicyConfig};
use burn::module::Module;
use burn::optim::{AdamWConfig, GradientsAccumulator, GradientsParams};
use burn::prelude::*;
use burn::store::ModuleRecord;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::ops::Range;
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
    Ok(Batch { examples, plans, rng: rng.clone() })
}

/// Stacks the examples `share` of a batch into the network's input and the targets (with the
/// semantic trunk's cached maps for a network with the semantic branch).
fn batch_tensors(
    batch: &Batch,
    share: Range<usize>,
    policy: &PolicyConfig,
    semantic: Option<&SemanticCache>,
    device: &Device,
) -> Result<(NetworkInput, Targets), ModelError> {
    let examples = &batch.examples[share.clone()];
    let b = examples.len();
    let xyz: Vec<f32> = examples.iter().flat_map(|e| e.xyz.iter().copied()).collect();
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
        xyz: &xyz,
        rgb: &rgb,
        normal: Some(&normal),
        proprio: &proprio,
        semantic: semantic.as_ref().map(|(maps, taps)| SemanticSource::Maps(maps.clone(), taps)),
    };
    let input = NetworkInput::with_plans(&policy.network, &arrays, &batch.plans[share], device)?;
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

/// A share's loss terms as numbers, in [`StepLog`]'s order (total first).
type Terms = [f64; 7];

/// One share's forward, loss and backward: the gradients of its loss times `weight` (its share of
/// the batch), and its terms times `weight`, so that the shares' sums are the whole batch's.
fn share_step(
    model: &SgrV2,
    (input, targets): (NetworkInput, Targets),
    weight: f64,
    classes: RotationClasses,
    dense: Dense,
) -> (GradientsParams, Terms) {
    let out = model.forward(&input);
    let l = loss(&out, &targets, classes, dense);
    let terms = [
        &l.total,
        &l.translation,
        &l.rotation,
        &l.gripper,
        &l.collision,
        &l.dense_translation,
        &l.dense_others,
    ]
    .map(|t| scalar(t.clone()) * weight);
    // NOTE: one replica's loss is not scaled, so its runs are bit for bit those of before replicas.
    let total = if weight == 1.0 { l.total } else { l.total * weight };
    (GradientsParams::from_grads(total.backward(), model), terms)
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
    let shares = replica::shares(config.batch, config.replicas);
    let weight = |share: &Range<usize>| share.len() as f64 / config.batch as f64;
    let dense = config.dense_loss();
    // With one replica, no pool of its own: flex's global one, as before replicas.
    let pools = match shares.len() {
        1 => Vec::new(),
        n => (0..n).map(|_| replica::pool()).collect::<Result<Vec<_>, _>>()?,
    };
    // The replicas' BatchNorm layers normalise with the whole batch's statistics.
    let (first_link, second_link) = batch_norm::links();
    let started = Instant::now();
    let model = std::thread::scope(|scope| -> Result<_, TrainError> {
        let mut model = model;
        let sampling = &sampling;
        let batches = prefetch(scope, config.steps - start, move || {
            draw_batch(config, set, sampling, &mut rng)
        });
        // The second replica's thread and its share of every batch.
        let second = pools.get(1).zip(shares.get(1)).map(|(pool, share)| {
            let replica =
                Replica::spawn(scope, move |(model, tensors, weight): (SgrV2, _, f64)| {
                    pool.install(|| {
                        sharing(&second_link, || {
                            share_step(&model, tensors, weight, classes, dense)
                        })
                    })
                });
            (replica, share.clone())
        });
        for step in start..config.steps {
            let batch = batches.recv().map_err(|_| TrainError::BatchBuilder)??;
            if let Some((second, share)) = &second {
                let tensors = batch_tensors(
                    &batch,
                    share.clone(),
                    &config.policy,
                    semantic.as_ref(),
                    &device,
                )?;
                // Its own leaves of the same parameters, so that its graph is its own (burn keeps
                // one lock per graph); the running statistics stay shared.
                second.start((model.clone().fork(&device), tensors, weight(share)))?;
            }
            let tensors = batch_tensors(
                &batch,
                shares[0].clone(),
                &config.policy,
                semantic.as_ref(),
                &device,
            )?;
            let first = || share_step(&model, tensors, weight(&shares[0]), classes, dense);
            let (mut grads, mut terms) = match pools.first() {
                Some(pool) => pool.install(|| sharing(&first_link, first)),
                None => first(),
            };
            if let Some((second, _)) = &second {
                let (more, more_terms) = second.finish()?;
                let mut sum = GradientsAccumulator::<SgrV2>::new();
                sum.accumulate(&model, grads);
                sum.accumulate(&model, more);
                grads = sum.grads();
                terms = std::array::from_fn(|k| terms[k] + more_terms[k]);
            }
            let [total, translation, rotation, gripper, collision, dense_translation, dense_others] =
                terms;
            let lr = config.learning_rate(step);
            let line = StepLog {
                step,
                lr,
                total,
                translation,
                rotation,
                gripper,
                collision,
                dense_translation,
                dense_others,
                seconds: started.elapsed().as_secs_f64(),
            };
            if !line.total.is_finite() {
                return Err(TrainError::Diverged { step, value: line.total });
            }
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

//! Dense control's training loop: batches of [`DenseTrainingSet`] examples, [`dense_loss`], AdamW
//! on the schedule of the [`TrainConfig`] (the paper's: lr 0.0003, no warm-up, cosine), the next
//! batch built on a second thread from the same random stream, checkpoints and `--resume` in the
//! run folder's layout ([`super::run_folder`]), one [`DenseStepLog`] a step in `log.jsonl`. With
//! the semantic branch the frozen trunk's maps of every sample are computed once
//! ([`SemanticCache`]) and feature drop zeroes a drawn sample's semantic features.

use super::config::TrainConfig;
use super::dense_dataset::{DenseExample, DenseTrainingSet};
use super::dense_loss::{DenseTarget, DenseTargets, dense_loss};
use super::error::{TrainError, io};
use super::run_folder::{checkpoint_dir, checkpoints, resume_state, save_checkpoint};
use super::run_loop::{RunLog, prefetch, write_settings};
use super::semantic_cache::{CachedCloud, SemanticCache};
use super::trainer::scalar;
use crate::data::PointSampling;
use crate::model::plan::CloudPlan;
use crate::model::weights::{load_dense_weights, save_dense_weights};
use crate::model::{BatchArrays, NetworkInput, SemanticSource, SgrV2Dense};
use burn::module::Module;
use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use burn::store::ModuleRecord;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::Path;
use web_time::Instant;

/// One line of a dense run's log: the terms before the paper's betas.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DenseStepLog {
    /// The step (from 0).
    pub step: usize,
    /// Learning rate used.
    pub lr: f64,
    /// `10 * (direction + magnitude) + rotation + open + 0.3 * smoothness`.
    pub total: f64,
    /// Direction MSE (aggregated + points).
    pub direction: f64,
    /// Magnitude MSE.
    pub magnitude: f64,
    /// Rotation MSE.
    pub rotation: f64,
    /// Open-state cross-entropy.
    pub open: f64,
    /// Smoothness of the points' targets.
    pub smoothness: f64,
    /// Seconds since the run (or its resumption) started.
    pub seconds: f64,
}

/// A finished dense run.
pub struct DenseTrainedRun {
    /// The trained network (inference mode).
    pub model: SgrV2Dense,
    /// Every step's losses.
    pub log: Vec<DenseStepLog>,
    /// Seconds of training in this process.
    pub seconds: f64,
    /// The step this process started from.
    pub start: usize,
}

struct Batch {
    examples: Vec<DenseExample>,
    xyz: Vec<f32>,
    plans: Vec<CloudPlan>,
    rng: ChaCha8Rng,
}

fn draw_batch(
    config: &TrainConfig,
    set: &DenseTrainingSet,
    sampling: &PointSampling,
    rng: &mut ChaCha8Rng,
) -> Result<Batch, TrainError> {
    // NOTE: feature drop is drawn per sample after its cloud, and only where there are semantic
    // features to drop, so a run without the branch draws the same stream as before it existed.
    let feature_drop = match config.policy.network.semantic_encoder {
        Some(_) => config.augmentation.feature_drop,
        None => 0.0,
    };
    let examples = (0..config.batch)
        .map(|_| {
            let i = rng.random_range(0..set.len());
            let mut example = set.example(i, sampling, rng)?;
            example.semantic_dropped = feature_drop > 0.0 && rng.random_bool(feature_drop);
            Ok(example)
        })
        .collect::<Result<Vec<_>, TrainError>>()?;
    let xyz: Vec<f32> = examples.iter().flat_map(|e| e.xyz.iter().copied()).collect();
    let plans = NetworkInput::plans(&config.policy.network, examples.len(), &xyz)?;
    Ok(Batch { examples, xyz, plans, rng: rng.clone() })
}

/// Stacks a batch into the network's input (with the semantic trunk's cached maps and the feature
/// drop's keep mask, for a network with the semantic branch) and the targets.
fn batch_tensors(
    batch: &Batch,
    config: &TrainConfig,
    semantic: Option<&SemanticCache>,
    device: &Device,
) -> Result<(NetworkInput, DenseTargets), TrainError> {
    let b = batch.examples.len();
    let semantic = match semantic {
        Some(cache) => {
            // Colour drop is 0 in dense control: no sample's images are blanked.
            let clouds: Vec<CachedCloud<'_>> = batch
                .examples
                .iter()
                .map(|e| CachedCloud { sample: e.sample, blank: false, pixels: &e.pixels })
                .collect();
            Some(cache.batch(&clouds, device)?)
        }
        None => None,
    };
    let rgb: Vec<f32> = batch.examples.iter().flat_map(|e| e.rgb.iter().copied()).collect();
    let normal: Vec<f32> = batch.examples.iter().flat_map(|e| e.normal.iter().copied()).collect();
    // The dense network reads no proprioception; the input's slot is filled with zeros.
    let proprio = vec![0.0; 4 * b];
    let arrays = BatchArrays {
        batch: b,
        xyz: &batch.xyz,
        rgb: &rgb,
        normal: Some(&normal),
        proprio: &proprio,
        semantic: semantic.as_ref().map(|(maps, taps)| SemanticSource::Maps(maps.clone(), taps)),
    };
    let mut input =
        NetworkInput::with_plans(&config.policy.network, &arrays, &batch.plans, device)?;
    if semantic.is_some() {
        let keep: Vec<f32> =
            batch.examples.iter().map(|e| if e.semantic_dropped { 0.0 } else { 1.0 }).collect();
        input.semantic_keep = Some(Tensor::from_data(TensorData::new(keep, [b, 1, 1]), device));
    }
    let targets: Vec<DenseTarget> = batch.examples.iter().map(|e| e.target).collect();
    Ok((input, DenseTargets::new(&targets, device)))
}

/// Trains a dense-control network on `set` into the run folder `run` (resuming from its last
/// checkpoint with `resume`); `on_step` sees every step's log line. Runs on flex.
pub fn train_dense(
    config: &TrainConfig,
    set: &DenseTrainingSet,
    run: &Path,
    resume: bool,
    mut on_step: impl FnMut(&DenseStepLog),
) -> Result<DenseTrainedRun, TrainError> {
    if set.is_empty() {
        return Err(TrainError::NoSamples);
    }
    config.validate()?;
    config.policy.validate()?;
    write_settings(config, run, resume)?;
    let backend = Device::flex();
    let device = backend.clone().autodiff();
    device.seed(config.seed);
    let mut model = config.policy.network.init_dense(&device)?;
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
    let (mut start, mut log) = (0, Vec::new());
    if resume && let Some(&step) = checkpoints(run).last() {
        let dir = checkpoint_dir(run, step);
        let record = ModuleRecord::load(dir.join("model.bpk")).map_err(|e| io(&dir, e))?;
        model = model.try_load_record(record).map_err(|e| io(&dir, e))?;
        // NOTE: as in keyframe training, BatchNorm's running statistics come from the weights file.
        let weights = dir.join("model.safetensors");
        let bytes = std::fs::read(&weights).map_err(|e| io(&weights, e))?;
        load_dense_weights(&mut model, bytes, &weights.display().to_string())?;
        optim = optim.load(dir.join("optimizer.bpk")).map_err(|e| io(&dir, e))?;
        let (resumed_rng, resumed_log) = resume_state(run, step, |l: &DenseStepLog| l.step)?;
        (rng, log, start) = (resumed_rng, resumed_log, step);
    }
    let mut log_file = RunLog::create(run, &log)?;
    // As in keyframe training, the trunk's maps are computed once, on the inner backend.
    let semantic = match config.policy.network.semantic_encoder {
        Some(_) => Some(SemanticCache::new(&model.valid(), set.frames()?.into_iter(), &backend)?),
        None => None,
    };
    let sampling = PointSampling { seed: None, ..config.policy.sampling };
    let started = Instant::now();
    let model = std::thread::scope(|scope| -> Result<_, TrainError> {
        let mut model = model;
        let sampling = &sampling;
        let batches = prefetch(scope, config.steps - start, move || {
            draw_batch(config, set, sampling, &mut rng)
        });
        for step in start..config.steps {
            let batch = batches.recv().map_err(|_| TrainError::BatchBuilder)??;
            let (input, targets) = batch_tensors(&batch, config, semantic.as_ref(), &device)?;
            let l = dense_loss(&model.forward(&input), &targets, config.dense);
            let lr = config.learning_rate(step);
            let line = DenseStepLog {
                step,
                lr,
                total: scalar(l.total.clone()),
                direction: scalar(l.direction),
                magnitude: scalar(l.magnitude),
                rotation: scalar(l.rotation),
                open: scalar(l.open),
                smoothness: scalar(l.smoothness),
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
                let weights = save_dense_weights(&model.valid())?;
                save_checkpoint(run, step + 1, &model, &optim, &batch.rng, config, weights)?;
            }
        }
        Ok(model)
    })?;
    let inference = model.valid();
    let model_dir = run.join("model");
    std::fs::create_dir_all(&model_dir).map_err(|e| io(&model_dir, e))?;
    let policy = serde_json::to_string_pretty(&config.policy).map_err(|e| io(run, e))?;
    let path = model_dir.join("config.json");
    std::fs::write(&path, policy).map_err(|e| io(&path, e))?;
    let path = model_dir.join("model.safetensors");
    std::fs::write(&path, save_dense_weights(&inference)?).map_err(|e| io(&path, e))?;
    Ok(DenseTrainedRun { model: inference, log, seconds: started.elapsed().as_secs_f64(), start })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::DenseTurn;
    use crate::geometry::SceneBounds;
    use crate::model::SgrV2Config;
    use crate::policy::PolicyConfig;
    use crate::sim::{demonstrate, task_by_name};

    fn short_run(steps: usize) -> TrainConfig {
        let mut network = SgrV2Config::tiny();
        network.head_channels = 32;
        let mut policy = PolicyConfig::dense(network);
        policy.network.num_points = 256;
        policy.sampling = PointSampling { points: 256, fps_points: 300, seed: Some(0) };
        TrainConfig { steps, batch: 2, checkpoint_every: steps, ..TrainConfig::dense_paper(policy) }
    }

    fn set() -> DenseTrainingSet {
        let task = task_by_name("reach_target").unwrap();
        let episode = demonstrate(task, 0).unwrap().episode;
        DenseTrainingSet::new(vec![episode], SceneBounds::RLBENCH, DenseTurn::Step)
    }

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("sgrv2-dense-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn feature_drop_takes_its_share_of_samples_and_none_without_the_semantic_branch() {
        let set = set();
        let draws = |config: &TrainConfig| {
            let mut rng = ChaCha8Rng::seed_from_u64(3);
            let sampling = config.policy.sampling;
            let dropped: Vec<bool> = (0..100)
                .flat_map(|_| draw_batch(config, &set, &sampling, &mut rng).unwrap().examples)
                .map(|e| e.semantic_dropped)
                .collect();
            dropped.iter().filter(|&&d| d).count() as f64 / dropped.len() as f64
        };
        let mut policy = short_run(1).policy;
        let encoder = crate::model::semantic::SemanticEncoder::MobileNetV2 { layer: 6 };
        policy.network = policy.network.clone().with_semantic(encoder);
        let semantic = TrainConfig { batch: 2, ..TrainConfig::dense_paper(policy) };
        assert_eq!(semantic.augmentation.feature_drop, 0.4);
        let rate = draws(&semantic);
        assert!((rate - 0.4).abs() < 0.1, "{rate} of 200 samples dropped");
        let mut plain = short_run(1);
        assert_eq!(plain.augmentation.feature_drop, 0.0);
        plain.augmentation.feature_drop = 0.4;
        assert_eq!(draws(&plain), 0.0);
    }

    #[test]
    fn two_replicas_are_refused_before_the_run_folder_is_made() {
        let run = scratch("replicas");
        let config = TrainConfig { replicas: 2, ..short_run(2) };
        let refused =
            train_dense(&config, &set(), &run, false, |_| {}).err().map(|e| e.to_string());
        let refused = refused.unwrap_or_default();
        assert!(refused.contains("replicas") && refused.contains("one replica"), "{refused}");
        assert!(!run.exists());
    }

    #[test]
    fn a_short_run_lowers_every_term() {
        let set = set();
        let dir = scratch("short");
        let config = TrainConfig { lr: 0.001, batch: 4, ..short_run(80) };
        let run = train_dense(&config, &set, &dir, false, |_| {}).unwrap();
        type Term = fn(&DenseStepLog) -> f64;
        let mean = |lines: &[DenseStepLog], term: Term| {
            lines.iter().map(term).sum::<f64>() / lines.len() as f64
        };
        let (first, last) = (&run.log[..10], &run.log[70..]);
        let terms: [(&str, Term); 5] = [
            ("direction", |l| l.direction),
            ("magnitude", |l| l.magnitude),
            ("rotation", |l| l.rotation),
            ("open", |l| l.open),
            ("smoothness", |l| l.smoothness),
        ];
        for (name, term) in terms {
            let (a, b) = (mean(first, term), mean(last, term));
            assert!(b < a, "{name}: {a} over the first 10 steps, {b} over the last 10");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

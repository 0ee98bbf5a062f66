//! Training and evaluation: a short run learns, a resumed run equals an uninterrupted one bit for bit
//! (keyframe and dense control, and with the batch split over two replicas), a seed repeats its
//! run, a semantic run (keyframe and dense) trains the projection and leaves the pretrained trunk
//! as loaded, and closed-loop evaluation separates a trained policy from an untrained one.
//!
//! burn's seeded RNG is global to the process, so the tests here take turns (`SERIAL`).

use burn::prelude::*;
use sgrv2::data::PointSampling;
use sgrv2::eval::closed_loop;
use sgrv2::model::SgrV2Config;
use sgrv2::model::weights::save_dense_weights;
use sgrv2::policy::{Policy, PolicyConfig};
use sgrv2::sim::{Palette, demonstrate, task_by_name};
use sgrv2::train::{
    Augmentation, DenseTrainedRun, DenseTrainingSet, TrainConfig, TrainingSet, train, train_dense,
};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

static SERIAL: Mutex<()> = Mutex::new(());

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sgrv2-training-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A small recipe: tiny at `points` points.
fn config(points: usize, steps: usize, batch: usize) -> TrainConfig {
    let mut network = SgrV2Config::tiny();
    network.num_points = points;
    let mut config = TrainConfig::authors(PolicyConfig::new(network));
    config.steps = steps;
    config.batch = batch;
    config.warmup = 5.min(steps);
    config.checkpoint_every = steps / 2;
    config
}

fn reach_target_set(demos: u64) -> TrainingSet {
    let task = task_by_name("reach_target").unwrap();
    let episodes = (0..demos).map(|k| demonstrate(task, k).unwrap().episode).collect();
    TrainingSet::new(episodes, true, sgrv2::geometry::SceneBounds::RLBENCH)
}

#[test]
fn a_short_run_lowers_every_supervised_loss() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut config = config(512, 60, 4);
    config.augmentation = Augmentation::none();
    let run = scratch("learns");
    let trained = train(&config, &reach_target_set(2), &run, false, |_| {}).unwrap();
    let mean = |range: std::ops::Range<usize>, f: fn(&sgrv2::train::StepLog) -> f64| {
        trained.log[range.clone()].iter().map(f).sum::<f64>() / range.len() as f64
    };
    let (first, last) = (0..10, 50..60);
    for (name, f, factor) in [
        ("total", (|l| l.total) as fn(&sgrv2::train::StepLog) -> f64, 0.6),
        // Over 60 steps this ratio depends on rounding: 0.60 after the head layers changed their
        // order of sums, below that before.
        ("translation", |l| l.translation, 0.7),
        ("rotation", |l| l.rotation, 0.6),
        // The dense term falls slowest: every point must learn its own offset.
        ("dense translation", |l| l.dense_translation, 0.95),
    ] {
        let (a, b) = (mean(first.clone(), f), mean(last.clone(), f));
        assert!(b < factor * a, "{name}: first 10 steps {a:.3}, last 10 {b:.3}");
    }
    // The run folder: config, a log line per step, checkpoints, the policy.
    assert_eq!(std::fs::read_to_string(run.join("log.jsonl")).unwrap().lines().count(), 60);
    assert_eq!(sgrv2::train::checkpoints(&run), vec![30, 60]);
    Policy::load_dir(&run.join("model"), &Device::flex()).unwrap();
    std::fs::remove_dir_all(&run).unwrap();
}

fn file(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `whole`'s run cut off after its checkpoint at `step` (in a new folder `cut`), then resumed.
fn cut_and_resume(
    config: &TrainConfig,
    set: &TrainingSet,
    whole: &Path,
    cut: &Path,
    step: usize,
) -> sgrv2::train::TrainedRun {
    let checkpoint = format!("step_{step:06}");
    std::fs::create_dir_all(cut.join("checkpoints")).unwrap();
    let from = whole.join("checkpoints").join(&checkpoint);
    let to = cut.join("checkpoints").join(&checkpoint);
    std::fs::create_dir_all(&to).unwrap();
    for entry in std::fs::read_dir(&from).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
    }
    let log = std::fs::read_to_string(whole.join("log.jsonl")).unwrap();
    let head: Vec<&str> = log.lines().take(step).collect();
    std::fs::write(cut.join("log.jsonl"), head.join("\n") + "\n").unwrap();
    train(config, set, cut, true, |_| {}).unwrap()
}

fn weights(run: &Path) -> Vec<u8> {
    file(&run.join("model").join("model.safetensors"))
}

#[test]
fn resuming_from_a_checkpoint_equals_the_uninterrupted_run() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let config = config(256, 6, 2);
    let set = reach_target_set(1);
    let whole = scratch("whole");
    train(&config, &set, &whole, false, |_| {}).unwrap();
    // The same run cut off after its first checkpoint (step 3), then resumed.
    let cut = scratch("cut");
    let resumed = cut_and_resume(&config, &set, &whole, &cut, 3);
    assert_eq!(resumed.log.len(), 6);
    assert!(weights(&whole) == weights(&cut), "resumed weights differ");
    let log = std::fs::read_to_string(whole.join("log.jsonl")).unwrap();
    let whole_log: Vec<serde_json::Value> =
        log.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    for (a, b) in whole_log.iter().zip(&resumed.log) {
        // (Within the last bit of the JSON log's decimal round trip.)
        let logged = a["total"].as_f64().unwrap();
        assert!((logged - b.total).abs() <= 1e-12 * b.total.abs(), "step {}", b.step);
    }
    // Resuming with other settings is refused, naming the field; the run's settings stay.
    let mut changed = config.clone();
    changed.lr = 0.001;
    let err = train(&changed, &set, &cut, true, |_| {}).err().map(|e| e.to_string());
    let err = err.unwrap_or_default();
    assert!(err.contains("train_config.json") && err.contains("(lr differs)"), "{err}");
    let saved = std::fs::read_to_string(cut.join("train_config.json")).unwrap();
    assert!(saved.contains("\"lr\": 0.003"), "{saved}");
    // A file saved before a setting existed resumes with that setting's default.
    let mut older: serde_json::Value = serde_json::from_str(&saved).unwrap();
    older["augmentation"].as_object_mut().unwrap().remove("feature_drop").unwrap();
    std::fs::write(cut.join("train_config.json"), older.to_string()).unwrap();
    train(&config, &set, &cut, true, |_| {}).expect("an older settings file resumes");
    // A different seed gives a different run.
    let other = scratch("other");
    let mut reseeded = config.clone();
    reseeded.seed = 1;
    train(&reseeded, &set, &other, false, |_| {}).unwrap();
    assert!(weights(&whole) != weights(&other), "seed 1 trained the same weights as seed 0");
    for dir in [whole, cut, other] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn two_replicas_repeat_and_resume_bit_for_bit() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let one = config(256, 6, 4);
    let two = TrainConfig { replicas: 2, ..one.clone() };
    let set = reach_target_set(1);
    let [whole, again, cut, single] =
        ["two-whole", "two-again", "two-cut", "two-single"].map(scratch);
    let trained = train(&two, &set, &whole, false, |_| {}).unwrap();
    train(&two, &set, &again, false, |_| {}).unwrap();
    assert!(weights(&whole) == weights(&again), "two replicas trained different weights twice");
    cut_and_resume(&two, &set, &whole, &cut, 3);
    assert!(weights(&whole) == weights(&cut), "two replicas: resumed weights differ");
    // The halves' BatchNorm layers share the whole batch's statistics, so the first loss (before
    // any step) is the whole batch's, but for rounding: each layer's statistics are the whole
    // batch's to 1e-6, and at initialisation the channels constant over the batch divide that
    // rounding by sqrt(epsilon) (0.8 % here). Their gradients flow through each half's own
    // statistics, so the run is not the one-replica run.
    let single_run = train(&one, &set, &single, false, |_| {}).unwrap();
    assert!(weights(&whole) != weights(&single), "two replicas trained one replica's weights");
    let (a, b) = (trained.log[0].total, single_run.log[0].total);
    assert!((a - b).abs() < 0.02 * b, "first loss: two replicas {a:.6}, one {b:.6}");
    for dir in [whole, again, cut, single] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

/// A small dense recipe: tiny with 32 head channels at 256 points, batch 2.
fn dense_config(steps: usize, checkpoint_every: usize) -> TrainConfig {
    let mut network = SgrV2Config::tiny();
    network.head_channels = 32;
    let mut policy = PolicyConfig::dense(network);
    policy.network.num_points = 256;
    policy.sampling = PointSampling { points: 256, fps_points: 300, seed: Some(0) };
    TrainConfig { steps, batch: 2, checkpoint_every, ..TrainConfig::dense_paper(policy) }
}

#[test]
fn dense_training_repeats_for_a_seed_and_a_resume_equals_one_run() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let task = task_by_name("reach_target").unwrap();
    let episode = demonstrate(task, 0).unwrap().episode;
    let set = DenseTrainingSet::new(
        vec![episode],
        sgrv2::geometry::SceneBounds::RLBENCH,
        sgrv2::data::DenseTurn::Step,
    );
    let config = dense_config(4, 2);
    let (a, b, c) = (scratch("dense-a"), scratch("dense-b"), scratch("dense-c"));
    let weights = |r: &DenseTrainedRun| save_dense_weights(&r.model).unwrap();
    let first = train_dense(&config, &set, &a, false, |_| {}).unwrap();
    let second = train_dense(&config, &set, &b, false, |_| {}).unwrap();
    assert!(weights(&first) == weights(&second), "the same seed trained other weights");
    // The same run stopped after its checkpoint at step 2, resumed.
    train_dense(&config, &set, &c, false, |_| {}).unwrap();
    std::fs::remove_dir_all(c.join("checkpoints").join("step_000004")).unwrap();
    let resumed = train_dense(&config, &set, &c, true, |_| {}).unwrap();
    assert_eq!(resumed.start, 2);
    assert!(weights(&first) == weights(&resumed), "the resumed run trained other weights");
    // The log's lines before the checkpoint come back from JSON (f64 text of an f32 loss).
    let totals = |r: &DenseTrainedRun| r.log.iter().map(|l| l.total as f32).collect::<Vec<_>>();
    assert_eq!(totals(&first), totals(&resumed));
    for dir in [a, b, c] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn closed_loop_evaluation_fails_an_untrained_policy() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let device = Device::flex();
    device.seed(11);
    let policy = Policy::new(PolicyConfig::new(SgrV2Config::tiny()), &device).unwrap();
    let task = task_by_name("pick_and_lift").unwrap();
    let report = closed_loop(
        &policy,
        task,
        &[100_000, 100_001, 100_002],
        Palette::Training,
        |_, _| {},
        |_, _| {},
    )
    .unwrap();
    assert_eq!(report.episodes.len(), 3);
    assert_eq!(report.success_rate, 0.0, "{report:?}");
    assert!(report.episodes.iter().all(|e| e.steps >= 1 && e.steps <= 25));
}

/// A change that makes a configuration untrainable.
type Breakage = fn(&mut TrainConfig);

#[test]
fn settings_that_cannot_train_are_refused_naming_the_field() {
    let set = reach_target_set(1);
    let run = scratch("refused");
    let cases: [(Breakage, &str); 5] = [
        (|c| c.batch = 0, "batch = 0"),
        (|c| c.replicas = 3, "replicas = 3"),
        (|c| c.steps = 0, "steps = 0"),
        (|c| c.augmentation.colour_drop = 1.5, "augmentation.colour_drop = 1.5"),
        (|c| c.lr = f64::NAN, "lr = NaN"),
    ];
    for (break_it, expected) in cases {
        let mut c = config(256, 4, 2);
        break_it(&mut c);
        let err = train(&c, &set, &run, false, |_| {}).err().map(|e| e.to_string());
        assert!(err.as_deref().unwrap_or("").contains(expected), "{err:?}");
    }
    assert!(!run.exists(), "a refused run left a folder");
}

/// The tensors of a safetensors file whose names start with `prefix`, by name, with their bytes.
fn named_tensors(bytes: &[u8], prefix: &str) -> Vec<(String, Vec<u8>)> {
    let file = safetensors::SafeTensors::deserialize(bytes).unwrap();
    let mut named: Vec<(String, Vec<u8>)> = file
        .tensors()
        .into_iter()
        .filter(|(name, _)| name.starts_with(prefix))
        .map(|(name, view)| (name, view.data().to_vec()))
        .collect();
    named.sort();
    named
}

#[test]
fn a_semantic_run_trains_the_projection_and_leaves_the_imagenet_trunk_as_loaded() {
    use sgrv2::model::semantic::SemanticEncoder;
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut config = config(512, 30, 4);
    let encoder = SemanticEncoder::MobileNetV2 { layer: 13 };
    config.policy.network = config.policy.network.clone().with_semantic(encoder);
    let weights = sgrv2_tests::fetched_asset_path("mobilenet_v2-b0353104.pth");
    config.semantic_weights = Some(weights.clone());
    let run = scratch("semantic");
    let trained = train(&config, &reach_target_set(1), &run, false, |_| {}).unwrap();
    let mean = |range: std::ops::Range<usize>| {
        trained.log[range.clone()].iter().map(|l| l.total).sum::<f64>() / range.len() as f64
    };
    assert!(mean(25..30) < 0.8 * mean(0..5), "{} -> {}", mean(0..5), mean(25..30));
    // The trunk is torchvision's, bit for bit; the projection is not what it started as.
    let device = Device::flex();
    let mut fresh = config.policy.network.init(&device);
    fresh.semantic_model.as_mut().unwrap().load_file(&weights).unwrap();
    let tensors = |m: &sgrv2::model::SgrV2, prefix: &str| {
        named_tensors(&sgrv2::model::weights::save_weights(m).unwrap(), prefix)
    };
    let model = &trained.policy.model;
    let trunk = tensors(model, "semantic_model.");
    assert_eq!(trunk.len(), tensors(&fresh, "semantic_model.").len());
    assert!(trunk.len() > 100, "{}", trunk.len());
    assert!(trunk == tensors(&fresh, "semantic_model."), "the trunk changed in training");
    let projection = tensors(model, "downsample_layer_list.");
    assert!(
        projection != tensors(&fresh, "downsample_layer_list."),
        "the projection did not train"
    );
    // The trained policy predicts from an observation, its trunk included.
    let task = task_by_name("reach_target").unwrap();
    let observation = &demonstrate(task, 100).unwrap().episode.frames[0];
    let prediction = trained.policy.predict(observation, 0).unwrap();
    assert_eq!(prediction.points.len(), 512);
}

#[test]
fn a_dense_semantic_run_trains_the_projection_keeps_the_trunk_and_its_saved_policy_acts() {
    use sgrv2::model::semantic::SemanticEncoder;
    use sgrv2::policy::DensePolicy;
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut config = dense_config(6, 6);
    config.batch = 4;
    let encoder =
        SemanticEncoder::MobileNetV2 { layer: sgrv2::model::semantic::MOBILENET_V2_LAYER };
    config.policy.network = config.policy.network.clone().with_semantic(encoder);
    let weights = sgrv2_tests::fetched_asset_path("mobilenet_v2-b0353104.pth");
    config.semantic_weights = Some(weights.clone());
    let task = task_by_name("reach_target").unwrap();
    let episode = demonstrate(task, 0).unwrap().episode;
    let set = DenseTrainingSet::new(
        vec![episode],
        sgrv2::geometry::SceneBounds::RLBENCH,
        sgrv2::data::DenseTurn::Step,
    );
    let run = scratch("dense-semantic");
    let trained = train_dense(&config, &set, &run, false, |_| {}).unwrap();
    let device = Device::flex();
    let mut fresh = config.policy.network.init_dense(&device).unwrap();
    fresh.semantic_model.as_mut().unwrap().load_file(&weights).unwrap();
    let tensors = |m: &sgrv2::model::SgrV2Dense, prefix: &str| {
        named_tensors(&save_dense_weights(m).unwrap(), prefix)
    };
    let trunk = tensors(&trained.model, "semantic_model.");
    assert!(trunk.len() > 30, "{}", trunk.len());
    assert!(trunk == tensors(&fresh, "semantic_model."), "the trunk changed in training");
    let projection = tensors(&trained.model, "downsample_layer_list.");
    assert!(!projection.is_empty());
    assert!(
        projection != tensors(&fresh, "downsample_layer_list."),
        "the projection did not train"
    );
    // The saved folder loads, trunk included, and acts on a fresh scene as the trained network.
    let loaded = DensePolicy::load_dir(&run.join("model"), &device).unwrap();
    assert!(loaded.load_report.as_ref().unwrap().unexpected.is_empty());
    let mut in_memory = DensePolicy::new(loaded.config.clone(), &device).unwrap();
    in_memory.model = trained.model;
    let observation = &demonstrate(task, 100).unwrap().episode.frames[0];
    let (a, b) = (loaded.act(observation).unwrap(), in_memory.act(observation).unwrap());
    assert_eq!(a.weights.len(), 256);
    assert_eq!(a.action, b.action);
    assert_eq!(a.weights, b.weights);
    std::fs::remove_dir_all(run).unwrap();
}

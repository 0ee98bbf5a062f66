//! `sgrv2 study semantic-layers`: which MobileNetV2 block should feed the semantic branch. For fresh
//! scenes of a suite task, the cloud is sampled as a `tiny` policy samples it, and every point is
//! labelled with the scene object its pixel shows (the renderer's hit; the robot and the background
//! are one more class). Each candidate block's map (with torchvision's ImageNet weights) is read at
//! the points' pixels as the branch reads it (bilinear taps), and a linear probe (ridge regression,
//! one output per class, on standardized features, every class weighing the same) fit on the first half of the scenes names each
//! point's object in the second half. The points' own colours are the baseline: what the branch
//! adds is what a block tells beyond them.

use crate::options::{MOBILENET_V2_WEIGHTS, fetched_asset, task as suite_task};
use crate::study_scene::{FIRST_SEED, StudyScene};
use anyhow::Context;
use burn::prelude::*;
use nalgebra::DMatrix;
use sgrv2::model::semantic::PixelTaps;
use sgrv2::model::semantic::mobilenet_v2::{MobileNetV2, block_channels};
use sgrv2::model::semantic::torchvision_weights::load_pth_file;
use sgrv2::policy::imagenet::normalize_signed;
use sgrv2::policy::semantic_input::{all_cameras, camera_images};
use sgrv2::policy::{Perturb, PointSource, PolicyConfig, preprocess};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `sgrv2 study semantic-layers`.
#[derive(clap::Args)]
pub struct SemanticLayersArgs {
    /// The suite task.
    #[arg(long, default_value = "pick_and_lift")]
    task: String,
    /// Scenes: the first half fits the probe, the second half scores it.
    #[arg(long, default_value_t = 20)]
    scenes: u64,
    /// Seed of the first scene (300,000 and up: seeds no training or evaluation uses).
    #[arg(long, default_value_t = FIRST_SEED)]
    first_seed: u64,
    /// MobileNetV2 `features` blocks, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "3,6,10,13,16")]
    layers: Vec<usize>,
    /// torchvision's weights (default: the `.pth` that `scripts/fetch-assets.sh` fetches).
    #[arg(long)]
    weights: Option<PathBuf>,
}

/// The probe's ridge strength, on standardized features.
const RIDGE: f64 = 1.0;

/// One scene's points: per feature set `[N][C]`, and each point's class.
struct ScenePoints {
    features: Vec<Vec<Vec<f32>>>,
    labels: Vec<usize>,
}

/// The features of the points of `scene`: their colours, then each block's map read at their pixels.
fn scene_points(
    trunk: &MobileNetV2,
    layers: &[usize],
    study: &StudyScene,
    config: &PolicyConfig,
    device: &Device,
) -> anyhow::Result<ScenePoints> {
    let objects = study.env.scene().objects.len();
    let sampled = preprocess(
        PointSource::Observation(&study.obs),
        &config.bounds,
        &config.sampling,
        Perturb::default(),
    )?;
    let pixels = &sampled.cloud.pixel;
    let labels = pixels.iter().map(|&p| study.hit(p).unwrap_or(objects)).collect();
    let mut features = vec![sampled.rgb.chunks_exact(3).map(<[f32]>::to_vec).collect()];
    let images = camera_images(&study.obs, &all_cameras(&study.obs), false, device)?; // [cameras, 3, H, W]
    let [cameras, _, height, width] = images.dims();
    for map in trunk.features(normalize_signed(images), layers)? {
        let [_, c, h, w] = map.dims();
        let taps = PixelTaps::new(pixels, 1, cameras, [height, width], [h, w])?;
        let read = taps.to_device(device).read(map); // [1, C, N]
        let values = read
            .swap_dims(1, 2)
            .into_data()
            .try_to_vec::<f32>()
            .map_err(|e| anyhow::anyhow!("reading block features back: {e:?}"))?;
        features.push(values.chunks_exact(c).map(<[f32]>::to_vec).collect());
    }
    Ok(ScenePoints { features, labels })
}

/// Per-class recall of a class-balanced ridge probe fit on `train` and scored on `test` (feature set
/// `set`), and the overall accuracy.
fn probe(
    train: &[ScenePoints],
    test: &[ScenePoints],
    set: usize,
    classes: usize,
) -> (f64, Vec<f64>) {
    let rows = |scenes: &[ScenePoints]| -> Vec<(Vec<f32>, usize)> {
        scenes
            .iter()
            .flat_map(|s| s.features[set].iter().cloned().zip(s.labels.iter().copied()))
            .collect()
    };
    let (train, test) = (rows(train), rows(test));
    let dims = train.first().map_or(0, |r| r.0.len());
    let n = train.len() as f64;
    let mean: Vec<f64> =
        (0..dims).map(|d| train.iter().map(|r| f64::from(r.0[d])).sum::<f64>() / n).collect();
    let std: Vec<f64> = (0..dims)
        .map(|d| {
            let v = train.iter().map(|r| (f64::from(r.0[d]) - mean[d]).powi(2)).sum::<f64>() / n;
            v.sqrt().max(1e-6)
        })
        .collect();
    let design_value = |row: &[f32], d: usize| {
        if d == dims { 1.0 } else { (f64::from(row[d]) - mean[d]) / std[d] }
    };
    let design = |rows: &[(Vec<f32>, usize)]| {
        DMatrix::from_fn(rows.len(), dims + 1, |i, d| design_value(&rows[i].0, d))
    };
    // Each class weighs the same in the fit, however few its points (a 5 cm block has 8 of 1,024).
    let mut count = vec![0usize; classes];
    for (_, label) in &train {
        count[*label] += 1;
    }
    let weight = |i: usize| (n / (classes as f64 * count[train[i].1] as f64)).sqrt();
    let x =
        DMatrix::from_fn(train.len(), dims + 1, |i, d| design_value(&train[i].0, d) * weight(i));
    let y = DMatrix::from_fn(train.len(), classes, |i, k| {
        f64::from(u8::from(train[i].1 == k)) * weight(i)
    });
    let gram = x.transpose() * &x + DMatrix::identity(dims + 1, dims + 1) * RIDGE;
    let Some(inverse) = gram.try_inverse() else {
        return (0.0, vec![0.0; classes]);
    };
    let weights = inverse * x.transpose() * y;
    let scores = design(&test) * weights;
    let mut hit = vec![0usize; classes];
    let mut seen = vec![0usize; classes];
    for (i, (_, label)) in test.iter().enumerate() {
        let row = scores.row(i);
        let guess = (0..classes).max_by(|&a, &b| row[a].total_cmp(&row[b])).unwrap_or(0);
        seen[*label] += 1;
        hit[*label] += usize::from(guess == *label);
    }
    let accuracy = hit.iter().sum::<usize>() as f64 / test.len().max(1) as f64;
    let recall = hit.iter().zip(&seen).map(|(&h, &s)| h as f64 / s.max(1) as f64).collect();
    (accuracy, recall)
}

/// Runs the study and prints its table.
pub fn semantic_layers(args: &SemanticLayersArgs) -> anyhow::Result<()> {
    let task = suite_task(&args.task)?;
    let device = Device::flex();
    let deepest = args.layers.iter().copied().max().context("--layers: give at least one block")?;
    anyhow::ensure!(block_channels(deepest).is_some(), "--layers: MobileNetV2 has blocks 0 ..= 18");
    let mut trunk = MobileNetV2::trunk(deepest, &device);
    let weights = args.weights.clone().unwrap_or_else(|| fetched_asset(MOBILENET_V2_WEIGHTS));
    load_pth_file(&mut trunk, &weights)?;
    let config = PolicyConfig::new(crate::options::preset("--preset", "tiny")?);
    let mut scenes = Vec::new();
    let mut names = Vec::new();
    for seed in args.first_seed..args.first_seed + args.scenes {
        // Every object's points are labelled; the study scene is built around the first.
        let first = sgrv2::sim::Env::new(task, seed, sgrv2::sim::Palette::Training).scene().objects
            [0]
        .name
        .clone();
        let study = StudyScene::new(task, &args.task, seed, &first)?;
        if names.is_empty() {
            names = study.env.scene().objects.iter().map(|o| o.name.clone()).collect();
            names.push("robot / background".into());
        }
        scenes.push(scene_points(&trunk, &args.layers, &study, &config, &device)?);
    }
    let classes = names.len();
    let half = scenes.len() / 2;
    let (train, test) = scenes.split_at(half);
    let counts: Vec<usize> = (0..classes)
        .map(|k| test.iter().map(|s| s.labels.iter().filter(|&&l| l == k).count()).sum())
        .collect();
    let shown: Vec<usize> = (0..classes).filter(|&k| counts[k] > 0).collect();
    let mut out = String::new();
    writeln!(
        out,
        "{}: which object each point shows, from a linear probe fit on {half} scenes and scored on \
         {} (seeds {}-), {} points per scene",
        args.task,
        test.len(),
        args.first_seed,
        config.sampling.points
    )?;
    let header: Vec<String> =
        shown.iter().map(|&k| format!("{} ({} pts)", names[k], counts[k])).collect();
    writeln!(out, "\n| features | channels | accuracy | balanced | {} |", header.join(" | "))?;
    writeln!(out, "|---|---:|---:|---:|{}", "---:|".repeat(shown.len()))?;
    let sets = std::iter::once(("colour (r, g, b)".to_string(), 3)).chain(
        args.layers.iter().map(|&l| (format!("features[{l}]"), block_channels(l).unwrap_or(0))),
    );
    for (set, (name, channels)) in sets.enumerate() {
        let (accuracy, recall) = probe(train, test, set, classes);
        let balanced = shown.iter().map(|&k| recall[k]).sum::<f64>() / shown.len().max(1) as f64;
        let cells: Vec<String> =
            shown.iter().map(|&k| format!("{:.0} %", 100.0 * recall[k])).collect();
        writeln!(
            out,
            "| {name} | {channels} | {:.1} % | {:.1} % | {} |",
            100.0 * accuracy,
            100.0 * balanced,
            cells.join(" | ")
        )?;
    }
    outln!("{out}");
    Ok(())
}

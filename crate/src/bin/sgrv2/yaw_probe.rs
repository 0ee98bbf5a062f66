//! `sgrv2 study yaw-probe`: where a trained policy's yaw comes from. For fresh scenes of a suite task
//! the policy's network runs on the start observation, and the points are split into those the
//! renderer says lie on `--object` and the rest. For each group it reports the share of the rotation
//! weight the group carries, and how often a point's own yaw (the argmax of its per-point z-bin
//! distribution) is within `--tolerance` of the expert's first keyframe. The aggregated prediction is
//! scored the same way, and the scene's parts that carry the most rotation weight are listed. With
//! it goes each group's share of the dense rotation term, `softmax(-d_i / t)` over the points (`d_i`
//! the distance of point i's vote from the keyframe) at the authors' and sharper temperatures. Object
//! points that read the yaw but carry little weight mean the aggregation fails. Object points that do
//! not read it mean the features fail.

use crate::options::{BackendArg, task as suite_task};
use crate::study_scene::{FIRST_SEED, StudyScene};
use anyhow::Context;
use sgrv2::data::proprioception;
use sgrv2::geometry::RotationBins;
use sgrv2::model::{BatchArrays, NetworkInput};
use sgrv2::policy::{Perturb, PointSource, Policy, preprocess};
use sgrv2::train::loss::DENSE_TEMPERATURE_OTHERS;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `sgrv2 study yaw-probe`.
#[derive(clap::Args)]
pub struct YawProbeArgs {
    /// A model folder (`config.json`, `model.safetensors`) or a checkpoint folder of a run.
    #[arg(long)]
    model: PathBuf,
    /// The suite task.
    #[arg(long, default_value = "pick_and_lift")]
    task: String,
    /// The scene object whose points are probed.
    #[arg(long, default_value = "block")]
    object: String,
    /// Scenes (seeds from 300,000, which no training or evaluation uses).
    #[arg(long, default_value_t = 20)]
    scenes: u64,
    /// A yaw within this many degrees of the expert's counts as read.
    #[arg(long, default_value_t = 10.0)]
    tolerance: f64,
    #[command(flatten)]
    backend: BackendArg,
}

/// The circular distance of two bins of `bins` per turn.
fn bin_distance(a: usize, b: usize, bins: usize) -> usize {
    let d = a.abs_diff(b) % bins;
    d.min(bins - d)
}

/// The dense rotation term's temperatures the probe reports: the authors' and two sharper ones.
const TEMPERATURES: [f64; 3] = [DENSE_TEMPERATURE_OTHERS, 0.1, 0.03];

/// One group of points over all scenes.
#[derive(Default)]
struct Group {
    points: usize,
    read: usize,
    weight: f64,
    /// The group's share of the dense rotation term at each of [`TEMPERATURES`].
    dense: [f64; TEMPERATURES.len()],
}

impl Group {
    fn row(&self, name: &str, scenes: u64) -> String {
        let per_scene = |v: f64| v / scenes as f64;
        let dense: Vec<String> =
            self.dense.iter().map(|&d| format!("{:.3}", per_scene(d))).collect();
        format!(
            "| {name} | {:.1} | {:.3} | {:.0} % | {} |",
            per_scene(self.points as f64),
            per_scene(self.weight),
            100.0 * self.read as f64 / self.points.max(1) as f64,
            dense.join(" | ")
        )
    }
}

/// `softmax(-d_i / t)` over the points.
fn dense_weights(distance: &[f64], t: f64) -> Vec<f64> {
    let nearest = distance.iter().copied().fold(f64::INFINITY, f64::min);
    let e: Vec<f64> = distance.iter().map(|d| (-(d - nearest) / t).exp()).collect();
    let sum: f64 = e.iter().sum();
    e.into_iter().map(|v| v / sum).collect()
}

/// Runs the probe and prints its table.
pub fn yaw_probe(args: &YawProbeArgs) -> anyhow::Result<()> {
    let task = suite_task(&args.task)?;
    let device = args.backend.device()?;
    let policy = Policy::load_dir(&args.model, &device)?;
    let config = &policy.config;
    let bins = config.network.rotation_bins;
    let tolerance = (args.tolerance / (360.0 / bins as f64)).round() as usize;
    let (mut object, mut rest) = (Group::default(), Group::default());
    // Rotation weight by what each point measures: a scene object's name, or the robot / nothing.
    let mut weight_by_part: BTreeMap<String, f64> = BTreeMap::new();
    let mut aggregated_read = 0;
    for seed in FIRST_SEED..FIRST_SEED + args.scenes {
        let study = StudyScene::new(task, &args.task, seed, &args.object)?;
        let (scene, obs) = (study.env.scene(), &study.obs);
        let first = task.expert(scene).into_iter().next().context("the expert has no waypoint")?;
        let truth = usize::from(RotationBins::from_quaternion(&first.pose.rotation).0[2]);
        let at = config.bounds.normalize(first.pose.position);
        let points = preprocess(
            PointSource::Observation(obs),
            &config.bounds,
            &config.sampling,
            Perturb::default(),
        )?;
        let proprio = proprioception(obs, 0);
        let arrays = BatchArrays::cloud(&points.xyz, &points.rgb, Some(&points.normal), &proprio);
        let input = NetworkInput::from_arrays(&config.network, &arrays, &device)?;
        let out = policy.model.forward(&input);
        let read = |t: burn::prelude::Tensor<3>| -> anyhow::Result<Vec<f32>> {
            t.into_data().try_into_vec::<f32>().map_err(|e| anyhow::anyhow!("{e:?}"))
        };
        let yaw = read(out.point_probs.rotation[2].clone())?; // [N * bins]
        let weights = read(out.point_weights_rotation.clone().unsqueeze())?; // [N]
        let aggregated = read(out.rotation_probs.clone())?; // [3 * bins]
        let votes = read(out.point_targets.clone())?; // [N * 3]
        let distance: Vec<f64> = votes
            .chunks_exact(3)
            .map(|v| (0..3).map(|k| f64::from(v[k] - at[k]).powi(2)).sum::<f64>().sqrt())
            .collect();
        let dense = TEMPERATURES.map(|t| dense_weights(&distance, t));
        let argmax = |v: &[f32]| {
            v.iter().enumerate().fold(0, |best, (i, &p)| if p > v[best] { i } else { best })
        };
        if bin_distance(argmax(&aggregated[2 * bins..]), truth, bins) <= tolerance {
            aggregated_read += 1;
        }
        for (i, &pixel) in points.cloud.pixel.iter().enumerate() {
            let hit = study.hit(pixel);
            let part = hit.map_or("the robot", |k| scene.objects[k].name.as_str());
            *weight_by_part.entry(part.to_string()).or_default() += f64::from(weights[i]);
            let on = hit == Some(study.object);
            let group = if on { &mut object } else { &mut rest };
            group.points += 1;
            group.weight += f64::from(weights[i]);
            for (share, w) in group.dense.iter_mut().zip(&dense) {
                *share += w[i];
            }
            if bin_distance(argmax(&yaw[i * bins..(i + 1) * bins]), truth, bins) <= tolerance {
                group.read += 1;
            }
        }
    }
    let mut out = String::new();
    writeln!(
        out,
        "{} on {} scenes of {} (seeds {FIRST_SEED}-): the yaw of the expert's first keyframe, \
         read within {}°",
        args.model.display(),
        args.scenes,
        args.task,
        args.tolerance
    )?;
    let columns: Vec<String> =
        TEMPERATURES.iter().map(|t| format!("dense rotation share, t = {t}")).collect();
    writeln!(
        out,
        "\n| points | per scene | rotation weight per scene | own yaw read | {} |",
        columns.join(" | ")
    )?;
    writeln!(out, "|---|---:|---:|---:|{}", "---:|".repeat(TEMPERATURES.len()))?;
    writeln!(out, "{}", object.row(&format!("on `{}`", args.object), args.scenes))?;
    writeln!(out, "{}", rest.row("the rest", args.scenes))?;
    writeln!(out, "\naggregated prediction: read in {aggregated_read} of {} scenes", args.scenes)?;
    let mut parts: Vec<(String, f64)> = weight_by_part.into_iter().collect();
    parts.sort_by(|a, b| b.1.total_cmp(&a.1));
    let heaviest: Vec<String> = parts
        .iter()
        .take(4)
        .map(|(name, w)| format!("`{name}` {:.3}", w / args.scenes as f64))
        .collect();
    writeln!(out, "rotation weight per scene by part: {}", heaviest.join(", "))?;
    crate::stdout::write(format_args!("{out}"));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_are_compared_around_the_circle() {
        assert_eq!(bin_distance(0, 71, 72), 1);
        assert_eq!(bin_distance(36, 0, 72), 36);
        assert_eq!(bin_distance(10, 12, 72), 2);
    }

    #[test]
    fn dense_weights_sum_to_one_and_sharpen_with_the_temperature() {
        let d = [0.0, 0.3, 0.3];
        for t in TEMPERATURES {
            let w = dense_weights(&d, t);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            let expected = 1.0 / (1.0 + 2.0 * (-0.3 / t).exp());
            assert!((w[0] - expected).abs() < 1e-12, "t = {t}: {} vs {expected}", w[0]);
        }
        assert!(dense_weights(&d, 0.03)[0] > dense_weights(&d, 0.3)[0]);
    }
}

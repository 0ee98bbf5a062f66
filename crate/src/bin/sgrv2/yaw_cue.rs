//! `sgrv2 study yaw-cue`: how much of an object's yaw the network's point cloud holds at all. For
//! fresh scenes of a suite task, the cloud is sampled as a policy of each point count samples it
//! (crop, FPS, seeded subset); the points that the renderer says lie on the object (the ground-truth
//! hit of each point's pixel) are counted, and the object's yaw modulo `--period` is estimated from
//! them alone by the smallest-area bounding rectangle of their top-down projection. No network is
//! involved: an estimator that is told which points are the object's and still misses the yaw says
//! the cloud at that density does not carry it.

use crate::options::task as suite_task;
use crate::study_scene::{FIRST_SEED, StudyScene};
use sgrv2::policy::{Perturb, PointSource, PolicyConfig, preprocess};
use std::fmt::Write as _;

/// Arguments of `sgrv2 study yaw-cue`.
#[derive(clap::Args)]
pub struct YawCueArgs {
    /// The suite task.
    #[arg(long, default_value = "pick_and_lift")]
    task: String,
    /// The scene object whose yaw is read.
    #[arg(long, default_value = "block")]
    object: String,
    /// Point counts, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1024,2048,4096")]
    points: Vec<usize>,
    /// Scenes (seeds from 300,000, which no training or evaluation uses).
    #[arg(long, default_value_t = 50)]
    scenes: u64,
    /// The object's symmetry in degrees: its yaw is read modulo this (a cube: 90).
    #[arg(long, default_value_t = 90.0)]
    period: f64,
    /// An error within this many degrees counts as read (the suite's grasp needs about 10).
    #[arg(long, default_value_t = 10.0)]
    tolerance: f64,
}

/// Candidate yaws of the rectangle fit, per degree.
const FIT_STEPS_PER_DEGREE: f64 = 4.0;

/// `a - b` modulo `period`, as a magnitude in `[0, period / 2]`.
fn yaw_distance(a: f64, b: f64, period: f64) -> f64 {
    let d = (a - b).rem_euclid(period);
    d.min(period - d)
}

/// The yaw in `[0, period)` degrees whose axes give the smallest bounding rectangle of `xy`.
fn rectangle_yaw(xy: &[[f64; 2]], period: f64) -> f64 {
    let steps = (period * FIT_STEPS_PER_DEGREE).round() as usize;
    let area = |yaw_degrees: f64| {
        let (s, c) = yaw_degrees.to_radians().sin_cos();
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for &[x, y] in xy {
            let r = [c * x + s * y, -s * x + c * y];
            for k in 0..2 {
                lo[k] = lo[k].min(r[k]);
                hi[k] = hi[k].max(r[k]);
            }
        }
        (hi[0] - lo[0]) * (hi[1] - lo[1])
    };
    (0..steps)
        .map(|i| i as f64 / FIT_STEPS_PER_DEGREE)
        .min_by(|a, b| area(*a).total_cmp(&area(*b)))
        .unwrap_or(0.0)
}

/// One point count's figures.
struct Row {
    points: usize,
    on_object: Vec<usize>,
    /// Yaw error of every scene with at least 3 points on the object.
    errors: Vec<f64>,
}

/// Runs the study and prints its table.
pub fn yaw_cue(args: &YawCueArgs) -> anyhow::Result<()> {
    let task = suite_task(&args.task)?;
    let mut rows: Vec<Row> = args
        .points
        .iter()
        .map(|&points| Row { points, on_object: Vec::new(), errors: Vec::new() })
        .collect();
    // The sampling of a policy of each point count (the preset does not change it).
    let configs = args
        .points
        .iter()
        .map(|&points| {
            let mut network = crate::options::preset("--preset", "tiny")?;
            network.num_points = points;
            Ok(PolicyConfig::new(network))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    for seed in FIRST_SEED..FIRST_SEED + args.scenes {
        let study = StudyScene::new(task, &args.task, seed, &args.object)?;
        let scene = study.env.scene();
        let truth = scene.object_pose(study.object).rotation.to_euler_xyz()[2].to_degrees();
        for (row, config) in rows.iter_mut().zip(&configs) {
            let sampled = preprocess(
                PointSource::Observation(&study.obs),
                &config.bounds,
                &config.sampling,
                Perturb::default(),
            )?;
            let xy: Vec<[f64; 2]> = sampled
                .cloud
                .xyz
                .iter()
                .zip(&sampled.cloud.pixel)
                .filter(|(_, pixel)| study.hit(**pixel) == Some(study.object))
                .map(|(p, _)| [f64::from(p[0]), f64::from(p[1])])
                .collect();
            row.on_object.push(xy.len());
            if xy.len() >= 3 {
                let fit = rectangle_yaw(&xy, args.period);
                row.errors.push(yaw_distance(fit, truth, args.period));
            }
        }
    }
    let mut out = String::new();
    writeln!(
        out,
        "{} `{}` over {} scenes (seeds {FIRST_SEED}-): yaw modulo {}° from the object's own points",
        args.task, args.object, args.scenes, args.period
    )?;
    writeln!(
        out,
        "\n| points | on the object, mean (min-max) | scenes with ≥ 3 | yaw error, mean / median (deg) | within {}° |",
        args.tolerance
    )?;
    writeln!(out, "|---:|---|---:|---|---:|")?;
    for row in &rows {
        let n = row.on_object.len().max(1) as f64;
        let mean = row.on_object.iter().sum::<usize>() as f64 / n;
        let (min, max) = (
            row.on_object.iter().min().copied().unwrap_or(0),
            row.on_object.iter().max().copied().unwrap_or(0),
        );
        let mut errors = row.errors.clone();
        errors.sort_by(f64::total_cmp);
        let (mean_error, median) = match errors.len() {
            0 => ("—".to_string(), "—".to_string()),
            k => (
                format!("{:.1}", errors.iter().sum::<f64>() / k as f64),
                format!("{:.1}", errors[k / 2]),
            ),
        };
        let within = errors.iter().filter(|&&e| e <= args.tolerance).count();
        writeln!(
            out,
            "| {} | {mean:.1} ({min}-{max}) | {} | {mean_error} / {median} | {:.0} % |",
            row.points,
            errors.len(),
            100.0 * within as f64 / n
        )?;
    }
    crate::stdout::write(format_args!("{out}"));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rectangle_fit_finds_a_turned_squares_yaw_modulo_90() {
        for turn in [-40.0f64, -12.5, 0.0, 30.0, 44.0] {
            let (s, c) = turn.to_radians().sin_cos();
            let corners = [[0.025, 0.025], [-0.025, 0.025], [0.025, -0.025], [-0.025, -0.025]];
            let xy: Vec<[f64; 2]> =
                corners.iter().map(|&[x, y]| [c * x - s * y + 0.3, s * x + c * y - 0.1]).collect();
            let fit = rectangle_yaw(&xy, 90.0);
            assert!(yaw_distance(fit, turn, 90.0) <= 0.25, "turn {turn}: fit {fit}");
        }
        assert_eq!(yaw_distance(44.0, -44.0, 90.0), 2.0);
    }
}

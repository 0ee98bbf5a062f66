//! `sgrv2 study yaw-cue`: how much of an object's yaw the network's point cloud holds at all. For
//! fresh scenes of a suite task, the cloud is sampled as a policy of each point count samples it
//! (crop, FPS, seeded subset); the points that the renderer says lie on the object (the ground-truth
//! hit of each point's pixel) are counted, and the object's yaw modulo `--period` is estimated from
//! them alone by the smallest-area bounding rectangle of their top-down projection, and, a second
//! estimate, from the surface normals of those of them on a side face (`geometry::pixel_normal`,
//! the input of `--normals` networks; a side face as `model::yaw_frames` gives it a frame) by their
//! circular mean modulo `--period`. No network is
//! involved: an estimator that is told which points are the object's and still misses the yaw says
//! the cloud at that density does not carry it.

use crate::options::task as suite_task;
use crate::study_scene::{FIRST_SEED, StudyScene};
use sgrv2::model::yaw_frames::FRAME_MIN_HORIZONTAL;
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

/// The yaw in `[0, period)` degrees that the horizontal directions of `normals` agree on modulo
/// `period` (their circular mean; a cube's four side faces give one yaw modulo 90).
fn normals_yaw(normals: &[[f32; 3]], period: f64) -> f64 {
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for n in normals {
        let angle = f64::from(n[1]).atan2(f64::from(n[0])).to_degrees();
        let (sa, ca) = (angle * 360.0 / period).to_radians().sin_cos();
        s += sa;
        c += ca;
    }
    (s.atan2(c).to_degrees() * period / 360.0).rem_euclid(period)
}

/// One point count's figures.
struct Row {
    points: usize,
    on_object: Vec<usize>,
    /// Yaw error of every scene with at least 3 points on the object.
    errors: Vec<f64>,
    /// Points on a side face of the object, per scene.
    on_side: Vec<usize>,
    /// Yaw error from the side faces' normals of every scene with at least one such point.
    normal_errors: Vec<f64>,
}

/// Runs the study and prints its table.
pub fn yaw_cue(args: &YawCueArgs) -> anyhow::Result<()> {
    let task = suite_task(&args.task)?;
    let mut rows: Vec<Row> = args
        .points
        .iter()
        .map(|&points| Row {
            points,
            on_object: Vec::new(),
            errors: Vec::new(),
            on_side: Vec::new(),
            normal_errors: Vec::new(),
        })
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
            let on_object: Vec<usize> = (0..sampled.cloud.len())
                .filter(|&i| study.hit(sampled.cloud.pixel[i]) == Some(study.object))
                .collect();
            let xy: Vec<[f64; 2]> = on_object
                .iter()
                .map(|&i| sampled.cloud.xyz[i])
                .map(|p| [f64::from(p[0]), f64::from(p[1])])
                .collect();
            row.on_object.push(xy.len());
            if xy.len() >= 3 {
                let fit = rectangle_yaw(&xy, args.period);
                row.errors.push(yaw_distance(fit, truth, args.period));
            }
            let side: Vec<[f32; 3]> = on_object
                .iter()
                .map(|&i| std::array::from_fn(|a| sampled.normal[3 * i + a]))
                .filter(|n: &[f32; 3]| (n[0] * n[0] + n[1] * n[1]).sqrt() >= FRAME_MIN_HORIZONTAL)
                .collect();
            row.on_side.push(side.len());
            if !side.is_empty() {
                let fit = normals_yaw(&side, args.period);
                row.normal_errors.push(yaw_distance(fit, truth, args.period));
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
        "\n| points | on the object, mean (min-max) | scenes with ≥ 3 | rectangle: yaw error, mean / median (deg) | within {0}° | on a side face, mean | normals: yaw error, mean / median (deg) | within {0}° |",
        args.tolerance
    )?;
    writeln!(out, "|---:|---|---:|---|---:|---:|---|---:|")?;
    for row in &rows {
        let n = row.on_object.len().max(1) as f64;
        let mean = row.on_object.iter().sum::<usize>() as f64 / n;
        let (min, max) = (
            row.on_object.iter().min().copied().unwrap_or(0),
            row.on_object.iter().max().copied().unwrap_or(0),
        );
        let summary = |errors: &[f64]| {
            let mut errors = errors.to_vec();
            errors.sort_by(f64::total_cmp);
            let within = errors.iter().filter(|&&e| e <= args.tolerance).count();
            let within = format!("{:.0} %", 100.0 * within as f64 / n);
            match errors.len() {
                0 => ("— / —".to_string(), within),
                k => (
                    format!("{:.1} / {:.1}", errors.iter().sum::<f64>() / k as f64, errors[k / 2]),
                    within,
                ),
            }
        };
        let (rectangle, rectangle_within) = summary(&row.errors);
        let (normals, normals_within) = summary(&row.normal_errors);
        let side = row.on_side.iter().sum::<usize>() as f64 / n;
        writeln!(
            out,
            "| {} | {mean:.1} ({min}-{max}) | {} | {rectangle} | {rectangle_within} | {side:.1} | {normals} | {normals_within} |",
            row.points,
            row.errors.len(),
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

    #[test]
    fn the_normals_fit_reads_a_turned_cubes_side_faces_modulo_90() {
        for turn in [-40.0f64, -12.5, 0.0, 30.0, 44.0] {
            // Two of the four faces, as a camera sees them, with a little noise.
            let normals: Vec<[f32; 3]> = [0.0f64, 90.0, 90.0, 0.0]
                .iter()
                .zip([1.0f64, -1.5, 0.5, 0.0])
                .map(|(face, noise)| {
                    let a = (turn + face + noise).to_radians();
                    [a.cos() as f32, a.sin() as f32, 0.1]
                })
                .collect();
            let fit = normals_yaw(&normals, 90.0);
            assert!(yaw_distance(fit, turn, 90.0) <= 1.0, "turn {turn}: fit {fit}");
        }
    }
}

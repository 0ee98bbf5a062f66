//! `sgrv2 inspect <episode-dir> [--frame K] [--json]`: what an episode holds, as the policy will see it.

use anyhow::Context;
use serde::Serialize;
use sgrv2::data::rlbench::import_episode_dir;
use sgrv2::data::{Episode, KeyframeAction, discover_keyframes, keyframe_action};
use sgrv2::geometry::{PinholeIntrinsics, RotationBins, SceneBounds};
use std::path::PathBuf;

/// Arguments of `sgrv2 inspect`.
#[derive(clap::Args)]
pub struct Args {
    /// An RLBench episode folder (holding `low_dim_obs.pkl`), or a folder above one.
    episode: PathBuf,
    /// The frame whose in-bounds points are counted.
    #[arg(long, default_value_t = 0)]
    frame: usize,
    /// Print one JSON document instead of text.
    #[arg(long)]
    json: bool,
    /// Also write a contact sheet PNG: the 4 cameras of frame 0 and of every keyframe.
    #[arg(long)]
    contact_sheet: Option<PathBuf>,
}

#[derive(Serialize)]
struct CameraReport {
    name: String,
    width: u32,
    height: u32,
    intrinsics: PinholeIntrinsics,
    near: f64,
    far: f64,
    points_in_bounds: usize,
    mean_in_bounds: Option<[f64; 3]>,
}

#[derive(Serialize)]
struct KeyframeReport {
    frame: usize,
    action: KeyframeAction,
    rotation_bins: RotationBins,
}

#[derive(Serialize)]
struct Report {
    episode: String,
    task: Option<String>,
    variation: Option<u32>,
    frames: usize,
    bounds: SceneBounds,
    points_frame: usize,
    cameras: Vec<CameraReport>,
    points_in_bounds: usize,
    keyframes: Vec<KeyframeReport>,
    warnings: Vec<String>,
}

fn report(episode: &Episode, frame: usize) -> anyhow::Result<Report> {
    let bounds = SceneBounds::RLBENCH;
    let obs = episode.frames.get(frame).with_context(|| {
        format!("--frame {frame}: the episode has frames 0 to {}", episode.frames.len() - 1)
    })?;
    let cameras: Vec<CameraReport> = obs
        .cameras
        .iter()
        .enumerate()
        .map(|(c, view)| {
            let cloud = obs.camera_points(&[c], &bounds);
            CameraReport {
                name: view.name.clone(),
                width: view.camera.width,
                height: view.camera.height,
                intrinsics: view.camera.intrinsics,
                near: view.near,
                far: view.far,
                points_in_bounds: cloud.len(),
                mean_in_bounds: cloud.mean(),
            }
        })
        .collect();
    let keyframes = discover_keyframes(episode)
        .into_iter()
        .map(|k| {
            let action = keyframe_action(episode, k);
            KeyframeReport {
                frame: k,
                rotation_bins: RotationBins::from_quaternion(&action.rotation),
                action,
            }
        })
        .collect();
    Ok(Report {
        episode: episode.name.clone(),
        task: episode.task.clone(),
        variation: episode.variation,
        frames: episode.frames.len(),
        bounds,
        points_frame: frame,
        points_in_bounds: cameras.iter().map(|c| c.points_in_bounds).sum(),
        cameras,
        keyframes,
        warnings: episode.warnings.clone(),
    })
}

fn print_text(r: &Report) {
    outln!("episode    {}", r.episode);
    let variation = r.variation.map(|v| format!(", variation {v}")).unwrap_or_default();
    outln!("task       {}{variation}", r.task.as_deref().unwrap_or("(unknown)"));
    outln!("frames     {}", r.frames);
    outln!();
    outln!(
        "{:<16} {:>9} {:>10} {:>10} {:>6} {:>6} {:>6} {:>6}  {:>10}  mean in bounds (m)",
        "camera",
        "size",
        "fx",
        "fy",
        "cx",
        "cy",
        "near",
        "far",
        "in bounds"
    );
    for c in &r.cameras {
        let mean = c
            .mean_in_bounds
            .map(|m| format!("{:.4} {:.4} {:.4}", m[0], m[1], m[2]))
            .unwrap_or_else(|| "-".into());
        outln!(
            "{:<16} {:>9} {:>10.4} {:>10.4} {:>6.1} {:>6.1} {:>6.3} {:>6.3}  {:>10}  {mean}",
            c.name,
            format!("{}x{}", c.width, c.height),
            c.intrinsics.fx,
            c.intrinsics.fy,
            c.intrinsics.cx,
            c.intrinsics.cy,
            c.near,
            c.far,
            c.points_in_bounds,
        );
    }
    outln!(
        "{:<16} {:>72}  (frame {}, bounds {:?} .. {:?})",
        "all",
        r.points_in_bounds,
        r.points_frame,
        r.bounds.min,
        r.bounds.max
    );
    outln!();
    let frames: Vec<String> = r.keyframes.iter().map(|k| k.frame.to_string()).collect();
    outln!("keyframes  {} at frames [{}]", r.keyframes.len(), frames.join(", "));
    outln!(
        "{:>6}  {:<26} {:<36} {:<8} {:<10} bins (x y z)",
        "frame",
        "position (m)",
        "quaternion (x y z w)",
        "gripper",
        "collisions"
    );
    for k in &r.keyframes {
        let a = &k.action;
        let q = a.rotation.0;
        outln!(
            "{:>6}  {:<26} {:<36} {:<8} {:<10} {} {} {}",
            k.frame,
            format!("{:.4} {:.4} {:.4}", a.position[0], a.position[1], a.position[2]),
            format!("{:.4} {:.4} {:.4} {:.4}", q[0], q[1], q[2], q[3]),
            if a.gripper_open { "open" } else { "closed" },
            if a.ignore_collisions { "ignore" } else { "avoid" },
            k.rotation_bins.0[0],
            k.rotation_bins.0[1],
            k.rotation_bins.0[2],
        );
    }
    for w in &r.warnings {
        outln!("warning: {w}");
    }
}

/// Runs `sgrv2 inspect`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let episode = import_episode_dir(&args.episode)?;
    let r = report(&episode, args.frame)?;
    if let Some(path) = &args.contact_sheet {
        let mut rows = vec![0];
        rows.extend(r.keyframes.iter().map(|k| k.frame));
        let sheet = sgrv2::sim::sheet::contact_sheet(&episode, &rows, 2);
        let png = sgrv2::data::rlbench::writer::encode_rgb_png(
            sheet.width,
            sheet.height,
            &sheet.data,
            "sheet",
        )?;
        std::fs::write(path, png).with_context(|| format!("{}: cannot write", path.display()))?;
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        print_text(&r);
    }
    Ok(())
}

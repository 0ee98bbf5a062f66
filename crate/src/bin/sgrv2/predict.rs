//! `sgrv2 predict --model DIR <episode-dir> [--frame K] [--json]`: the policy on one observation of an
//! episode, beside the episode's own next keyframe.

use crate::options::BackendArg;
use anyhow::Context;
use serde::Serialize;
use sgrv2::data::rlbench::import_episode_dir;
use sgrv2::data::{KeyframeAction, discover_keyframes, keyframe_action};
use sgrv2::geometry::RotationBins;
use sgrv2::policy::{Policy, Prediction, StageTimings};
use std::path::PathBuf;

/// Arguments of `sgrv2 predict`.
#[derive(clap::Args)]
pub struct Args {
    /// A model folder: `config.json` and `model.safetensors`.
    #[arg(long)]
    model: PathBuf,
    /// An RLBench episode folder.
    episode: PathBuf,
    /// The frame to predict from.
    #[arg(long, default_value_t = 0)]
    frame: usize,
    /// The keyframe step of the time feature (default: the keyframes at or before `--frame`).
    #[arg(long)]
    step: Option<usize>,
    /// Print JSON (with the per-point targets and weights).
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    backend: BackendArg,
}

#[derive(Serialize)]
struct Comparison {
    keyframe: usize,
    truth: KeyframeAction,
    truth_bins: RotationBins,
    position_error_m: f64,
    rotation_error_deg: f64,
    gripper_correct: bool,
    collision_correct: bool,
}

#[derive(Serialize)]
struct Report {
    episode: String,
    frame: usize,
    step: usize,
    prediction: Prediction,
    next_keyframe: Option<Comparison>,
}

fn print_text(r: &Report) {
    let p = &r.prediction;
    let a = &p.action;
    let q = a.rotation.0;
    outln!("episode    {} frame {} (keyframe step {})", r.episode, r.frame, r.step);
    outln!("points     {}", p.points.len());
    outln!(
        "predicted  position {:.4} {:.4} {:.4} m, quaternion {:.4} {:.4} {:.4} {:.4} (bins {:?}), \
         gripper {} ({:.2}), collisions {} ({:.2})",
        a.position[0],
        a.position[1],
        a.position[2],
        q[0],
        q[1],
        q[2],
        q[3],
        p.rotation_bins.0,
        if a.gripper_open { "open" } else { "closed" },
        p.gripper_open_probability,
        if a.ignore_collisions { "ignored" } else { "avoided" },
        p.ignore_collisions_probability,
    );
    if let Some(c) = &r.next_keyframe {
        let t = &c.truth;
        outln!(
            "truth      position {:.4} {:.4} {:.4} m (keyframe at frame {}), bins {:?}, gripper {}, \
             collisions {}",
            t.position[0],
            t.position[1],
            t.position[2],
            c.keyframe,
            c.truth_bins.0,
            if t.gripper_open { "open" } else { "closed" },
            if t.ignore_collisions { "ignored" } else { "avoided" },
        );
        outln!(
            "error      position {:.1} cm, rotation {:.1} deg, gripper {}, collision {}",
            c.position_error_m * 100.0,
            c.rotation_error_deg,
            if c.gripper_correct { "right" } else { "wrong" },
            if c.collision_correct { "right" } else { "wrong" },
        );
    }
    let StageTimings { crop_and_sampling_ms, index_plan_ms, network_ms, decode_action_ms } =
        p.timings;
    outln!(
        "timings    crop + sampling {crop_and_sampling_ms:.1} ms, FPS / ball query / 3-NN \
         {index_plan_ms:.1} ms, network {network_ms:.1} ms, decode {decode_action_ms:.2} ms"
    );
}

/// Runs `sgrv2 predict`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let device = args.backend.device()?;
    let policy = Policy::load_dir(&args.model, &device)?;
    let episode = import_episode_dir(&args.episode)?;
    let obs = episode.frames.get(args.frame).with_context(|| {
        format!("--frame {}: the episode has frames 0 to {}", args.frame, episode.frames.len() - 1)
    })?;
    let keyframes = discover_keyframes(&episode);
    let step = args.step.unwrap_or_else(|| keyframes.iter().filter(|&&k| k <= args.frame).count());
    let prediction = policy.predict(obs, step)?;
    let next_keyframe = keyframes.iter().find(|&&k| k > args.frame).map(|&k| {
        let truth = keyframe_action(&episode, k);
        let a = &prediction.action;
        let d: f64 = (0..3).map(|i| (a.position[i] - truth.position[i]).powi(2)).sum();
        Comparison {
            keyframe: k,
            truth_bins: RotationBins::from_quaternion(&truth.rotation),
            position_error_m: d.sqrt(),
            rotation_error_deg: a.rotation.angle_to(&truth.rotation).to_degrees(),
            gripper_correct: a.gripper_open == truth.gripper_open,
            collision_correct: a.ignore_collisions == truth.ignore_collisions,
            truth,
        }
    });
    let report = Report {
        episode: episode.name.clone(),
        frame: args.frame,
        step,
        prediction,
        next_keyframe,
    };
    if args.json {
        outln!("{}", serde_json::to_string(&report)?);
    } else {
        print_text(&report);
    }
    Ok(())
}

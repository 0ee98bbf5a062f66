//! `sgrv2 predict --model DIR INPUT...`: the policy on what the page reads, through the same library
//! calls ([`import_scan`], [`fit_scan`], [`Policy`]). An RLBench episode (a folder or a zip;
//! `--episode` picks one of several) is predicted from `--frame`, beside the episode's own next
//! keyframe. A scan (a PLY or PCD cloud, an RGB or JPEG colour + depth PNG + camera JSON, or a folder
//! or zip of one) is brought into the workspace as the page does (`--fit`) and its prediction reported
//! in the workspace and in the scan's own frame.

use crate::options::BackendArg;
use anyhow::Context;
use serde::Serialize;
use sgrv2::data::{
    BoundsFit, Episode, FileMap, FitMode, FittedScan, KeyframeAction, SCAN_PROPRIOCEPTION, Scan,
    discover_keyframes, fit_scan, import_scan, keyframe_action,
};
use sgrv2::eval::KeyframeError;
use sgrv2::geometry::RotationBins;
use sgrv2::policy::{Policy, Prediction, StageTimings};
use std::path::{Path, PathBuf};

/// How a scan that misses the workspace is brought into it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FitArg {
    /// Its supporting plane made the table (turned and moved); moved only when it has none.
    Level,
    /// Moved only (its median to the workspace's centre), never turned.
    Move,
    /// Left in its own coordinates.
    Off,
}

impl From<FitArg> for FitMode {
    fn from(arg: FitArg) -> Self {
        match arg {
            FitArg::Level => FitMode::Level,
            FitArg::Move => FitMode::Move,
            FitArg::Off => FitMode::Off,
        }
    }
}

/// Arguments of `sgrv2 predict`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    model: crate::options::ModelArg,
    /// What the page takes: an RLBench episode folder or zip, a .ply or .pcd cloud, the colour and
    /// depth images and camera .json of an RGB-D scan, or a folder holding one of these.
    #[arg(required = true, num_args = 1..)]
    input: Vec<PathBuf>,
    /// Of several episodes in the input, the one to predict on (0 = the first, in task, variation
    /// and episode order).
    #[arg(long, default_value_t = 0)]
    episode: usize,
    /// The episode's frame to predict from.
    #[arg(long, default_value_t = 0)]
    frame: usize,
    /// The keyframe step of the time feature (default: the keyframes at or before `--frame`).
    #[arg(long)]
    step: Option<usize>,
    /// How a scan that misses the workspace is brought into it.
    #[arg(long, value_enum, default_value_t = FitArg::Level)]
    fit: FitArg,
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

#[derive(Serialize)]
struct ScanReport {
    /// The scan in words (format, file, points).
    scan: String,
    /// Its points inside the workspace as given.
    points_in_bounds: usize,
    /// How it was brought into the workspace (`None`: it was in it, or `--fit off`).
    fit: Option<BoundsFit>,
    /// The fit in words.
    fit_summary: Option<String>,
    /// The prediction, in the workspace frame.
    prediction: Prediction,
    /// The predicted keyframe in the scan's own frame (the fit undone).
    in_scan_frame: Option<KeyframeAction>,
}

/// `position x y z m, quaternion x y z w`.
fn pose_text(a: &KeyframeAction) -> String {
    let ([x, y, z], [qx, qy, qz, qw]) = (a.position, a.rotation.0);
    format!("position {x:.4} {y:.4} {z:.4} m, quaternion {qx:.4} {qy:.4} {qz:.4} {qw:.4}")
}

fn print_prediction(p: &Prediction) {
    let a = &p.action;
    outln!("points     {}", p.points.len());
    outln!(
        "predicted  {} (bins {:?}), gripper {} ({:.2}), collisions {} ({:.2})",
        pose_text(a),
        p.rotation_bins.0,
        if a.gripper_open { "open" } else { "closed" },
        p.gripper_open_probability,
        if a.ignore_collisions { "ignored" } else { "avoided" },
        p.ignore_collisions_probability,
    );
}

fn print_timings(p: &Prediction) {
    let StageTimings { crop_and_sampling_ms, index_plan_ms, network_ms, decode_action_ms } =
        p.timings;
    outln!(
        "timings    crop + sampling {crop_and_sampling_ms:.1} ms, FPS / ball query / 3-NN \
         {index_plan_ms:.1} ms, network {network_ms:.1} ms, decode {decode_action_ms:.2} ms"
    );
}

fn print_scan(r: &ScanReport) {
    outln!("scan       {} ({} inside the workspace)", r.scan, r.points_in_bounds);
    outln!("fit        {}", r.fit_summary.as_deref().unwrap_or("none"));
    print_prediction(&r.prediction);
    if let Some(a) = &r.in_scan_frame {
        outln!("scan frame {}", pose_text(a));
    }
    print_timings(&r.prediction);
}

fn print_text(r: &Report) {
    outln!("episode    {} frame {} (keyframe step {})", r.episode, r.frame, r.step);
    print_prediction(&r.prediction);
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
    print_timings(&r.prediction);
}

/// The inputs as one file map, as the page makes one of a drop: a folder's files under their paths in
/// it; files, and the files of several folders, under their names (a folder's prefixed by its name).
fn input_files(inputs: &[PathBuf]) -> anyhow::Result<FileMap> {
    if let [dir] = inputs
        && dir.is_dir()
    {
        return Ok(FileMap::from_dir(dir)?);
    }
    let parent = |p: &PathBuf| p.parent().map(Path::to_path_buf).unwrap_or_default();
    let first = parent(&inputs[0]);
    let origin = if inputs.iter().all(|p| parent(p) == first) {
        first.display().to_string()
    } else {
        String::new()
    };
    let mut files = FileMap::new(origin);
    for input in inputs {
        let name = input.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        if input.is_dir() {
            let inner = FileMap::from_dir(input)?;
            for path in inner.paths() {
                files.insert(
                    &format!("{name}/{path}"),
                    inner.get(path).unwrap_or_default().to_vec(),
                );
            }
        } else {
            let bytes =
                std::fs::read(input).with_context(|| format!("reading {}", input.display()))?;
            files.insert(&name, bytes);
        }
    }
    Ok(files)
}

/// Runs `sgrv2 predict`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let device = args.backend.device()?;
    let source = args.model.source()?.context("give --model DIR, or --weights FILE")?;
    let policy = source.load(&device)?;
    let files = input_files(&args.input)?;
    let scan = import_scan(&files)?;
    let summary = scan.summary();
    let cloud = match scan {
        Scan::Episodes(mut episodes) => {
            let count = episodes.len();
            anyhow::ensure!(
                args.episode < count,
                "--episode {}: the input has {count} episode{} ({summary})",
                args.episode,
                if count == 1 { "" } else { "s" },
            );
            return predict_episode(args, &policy, episodes.swap_remove(args.episode));
        }
        scan => scan.cloud().unwrap_or_default(),
    };
    let FittedScan { cloud, fit, points_in_bounds } =
        fit_scan(cloud, &policy.config.bounds, args.fit.into());
    let prediction = policy.predict_cloud(&cloud, SCAN_PROPRIOCEPTION, &summary)?;
    let report = ScanReport {
        scan: summary,
        points_in_bounds,
        fit_summary: fit.as_ref().map(BoundsFit::to_string),
        in_scan_frame: fit.as_ref().map(|f| f.undo_action(&prediction.action)),
        fit,
        prediction,
    };
    emit(args.json, &report, print_scan)
}

/// `report` as JSON with `--json`, else as `text` prints it.
fn emit<T: Serialize>(json: bool, report: &T, text: fn(&T)) -> anyhow::Result<()> {
    if json {
        outln!("{}", serde_json::to_string(report)?);
    } else {
        text(report);
    }
    Ok(())
}

/// The prediction on an episode's `--frame`, beside its next keyframe.
fn predict_episode(args: &Args, policy: &Policy, episode: Episode) -> anyhow::Result<()> {
    let obs = episode.frames.get(args.frame).with_context(|| {
        format!("--frame {}: the episode has frames 0 to {}", args.frame, episode.frames.len() - 1)
    })?;
    let keyframes = discover_keyframes(&episode);
    let step = args.step.unwrap_or_else(|| keyframes.iter().filter(|&&k| k <= args.frame).count());
    let prediction = policy.predict(obs, step)?;
    let next_keyframe = keyframes.iter().find(|&&k| k > args.frame).map(|&k| {
        let truth = keyframe_action(&episode, k);
        let error = KeyframeError::between(
            &prediction.action,
            &truth,
            policy.config.network.yaw_label_period_degrees,
        );
        Comparison {
            keyframe: k,
            truth_bins: RotationBins::from_quaternion(&truth.rotation),
            position_error_m: error.position_m,
            rotation_error_deg: error.rotation_deg,
            gripper_correct: error.gripper_right,
            collision_correct: error.collision_right,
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
    emit(args.json, &report, print_text)
}

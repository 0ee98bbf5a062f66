//! `sgrv2 bench preprocess <episode-dir>`: times the preprocessing of one real frame: decoding its 8
//! PNGs, unprojecting and cropping the 4 cameras, FPS to 4800 and the random 4096. FPS is timed three
//! ways on the same cropped cloud: ours, the kernel's brute-force loop, and (with `--fpsample`) the
//! `fpsample` package from PyPI, exact and bucket versions, run by `python3`.

use super::{summary, time};
use anyhow::Context;
use serde_json::Value;
use sgrv2::data::rlbench::images::{DepthEncoding, decode_depth_png, decode_rgb_png};
use sgrv2::data::{FileMap, PointSampling, find_episodes, import_episode};
use sgrv2::geometry::{SceneBounds, farthest_point_sample, farthest_point_sample_brute_force};
use std::path::PathBuf;

/// Arguments of `sgrv2 bench preprocess`.
#[derive(clap::Args)]
pub struct Args {
    /// An RLBench episode folder.
    episode: PathBuf,
    /// The frame to preprocess.
    #[arg(long, default_value_t = 0)]
    frame: usize,
    /// Timed repetitions of every stage (the brute-force FPS runs a third as often).
    #[arg(long, default_value_t = 10)]
    repeats: usize,
    /// Points kept by farthest point sampling.
    #[arg(long, default_value_t = 4800)]
    fps_points: usize,
    /// Points the network sees.
    #[arg(long, default_value_t = 4096)]
    points: usize,
    /// Also time the `fpsample` package (`pip install fpsample numpy`) on the same cloud.
    #[arg(long)]
    fpsample: bool,
    /// The Python interpreter for `--fpsample`.
    #[arg(long, default_value = "python3")]
    python: String,
}

/// One line of the table: a stage, its timings (seconds) and a note.
struct Row {
    label: String,
    seconds: Vec<f64>,
    note: String,
}

impl Row {
    fn new(label: impl Into<String>, seconds: Vec<f64>, note: impl Into<String>) -> Self {
        Self { label: label.into(), seconds, note: note.into() }
    }
}

/// How another sampler's indices compare with ours: the same sequence, or where it departs and how
/// many indices the two share.
fn same_indices(ours: &[u32], theirs: &[u32]) -> String {
    if ours == theirs {
        return "same indices, same order as ours".into();
    }
    let mine: std::collections::HashSet<u32> = ours.iter().copied().collect();
    let common = theirs.iter().collect::<std::collections::HashSet<_>>();
    let shared = common.iter().filter(|i| mine.contains(i)).count();
    let first = ours.iter().zip(theirs).position(|(a, b)| a != b).unwrap_or(ours.len());
    format!("departs from ours at sample {first}; {shared} of {} indices shared", ours.len())
}

const FPSAMPLE_SCRIPT: &str = r#"
import json, sys, time
try:
    import numpy as np
    import fpsample
except ImportError as e:
    print(json.dumps({"error": f"{e} (pip install fpsample numpy)"}))
    sys.exit(0)
pts = np.fromfile(sys.argv[1], dtype="<f4").reshape(-1, 3)
n, repeats = int(sys.argv[2]), int(sys.argv[3])
out = {"version": getattr(fpsample, "__version__", "?")}
for name in ["fps_sampling", "bucket_fps_kdtree_sampling"]:
    fn = getattr(fpsample, name)
    fn(pts, n, start_idx=0)
    seconds = []
    for _ in range(repeats):
        t = time.perf_counter()
        idx = fn(pts, n, start_idx=0)
        seconds.append(time.perf_counter() - t)
    out[name] = {"seconds": seconds, "indices": [int(i) for i in idx]}
print(json.dumps(out))
"#;

/// Runs the `fpsample` rows: (label, timings, note) per function.
fn fpsample_rows(args: &Args, xyz: &[[f32; 3]], ours: &[u32]) -> anyhow::Result<Vec<Row>> {
    let path = std::env::temp_dir().join(format!("sgrv2-bench-cloud-{}.f32", std::process::id()));
    let bytes: Vec<u8> = xyz.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
    std::fs::write(&path, bytes)?;
    let output = std::process::Command::new(&args.python)
        .arg("-c")
        .arg(FPSAMPLE_SCRIPT)
        .arg(&path)
        .arg(args.fps_points.to_string())
        .arg(args.repeats.max(1).to_string())
        .output();
    std::fs::remove_file(&path).ok();
    let output = output.with_context(|| format!("cannot run `{}`", args.python))?;
    if !output.status.success() {
        anyhow::bail!("fpsample script failed: {}", String::from_utf8_lossy(&output.stderr));
    }
    let v: Value = serde_json::from_slice(&output.stdout)?;
    if let Some(e) = v.get("error").and_then(Value::as_str) {
        anyhow::bail!("--fpsample: {e}");
    }
    let version = v["version"].as_str().unwrap_or("?");
    let mut rows = Vec::new();
    for name in ["fps_sampling", "bucket_fps_kdtree_sampling"] {
        let seconds: Vec<f64> =
            v[name]["seconds"].as_array().into_iter().flatten().filter_map(Value::as_f64).collect();
        let indices: Vec<u32> = v[name]["indices"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|i| i.as_u64().map(|i| i as u32))
            .collect();
        rows.push(Row::new(
            format!("fpsample {version} {name}"),
            seconds,
            same_indices(ours, &indices),
        ));
    }
    Ok(rows)
}

/// Runs `sgrv2 bench preprocess`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let files = FileMap::from_dir(&args.episode)?;
    let at = find_episodes(&files)
        .into_iter()
        .next()
        .with_context(|| format!("{}: no RLBench episode here", args.episode.display()))?;
    let episode = import_episode(&files, &at)?;
    let obs = episode.frames.get(args.frame).context("--frame is past the episode's end")?;
    // The frame's image files, with each camera's near / far as the importer read them.
    let images: Vec<(String, String, DepthEncoding)> = obs
        .cameras
        .iter()
        .map(|view| {
            let file = |kind: &str| {
                let name = format!("{}_{kind}/{}.png", view.name, args.frame);
                if at.root.is_empty() { name } else { format!("{}/{name}", at.root) }
            };
            (
                file("rgb"),
                file("depth"),
                DepthEncoding::Rlbench24 { near: view.near, far: view.far },
            )
        })
        .collect();

    let r = args.repeats;
    let (t_decode, decoded) = time(r, || -> anyhow::Result<usize> {
        let mut pixels = 0;
        for (rgb, depth, enc) in &images {
            pixels += decode_rgb_png(files.require(rgb)?, rgb, None)?.data.len() / 3;
            pixels += decode_depth_png(files.require(depth)?, depth, *enc, None)?.metres.len();
        }
        Ok(pixels)
    });
    decoded?;
    let bounds = SceneBounds::RLBENCH;
    let (t_crop, cloud) = time(r, || obs.point_cloud(&bounds));
    let cloud = cloud?;
    let n = cloud.len();
    let (t_fps, fps) = time(r, || farthest_point_sample(&cloud.xyz, args.fps_points));
    let (t_brute, brute) =
        time(r.div_ceil(3), || farthest_point_sample_brute_force(&cloud.xyz, args.fps_points));
    let sampling =
        PointSampling { fps_points: args.fps_points, points: args.points, seed: Some(0) };
    let kept: Vec<[f32; 3]> = fps.iter().map(|&i| cloud.xyz[i as usize]).collect();
    let subset = PointSampling { fps_points: usize::MAX, ..sampling };
    let (t_random, _) = time(r, || subset.sample(&kept));
    let (t_total, total) = time(r, || -> anyhow::Result<usize> {
        for (rgb, depth, enc) in &images {
            decode_rgb_png(files.require(rgb)?, rgb, None)?;
            decode_depth_png(files.require(depth)?, depth, *enc, None)?;
        }
        let cloud = obs.point_cloud(&bounds)?;
        Ok(sampling.sample(&cloud.xyz).len())
    });
    let total = total?;

    let m = args.fps_points;
    let mut rows = vec![
        Row::new("decode 8 PNGs (4 RGB + 4 depth)", t_decode, "each 128 x 128"),
        Row::new("unproject + crop, 4 cameras", t_crop, format!("{n} points in bounds")),
        Row::new(format!("FPS {n} -> {m}, ours"), t_fps, "exact"),
        Row::new(format!("FPS {n} -> {m}, brute force"), t_brute, same_indices(&fps, &brute)),
        Row::new(format!("random {} of {m}", args.points), t_random, "seeded"),
        Row::new("total: decode -> crop -> FPS -> random", t_total, format!("{total} points")),
    ];
    if args.fpsample {
        rows.extend(fpsample_rows(args, &cloud.xyz, &fps)?);
    }
    outln!(
        "preprocessing of {} frame {} ({} repeats; ours single-threaded)",
        episode.name,
        args.frame,
        r
    );
    outln!("{:<52} {:>10} {:>10}  note", "stage", "median ms", "min ms");
    for row in rows {
        let (median, min) = summary(&row.seconds);
        outln!("{:<52} {median:>10.2} {min:>10.2}  {}", row.label, row.note);
    }
    Ok(())
}

//! `sgrv2 bench ...`: benchmarks that print tables (figures, never assertions).
//!
//! `sgrv2 bench preprocess <episode-dir>` times the preprocessing of one real frame: decoding its 8
//! PNGs, unprojecting and cropping the 4 cameras, FPS to 4800 and the random 4096. FPS is timed three
//! ways on the same cropped cloud: ours, the kernel's brute-force loop, and (with `--fpsample`) the
//! `fpsample` package from PyPI, exact and bucket versions, run by `python3`.

use serde_json::Value;
use sgrv2::data::image::{DepthEncoding, decode_depth_png, decode_rgb_png};
use sgrv2::data::{FileMap, PointSampling, find_episodes, import_episode};
use sgrv2::geometry::{SceneBounds, farthest_point_sample, farthest_point_sample_brute_force};
use std::error::Error;
use std::path::PathBuf;
use std::time::Instant;

/// The benchmarks.
#[derive(clap::Subcommand)]
pub enum Bench {
    /// One RLBench frame: decode -> 4 cameras -> crop -> FPS to 4800 -> 4096 points.
    Preprocess(PreprocessArgs),
    /// Network latency per preset at batch 1: the index plan and the tensor forward, separately.
    Network(NetworkArgs),
    /// The task suite: rendering one observation (4 cameras) and one closed-loop step, per task.
    Suite(SuiteArgs),
    /// Training steps per second on a backend, and what a step's time goes to.
    Train(TrainArgs),
}

/// Arguments of `sgrv2 bench train`.
#[derive(clap::Args)]
pub struct TrainArgs {
    /// The backend (as for `bench network`).
    #[arg(long, default_value = "flex")]
    backend: String,
    /// Network preset.
    #[arg(long, default_value = "tiny")]
    preset: String,
    /// Timed steps (after 3 warm-up steps).
    #[arg(long, default_value_t = 30)]
    steps: usize,
    /// Batch size (the shipped models: 8).
    #[arg(long, default_value_t = 8)]
    batch: usize,
    /// Points (default: the preset's).
    #[arg(long)]
    points: Option<usize>,
}

fn train_speed(args: &TrainArgs) -> Result<(), Box<dyn Error>> {
    use rand::SeedableRng;
    use sgrv2::model::{PolicyConfig, SgrV2Config};
    use sgrv2::train::{Augmentation, TrainConfig, TrainingSet, trainer::train_on};
    let device = backend_device(&args.backend)?;
    let mut network = SgrV2Config::by_name(&args.preset)
        .ok_or_else(|| format!("--preset {}: not one of xl, l, b, s, tiny", args.preset))?;
    network.num_points = args.points.unwrap_or(network.num_points);
    let mut config = TrainConfig::authors(PolicyConfig::new(network));
    let warm_up = 3;
    config.steps = args.steps.max(1) + warm_up;
    config.batch = args.batch;
    config.checkpoint_every = usize::MAX;
    let task = sgrv2::sim::task_by_name("pick_and_lift").ok_or("pick_and_lift: missing")?;
    let episodes = (0..5)
        .map(|k| sgrv2::sim::demonstrate(task, k).map(|d| d.episode))
        .collect::<Result<Vec<_>, _>>()?;
    let set = TrainingSet::new(episodes, true, config.policy.bounds);
    // The data side alone: augmented, resampled examples.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let sampling = PointSampling { seed: None, ..config.policy.sampling };
    let mut example = Vec::new();
    for i in 0..40 {
        let t = Instant::now();
        set.example(i % set.len(), &Augmentation::default(), &sampling, &mut rng)?;
        example.push(t.elapsed().as_secs_f64());
    }
    let run = std::env::temp_dir().join(format!("sgrv2-bench-train-{}", std::process::id()));
    let trained = train_on(&device, &config, &set, &run, false, |_| {})?;
    let _ = std::fs::remove_dir_all(&run);
    let seconds: Vec<f64> = trained.log.iter().map(|l| l.seconds).collect();
    let steps: Vec<f64> = seconds.windows(2).skip(warm_up - 1).map(|w| w[1] - w[0]).collect();
    let (step, _) = summary(&steps);
    let (prep, _) = summary(&example);
    println!(
        "train {} on {} ({} points, batch {}): {:.2} steps/s; a step {step:.0} ms of which examples \
         {:.0} ms ({} x {prep:.1} ms), forward + backward + AdamW the rest (medians of {} steps)",
        args.preset,
        args.backend,
        config.policy.sampling.points,
        args.batch,
        1000.0 / step,
        prep * args.batch as f64,
        args.batch,
        steps.len()
    );
    Ok(())
}

/// Arguments of `sgrv2 bench suite`.
#[derive(clap::Args)]
pub struct SuiteArgs {
    /// Timed repetitions (each on a fresh seed).
    #[arg(long, default_value_t = 10)]
    repeats: usize,
}

fn suite(args: &SuiteArgs) -> Result<(), Box<dyn Error>> {
    use sgrv2::data::KeyframeAction;
    use sgrv2::sim::{Env, all_tasks};
    println!("task suite, {} repeats, medians (single thread)", args.repeats);
    println!("{:<30} {:>16} {:>20}", "task", "observe ms", "first expert step ms");
    for task in all_tasks() {
        let mut render = Vec::new();
        let mut step = Vec::new();
        for seed in 0..args.repeats.max(1) as u64 {
            let mut env = Env::new(task, seed);
            let t = Instant::now();
            let obs = env.observe();
            render.push(t.elapsed().as_secs_f64());
            let w = task.expert(env.scene())[0];
            let action = KeyframeAction {
                position: w.pose.position,
                rotation: w.pose.rotation,
                gripper_open: w.gripper_open,
                ignore_collisions: w.ignore_collisions,
            };
            let t = Instant::now();
            let result = env.step(&action);
            step.push(t.elapsed().as_secs_f64());
            if obs.cameras.len() != 4 || result.blocked.is_some() {
                return Err(
                    format!("{}: the expert's first step failed: {result:?}", task.name()).into()
                );
            }
        }
        let (r, _) = summary(&render);
        let (s, _) = summary(&step);
        println!("{:<30} {r:>16.2} {s:>20.2}", task.name());
    }
    Ok(())
}

/// Arguments of `sgrv2 bench network`.
#[derive(clap::Args)]
pub struct NetworkArgs {
    /// An RLBench episode folder; frame 0's cloud is the input.
    episode: PathBuf,
    /// Presets to time, comma-separated.
    #[arg(long, default_value = "tiny,s,xl")]
    presets: String,
    /// Points the network sees (every preset is run at this size).
    #[arg(long, default_value_t = 4096)]
    points: usize,
    /// Timed repetitions after one warm-up run.
    #[arg(long, default_value_t = 5)]
    repeats: usize,
    /// The burn backend: `flex` (always built), or `ndarray`, `cpu`, `tch`, `wgpu` when the binary is
    /// built with the matching `backend-*` / `wgpu` feature.
    #[arg(long, default_value = "flex")]
    backend: String,
}

/// The device of a backend name, if this binary was built with it.
fn backend_device(name: &str) -> Result<burn::prelude::Device, String> {
    use burn::prelude::Device;
    match name {
        "flex" => Ok(Device::flex()),
        // NOTE: burn 0.22 deprecates ndarray in favour of flex; it stays here only to be measured.
        #[cfg(feature = "backend-ndarray")]
        #[allow(deprecated)]
        "ndarray" => Ok(Device::ndarray()),
        #[cfg(feature = "backend-cpu")]
        "cpu" => Ok(Device::cpu()),
        // NOTE: burn 0.22 deprecates tch too; measured here against flex for training and inference.
        #[cfg(feature = "backend-tch")]
        #[allow(deprecated)]
        "tch" => Ok(Device::libtorch()),
        #[cfg(feature = "wgpu")]
        "wgpu" => Ok(Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)),
        other => Err(format!(
            "--backend {other}: not built into this binary (build with --features backend-{other}, or wgpu)"
        )),
    }
}

/// Arguments of `sgrv2 bench preprocess`.
#[derive(clap::Args)]
pub struct PreprocessArgs {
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

/// Median and minimum of timings, in milliseconds.
fn summary(seconds: &[f64]) -> (f64, f64) {
    let mut s = seconds.to_vec();
    s.sort_by(f64::total_cmp);
    let median = if s.is_empty() { f64::NAN } else { s[s.len() / 2] };
    (median * 1e3, s.first().copied().unwrap_or(f64::NAN) * 1e3)
}

fn time<T>(repeats: usize, mut f: impl FnMut() -> T) -> (Vec<f64>, T) {
    let mut out = f();
    let mut seconds = Vec::with_capacity(repeats);
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        out = f();
        seconds.push(t.elapsed().as_secs_f64());
    }
    (seconds, out)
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
fn fpsample_rows(
    args: &PreprocessArgs,
    xyz: &[[f32; 3]],
    ours: &[u32],
) -> Result<Vec<Row>, Box<dyn Error>> {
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
    let output = output.map_err(|e| format!("cannot run `{}`: {e}", args.python))?;
    if !output.status.success() {
        return Err(
            format!("fpsample script failed: {}", String::from_utf8_lossy(&output.stderr)).into()
        );
    }
    let v: Value = serde_json::from_slice(&output.stdout)?;
    if let Some(e) = v.get("error").and_then(Value::as_str) {
        return Err(format!("--fpsample: {e}").into());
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

fn preprocess(args: &PreprocessArgs) -> Result<(), Box<dyn Error>> {
    let files = FileMap::from_dir(&args.episode)?;
    let at = find_episodes(&files)
        .into_iter()
        .next()
        .ok_or_else(|| format!("{}: no RLBench episode here", args.episode.display()))?;
    let episode = import_episode(&files, &at)?;
    let obs = episode.frames.get(args.frame).ok_or("--frame is past the episode's end")?;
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
    let (t_decode, decoded) = time(r, || -> Result<usize, Box<dyn Error>> {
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
    let (t_total, total) = time(r, || -> Result<usize, Box<dyn Error>> {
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
    println!(
        "preprocessing of {} frame {} ({} repeats; ours single-threaded)",
        episode.name, args.frame, r
    );
    println!("{:<52} {:>10} {:>10}  note", "stage", "median ms", "min ms");
    for row in rows {
        let (median, min) = summary(&row.seconds);
        println!("{:<52} {median:>10.2} {min:>10.2}  {}", row.label, row.note);
    }
    Ok(())
}

fn network(args: &NetworkArgs) -> Result<(), Box<dyn Error>> {
    use sgrv2::model::{NetworkInput, SgrV2Config};
    let episode = sgrv2::data::rlbench::import_episode_dir(&args.episode)?;
    let bounds = SceneBounds::RLBENCH;
    let full = episode.frames[0].point_cloud(&bounds)?;
    let cloud = full.select(&PointSampling::deterministic(args.points).sample(&full.xyz));
    let xyz: Vec<f32> = cloud.xyz.iter().flat_map(|p| bounds.normalize(p.map(f64::from))).collect();
    let rgb: Vec<f32> =
        cloud.rgb.iter().flatten().map(|&c| f32::from(c) / 255.0 * 2.0 - 1.0).collect();
    let proprio = [1.0, 0.04, 0.04, 1.0];
    let device = backend_device(&args.backend)?;
    println!(
        "network latency, batch 1, {} points of {} frame 0, backend {} ({} repeats, medians)",
        args.points, episode.name, args.backend, args.repeats
    );
    println!(
        "{:<8} {:>12} {:>16} {:>14} {:>12}",
        "preset", "parameters", "index plan ms", "forward ms", "total ms"
    );
    for name in args.presets.split(',').map(str::trim) {
        let mut config = SgrV2Config::by_name(name)
            .ok_or_else(|| format!("--presets: unknown preset {name}"))?;
        config.num_points = args.points;
        let model = config.init(&device);
        let (t_plan, input) = time(args.repeats, || {
            NetworkInput::from_arrays(&config, 1, &xyz, &rgb, &proprio, None, &device)
        });
        let input = input?;
        let (t_forward, _) = time(args.repeats, || {
            let out = model.forward(&input);
            out.translation.into_data().num_elements()
                + out.point_targets.into_data().num_elements()
        });
        let (plan, _) = summary(&t_plan);
        let (forward, _) = summary(&t_forward);
        println!(
            "{name:<8} {:>12} {plan:>16.1} {forward:>14.1} {:>12.1}",
            model.trainable_params(),
            plan + forward
        );
    }
    Ok(())
}

/// Runs a benchmark.
pub fn run(bench: &Bench) -> Result<(), Box<dyn Error>> {
    match bench {
        Bench::Preprocess(args) => preprocess(args),
        Bench::Network(args) => network(args),
        Bench::Suite(args) => suite(args),
        Bench::Train(args) => train_speed(args),
    }
}

//! The `sgrv2` binary end to end on a real RLBench episode in `../shared` (needs feature `cli`).

#![allow(clippy::unwrap_used)]

use std::process::Command;

fn episode(k: usize) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../shared/rlbench/reach_target/variation0/episodes/episode{k}"))
}

fn sgrv2(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sgrv2")).args(args).output().unwrap()
}

/// `sgrv2 predict --weights W --preset P` on frame 0 of the real episode0: the points it predicts
/// with (one vote each in its JSON).
fn predicted_points(weights: &str, preset: &str) -> usize {
    let episode = episode(0);
    let args = ["predict", "--weights", weights, "--preset", preset, episode.to_str().unwrap()];
    let out = sgrv2(&[&args[..], &["--json"]].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v["prediction"]["points"].as_array().unwrap().len()
}

#[test]
fn inspect_json_reports_counts_and_keyframes() {
    let out = sgrv2(&["inspect", episode(1).to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["frames"], 64);
    assert_eq!(v["cameras"].as_array().unwrap().len(), 4);
    assert_eq!(v["keyframes"].as_array().unwrap().len(), 1);
    let counts: u64 = v["cameras"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["points_in_bounds"].as_u64().unwrap())
        .sum();
    assert_eq!(v["points_in_bounds"].as_u64(), Some(counts));
}

#[test]
fn inspect_text_and_errors() {
    let out = sgrv2(&["inspect", episode(0).to_str().unwrap()]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("frames     70"), "{text}");
    assert!(text.contains("keyframes  1 at frames [69]"), "{text}");
    let out = sgrv2(&["inspect", "/nonexistent/episode"]);
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.starts_with("error: /nonexistent/episode: cannot read"), "{err}");
    let out = sgrv2(&["inspect", episode(0).to_str().unwrap(), "--frame", "70"]);
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("--frame 70: the episode has frames 0 to 69")
    );
}

#[test]
fn bench_preprocess_prints_a_table() {
    let out = sgrv2(&["bench", "preprocess", episode(0).to_str().unwrap(), "--repeats", "1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("FPS 42770 -> 4800, ours"), "{text}");
    assert!(text.contains("same indices, same order as ours"), "{text}");
}

/// The parity fixtures' tolerances (`../shared/reference/parity/README.md`), by output.
const TOLERANCES: [(&str, [f32; 3]); 6] = [
    ("translation", [4e-6, 2e-5, 2e-5]),
    ("rotation_probs", [2e-6, 6e-6, 9e-6]),
    ("gripper_probs", [4e-6, 8e-6, 7e-6]),
    ("collision_probs", [5e-6, 8e-6, 3e-6]),
    ("point_targets", [3e-5, 3e-4, 2e-4]),
    ("point_weights_", [2e-6, 2e-6, 2e-6]),
];

#[test]
fn forward_reproduces_the_parity_fixtures() {
    for (column, (file, preset)) in
        [("sgrv2_s_nosem", "s"), ("sgrv2_b_nosem", "b"), ("sgrv2_b_semfeat", "b")]
            .iter()
            .enumerate()
    {
        let fixture = parity_fixture(file);
        let f = fixture.to_str().unwrap();
        let diffs = forward_differences(&["forward", "--preset", preset, "--weights", f], &fixture)
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        for (name, diff) in &diffs {
            let (_, tol) = TOLERANCES.iter().find(|(p, _)| name.starts_with(p)).unwrap();
            assert!(*diff <= tol[column], "{file} {name}: {diff:e} > {:e}", tol[column]);
        }
        assert_eq!(diffs.len(), 9, "{file}");
    }
}

/// `README-semantic.md`'s "tol" column, by output.
const CLIP_TOLERANCES: [(&str, f32); 7] = [
    ("translation", 6e-5),
    ("rotation_probs", 6e-5),
    ("gripper_probs", 1e-4),
    ("collision_probs", 2e-5),
    ("point_targets", 3e-3),
    ("point_weights_", 3e-5),
    ("semantic", 9e-4),
];

#[test]
fn forward_runs_the_clip_branch_on_the_semantic_fixture() {
    let fixture = parity_fixture("sgrv2_b_clip");
    let f = fixture.to_str().unwrap();
    let args = ["forward", "--preset", "b", "--semantic", "clip", "--weights", f];
    let diffs = forward_differences(&args, &fixture).unwrap();
    for (name, diff) in &diffs {
        let (_, tol) = CLIP_TOLERANCES.iter().find(|(p, _)| name.starts_with(p)).unwrap();
        assert!(diff <= tol, "{name}: {diff:e} > {tol:e}");
    }
    assert_eq!(diffs.len(), 10);
    // Without the images, the branch has nothing to run on.
    let err = forward_differences(&args, &parity_fixture("sgrv2_b_nosem")).unwrap_err();
    assert!(err.contains("no tensor `images`"), "{err}");
}

#[test]
fn info_counts_the_network_and_the_frozen_clip_trunk_apart() {
    let out = sgrv2(&["info", "--preset", "xl", "--semantic", "clip", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["trainable_parameters"], 42_900_931);
    assert_eq!(v["frozen_trunk_parameters"], 23_527_264);
    let out = sgrv2(&["info", "--preset", "xl", "--semantic", "clip"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("attention pool (14789632 parameters)"), "{text}");
    let out = sgrv2(&["info", "--semantic", "resnet"]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("--semantic resnet: expected `clip` or `mobilenet_v2`"), "{err}");
}

#[test]
fn info_saves_seeded_weights_that_predict_reads() {
    let dir = std::env::temp_dir().join(format!("sgrv2-cli-save-weights-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let save = |name: &str, seed: &str| {
        let path = dir.join(name);
        let file = path.to_str().unwrap();
        let out = sgrv2(&["info", "--preset", "tiny", "--save-weights", file, "--seed", seed]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert!(String::from_utf8_lossy(&out.stderr).contains("wrote"));
        (path.clone(), std::fs::read(path).unwrap())
    };
    let (first, bytes) = save("a.safetensors", "3");
    assert_eq!(save("b.safetensors", "3").1, bytes, "the same seed writes the same file");
    assert_ne!(save("c.safetensors", "4").1, bytes, "another seed writes other weights");
    assert_eq!(predicted_points(first.to_str().unwrap(), "tiny"), 1024);
    let out = sgrv2(&["info", "--preset", "tiny", "--seed", "3"]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("--save-weights"), "--seed alone is refused: {err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn predict_runs_a_model_folder_on_a_real_episode() {
    use burn::prelude::*;
    use sgrv2::model::SgrV2Config;
    use sgrv2::policy::{Policy, PolicyConfig};
    let dir = std::env::temp_dir().join(format!("sgrv2-cli-model-{}", std::process::id()));
    Policy::new(PolicyConfig::new(SgrV2Config::tiny()), &Device::flex())
        .unwrap()
        .save_dir(&dir)
        .unwrap();
    let out = sgrv2(&[
        "predict",
        "--model",
        dir.to_str().unwrap(),
        episode(0).to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["prediction"]["points"].as_array().unwrap().len(), 1024);
    assert_eq!(v["next_keyframe"]["keyframe"], 69);
    assert!(v["next_keyframe"]["position_error_m"].as_f64().unwrap() >= 0.0);
    let out = sgrv2(&[
        "predict",
        "--model",
        dir.to_str().unwrap(),
        episode(0).to_str().unwrap(),
        "--frame",
        "69",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("keyframe step 1") && text.contains("timings"), "{text}");
    let out = sgrv2(&["predict", "--model", "/nonexistent", episode(0).to_str().unwrap()]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.starts_with("error: /nonexistent/config.json: "), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An ASCII PLY of a 40 x 40 cm table with a 5 cm box on it, pitched by 35 degrees, 2 m in front
/// of a depth camera in the camera's frame (z forward): it misses the workspace and must be levelled.
fn tilted_table_ply() -> String {
    let a = 35f64.to_radians();
    // u along x, v up the pitched table, h off it towards the camera.
    let at =
        |u: f64, v: f64, h: f64| [u, v * a.cos() + h * a.sin(), 2.0 + v * a.sin() - h * a.cos()];
    let mut points: Vec<[f64; 3]> = (0..1600)
        .map(|i| at((i % 40) as f64 * 0.01 - 0.2, (i / 40) as f64 * 0.01 - 0.2, 0.0))
        .collect();
    points.extend((0..100).map(|i| at((i % 10) as f64 * 0.005, (i / 10) as f64 * 0.005, 0.05)));
    let body: String =
        points.iter().map(|p| format!("{} {} {} 200 40 40\n", p[0], p[1], p[2])).collect();
    format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
         end_header\n{body}",
        points.len()
    )
}

#[test]
fn predict_takes_what_the_page_takes_and_levels_a_scan_as_the_page_does() {
    use burn::prelude::*;
    use sgrv2::data::rlbench::writer::{encode_depth_24, encode_rgb_png};
    use sgrv2::data::{FileMap, zip_file_map};
    use sgrv2::model::SgrV2Config;
    use sgrv2::policy::{Policy, PolicyConfig};
    let dir = std::env::temp_dir().join(format!("sgrv2-cli-scan-{}", std::process::id()));
    let model = dir.join("model");
    Policy::new(PolicyConfig::new(SgrV2Config::tiny()), &Device::flex())
        .unwrap()
        .save_dir(&model)
        .unwrap();
    let ply = dir.join("table.ply");
    std::fs::write(&ply, tilted_table_ply()).unwrap();
    let run = |input: &std::path::Path, extra: &[&str]| {
        let mut argv = vec!["predict", "--model", model.to_str().unwrap(), input.to_str().unwrap()];
        argv.extend(extra);
        sgrv2(&argv)
    };
    let predict = |input: &std::path::Path, extra: &[&str]| {
        let out = run(input, extra);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        out.stdout
    };
    let v: serde_json::Value = serde_json::from_slice(&predict(&ply, &["--json"])).unwrap();
    assert_eq!(v["points_in_bounds"], 0);
    let levelled = &v["fit"]["levelled"];
    assert!(levelled["inliers"].as_u64().unwrap() >= 1600, "{}", v["fit"]);
    // The table faced the camera, pitched 35 degrees: levelling turns it by 180 - 35.
    assert!((levelled["degrees"].as_f64().unwrap() - 145.0).abs() < 1.0, "{}", v["fit"]);
    assert!(v["fit_summary"].as_str().unwrap().starts_with("levelled onto the table"));
    let (world, scan) = (&v["prediction"]["action"]["position"], &v["in_scan_frame"]["position"]);
    let far: f64 =
        (0..3).map(|i| (world[i].as_f64().unwrap() - scan[i].as_f64().unwrap()).abs()).sum();
    assert!(far > 0.5, "the scan frame is another frame: {world} vs {scan}");
    let text = String::from_utf8(predict(&ply, &["--fit", "move"])).unwrap();
    assert!(text.contains("fit        moved by") && text.contains("scan frame"), "{text}");
    // Left in the camera's frame, it misses the workspace: a clear error.
    let out = run(&ply, &["--fit", "off"]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        !out.status.success()
            && err.contains("table.ply, 1,700 points: no points inside the scene bounds"),
        "{err}"
    );
    // An RGB-D scan as three files: a floor 1.6 m from a camera pitched towards it (its normal
    // (0, 0.6, 0.8) in the camera's frame), no camera pose. Nothing stands on it, so its normal is
    // taken to the camera's side, and levelling turns it by acos(-0.8) = 143.1 degrees.
    let (w, h) = (64u32, 48u32);
    let depth: Vec<f32> = (0..w * h)
        .map(|i| {
            let y = (f64::from(i / w) - 24.0) / 50.0;
            (1.6 / (0.6 * y + 0.8)) as f32
        })
        .collect();
    let rgbd = [
        ("color.png", encode_rgb_png(w, h, &vec![128; (w * h * 3) as usize], "color.png").unwrap()),
        (
            "depth.png",
            encode_rgb_png(w, h, &encode_depth_24(&depth, 0.5, 4.0), "depth.png").unwrap(),
        ),
        (
            "camera.json",
            br#"{"width": 64, "height": 48, "intrinsics": [[50, 0, 32], [0, 50, 24], [0, 0, 1]],
                "depth_encoding": "rlbench", "near": 0.5, "far": 4.0}"#
                .to_vec(),
        ),
    ]
    .map(|(name, bytes)| {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    });
    let mut argv = vec!["predict", "--model", model.to_str().unwrap(), "--json"];
    argv.extend(rgbd.iter().map(|p| p.to_str().unwrap()));
    let out = sgrv2(&argv);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["fit"]["levelled"]["inliers"], 3072, "{}", v["fit"]);
    assert!(
        (v["fit"]["levelled"]["degrees"].as_f64().unwrap() - 143.13).abs() < 0.5,
        "{}",
        v["fit"]
    );
    // A zipped episode, as dropped on the page.
    let files = FileMap::from_dir(&episode(0)).unwrap();
    let zip = dir.join("episode0.zip");
    std::fs::write(&zip, zip_file_map(&files).unwrap()).unwrap();
    let v: serde_json::Value = serde_json::from_slice(&predict(&zip, &["--json"])).unwrap();
    assert_eq!(v["next_keyframe"]["keyframe"], 69);
    let out = run(&zip, &["--episode", "1"]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("--episode 1: the input has 1 episode ("), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn generate_lists_tasks_and_writes_episodes_the_importer_reads() {
    let out = sgrv2(&["generate", "--list"]);
    let text = String::from_utf8(out.stdout).unwrap();
    let names: Vec<&str> = text.lines().filter_map(|l| l.split_whitespace().next()).collect();
    assert_eq!(names.len(), 8, "{text}");
    assert!(names.contains(&"reach_target") && names.contains(&"turn_tap"));
    let dir = std::env::temp_dir().join(format!("sgrv2-generate-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let out = sgrv2(&[
        "generate",
        "--task",
        "push_button",
        "--episodes",
        "2",
        "--seed",
        "7",
        "--out",
        d,
        "--contact-sheet",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(dir.join("push_button_contact_sheet.png").is_file());
    assert!(dir.join("push_button/variation0/variation_descriptions.pkl").is_file());
    let episode = dir.join("push_button/variation0/episodes/episode1");
    let out = sgrv2(&["inspect", episode.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["task"], "push_button");
    assert_eq!(v["keyframes"].as_array().unwrap().len(), 2);
    let out = sgrv2(&["generate", "--task", "fly", "--out", d]);
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("--task fly: unknown; the tasks are reach_target")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn eval_json_reports_the_shipped_model_and_train_names_bad_options() {
    let model = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/push_button");
    let args =
        ["eval", "--model", model.to_str().unwrap(), "--task", "push_button", "--episodes", "3"];
    let out = sgrv2(&[&args[..], &["--heldout", "1", "--json"]].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["task"], "push_button");
    let policy = &v["policies"][0];
    let episodes = policy["closed_loop"]["episodes"].as_array().unwrap();
    assert_eq!(episodes.len(), 3);
    assert_eq!(episodes[0]["seed"], 100_000);
    let rate = v["success_rate"].as_f64().unwrap();
    let successes = episodes.iter().filter(|e| e["success"] == true).count();
    assert_eq!(rate, successes as f64 / 3.0);
    // The held-out demonstration's 2 keyframes, each scored.
    assert_eq!(policy["offline"]["per_keyframe"].as_array().unwrap().len(), 2);
    assert!(policy["offline"]["overall"]["position_error_m"].as_f64().unwrap() >= 0.0);
    let text = sgrv2(&args);
    assert!(String::from_utf8_lossy(&text.stdout).contains("closed-loop success"));
    // The held-out palette is reported with the closed loop; a name that is none is refused.
    let reach = model.with_file_name("reach_target");
    let unseen = ["eval", "--model", reach.to_str().unwrap(), "--task", "reach_target"];
    let unseen = [&unseen[..], &["--episodes", "1", "--heldout", "0"]].concat();
    let out = sgrv2(&[&unseen[..], &["--colours", "unseen", "--json"]].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["policies"][0]["closed_loop"]["palette"], "unseen");
    let out = sgrv2(&[&unseen[..], &["--colours", "sepia"]].concat());
    let error = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && error.contains("sepia") && error.contains("unseen"),
        "{error}"
    );
    // Bad options are named.
    let out = sgrv2(&["train", "--task", "no_such_task", "--out", "/tmp/never"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no_such_task"));
    let out = sgrv2(&["eval", "--model", "/nonexistent/model", "--task", "push_button"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/model"));
}

#[test]
fn train_and_eval_take_dense_control_and_refuse_keyframe_options_for_it() {
    let out_dir = std::env::temp_dir().join(format!("sgrv2-cli-dense-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out_dir);
    let out = out_dir.to_str().unwrap();
    let train = ["train", "--control", "dense", "--task", "reach_target", "--demos", "1"];
    let short = ["--steps", "2", "--batch", "2", "--points", "256", "--out", out];
    let done = sgrv2(&[&train[..], &short[..]].concat());
    assert!(done.status.success(), "{}", String::from_utf8_lossy(&done.stderr));
    let config = std::fs::read_to_string(out_dir.join("model/config.json")).unwrap();
    assert!(config.contains("\"control\": \"dense\""), "{config}");
    let model = out_dir.join("model");
    let eval = ["eval", "--model", model.to_str().unwrap(), "--task", "reach_target"];
    let report = sgrv2(&[&eval[..], &["--episodes", "1", "--heldout", "1", "--json"]].concat());
    assert!(report.status.success(), "{}", String::from_utf8_lossy(&report.stderr));
    let v: serde_json::Value = serde_json::from_slice(&report.stdout).unwrap();
    let policy = &v["policies"][0];
    assert_eq!(policy["closed_loop"]["episodes"].as_array().unwrap().len(), 1);
    assert!(policy["offline"]["count"].as_u64().unwrap() > 10, "{policy}");
    // The keyframe evaluation of a dense folder is refused, naming the field.
    let predict =
        sgrv2(&["predict", "--model", model.to_str().unwrap(), &episode(0).display().to_string()]);
    assert!(!predict.status.success());
    assert!(
        String::from_utf8_lossy(&predict.stderr).contains("control"),
        "{}",
        String::from_utf8_lossy(&predict.stderr)
    );
    // Augmentation is a keyframe option.
    let refused = sgrv2(&[&train[..], &short[..], &["--perturb-yaw", "10"]].concat());
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--perturb-yaw"));
    // A DAgger round of the model just trained: its rollout's frames join the demonstration's.
    let round = out_dir.join("dagger");
    let dagger = ["--dagger", model.to_str().unwrap(), "--dagger-rollouts", "1"];
    let short_round = [&short[..short.len() - 1], &[round.to_str().unwrap()]].concat();
    let done = sgrv2(&[&train[..], &short_round[..], &dagger[..]].concat());
    assert!(done.status.success(), "{}", String::from_utf8_lossy(&done.stderr));
    let data: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(round.join("data.json")).unwrap()).unwrap();
    assert_eq!(data["dagger"][0]["seeds"], serde_json::json!([300000]), "{data}");
    assert!(data["dagger"][0]["frames"].as_u64().unwrap() > 0, "{data}");
    let refused =
        sgrv2(&[&train[..], &short_round[..], &dagger[..], &["--dagger-beta", "2"]].concat());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--dagger-beta 2"));
    let _ = std::fs::remove_dir_all(&out_dir);
}

#[test]
fn eval_trace_writes_every_step_of_dense_and_keyframe_policies() {
    // In a folder that does not exist yet: the command makes it.
    let folder = std::env::temp_dir().join(format!("sgrv2-cli-trace-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&folder);
    let trace = folder.join("steps.jsonl");
    // `sgrv2 eval --trace` of one episode of `model` on `task`: the episode's report and the lines.
    let traced = |model: &str, task: &str| {
        let model =
            std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models").join(model);
        let eval = ["eval", "--model", model.to_str().unwrap(), "--task", task];
        let options = ["--episodes", "1", "--heldout", "1", "--json", "--trace"];
        let out = sgrv2(&[&eval[..], &options[..], &[trace.to_str().unwrap()]].concat());
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let episode = report["policies"][0]["closed_loop"]["episodes"][0].clone();
        let rows: Vec<serde_json::Value> = std::fs::read_to_string(&trace)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        (episode, rows)
    };
    let (episode, rows) = traced("reach_target_dense", "reach_target");
    assert_eq!(rows.len() as u64, episode["steps"].as_u64().unwrap());
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row["step"].as_u64(), Some(k as u64 + 1));
        assert_eq!(row["seed"], episode["seed"]);
        assert!(row["model"].as_str().unwrap().ends_with("reach_target_dense"));
        let objects = row["objects"].as_array().unwrap();
        assert!(objects.iter().any(|o| o["name"] == "target"), "{row}");
    }
    let last = rows.last().unwrap();
    assert_eq!(last["success"], episode["success"]);
    // The gripper moves as the actions say: a step's start is the last one's start plus its motion.
    let moved = |k: usize| {
        let p = |r: &serde_json::Value| -> Vec<f64> {
            r["gripper_position"].as_array().unwrap().iter().map(|c| c.as_f64().unwrap()).collect()
        };
        let (a, b) = (p(&rows[k]), p(&rows[k + 1]));
        (0..3).map(|i| (b[i] - a[i]).powi(2)).sum::<f64>().sqrt()
    };
    let action = |k: usize| {
        let t = rows[k]["action"]["translation"].as_array().unwrap();
        t.iter().map(|c| c.as_f64().unwrap().powi(2)).sum::<f64>().sqrt().min(0.03)
    };
    assert!((moved(0) - action(0)).abs() < 1e-6, "{} against {}", moved(0), action(0));
    // A keyframe policy's steps: each sends the gripper to its keyframe, where the next starts.
    let (episode, rows) = traced("push_button", "push_button");
    assert_eq!(rows.len() as u64, episode["steps"].as_u64().unwrap());
    assert!(rows.len() >= 2, "push_button takes more than one keyframe: {rows:?}");
    let vector = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array().unwrap().iter().map(|c| c.as_f64().unwrap()).collect()
    };
    for pair in rows.windows(2) {
        assert!(pair[0]["blocked"].is_null(), "{}", pair[0]);
        assert_eq!(vector(&pair[0]["action"]["euler_deg"]).len(), 3);
        let (sent, reached) =
            (vector(&pair[0]["action"]["position"]), vector(&pair[1]["gripper_position"]));
        let d = (0..3).map(|i| (sent[i] - reached[i]).powi(2)).sum::<f64>().sqrt();
        assert!(d < 1e-3, "sent to {sent:?}, started the next step at {reached:?}");
    }
    assert_eq!(rows.last().unwrap()["success"], episode["success"]);
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn site_bundles_every_model_with_a_sample_episode_the_importer_reads() {
    let models = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models");
    let dir = std::env::temp_dir().join(format!("sgrv2-site-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let m = models.to_str().unwrap();
    let out = sgrv2(&["site", "--out", d, "--models", m]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["defaultTask"], "push_button");
    let tasks = manifest["tasks"].as_array().unwrap();
    assert_eq!(tasks.len(), 8);
    for task in tasks {
        let name = task["task"].as_str().unwrap();
        let weights = dir.join(task["model"].as_str().unwrap()).join("model.safetensors");
        assert_eq!(
            std::fs::metadata(&weights).unwrap().len(),
            task["modelBytes"].as_u64().unwrap()
        );
        let zip = std::fs::read(dir.join(task["episode"].as_str().unwrap())).unwrap();
        assert_eq!(zip.len() as u64, task["episodeBytes"].as_u64().unwrap());
        let files = sgrv2::data::files_from_zip(&zip, name).unwrap();
        let found = sgrv2::data::find_episodes(&files);
        assert_eq!(found.len(), 1, "{name}");
        assert_eq!(found[0].task.as_deref(), Some(name));
        let episode = sgrv2::data::import_episode(&files, &found[0]).unwrap();
        assert!(!sgrv2::data::discover_keyframes(&episode).is_empty(), "{name}");
        // The task's semantic and dense-control models ride beside its own, each copied whole.
        for variant in task["variants"].as_array().unwrap() {
            let folder = variant["model"].as_str().unwrap();
            match variant["control"].as_str().unwrap() {
                "keyframe" => assert_eq!(variant["semantic"], "mobilenet_v2", "{folder}"),
                "dense" => {
                    let suffix = match variant["semantic"].as_str() {
                        Some(encoder) => format!("_dense_{encoder}/"),
                        None => "_dense/".into(),
                    };
                    assert!(folder.ends_with(&suffix), "{folder}");
                }
                other => panic!("{folder}: control {other}"),
            }
            assert!(variant["name"].as_str().unwrap().starts_with(&format!("{name}_")));
            let weights = std::fs::metadata(dir.join(folder).join("model.safetensors")).unwrap();
            assert_eq!(weights.len(), variant["modelBytes"].as_u64().unwrap());
        }
    }
    let variants: Vec<&str> = tasks
        .iter()
        .flat_map(|t| t["variants"].as_array().unwrap())
        .filter(|v| v["control"] == "keyframe")
        .map(|v| v["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        variants,
        [
            "reach_target_mobilenet_v2",
            "push_button_mobilenet_v2",
            "slide_block_to_color_target_mobilenet_v2"
        ]
    );
    let dense_semantic: Vec<&str> = tasks
        .iter()
        .flat_map(|t| t["variants"].as_array().unwrap())
        .filter(|v| v["control"] == "dense" && v["semantic"].is_string())
        .map(|v| v["name"].as_str().unwrap())
        .collect();
    assert_eq!(dense_semantic, ["pick_and_lift_dense_mobilenet_v2"]);
    let out = sgrv2(&["site", "--out", d, "--models", m, "--default-task", "fly"]);
    assert!(String::from_utf8(out.stderr).unwrap().contains("--default-task fly"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_closed_pipe_ends_the_command_quietly() {
    use std::io::Read;
    // `sgrv2 predict ... --json | head -c 1`: the reader takes one byte of the ~200 KB and goes
    // away, so the write after the pipe's 64 KB buffer fails.
    let model = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/reach_target");
    let mut child = Command::new(env!("CARGO_BIN_EXE_sgrv2"))
        .args([
            "predict",
            "--model",
            model.to_str().unwrap(),
            episode(0).to_str().unwrap(),
            "--json",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 1];
    stdout.read_exact(&mut first).unwrap();
    drop(stdout);
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "status {:?}: {stderr}", out.status);
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn study_semantic_layers_probes_each_block_against_colour() {
    let out = sgrv2(&[
        "study",
        "semantic-layers",
        "--task",
        "pick_and_lift",
        "--scenes",
        "4",
        "--layers",
        "3,6",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    for row in ["| colour (r, g, b) | 3 |", "| features[3] | 24 |", "| features[6] | 32 |"] {
        assert!(text.contains(row), "{text}");
    }
    assert!(text.contains("block ("), "{text}");
}

/// The parity fixture `name` (`../shared/reference/parity/<name>.safetensors`).
fn parity_fixture(name: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../shared/reference/parity/{name}.safetensors"))
}

/// Runs `sgrv2 forward` with `args` (everything but `--input` / `--output`) on `fixture`'s input:
/// the shape check and the largest difference of each output from the fixture's, or the error.
fn forward_differences(
    args: &[&str],
    fixture: &std::path::Path,
) -> Result<Vec<(String, f32)>, String> {
    use sgrv2::model::tensor_file::TensorFile;
    static RUNS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let run = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let output = std::env::temp_dir()
        .join(format!("sgrv2-forward-{}-{run}.safetensors", std::process::id()));
    let io = ["--input", fixture.to_str().unwrap(), "--output", output.to_str().unwrap()];
    let out = sgrv2(&[args, &io[..]].concat());
    if !out.status.success() {
        return Err(String::from_utf8(out.stderr).unwrap());
    }
    let ours_bytes = std::fs::read(&output).unwrap();
    std::fs::remove_file(&output).ok();
    let theirs_bytes = std::fs::read(fixture).unwrap();
    let ours = TensorFile::parse(&ours_bytes, "ours").unwrap();
    let theirs = TensorFile::parse(&theirs_bytes, "theirs").unwrap();
    Ok(ours
        .names()
        .into_iter()
        .map(|name| {
            let a = ours.floats(&name, &[]).unwrap().unwrap();
            let b = theirs.floats(&format!("output.{name}"), &[]).unwrap().unwrap();
            assert_eq!(a.shape, b.shape, "{name}");
            let diff =
                a.values.iter().zip(&b.values).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max);
            (name, diff)
        })
        .collect())
}

/// `sgrv2 forward --preset <preset> --weights <weights>` on the S fixture's input.
fn forward_s_with(weights: &std::path::Path, preset: &str) -> Result<Vec<(String, f32)>, String> {
    let args = ["forward", "--preset", preset, "--weights", weights.to_str().unwrap()];
    forward_differences(&args, &parity_fixture("sgrv2_s_nosem"))
}

#[test]
fn forward_reads_the_authors_pytorch_checkpoints() {
    let checkpoints = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/reference/checkpoints");
    for file in ["s_state_dict.pth", "weights/800/SGR_Agent.pt"] {
        let diffs = forward_s_with(&checkpoints.join(file), "s").unwrap();
        assert_eq!(diffs.len(), 9, "{file}");
        for (name, diff) in diffs {
            let (_, tol) = TOLERANCES.iter().find(|(p, _)| name.starts_with(p)).unwrap();
            assert!(diff <= tol[0], "{file} {name}: {diff:e} > {:e}", tol[0]);
        }
    }
    // A truncated checkpoint, a file that is not one, and one of another network.
    let dir = std::env::temp_dir().join(format!("sgrv2-torch-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let whole = std::fs::read(checkpoints.join("s_state_dict.pth")).unwrap();
    let truncated = dir.join("truncated.pth");
    std::fs::write(&truncated, &whole[..whole.len() / 2]).unwrap();
    let text = dir.join("notes.pth");
    std::fs::write(&text, "not a checkpoint at all, just some words").unwrap();
    for bad in [&truncated, &text] {
        let err = forward_s_with(bad, "s").unwrap_err();
        assert!(err.contains(bad.to_str().unwrap()), "{err}");
        assert!(err.contains("not a PyTorch checkpoint"), "{err}");
    }
    let err = forward_s_with(&checkpoints.join("s_state_dict.pth"), "b").unwrap_err();
    assert!(err.contains("s_state_dict.pth"), "{err}");
    assert!(
        err.contains(
            "tensor `point_network.encoder.encoder.1.0.convs.0.0.weight` has shape [32, 35, 1, 1], \
             the network needs [64, 35, 1, 1]"
        ),
        "{err}"
    );
    assert!(err.contains("point_network.encoder.encoder.1.1.pwconv.0.1.weight"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn predict_and_eval_run_the_authors_checkpoint_with_its_preset() {
    let pt = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/reference/checkpoints/weights/800/SGR_Agent.pt");
    let pt = pt.to_str().unwrap();
    assert_eq!(predicted_points(pt, "s"), 4096);
    let out = sgrv2(&[
        "eval",
        "--weights",
        pt,
        "--preset",
        "s",
        "--task",
        "reach_target",
        "--episodes",
        "1",
        "--heldout",
        "1",
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["policies"][0]["model"].as_str().unwrap().ends_with("SGR_Agent.pt"), "{v}");
    // The wrong preset names the file and a tensor.
    let out =
        sgrv2(&["predict", "--weights", pt, "--preset", "tiny", episode(0).to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("SGR_Agent.pt") && err.contains("has shape"), "{err}");
}

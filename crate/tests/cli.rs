//! The `sgrv2` binary end to end on a real RLBench episode in `../shared` (needs feature `cli`).

#![allow(clippy::unwrap_used)]

use std::process::Command;

fn episode(k: usize) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!(
        "../../shared/rlbench/reach_target/variation0/episodes/episode{k}"
    ))
}

fn sgrv2(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sgrv2"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn inspect_json_reports_counts_and_keyframes() {
    let out = sgrv2(&["inspect", episode(1).to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
    assert!(
        err.starts_with("error: /nonexistent/episode: cannot read"),
        "{err}"
    );
    let out = sgrv2(&["inspect", episode(0).to_str().unwrap(), "--frame", "70"]);
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("--frame 70: the episode has frames 0 to 69")
    );
}

#[test]
fn bench_preprocess_prints_a_table() {
    let out = sgrv2(&[
        "bench",
        "preprocess",
        episode(0).to_str().unwrap(),
        "--repeats",
        "1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("FPS 42770 -> 4800, ours"), "{text}");
    assert!(text.contains("same indices, same order as ours"), "{text}");
}

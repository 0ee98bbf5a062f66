//! The house's rules, read from the code's own imports: every room of the crate uses only the rooms
//! listed before it (geometry, data, model, policy, sim, train, eval, site), so the arrows all run one
//! way and there is no circle; the network (`model`) needs `geometry` alone; the crate never depends
//! on the page's renderer or the browser's APIs; the page's viewer never sees a burn type.

use sgrv2_tests::repo_root;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The rooms in the order they may use each other: a room uses only rooms before it.
const ROOMS: [&str; 8] = ["geometry", "data", "model", "policy", "sim", "train", "eval", "site"];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Every `crate::<room>` a file names outside comments, with its line number.
fn crate_references(text: &str) -> Vec<(usize, String)> {
    let mut found = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(at) = rest.find("crate::") {
            let after = &rest[at + "crate::".len()..];
            let name: String =
                after.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
            found.push((n + 1, name));
            rest = after;
        }
    }
    found
}

/// Which rooms each room uses (room -> used room -> first place).
fn room_graph() -> BTreeMap<String, BTreeMap<String, String>> {
    let src = repo_root().join("crate/src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut graph: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
    for file in files {
        let relative = file.strip_prefix(&src).unwrap().to_string_lossy().replace('\\', "/");
        let room = relative.split(['/', '.']).next().unwrap().to_string();
        if !ROOMS.contains(&room.as_str()) {
            continue; // lib.rs and the command line, which may use every room
        }
        let text = std::fs::read_to_string(&file).unwrap();
        for (line, used) in crate_references(&text) {
            if used != room && ROOMS.contains(&used.as_str()) {
                graph
                    .entry(room.clone())
                    .or_default()
                    .entry(used)
                    .or_insert_with(|| format!("crate/src/{relative}:{line}"));
            }
        }
    }
    graph
}

#[test]
fn every_room_uses_only_the_rooms_before_it() {
    let graph = room_graph();
    let rank = |r: &str| ROOMS.iter().position(|x| *x == r).unwrap();
    let upward: Vec<String> = graph
        .iter()
        .flat_map(|(room, used)| {
            used.iter()
                .filter(|(u, _)| rank(u) > rank(room))
                .map(move |(u, at)| format!("{room} -> {u} ({at})"))
        })
        .collect();
    assert!(upward.is_empty(), "arrows that run back up: {upward:#?}");
    // The rooms are all there (a renamed room would silently escape the rule).
    for room in ROOMS {
        assert!(repo_root().join("crate/src").join(room).is_dir(), "crate/src/{room} is missing");
    }
}

#[test]
fn the_network_needs_geometry_alone() {
    let graph = room_graph();
    let used: Vec<&String> = graph.get("model").map(|u| u.keys().collect()).unwrap_or_default();
    assert_eq!(used, vec!["geometry"], "model uses {:?}", graph.get("model"));
}

#[test]
fn the_crate_stays_free_of_the_page() {
    let manifest = std::fs::read_to_string(repo_root().join("crate/Cargo.toml")).unwrap();
    for dependency in ["three-d", "web-sys", "wasm-bindgen"] {
        let declared = manifest
            .lines()
            .take_while(|l| !l.starts_with("[dev-dependencies]"))
            .any(|l| l.trim_start().starts_with(dependency));
        assert!(!declared, "crate/Cargo.toml depends on {dependency}");
    }
    let mut files = Vec::new();
    rust_files(&repo_root().join("web/src/viewer"), &mut files);
    assert!(!files.is_empty());
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(!text.contains("burn"), "{} names burn", file.display());
    }
}

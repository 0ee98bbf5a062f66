//! The trained models in `models/`: every suite task has one (and some a semantic one beside it,
//! `<task>_mobilenet_v2`, or dense-control ones, `<task>_dense` and `<task>_dense_mobilenet_v2`),
//! each loads, its card's closed-loop outcomes reproduce on the first seeds, it beats random actions where the card says so, and the
//! reach_target model finds the keyframe of the real RLBench episodes from their first frame within
//! 5 cm.

use burn::prelude::*;
use sgrv2::data::rlbench::import_episode_dir;
use sgrv2::data::{discover_keyframes, keyframe_action};
use sgrv2::eval::{EpisodeOutcome, closed_loop, dense_closed_loop};
use sgrv2::policy::{DensePolicy, Policy};
use sgrv2::sim::{Palette, all_tasks};
use sgrv2_tests::{repo_root, rlbench_episode};

/// Seeds re-run per model (the card has 50).
const RECHECKED: usize = 10;
/// Seeds re-run per dense model (an episode is up to 200 rendered steps).
const DENSE_RECHECKED: usize = 4;

fn load(model: &str) -> Policy {
    let dir = repo_root().join("models").join(model);
    Policy::load_dir(&dir, &Device::flex()).unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
}

#[test]
fn every_task_has_a_model_whose_card_reproduces() {
    let semantic = all_tasks().into_iter().filter_map(|task| {
        let name = format!("{}_mobilenet_v2", task.name());
        repo_root().join("models").join(&name).is_dir().then_some((task, name))
    });
    let models: Vec<_> = all_tasks()
        .into_iter()
        .map(|task| (task, task.name().to_string()))
        .chain(semantic)
        .collect();
    assert!(models.len() > all_tasks().len(), "no semantic model is shipped");
    for (task, name) in models {
        let name = name.as_str();
        let policy = load(name);
        let card = card(name);
        let episodes = card_episodes(name, &card);
        let seeds: Vec<u64> =
            episodes.iter().take(RECHECKED).map(|e| e["seed"].as_u64().unwrap()).collect();
        assert!(seeds.iter().all(|&s| s >= 100_000), "{name}: seeds overlap training seeds");
        let report =
            closed_loop(&policy, task, &seeds, Palette::Training, |_, _| {}, |_, _| {}).unwrap();
        assert_outcomes_match(name, &report.episodes, episodes);
    }
}

/// The `eval.json` of `models/<name>/`.
fn card(name: &str) -> serde_json::Value {
    let path = repo_root().join("models").join(name).join("eval.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    serde_json::from_str(&text).unwrap()
}

/// The card's closed-loop episodes of the shipped model, 50 of them.
fn card_episodes<'a>(name: &str, card: &'a serde_json::Value) -> &'a [serde_json::Value] {
    let episodes = card["model"]["policies"][0]["closed_loop"]["episodes"].as_array().unwrap();
    assert_eq!(episodes.len(), 50, "{name}: the card's closed loop has 50 seeds");
    episodes
}

/// Each re-run episode has the card's outcome and step count.
fn assert_outcomes_match(name: &str, ours: &[EpisodeOutcome], card: &[serde_json::Value]) {
    for (ours, theirs) in ours.iter().zip(card) {
        assert_eq!(
            (ours.success, ours.steps as u64),
            (theirs["success"].as_bool().unwrap(), theirs["steps"].as_u64().unwrap()),
            "{name}: seed {}",
            ours.seed
        );
    }
}

#[test]
fn every_dense_model_s_card_reproduces_and_beats_random_actions() {
    let dense: Vec<_> = all_tasks()
        .into_iter()
        .flat_map(|task| {
            let names =
                [format!("{}_dense", task.name()), format!("{}_dense_mobilenet_v2", task.name())];
            names.map(|name| (task, name))
        })
        .filter(|(_, name)| repo_root().join("models").join(name).is_dir())
        .collect();
    assert!(dense.len() >= 3, "{} dense models shipped", dense.len());
    for (task, name) in dense {
        let dir = repo_root().join("models").join(&name);
        let policy = DensePolicy::load_dir(&dir, &Device::flex())
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        let card = card(&name);
        let episodes = card_episodes(&name, &card);
        let random = card["random_action_successes"].as_u64().unwrap();
        let successes = episodes.iter().filter(|e| e["success"].as_bool().unwrap()).count();
        assert!(successes as u64 > random, "{name}: {successes} of 50, random actions {random}");
        let seeds: Vec<u64> =
            episodes.iter().take(DENSE_RECHECKED).map(|e| e["seed"].as_u64().unwrap()).collect();
        let report =
            dense_closed_loop(&policy, task, &seeds, Palette::Training, |_, _| {}, |_, _| {})
                .unwrap();
        assert_outcomes_match(&name, &report.episodes, episodes);
    }
}

#[test]
fn reach_target_model_finds_the_real_rlbench_target_within_5_cm() {
    let policy = load("reach_target");
    for k in 0..2 {
        let episode = import_episode_dir(&rlbench_episode(k)).unwrap();
        let keyframes = discover_keyframes(&episode);
        let truth = keyframe_action(&episode, keyframes[0]);
        let p = policy.predict(&episode.frames[0], 0).unwrap();
        let error = (0..3).map(|i| (p.action.position[i] - truth.position[i]).powi(2)).sum::<f64>();
        let error = error.sqrt();
        println!("episode{k}: keyframe position error {:.2} cm", 100.0 * error);
        assert!(error < 0.05, "episode{k}: {:.2} cm from the keyframe", 100.0 * error);
    }
}

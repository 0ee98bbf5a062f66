//! The evaluator's measurements, one request per unit of work so the page can show progress:
//! offline errors of a keyframe model on a loaded episode (the library's offline evaluation), a
//! dense model's offline errors on the suite's held-out demonstrations of its task (made here by
//! the expert, the seeds `sgrv2 eval` uses), and one closed-loop episode of a task at a seed (the
//! library's keyframe or dense closed loop, as the model's control mode says, as `sgrv2 eval` runs
//! it). Offline errors on a keyframe episode are for keyframe models: a dense model is refused,
//! naming it.

use super::episodes::episode_and_policy;
use super::models::{AnyPolicy, any_policy};
use super::{js_error, suite_task, with_state};
use crate::protocol::{DenseOfflineRecord, OfflineRecord};
use sgrv2::eval::{
    EpisodeOutcome, HELDOUT_SEED_OFFSET, dense_offline_async, offline_async,
    run_dense_episode_async, run_episode,
};
use sgrv2::sim::{Palette, demonstrate};
use wasm_bindgen::prelude::*;

/// Offline errors of `model` on episode `id` (metres, degrees, accuracies).
pub async fn eval_offline(model: &str, id: &str) -> Result<OfflineRecord, JsError> {
    let (loaded, (_, policy)) = with_state(|s| episode_and_policy(s, id, model))?;
    let report = offline_async(&policy, std::slice::from_ref(&loaded.episode)).await;
    Ok(report.map_err(js_error)?.into())
}

/// The most held-out demonstrations one request makes.
pub const MAX_HELDOUT: u64 = 20;

/// Offline errors of the dense model `model` on `heldout` held-out demonstrations of `task` (seeds
/// from [`HELDOUT_SEED_OFFSET`], made here by the suite's expert, as `sgrv2 eval` makes them).
pub async fn eval_dense_offline(
    model: &str,
    task: &str,
    heldout: u64,
) -> Result<DenseOfflineRecord, JsError> {
    let found = suite_task(task)?;
    if !(1..=MAX_HELDOUT).contains(&heldout) {
        return Err(JsError::new(&format!(
            "heldout {heldout}: give 1 to {MAX_HELDOUT} held-out demonstrations"
        )));
    }
    let AnyPolicy::Dense(policy) = with_state(|s| any_policy(s, model))?.1 else {
        return Err(JsError::new(&format!(
            "`{model}` is a keyframe model: its offline errors are measured on an episode (evalOffline)"
        )));
    };
    let seeds: Vec<u64> = (0..heldout).map(|k| HELDOUT_SEED_OFFSET + k).collect();
    let episodes = seeds
        .iter()
        .map(|&seed| demonstrate(found, seed).map(|d| d.episode))
        .collect::<Result<Vec<_>, _>>()
        .map_err(js_error)?;
    let report = dense_offline_async(&policy, &episodes).await.map_err(js_error)?;
    Ok(DenseOfflineRecord::new(report, seeds))
}

/// One closed-loop episode of `task` at `seed` (distractors from `palette`) with `model`.
pub async fn eval_closed_loop(
    model: &str,
    task: &str,
    seed: u64,
    palette: Palette,
) -> Result<EpisodeOutcome, JsError> {
    let found = suite_task(task)?;
    let outcome = match with_state(|s| any_policy(s, model))?.1 {
        AnyPolicy::Keyframe(policy) => run_episode(&policy, found, seed, palette, |_, _| {}).await,
        AnyPolicy::Dense(policy) => {
            run_dense_episode_async(&policy, found, seed, palette, |_, _| {}).await
        }
    };
    outcome.map_err(js_error)
}

//! The evaluator's two measurements, one request per unit of work so the page can show progress:
//! offline errors of a model on a loaded episode (the library's offline evaluation), and one
//! closed-loop episode of a task at a seed (the library's keyframe or dense closed loop, as the
//! model's control mode says, as `sgrv2 eval` runs it). Offline errors on a keyframe episode are for
//! keyframe models: a dense model is refused, naming it.

use super::episodes::episode_and_policy;
use super::models::{AnyPolicy, any_policy};
use super::{js_error, suite_task, with_state};
use crate::protocol::OfflineRecord;
use sgrv2::eval::{EpisodeOutcome, offline_async, run_dense_episode_async, run_episode};
use sgrv2::sim::Palette;
use wasm_bindgen::prelude::*;

/// Offline errors of `model` on episode `id` (metres, degrees, accuracies).
pub async fn eval_offline(model: &str, id: &str) -> Result<OfflineRecord, JsError> {
    let (loaded, (_, policy)) = with_state(|s| episode_and_policy(s, id, model))?;
    let report = offline_async(&policy, std::slice::from_ref(&loaded.episode)).await;
    Ok(report.map_err(js_error)?.into())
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
        AnyPolicy::Keyframe(policy) => run_episode(&policy, found, seed, palette).await,
        AnyPolicy::Dense(policy) => {
            run_dense_episode_async(&policy, found, seed, palette, |_, _| {}).await
        }
    };
    outcome.map_err(js_error)
}

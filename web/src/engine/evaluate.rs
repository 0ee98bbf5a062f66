//! The evaluator's two measurements, one call per unit of work so the page can show progress:
//! offline errors of a model on a loaded episode (every timeline entry against the demonstration), and
//! one closed-loop episode of a task at a seed (the suite's simulator, as `sgrv2 eval` runs it).

use super::episodes::episode_and_policy;
use super::models::policy;
use super::{to_js, with_state};
use sgrv2::eval::{EpisodeOutcome, KeyframeError, OfflineReport};
use sgrv2::sim::{Env, task_by_name};
use wasm_bindgen::prelude::*;

fn js(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

/// Offline errors of `model` on episode `id`: `{overall, per_keyframe}` (metres, degrees, accuracies).
#[wasm_bindgen(js_name = evalOffline)]
pub async fn eval_offline(model: String, id: String) -> Result<JsValue, JsError> {
    let (loaded, (_, policy)) = with_state(|s| episode_and_policy(s, &id, &model))?;
    let mut errors = Vec::with_capacity(loaded.samples.len());
    for sample in &loaded.samples {
        let p = policy
            .predict_async(&loaded.episode.frames[sample.frame], sample.step)
            .await
            .map_err(js)?;
        errors.push((sample.step, KeyframeError::between(&p.action, &sample.action)));
    }
    to_js(&OfflineReport::from_errors(errors))
}

/// One closed-loop episode of `task` at `seed` with `model`: `{seed, success, steps, blocked}`.
#[wasm_bindgen(js_name = evalClosedLoop)]
pub async fn eval_closed_loop(model: String, task: String, seed: f64) -> Result<JsValue, JsError> {
    let seed = super::seed_from(seed)?;
    let found = task_by_name(&task)
        .ok_or_else(|| JsError::new(&format!("task `{task}`: not in the suite")))?;
    let (_, policy) = with_state(|s| policy(s, &model))?;
    let mut env = Env::new(found, seed);
    let outcome = loop {
        let p = policy.predict_async(&env.observe(), env.steps()).await.map_err(js)?;
        if let Some(outcome) = EpisodeOutcome::when_done(seed, env.step(&p.action)) {
            break outcome;
        }
    };
    to_js(&outcome)
}

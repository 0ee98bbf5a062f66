//! The page's stepwise closed-loop run: reset a suite task at a seed, then one step per request of
//! the library's closed loop ([`ClosedLoopEpisode::step`]: observe, predict, execute) until success,
//! a blocked action, or 25 steps. The episode is taken out of the state while its step awaits the
//! prediction, and put back only if no reset replaced it meanwhile.

use super::models::policy;
use super::record::{Context, camera_images, prediction_record};
use super::{js_error, suite_task, with_state};
use crate::protocol::{SimStartRecord, SimStepRecord};
use sgrv2::eval::ClosedLoopEpisode;
use sgrv2::sim::Palette;
use wasm_bindgen::prelude::*;

/// Starts a closed-loop run of `task` at `seed` (distractors from `palette`), replacing any run.
pub fn sim_reset(task: &str, seed: u64, palette: Palette) -> Result<SimStartRecord, JsError> {
    let found = suite_task(task)?;
    let mut episode = ClosedLoopEpisode::new(found, seed, palette);
    let reply =
        SimStartRecord { task: found.name(), seed, cameras: camera_images(episode.observation()) };
    with_state(|s| {
        s.sim = Some(episode);
        s.sim_resets += 1;
    });
    Ok(reply)
}

/// One keyframe step of the run with model `model`.
pub async fn sim_step(model: &str) -> Result<SimStepRecord, JsError> {
    let (mut episode, resets, (backend, policy)) = with_state(|s| {
        let policy = policy(s, model)?;
        let episode = s.sim.take().ok_or_else(|| {
            JsError::new("no closed-loop run to step: reset one (or wait for the step in progress)")
        })?;
        Ok::<_, JsError>((episode, s.sim_resets, policy))
    })?;
    let stepped = episode.step(&policy).await;
    let task = episode.env().task().name();
    let seed = episode.seed();
    let cameras = camera_images(episode.observation());
    let replaced = with_state(|s| {
        let replaced = s.sim_resets != resets;
        if !replaced {
            s.sim = Some(episode);
        }
        replaced
    });
    let step = stepped.map_err(js_error)?;
    if replaced {
        return Err(JsError::new(&format!(
            "the closed-loop run of {task} at seed {seed} was reset during its step {}",
            step.step + 1
        )));
    }
    let prediction = prediction_record(
        step.prediction,
        Context {
            source: format!("{task} seed {seed}: step {}", step.step + 1),
            backend,
            model,
            truth: None,
            yaw_period: None,
            fit: None,
            decode_ms: 0.0,
            observation: Some(&step.observation),
        },
    );
    Ok(SimStepRecord { task, seed, prediction, result: step.result, cameras })
}

//! The page's stepwise dense closed loop: reset a suite task at a seed, then one step per request of
//! the library's dense closed loop ([`DenseEpisode::step_async`]: observe the front and wrist
//! cameras, act, execute the delta) until success or the task's step limit. The run keeps the
//! gripper's path so far for the view. As the keyframe run ([`super::sim`]), it is taken out of the
//! state while its step awaits the network, and put back only if no reset replaced it meanwhile.

use super::dense_record::{StepContext, dense_step_record, gripper_record, path_array};
use super::models::dense_policy;
use super::record::camera_images;
use super::{js_error, now_ms, suite_task, with_state};
use crate::protocol::{DenseStartRecord, DenseStepRecord};
use sgrv2::eval::DenseEpisode;
use sgrv2::sim::Palette;
use sgrv2::sim::dense_env::step_limit;
use wasm_bindgen::prelude::*;

/// A dense run: its episode and the gripper's positions so far (the start, then after each step).
pub struct DenseRun {
    episode: DenseEpisode,
    path: Vec<[f64; 3]>,
}

/// Starts a dense run of `task` at `seed` (distractors from `palette`), replacing any dense run.
pub fn dense_reset(task: &str, seed: u64, palette: Palette) -> Result<DenseStartRecord, JsError> {
    let found = suite_task(task)?;
    let mut episode = DenseEpisode::new(found, seed, palette);
    let gripper = &episode.env().scene().gripper;
    let path = vec![gripper.pose.position];
    let start = DenseStartRecord {
        task: found.name(),
        seed,
        step_limit: step_limit(found),
        gripper: gripper_record(gripper),
        path: path_array(&path),
        cameras: camera_images(episode.observation()),
    };
    with_state(|s| {
        s.dense = Some(DenseRun { episode, path });
        s.dense_resets += 1;
    });
    Ok(start)
}

/// One step of the dense run with the dense-control model `model`.
pub async fn dense_step(model: &str) -> Result<DenseStepRecord, JsError> {
    let (mut run, resets, (backend, policy)) = with_state(|s| {
        let policy = dense_policy(s, model)?;
        let run = s.dense.take().ok_or_else(|| {
            JsError::new("no dense run to step: reset one (or wait for the step in progress)")
        })?;
        Ok::<_, JsError>((run, s.dense_resets, policy))
    })?;
    let started = now_ms();
    let stepped = run.episode.step_async(&policy).await;
    let gripper = run.episode.env().scene().gripper;
    // A step after the end repeats the last result and moves nothing.
    if stepped.as_ref().is_ok_and(|step| step.result.steps == run.path.len()) {
        run.path.push(gripper.pose.position);
    }
    let task = run.episode.env().task().name();
    let seed = run.episode.seed();
    let cameras = camera_images(run.episode.observation());
    let step_ms = now_ms() - started;
    let path = path_array(&run.path);
    let replaced = with_state(|s| {
        let replaced = s.dense_resets != resets;
        if !replaced {
            s.dense = Some(run);
        }
        replaced
    });
    let step = stepped.map_err(js_error)?;
    if replaced {
        return Err(JsError::new(&format!(
            "the dense run of {task} at seed {seed} was reset during its step {}",
            step.result.steps
        )));
    }
    let run = StepContext { task, seed, model, backend, step_ms };
    Ok(dense_step_record(step, &gripper, path, cameras, run))
}

//! Episodes in the page: the bundled sample episodes (a zip of an RLBench episode folder each) and
//! dropped ones, with their keyframes; a prediction at any point of the keyframe timeline, beside the
//! demonstrated keyframe.

use super::models::{BackendPolicy, policy};
use super::record::{Context, prediction_record};
use super::{State, js_error, now_ms, with_state};
use crate::protocol::{EpisodeInfo, PredictionRecord};
use sgrv2::data::rlbench::{EpisodeImages, import_episode_with};
use sgrv2::data::{
    Episode, TrainingSample, discover_keyframes, files_from_zip, find_episodes, training_samples,
};
use std::rc::Rc;
use wasm_bindgen::prelude::*;

/// An episode with its keyframes and the samples of its timeline.
pub struct LoadedEpisode {
    /// The episode.
    pub episode: Episode,
    /// Keyframe frame indices.
    pub keyframes: Vec<usize>,
    /// One per prediction of the timeline: the start frame, then every keyframe but the last.
    pub samples: Vec<TrainingSample>,
    /// Decode time (ms): the pickle and the images of the timeline's frames.
    pub decode_ms: f64,
}

impl LoadedEpisode {
    /// Keyframes and timeline of `episode`.
    pub fn new(episode: Episode, decode_ms: f64) -> Self {
        let keyframes = discover_keyframes(&episode);
        let samples = training_samples(&episode, &keyframes, None);
        Self { episode, keyframes, samples, decode_ms }
    }

    /// The page's summary of it under `id`.
    pub fn info(&self, id: &str) -> EpisodeInfo {
        EpisodeInfo {
            id: id.into(),
            name: self.episode.name.clone(),
            task: self.episode.task.clone(),
            frames: self.episode.frames.len(),
            keyframes: self.keyframes.clone(),
            input_frames: self.samples.iter().map(|s| s.frame).collect(),
            decode_ms: self.decode_ms,
            warnings: self.episode.warnings.clone(),
        }
    }
}

/// Stores `episode` under `id` and returns its summary.
pub fn store(id: String, episode: LoadedEpisode) -> EpisodeInfo {
    let info = episode.info(&id);
    with_state(|s| s.episodes.insert(id, Rc::new(episode)));
    info
}

/// Episode `id` and model `model` on the active backend, or an error naming the one missing.
pub fn episode_and_policy(
    s: &mut State,
    id: &str,
    model: &str,
) -> Result<(Rc<LoadedEpisode>, BackendPolicy), JsError> {
    let loaded = s
        .episodes
        .get(id)
        .cloned()
        .ok_or_else(|| JsError::new(&format!("episode `{id}` is not loaded")))?;
    Ok((loaded, policy(s, model)?))
}

/// Loads an episode from the bytes of a zip of its RLBench folder (`name` for messages) under `id`.
pub fn load_episode_zip(id: String, name: &str, bytes: &[u8]) -> Result<EpisodeInfo, JsError> {
    let started = now_ms();
    let files = files_from_zip(bytes, name).map_err(js_error)?;
    let at = find_episodes(&files).into_iter().next().ok_or_else(|| {
        JsError::new(&format!("{name}: no RLBench episode folder (low_dim_obs.pkl) inside"))
    })?;
    let episode = import_episode_with(&files, &at, EpisodeImages::Timeline).map_err(js_error)?;
    Ok(store(id, LoadedEpisode::new(episode, now_ms() - started)))
}

/// Predicts entry `index` of episode `id`'s timeline with model `model`: from the start frame
/// (index 0) or from keyframe `index`, the next keyframe, beside the demonstrated one.
pub async fn predict_keyframe(
    model: &str,
    id: &str,
    index: usize,
) -> Result<PredictionRecord, JsError> {
    let (loaded, (backend, policy)) = with_state(|s| episode_and_policy(s, id, model))?;
    let count = loaded.samples.len();
    let sample = loaded.samples.get(index).ok_or_else(|| {
        JsError::new(&format!(
            "episode `{id}`: timeline entry {index} does not exist ({count} entries)"
        ))
    })?;
    let obs = &loaded.episode.frames[sample.frame];
    let prediction = policy.predict_async(obs, sample.step).await.map_err(js_error)?;
    let label = loaded.episode.task.as_deref().unwrap_or(&loaded.episode.name);
    Ok(prediction_record(
        prediction,
        Context {
            source: format!(
                "{label}: keyframe {} of {count} (input frame {})",
                index + 1,
                sample.frame
            ),
            backend,
            model,
            truth: Some(&sample.action),
            yaw_period: policy.config.network.yaw_label_period_degrees,
            fit: None,
            decode_ms: loaded.decode_ms,
            observation: Some(obs),
        },
    ))
}

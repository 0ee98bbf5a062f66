//! The models the page loaded (a model folder's `config.json` text and `model.safetensors` bytes,
//! fetched by the page, or a dropped PyTorch checkpoint with a preset's config), built on the active
//! backend when first used there: a keyframe [`Policy`] or a [`DensePolicy`], as the config's
//! `control` says ([`AnyPolicy::from_files`], the one place that reads it).

use super::{State, js_error, with_state};
use crate::protocol::{Backend, ModelInfo};
use burn::prelude::Device;
use sgrv2::model::SgrV2Config;
use sgrv2::model::params::trainable_params;
use sgrv2::model::semantic::SemanticEncoder;
use sgrv2::policy::{Control, DensePolicy, Policy, PolicyConfig};
use std::rc::Rc;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;

/// A loaded model of either control mode.
#[derive(Clone)]
pub enum AnyPolicy {
    /// A keyframe policy: predictions on episodes and scans, the keyframe closed loop.
    Keyframe(Rc<Policy>),
    /// A dense-control policy: the dense closed loop.
    Dense(Rc<DensePolicy>),
}

impl AnyPolicy {
    /// The policy of a model folder's files on `device`, of the control mode its config names.
    fn from_files(
        config_json: &str,
        weights: Vec<u8>,
        name: &str,
        device: &Device,
    ) -> Result<Self, JsError> {
        let origin = format!("models/{name}");
        let config = PolicyConfig::from_folder_json(config_json, &origin).map_err(js_error)?;
        match config.control {
            Control::Keyframe => Policy::from_bytes(config_json, weights, &origin, device)
                .map(|p| Self::Keyframe(Rc::new(p))),
            Control::Dense => DensePolicy::from_bytes(config_json, weights, &origin, device)
                .map(|p| Self::Dense(Rc::new(p))),
        }
        .map_err(js_error)
    }

    /// What the page is told about it under `name`, built on `backend`.
    fn info(&self, name: String, backend: Backend) -> ModelInfo {
        let (config, parameters, report) = match self {
            Self::Keyframe(p) => (&p.config, trainable_params(&p.model), &p.load_report),
            Self::Dense(p) => (&p.config, trainable_params(&p.model), &p.load_report),
        };
        ModelInfo {
            network: config.network.name.clone(),
            points: config.network.num_points,
            parameters,
            backend,
            unused_tensors: report.as_ref().map_or(0, |r| r.unexpected.len()),
            control: config.control,
            semantic: config.network.semantic_encoder.map(|e| e.name().to_string()),
            engine_memory_bytes: engine_memory_bytes(),
            name,
        }
    }
}

/// The engine's WebAssembly linear memory, in bytes.
fn engine_memory_bytes() -> f64 {
    let memory: js_sys::WebAssembly::Memory = wasm_bindgen::memory().unchecked_into();
    memory.buffer().unchecked_into::<js_sys::ArrayBuffer>().byte_length() as f64
}

/// Loads the model `name` from its `config.json` text and `model.safetensors` bytes onto the active
/// backend, replacing one of the same name.
pub fn load_model(name: String, config_json: &str, weights: Vec<u8>) -> Result<ModelInfo, JsError> {
    with_state(|s| {
        s.models.retain(|(n, _), _| *n != name);
        s.model_files.insert(name.clone(), Rc::new((config_json.into(), weights)));
    });
    let (backend, policy) = with_state(|s| any_policy(s, &name))?;
    Ok(policy.info(name, backend))
}

/// The `config.json` text of the network preset `preset`, with the semantic branch of the 2-D
/// encoder `semantic` (`clip`, `mobilenet_v2`; none if `None` or empty), and the authors' bounds
/// and sampling.
pub fn preset_config(preset: &str, semantic: Option<&str>) -> Result<String, JsError> {
    let mut network = SgrV2Config::by_name(preset).ok_or_else(|| {
        JsError::new(&format!("preset {preset:?}: unknown; the presets are xl, l, b, s, tiny"))
    })?;
    if let Some(name) = semantic.filter(|s| !s.is_empty()) {
        let encoder = SemanticEncoder::by_name(name).ok_or_else(|| {
            JsError::new(&format!(
                "2-D encoder {name:?}: unknown; the encoders are clip, mobilenet_v2 (or none)"
            ))
        })?;
        network = network.with_semantic(encoder);
    }
    serde_json::to_string(&PolicyConfig::new(network)).map_err(js_error)
}

/// A keyframe model with the backend it runs on.
pub type BackendPolicy = (Backend, Rc<Policy>);

/// The model `name` on the active backend (built from its files on first use there).
pub fn any_policy(s: &mut State, name: &str) -> Result<(Backend, AnyPolicy), JsError> {
    let (backend, device) = s.backends.active();
    if let Some(p) = s.models.get(&(name.to_string(), backend)) {
        return Ok((backend, p.clone()));
    }
    let files = s.model_files.get(name).cloned().ok_or_else(|| {
        JsError::new(&format!(
            "model `{name}` is not loaded (load its config.json and weights first)"
        ))
    })?;
    let policy = AnyPolicy::from_files(&files.0, files.1.clone(), name, &device)?;
    s.models.insert((name.to_string(), backend), policy.clone());
    Ok((backend, policy))
}

/// The keyframe model `name` on the active backend, or an error naming a dense one.
pub fn policy(s: &mut State, name: &str) -> Result<BackendPolicy, JsError> {
    match any_policy(s, name)? {
        (backend, AnyPolicy::Keyframe(p)) => Ok((backend, p)),
        (_, AnyPolicy::Dense(_)) => Err(JsError::new(&format!(
            "model `{name}` is a dense-control model: it acts step by step in the dense closed \
             loop; keyframe predictions (on an episode or a scan) and offline keyframe errors need \
             a keyframe model"
        ))),
    }
}

/// The dense-control model `name` on the active backend, or an error naming a keyframe one.
pub fn dense_policy(s: &mut State, name: &str) -> Result<(Backend, Rc<DensePolicy>), JsError> {
    match any_policy(s, name)? {
        (backend, AnyPolicy::Dense(p)) => Ok((backend, p)),
        (_, AnyPolicy::Keyframe(_)) => Err(JsError::new(&format!(
            "model `{name}` is a keyframe model: the dense closed loop needs a dense-control model \
             (\"control\": \"dense\" in its config.json)"
        ))),
    }
}

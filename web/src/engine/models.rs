//! The models the page loaded (a model folder's `config.json` text and `model.safetensors` bytes,
//! fetched by the page, or a dropped PyTorch checkpoint with a preset's config), built on the active
//! backend when first used there.

use super::{State, js_error, with_state};
use crate::protocol::{Backend, ModelInfo};
use burn::module::Module;
use sgrv2::model::SgrV2Config;
use sgrv2::policy::{Policy, PolicyConfig};
use std::rc::Rc;
use wasm_bindgen::prelude::*;

/// Loads the model `name` from its `config.json` text and `model.safetensors` bytes onto the active
/// backend, replacing one of the same name.
pub fn load_model(name: String, config_json: &str, weights: Vec<u8>) -> Result<ModelInfo, JsError> {
    with_state(|s| {
        s.models.retain(|(n, _), _| *n != name);
        s.model_files.insert(name.clone(), Rc::new((config_json.into(), weights)));
    });
    let (backend, policy) = with_state(|s| policy(s, &name))?;
    Ok(ModelInfo {
        network: policy.config.network.name.clone(),
        points: policy.config.network.num_points,
        parameters: policy.model.num_params(),
        backend,
        unused_tensors: policy.load_report.as_ref().map_or(0, |r| r.unexpected.len()),
        name,
    })
}

/// The `config.json` text of the network preset `preset` with the authors' bounds and sampling.
pub fn preset_config(preset: &str) -> Result<String, JsError> {
    let network = SgrV2Config::by_name(preset).ok_or_else(|| {
        JsError::new(&format!("preset {preset:?}: unknown; the presets are xl, l, b, s, tiny"))
    })?;
    serde_json::to_string(&PolicyConfig::new(network)).map_err(js_error)
}

/// A model with the backend it runs on.
pub type BackendPolicy = (Backend, Rc<Policy>);

/// The model `name` on the active backend (built from its files on first use there).
pub fn policy(s: &mut State, name: &str) -> Result<BackendPolicy, JsError> {
    let (backend, device) = s.backends.active();
    if let Some(p) = s.models.get(&(name.to_string(), backend)) {
        return Ok((backend, p.clone()));
    }
    let files = s.model_files.get(name).cloned().ok_or_else(|| {
        JsError::new(&format!(
            "model `{name}` is not loaded (load its config.json and weights first)"
        ))
    })?;
    let policy = Policy::from_bytes(&files.0, files.1.clone(), &format!("models/{name}"), &device)
        .map_err(js_error)?;
    let policy = Rc::new(policy);
    s.models.insert((name.to_string(), backend), policy.clone());
    Ok((backend, policy))
}

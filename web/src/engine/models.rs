//! The models the page loaded (a model folder's `config.json` text and `model.safetensors` bytes,
//! fetched by the page), built on the active backend when first used there.

use super::{State, to_js, with_state};
use burn::module::Module;
use serde::Serialize;
use sgrv2::model::Policy;
use std::rc::Rc;
use wasm_bindgen::prelude::*;

/// What the page is told about a loaded model.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct ModelInfo {
    name: String,
    network: String,
    points: usize,
    parameters: usize,
    backend: &'static str,
    unused_tensors: usize,
}

/// Loads the model `name` from its `config.json` text and `model.safetensors` bytes onto the active
/// backend. Returns `{name, network, points, parameters, backend, unusedTensors}`.
#[wasm_bindgen(js_name = loadModel)]
pub fn load_model(name: String, config_json: String, weights: Vec<u8>) -> Result<JsValue, JsError> {
    with_state(|s| {
        s.models.retain(|(n, _), _| *n != name);
        s.model_files.insert(name.clone(), Rc::new((config_json, weights)));
    });
    let (backend, policy) = with_state(|s| policy(s, &name))?;
    to_js(&ModelInfo {
        name,
        network: policy.config.network.name.clone(),
        points: policy.config.network.num_points,
        parameters: policy.model.num_params(),
        backend,
        unused_tensors: policy.load_report.as_ref().map_or(0, |r| r.unexpected.len()),
    })
}

/// A model with the name of the backend it runs on.
pub type BackendPolicy = (&'static str, Rc<Policy>);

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
        .map_err(|e| JsError::new(&e.to_string()))?;
    let policy = Rc::new(policy);
    s.models.insert((name.to_string(), backend), policy.clone());
    Ok((backend, policy))
}

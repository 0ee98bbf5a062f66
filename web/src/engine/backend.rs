//! Which device the policy runs on: WebGPU (burn's wgpu backend) when the browser gives an adapter,
//! else burn's flex CPU backend. The wgpu runtime is initialised once per worker (a second init fails),
//! so the device is kept; the page may switch between the two at any time.

use super::{to_js, with_state};
use burn::prelude::Device;
use serde::Serialize;
use wasm_bindgen::prelude::*;

/// The devices of this worker.
#[derive(Default)]
pub struct Backends {
    webgpu: Option<Device>,
    /// Why WebGPU is not there, when it was tried and failed.
    webgpu_error: Option<String>,
    /// The backend calls run on: `webgpu` or `cpu`.
    active: Option<&'static str>,
}

impl Backends {
    /// The active backend's name and device.
    pub fn active(&self) -> (&'static str, Device) {
        match (self.active, &self.webgpu) {
            (Some("webgpu"), Some(device)) => ("webgpu", device.clone()),
            _ => ("cpu", Device::flex()),
        }
    }
}

/// What the page is told about the backends.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct BackendInfo {
    /// The backend in use.
    backend: &'static str,
    /// Whether WebGPU can be chosen.
    webgpu_available: bool,
    /// Why WebGPU is not available, when it was tried.
    webgpu_error: Option<String>,
}

fn info() -> Result<JsValue, JsError> {
    with_state(|s| {
        to_js(&BackendInfo {
            backend: s.backends.active().0,
            webgpu_available: s.backends.webgpu.is_some(),
            webgpu_error: s.backends.webgpu_error.clone(),
        })
    })
}

fn has_webgpu() -> bool {
    let navigator = js_sys::Reflect::get(&js_sys::global(), &"navigator".into());
    navigator
        .and_then(|n| js_sys::Reflect::get(&n, &"gpu".into()))
        .is_ok_and(|gpu| !gpu.is_undefined() && !gpu.is_null())
}

/// Sets the engine up: `preference` is `auto` (WebGPU when there is an adapter, else the CPU),
/// `webgpu` (the same, but reports why when it falls back) or `cpu`. Returns
/// `{backend, webgpuAvailable, webgpuError}`.
#[wasm_bindgen(js_name = initBackend)]
pub async fn init_backend(preference: String) -> Result<JsValue, JsError> {
    if !matches!(preference.as_str(), "auto" | "webgpu" | "cpu") {
        return Err(JsError::new(&format!(
            "backend `{preference}`: unknown (choose auto, webgpu or cpu)"
        )));
    }
    let tried = with_state(|s| s.backends.webgpu.is_some() || s.backends.webgpu_error.is_some());
    if preference != "cpu" && !tried {
        let outcome = if has_webgpu() {
            Device::wgpu_options().init_async().await.map_err(|e| format!("{e}"))
        } else {
            Err("this browser offers no WebGPU (navigator.gpu is missing)".into())
        };
        with_state(|s| match outcome {
            Ok(device) => s.backends.webgpu = Some(device),
            Err(e) => s.backends.webgpu_error = Some(e),
        });
    }
    with_state(|s| {
        s.backends.active = Some(match preference.as_str() {
            "cpu" => "cpu",
            _ if s.backends.webgpu.is_some() => "webgpu",
            _ => "cpu",
        });
    });
    info()
}

/// Switches to `backend` (`webgpu` or `cpu`); models are rebuilt on it the next time they are used.
#[wasm_bindgen(js_name = setBackend)]
pub async fn set_backend(backend: String) -> Result<JsValue, JsError> {
    if backend == "webgpu" && with_state(|s| s.backends.webgpu.is_none()) {
        init_backend("webgpu".into()).await?;
        if let Some(e) = with_state(|s| s.backends.webgpu_error.clone()) {
            return Err(JsError::new(&format!("WebGPU is not available: {e}")));
        }
    }
    init_backend(backend).await
}

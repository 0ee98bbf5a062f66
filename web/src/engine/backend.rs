//! Which device the policy runs on: WebGPU (burn's wgpu backend) when the browser gives a hardware
//! adapter, else burn's flex CPU backend. A software adapter (SwiftShader, llvmpipe, WARP) is slower
//! than the CPU backend (27 s against 2.3 s to the first prediction in headless Chromium), so `auto`
//! leaves it to an explicit choice. The wgpu runtime is initialised once per worker (a second init
//! fails), so the device is kept; the page may switch between the two at any time.

use super::with_state;
use crate::protocol::{Backend, BackendInfo, BackendPreference};
use burn::prelude::Device;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use wasm_bindgen_futures::JsFuture;

/// The devices of this worker.
#[derive(Default)]
pub struct Backends {
    webgpu: Option<Device>,
    /// Why WebGPU is not there, when it was tried and failed.
    webgpu_error: Option<String>,
    /// The browser's adapter when it is a software one (`Some(None)`: checked, hardware or none).
    software_adapter: Option<Option<String>>,
    /// Why `auto` chose the CPU although WebGPU is there.
    cpu_reason: Option<String>,
    /// The backend calls run on (the CPU until set up).
    active: Option<Backend>,
}

impl Backends {
    /// The active backend and its device.
    pub fn active(&self) -> (Backend, Device) {
        match (self.active, &self.webgpu) {
            (Some(Backend::Webgpu), Some(device)) => (Backend::Webgpu, device.clone()),
            _ => (Backend::Cpu, Device::flex()),
        }
    }

    fn info(&self) -> BackendInfo {
        BackendInfo {
            backend: self.active().0,
            webgpu_available: self.webgpu.is_some()
                || (self.webgpu_error.is_none() && matches!(self.software_adapter, Some(Some(_)))),
            webgpu_error: self.webgpu_error.clone(),
            cpu_reason: self.cpu_reason.clone(),
        }
    }
}

fn get(object: &JsValue, key: &str) -> Option<JsValue> {
    js_sys::Reflect::get(object, &key.into()).ok().filter(|v| !v.is_undefined() && !v.is_null())
}

fn gpu() -> Option<JsValue> {
    get(&js_sys::global(), "navigator").and_then(|n| get(&n, "gpu"))
}

/// The names of software renderers in adapter descriptions (lower case).
const SOFTWARE_RENDERERS: [&str; 5] = ["swiftshader", "llvmpipe", "lavapipe", "softpipe", "warp"];

/// The adapter the browser offers by default, when it is a fallback or software one: its
/// description (for example `google swiftshader`). `None` for a hardware adapter or none at all.
async fn software_adapter() -> Option<String> {
    let gpu = gpu()?;
    let request: js_sys::Function = get(&gpu, "requestAdapter")?.dyn_into().ok()?;
    let promise: js_sys::Promise = request.call0(&gpu).ok()?.dyn_into().ok()?;
    let adapter =
        JsFuture::from(promise).await.ok().filter(|a| !a.is_null() && !a.is_undefined())?;
    // `GPUAdapterInfo.isFallbackAdapter` (newer browsers), `GPUAdapter.isFallbackAdapter` (older).
    let info = get(&adapter, "info");
    let fallback = [info.as_ref(), Some(&adapter)]
        .into_iter()
        .flatten()
        .any(|o| get(o, "isFallbackAdapter").is_some_and(|f| f.is_truthy()));
    let words: Vec<String> = ["vendor", "architecture", "device", "description"]
        .into_iter()
        .filter_map(|k| info.as_ref().and_then(|i| get(i, k)).and_then(|v| v.as_string()))
        .filter(|w| !w.is_empty())
        .collect();
    let name = words.join(" ");
    let lower = name.to_lowercase();
    let software = fallback || SOFTWARE_RENDERERS.iter().any(|r| lower.contains(r));
    software.then(|| if name.is_empty() { "a fallback adapter".into() } else { name })
}

/// Sets the engine up: `auto` takes WebGPU when there is a hardware adapter, else the CPU (the reply
/// says why when a software adapter is passed over); `webgpu` takes any adapter (the reply says why
/// when it falls back); `cpu` the CPU.
pub async fn init_backend(preference: BackendPreference) -> BackendInfo {
    let checked = with_state(|s| s.backends.software_adapter.is_some());
    if preference == BackendPreference::Auto && !checked {
        let software = software_adapter().await;
        with_state(|s| s.backends.software_adapter = Some(software));
    }
    let software = with_state(|s| s.backends.software_adapter.clone().flatten());
    let passed_over = match (preference, software) {
        (BackendPreference::Auto, Some(name)) => Some(format!(
            "the WebGPU adapter is a software one ({name}), slower than the CPU backend"
        )),
        _ => None,
    };
    let wants_webgpu = preference != BackendPreference::Cpu && passed_over.is_none();
    let tried = with_state(|s| s.backends.webgpu.is_some() || s.backends.webgpu_error.is_some());
    if wants_webgpu && !tried {
        let outcome = if gpu().is_some() {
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
        let webgpu = wants_webgpu && s.backends.webgpu.is_some();
        s.backends.active = Some(if webgpu { Backend::Webgpu } else { Backend::Cpu });
        s.backends.cpu_reason = passed_over;
        s.backends.info()
    })
}

/// Switches to `backend`; models are rebuilt on it the next time they are used.
pub async fn set_backend(backend: Backend) -> Result<BackendInfo, JsError> {
    match backend {
        Backend::Cpu => Ok(init_backend(BackendPreference::Cpu).await),
        Backend::Webgpu => {
            let info = init_backend(BackendPreference::Webgpu).await;
            match info.webgpu_error {
                Some(e) if !info.webgpu_available => {
                    Err(JsError::new(&format!("WebGPU is not available: {e}")))
                }
                _ => Ok(info),
            }
        }
    }
}

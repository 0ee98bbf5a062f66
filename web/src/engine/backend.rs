//! Which device the policy runs on: WebGPU (burn's wgpu backend) when the browser gives an adapter,
//! else burn's flex CPU backend. The wgpu runtime is initialised once per worker (a second init fails),
//! so the device is kept; the page may switch between the two at any time.

use super::with_state;
use crate::protocol::{Backend, BackendInfo, BackendPreference};
use burn::prelude::Device;
use wasm_bindgen::prelude::*;

/// The devices of this worker.
#[derive(Default)]
pub struct Backends {
    webgpu: Option<Device>,
    /// Why WebGPU is not there, when it was tried and failed.
    webgpu_error: Option<String>,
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
            webgpu_available: self.webgpu.is_some(),
            webgpu_error: self.webgpu_error.clone(),
        }
    }
}

fn has_webgpu() -> bool {
    let navigator = js_sys::Reflect::get(&js_sys::global(), &"navigator".into());
    navigator
        .and_then(|n| js_sys::Reflect::get(&n, &"gpu".into()))
        .is_ok_and(|gpu| !gpu.is_undefined() && !gpu.is_null())
}

/// Sets the engine up: `auto` takes WebGPU when there is an adapter, else the CPU; `webgpu` the same
/// (the reply says why when it falls back); `cpu` the CPU.
pub async fn init_backend(preference: BackendPreference) -> BackendInfo {
    let tried = with_state(|s| s.backends.webgpu.is_some() || s.backends.webgpu_error.is_some());
    if preference != BackendPreference::Cpu && !tried {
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
        let webgpu = preference != BackendPreference::Cpu && s.backends.webgpu.is_some();
        s.backends.active = Some(if webgpu { Backend::Webgpu } else { Backend::Cpu });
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

//! The demo page's WebAssembly, one module used in two places:
//! - [`engine`], in a Web Worker: the SGRv2 policy on WebGPU (burn's wgpu backend) or the CPU (flex),
//!   the sample episodes and dropped scans, the suite's simulator for closed-loop runs, the evaluator;
//! - [`viewer`], on the page's canvas: a three-d view of the points, weights, gripper poses, bounds
//!   and votes — plain numbers in, never burn types.
//!
//! Natively this crate is empty (everything is `wasm32`-only), so native workspace builds skip the
//! browser stack.

#![cfg(target_arch = "wasm32")]

pub mod colormap;
pub mod engine;
pub mod viewer;
pub mod views;

use wasm_bindgen::prelude::*;

/// Sends Rust panics to the console with their message and location, instead of wasm's bare
/// "unreachable". Called once by each context that loads the module.
#[wasm_bindgen(js_name = installPanicHook)]
pub fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        web_sys::console::error_1(&format!("sgrv2 panicked: {info}").into());
    }));
}

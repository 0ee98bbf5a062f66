//! The demo page's WebAssembly, one module used in two places:
//! - in a Web Worker, the policy engine behind [`protocol::dispatch`], the page's one entry point
//!   ([`protocol`] holds every request and reply type): the SGRv2 policy on WebGPU (burn's wgpu
//!   backend) or the CPU (flex), the sample episodes and dropped scans, the library's closed loops
//!   (keyframe and dense control) step by step, the evaluator;
//! - [`viewer`], on the page's canvas: a three-d view of the points, weights, gripper poses, bounds
//!   and votes — plain numbers in, never burn types — with its weight colour scale ([`colormap`]).
//!
//! Natively this crate is empty (everything is `wasm32`-only), so native workspace builds skip the
//! browser stack.

#![cfg(target_arch = "wasm32")]

pub mod colormap;
mod engine;
pub mod protocol;
pub mod viewer;

use wasm_bindgen::prelude::*;

/// Sends Rust panics to the console with their message and location, instead of wasm's bare
/// "unreachable". Called once by each context that loads the module.
#[wasm_bindgen(js_name = installPanicHook)]
pub fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        web_sys::console::error_1(&format!("sgrv2 panicked: {info}").into());
    }));
}

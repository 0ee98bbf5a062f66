//! The policy engine the page's Web Worker runs: one per worker, kept in a thread-local. It picks the
//! device (WebGPU when the browser gives an adapter, else the CPU), holds the models, the loaded
//! episodes, the dropped scan and the closed-loop run, and answers the page's calls. Every call
//! returns plain data ([`crate::views`]) or a `JsError` whose message names what is wrong.
//!
//! No borrow of the state is held across an `await` (WebGPU reads are asynchronous): calls clone
//! the `Rc`s they need first.

mod backend;
mod episodes;
mod evaluate;
mod models;
mod scans;
mod sim;

pub use backend::{init_backend, set_backend};
pub use episodes::{load_episode_zip, predict_keyframe};
pub use evaluate::{eval_closed_loop, eval_offline};
pub use models::load_model;
pub use scans::{import_files, predict_scan};
pub use sim::{sim_reset, sim_step};

use crate::views::to_js;
use backend::Backends;
use episodes::LoadedEpisode;
use scans::LoadedScan;
use sgrv2::model::Policy;
use sgrv2::sim::Env;
use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;
use wasm_bindgen::prelude::*;

/// A closed-loop run in progress.
struct SimRun {
    env: Env,
    task: &'static str,
    seed: u64,
}

#[derive(Default)]
struct State {
    backends: Backends,
    /// Models by `(name, backend)`.
    models: HashMap<(String, &'static str), Rc<Policy>>,
    /// The weights and config of every model loaded, to rebuild it on the other backend.
    model_files: HashMap<String, Rc<(String, Vec<u8>)>>,
    episodes: HashMap<String, Rc<LoadedEpisode>>,
    scan: Option<Rc<LoadedScan>>,
    /// Drops so far, for unique episode ids.
    drops: usize,
    sim: Option<SimRun>,
}

thread_local! {
    static STATE: RefCell<State> = RefCell::new(State::default());
}

fn with_state<T>(f: impl FnOnce(&mut State) -> T) -> T {
    STATE.with(|s| f(&mut s.borrow_mut()))
}

/// A seed from JavaScript (a Number): a whole number from 0 to 2^53.
fn seed_from(seed: f64) -> Result<u64, JsError> {
    if seed.is_finite() && seed >= 0.0 && seed.fract() == 0.0 && seed <= 9_007_199_254_740_992.0 {
        Ok(seed as u64)
    } else {
        Err(JsError::new(&format!("seed {seed}: not a whole number from 0 to 2^53")))
    }
}

/// Milliseconds since the page started (the worker's clock).
fn now_ms() -> f64 {
    js_sys::Date::now()
}

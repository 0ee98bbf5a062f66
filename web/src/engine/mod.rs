//! The policy engine the page's Web Worker runs: one per worker, kept in a thread-local. It picks the
//! device (WebGPU when the browser gives an adapter, else the CPU), holds the models (keyframe and
//! dense-control ones), the loaded episodes, the dropped scan and the closed-loop runs (keyframe and
//! dense), and answers the page's requests
//! ([`crate::protocol`], which routes each to one function here). Every answer is a reply record of
//! the protocol or a `JsError` whose message names what is wrong.
//!
//! No borrow of the state is held across an `await` (WebGPU reads are asynchronous): calls clone
//! the `Rc`s they need first, and a closed-loop step takes its episode out of the state meanwhile.

mod backend;
mod dense;
mod dense_record;
mod episodes;
mod evaluate;
mod models;
mod record;
mod scans;
mod sim;

pub use backend::{init_backend, set_backend};
pub use dense::{dense_reset, dense_step};
pub use episodes::{load_episode_zip, predict_keyframe};
pub use evaluate::{eval_closed_loop, eval_dense_offline, eval_offline};
pub use models::{load_model, preset_config};
pub use scans::{import_files, predict_scan};
pub use sim::{sim_reset, sim_step};

use crate::protocol::Backend;
use backend::Backends;
use dense::DenseRun;
use episodes::LoadedEpisode;
use models::AnyPolicy;
use scans::LoadedScan;
use sgrv2::eval::ClosedLoopEpisode;
use sgrv2::sim::{Task, task_by_name};
use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;
use wasm_bindgen::JsError;

#[derive(Default)]
struct State {
    backends: Backends,
    /// Models by `(name, backend)`.
    models: HashMap<(String, Backend), AnyPolicy>,
    /// The weights and config of every model loaded, to rebuild it on the other backend.
    model_files: HashMap<String, Rc<(String, Vec<u8>)>>,
    episodes: HashMap<String, Rc<LoadedEpisode>>,
    scan: Option<Rc<LoadedScan>>,
    /// Drops so far, for unique episode ids.
    drops: usize,
    /// The closed-loop run (out of the state while one of its steps runs).
    sim: Option<ClosedLoopEpisode>,
    /// Closed-loop resets so far: a step puts its episode back only if no reset came meanwhile.
    sim_resets: u64,
    /// The dense closed-loop run (out of the state while one of its steps runs).
    dense: Option<DenseRun>,
    /// Dense resets so far, as `sim_resets`.
    dense_resets: u64,
}

thread_local! {
    static STATE: RefCell<State> = RefCell::new(State::default());
}

fn with_state<T>(f: impl FnOnce(&mut State) -> T) -> T {
    STATE.with(|s| f(&mut s.borrow_mut()))
}

/// `e` as the page's error.
fn js_error(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

/// The suite's task `name`, or an error naming it.
fn suite_task(name: &str) -> Result<&'static dyn Task, JsError> {
    task_by_name(name).ok_or_else(|| JsError::new(&format!("task `{name}`: not in the suite")))
}

/// Milliseconds since the page started (the worker's clock).
fn now_ms() -> f64 {
    js_sys::Date::now()
}

//! A closed-loop run of the suite's simulator in the page: reset a task at a seed, then one keyframe
//! step at a time — observe, predict, execute — until success, a blocked action, or 25 steps.

use super::models::policy;
use super::{SimRun, to_js, with_state};
use crate::views::{CameraImage, Context, PredictionView, camera_images, cameras_to_js};
use serde::Serialize;
use sgrv2::sim::env::StepResult;
use sgrv2::sim::{Env, task_by_name};
use wasm_bindgen::prelude::*;

/// A closed-loop step as the page shows it.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct SimStepView {
    task: &'static str,
    seed: u64,
    /// The prediction made from the observation before the step (`None` after a reset).
    #[serde(skip)]
    prediction: Option<PredictionView>,
    /// What the step did (`None` after a reset).
    result: Option<StepResult>,
    /// The cameras after the step.
    #[serde(skip)]
    cameras: Vec<CameraImage>,
    /// The gripper after the step, `[x, y, z, qx, qy, qz, qw, open]`.
    gripper: [f64; 8],
}

impl SimStepView {
    fn to_js(&self) -> Result<JsValue, JsError> {
        let object = to_js(self)?;
        let prediction = match &self.prediction {
            Some(p) => p.to_js()?,
            None => JsValue::NULL,
        };
        for (key, value) in [("prediction", prediction), ("cameras", cameras_to_js(&self.cameras)?)]
        {
            js_sys::Reflect::set(&object, &key.into(), &value)
                .map_err(|e| JsError::new(&format!("passing `{key}` to the page: {e:?}")))?;
        }
        Ok(object)
    }
}

fn gripper(env: &Env) -> [f64; 8] {
    let g = &env.scene().gripper;
    let [x, y, z] = g.pose.position;
    let [qx, qy, qz, qw] = g.pose.rotation.0;
    [x, y, z, qx, qy, qz, qw, f64::from(u8::from(g.open))]
}

/// Starts a closed-loop run of `task` at `seed`.
#[wasm_bindgen(js_name = simReset)]
pub fn sim_reset(task: String, seed: f64) -> Result<JsValue, JsError> {
    let seed = super::seed_from(seed)?;
    let found = task_by_name(&task)
        .ok_or_else(|| JsError::new(&format!("task `{task}`: not in the suite")))?;
    let env = Env::new(found, seed);
    let view = SimStepView {
        task: found.name(),
        seed,
        prediction: None,
        result: None,
        cameras: camera_images(&env.observe()),
        gripper: gripper(&env),
    };
    with_state(|s| s.sim = Some(SimRun { env, task: found.name(), seed }));
    view.to_js()
}

/// One keyframe step of the run with model `model`.
#[wasm_bindgen(js_name = simStep)]
pub async fn sim_step(model: String) -> Result<JsValue, JsError> {
    let (obs, steps, task, seed, (backend, policy)) = with_state(|s| {
        let run =
            s.sim.as_ref().ok_or_else(|| JsError::new("no closed-loop run: reset one first"))?;
        let (obs, steps, task, seed) = (run.env.observe(), run.env.steps(), run.task, run.seed);
        Ok::<_, JsError>((obs, steps, task, seed, policy(s, &model)?))
    })?;
    let prediction =
        policy.predict_async(&obs, steps).await.map_err(|e| JsError::new(&e.to_string()))?;
    let action = prediction.action;
    let (result, cameras, gripper) = with_state(|s| {
        let run = s.sim.as_mut().ok_or_else(|| JsError::new("the closed-loop run was reset"))?;
        let result = run.env.step(&action);
        Ok::<_, JsError>((result, camera_images(&run.env.observe()), gripper(&run.env)))
    })?;
    let view = PredictionView::new(
        prediction,
        Context {
            source: format!("{task} seed {seed}: step {}", steps + 1),
            backend,
            model: &model,
            truth: None,
            fit_offset: None,
            decode_ms: 0.0,
            observation: Some(&obs),
        },
    );
    SimStepView { task, seed, prediction: Some(view), result: Some(result), cameras, gripper }
        .to_js()
}

//! The page's bindings in headless Chromium (`wasm-pack test --headless --chrome --release web`): the
//! engine on the CPU backend loads a model and a zipped suite episode as the page does, predicts with
//! everything the view draws, refuses bad input with a message naming it, and runs the closed loop;
//! the viewer's colour scale spans its range.

#![cfg(target_arch = "wasm32")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use burn::prelude::Device;
use sgrv2::data::rlbench_writer::episode_files;
use sgrv2::data::{FileMap, zip_file_map};
use sgrv2::model::{Policy, PolicyConfig, SgrV2Config};
use sgrv2::sim::{demonstrate, task_by_name};
use sgrv2::weights::save_weights;
use sgrv2_web::colormap::{viridis, weight_colors};
use sgrv2_web::engine::{
    import_files, init_backend, load_episode_zip, load_model, predict_keyframe, sim_reset, sim_step,
};
use wasm_bindgen::prelude::*;
use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

fn get(value: &JsValue, path: &str) -> JsValue {
    path.split('.').fold(value.clone(), |v, key| js_sys::Reflect::get(&v, &key.into()).unwrap())
}

fn length(value: &JsValue, path: &str) -> u32 {
    get(value, &format!("{path}.length")).as_f64().unwrap() as u32
}

fn message(error: JsError) -> String {
    js_sys::Error::from(JsValue::from(error)).message().into()
}

/// An untrained tiny policy's `config.json` text and weights.
fn model_files() -> (String, Vec<u8>) {
    let config = PolicyConfig::new(SgrV2Config::tiny());
    let policy = Policy::new(config.clone(), &Device::flex()).unwrap();
    (serde_json::to_string(&config).unwrap(), save_weights(&policy.model).unwrap())
}

/// A suite demonstration zipped in RLBench's layout, as `sgrv2 site` bundles it.
fn episode_zip(task: &str, seed: u64) -> Vec<u8> {
    let demo = demonstrate(task_by_name(task).unwrap(), seed).unwrap();
    let files = episode_files(&demo.episode).unwrap();
    let mut zipped = FileMap::new("test");
    for path in files.paths() {
        let at = format!("{task}/variation0/episodes/episode0/{path}");
        zipped.insert(&at, files.get(path).unwrap().to_vec());
    }
    zip_file_map(&zipped).unwrap()
}

async fn ready_engine() {
    let backend = init_backend("cpu".into()).await.map_err(message).unwrap();
    assert_eq!(get(&backend, "backend").as_string().unwrap(), "cpu");
    let (config, weights) = model_files();
    let info = load_model("tiny".into(), config, weights).map_err(message).unwrap();
    assert_eq!(get(&info, "points").as_f64().unwrap(), 1024.0);
}

#[wasm_bindgen_test]
async fn a_zipped_episode_gives_predictions_with_what_the_view_draws() {
    ready_engine().await;
    let zip = episode_zip("push_button", 7);
    let info =
        load_episode_zip("e".into(), "push_button.zip".into(), zip).map_err(message).unwrap();
    assert_eq!(get(&info, "task").as_string().unwrap(), "push_button");
    let entries = length(&info, "inputFrames");
    assert!(entries >= 2, "push_button has at least 2 keyframes, got {entries}");
    let p = predict_keyframe("tiny".into(), "e".into(), 1).await.map_err(message).unwrap();
    assert_eq!(length(&p, "points"), 3 * 1024);
    assert_eq!(length(&p, "colors"), 3 * 1024);
    for head in ["translation", "rotation", "gripper", "collision"] {
        assert_eq!(length(&p, &format!("weights.{head}")), 1024, "{head}");
    }
    assert_eq!(length(&p, "cameras"), 4);
    assert_eq!(length(&p, "cameras.0.rgba"), 128 * 128 * 4);
    assert!(get(&p, "truth").is_object(), "the demonstrated keyframe");
    assert!(get(&p, "error.position_m").as_f64().unwrap().is_finite());
    assert!(get(&p, "timings.networkMs").as_f64().unwrap() > 0.0);
    let missing =
        predict_keyframe("tiny".into(), "e".into(), 99).await.map_err(message).unwrap_err();
    assert!(missing.contains("timeline entry 99"), "{missing}");
}

#[wasm_bindgen_test]
async fn bad_input_is_refused_with_a_message_naming_it() {
    ready_engine().await;
    let garbage = js_sys::Object::new();
    js_sys::Reflect::set(&garbage, &"path".into(), &"garbage.bin".into()).unwrap();
    let bytes = js_sys::Uint8Array::from(&b"not a scan"[..]);
    js_sys::Reflect::set(&garbage, &"bytes".into(), &bytes).unwrap();
    let list = js_sys::Array::of1(&garbage);
    let error = import_files(list, None).map_err(message).unwrap_err();
    assert!(error.contains("garbage.bin"), "{error}");
    let error = load_episode_zip("z".into(), "broken.zip".into(), b"PK nonsense".to_vec())
        .map_err(message)
        .unwrap_err();
    assert!(error.contains("broken.zip"), "{error}");
    let error = init_backend("tpu".into()).await.map_err(message).unwrap_err();
    assert!(error.contains("tpu"), "{error}");
    let zip = episode_zip("reach_target", 3);
    load_episode_zip("r".into(), "reach_target.zip".into(), zip).map_err(message).unwrap();
    let error = predict_keyframe("nope".into(), "r".into(), 0).await.map_err(message).unwrap_err();
    assert!(error.contains("nope"), "{error}");
    let error = sim_reset("reach_target".into(), -1.5).map_err(message).unwrap_err();
    assert!(error.contains("-1.5"), "{error}");
}

#[wasm_bindgen_test]
async fn a_closed_loop_run_ends_within_25_steps() {
    ready_engine().await;
    let reset = sim_reset("reach_target".into(), 100_000.0).map_err(message).unwrap();
    assert_eq!(length(&reset, "cameras"), 4);
    let mut done = false;
    for _ in 0..25 {
        let step = sim_step("tiny".into()).await.map_err(message).unwrap();
        assert!(get(&step, "prediction.action.position").is_array());
        if get(&step, "result.done").as_bool().unwrap() {
            done = true;
            break;
        }
    }
    assert!(done, "the run ends by 25 steps");
    assert!(
        sim_reset("no_such_task".into(), 0.0)
            .map_err(message)
            .unwrap_err()
            .contains("no_such_task")
    );
}

#[wasm_bindgen_test]
fn the_weight_scale_spans_viridis() {
    // Log scale: 0.3 is halfway between 0.1 and 0.9.
    let colours = weight_colors(&[0.3, 0.1, 0.9, f32::NAN]);
    assert_eq!(colours.len(), 12);
    assert_eq!(&colours[3..6], &viridis(0.0));
    assert_eq!(&colours[6..9], &viridis(1.0));
    assert_eq!(&colours[0..3], &viridis(0.5));
    assert_ne!(viridis(0.0), viridis(1.0));
}

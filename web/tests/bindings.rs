//! The page's bindings in headless Chromium (`wasm-pack test --headless --chrome --release web`): the
//! engine, sent requests through its one entry point as the page's worker sends them
//! (`{<operation>: {<argument>: value}}` to `dispatch`), on the CPU backend loads a model and a zipped
//! suite episode, predicts with everything the view draws, refuses bad input with a message naming
//! it, and runs the closed loop; a dense-control model steps the dense closed loop with everything
//! the view draws; the viewer's colour scale spans its range.

#![cfg(target_arch = "wasm32")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use burn::prelude::Device;
use sgrv2::data::rlbench::writer::episode_files;
use sgrv2::data::{FileMap, zip_file_map};
use sgrv2::model::SgrV2Config;
use sgrv2::model::weights::save_weights;
use sgrv2::policy::{DensePolicy, Policy, PolicyConfig};
use sgrv2::sim::{demonstrate, task_by_name};
use sgrv2_web::colormap::{viridis, weight_colors};
use sgrv2_web::protocol::dispatch;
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

/// The reply to `{operation: {argument: value, ...}}`, or the error's message.
async fn call(operation: &str, arguments: &[(&str, JsValue)]) -> Result<JsValue, String> {
    let fields = js_sys::Object::new();
    for (name, value) in arguments {
        js_sys::Reflect::set(&fields, &(*name).into(), value).unwrap();
    }
    let request = js_sys::Object::new();
    js_sys::Reflect::set(&request, &operation.into(), &fields).unwrap();
    dispatch(request.into()).await.map_err(message)
}

fn bytes(data: &[u8]) -> JsValue {
    js_sys::Uint8Array::from(data).into()
}

/// An untrained tiny policy's `config.json` text and weights.
fn model_files() -> (String, Vec<u8>) {
    let config = PolicyConfig::new(SgrV2Config::tiny());
    let policy = Policy::new(config.clone(), &Device::flex()).unwrap();
    (serde_json::to_string(&config).unwrap(), save_weights(&policy.model).unwrap())
}

/// An untrained tiny dense-control policy's `config.json` text and weights.
fn dense_model_files() -> (String, Vec<u8>) {
    let config = PolicyConfig::dense(SgrV2Config::tiny());
    let policy = DensePolicy::new(config.clone(), &Device::flex()).unwrap();
    (serde_json::to_string(&config).unwrap(), policy.weights().unwrap())
}

fn floats(value: &JsValue, path: &str) -> Vec<f32> {
    js_sys::Float32Array::from(get(value, path)).to_vec()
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
    let backend = call("initBackend", &[("preference", "cpu".into())]).await.unwrap();
    assert_eq!(get(&backend, "backend").as_string().unwrap(), "cpu");
    let (config, weights) = model_files();
    let model =
        [("name", "tiny".into()), ("configJson", config.into()), ("weights", bytes(&weights))];
    let info = call("loadModel", &model).await.unwrap();
    assert_eq!(get(&info, "points").as_f64().unwrap(), 1024.0);
}

#[wasm_bindgen_test]
async fn a_preset_config_builds_a_model_and_an_unknown_preset_is_named() {
    ready_engine().await;
    let config = call("presetConfig", &[("preset", "s".into())]).await.unwrap();
    let config = config.as_string().unwrap();
    let (_, weights) = model_files();
    let model = [("name", "s".into()), ("configJson", config.into()), ("weights", bytes(&weights))];
    // The tiny weights do not fit the S network: the error names the tensors.
    let error = call("loadModel", &model).await.unwrap_err();
    assert!(error.contains("has shape") || error.contains("missing"), "{error}");
    let error = call("presetConfig", &[("preset", "huge".into())]).await.unwrap_err();
    assert!(error.contains("huge") && error.contains("xl, l, b, s, tiny"), "{error}");
    // With the authors' semantic branch: the config names CLIP; an unknown encoder is named.
    let clip = call("presetConfig", &[("preset", "xl".into()), ("semantic", "clip".into())]).await;
    let clip = clip.unwrap().as_string().unwrap();
    assert!(clip.contains("\"semantic_encoder\":{\"encoder\":\"clip\"}"), "{clip}");
    let error = call("presetConfig", &[("preset", "s".into()), ("semantic", "vgg".into())]).await;
    let error = error.unwrap_err();
    assert!(error.contains("vgg") && error.contains("clip, mobilenet_v2"), "{error}");
}

#[wasm_bindgen_test]
async fn a_zipped_episode_gives_predictions_with_what_the_view_draws() {
    ready_engine().await;
    let zip = episode_zip("push_button", 7);
    let episode = [("id", "e".into()), ("name", "push_button.zip".into()), ("bytes", bytes(&zip))];
    let info = call("loadEpisodeZip", &episode).await.unwrap();
    assert_eq!(get(&info, "task").as_string().unwrap(), "push_button");
    let entries = length(&info, "inputFrames");
    assert!(entries >= 2, "push_button has at least 2 keyframes, got {entries}");
    let keyframe =
        |index: f64| [("model", "tiny".into()), ("episode", "e".into()), ("index", index.into())];
    let p = call("predictKeyframe", &keyframe(1.0)).await.unwrap();
    assert_eq!(length(&p, "cloud.xyz"), 3 * 1024);
    assert_eq!(length(&p, "cloud.colors"), 3 * 1024);
    for head in ["translation", "rotation", "gripper", "collision"] {
        assert_eq!(length(&p, &format!("cloud.weights.{head}")), 1024, "{head}");
    }
    assert_eq!(length(&p, "cameras"), 4);
    assert_eq!(length(&p, "cameras.0.rgba"), 128 * 128 * 4);
    assert!(get(&p, "truth").is_object(), "the demonstrated keyframe");
    assert!(get(&p, "error.positionM").as_f64().unwrap().is_finite());
    assert!(get(&p, "timings.networkMs").as_f64().unwrap() > 0.0);
    let missing = call("predictKeyframe", &keyframe(99.0)).await.unwrap_err();
    assert!(missing.contains("timeline entry 99"), "{missing}");
}

#[wasm_bindgen_test]
async fn bad_input_is_refused_with_a_message_naming_it() {
    ready_engine().await;
    let garbage = js_sys::Object::new();
    js_sys::Reflect::set(&garbage, &"path".into(), &"garbage.bin".into()).unwrap();
    js_sys::Reflect::set(&garbage, &"bytes".into(), &bytes(b"not a scan")).unwrap();
    let list = js_sys::Array::of1(&garbage);
    let error = call("importFiles", &[("files", list.into())]).await.unwrap_err();
    assert!(error.contains("garbage.bin"), "{error}");
    let broken =
        [("id", "z".into()), ("name", "broken.zip".into()), ("bytes", bytes(b"PK nonsense"))];
    let error = call("loadEpisodeZip", &broken).await.unwrap_err();
    assert!(error.contains("broken.zip"), "{error}");
    let error = call("initBackend", &[("preference", "tpu".into())]).await.unwrap_err();
    assert!(error.contains("tpu"), "{error}");
    let zip = episode_zip("reach_target", 3);
    let episode = [("id", "r".into()), ("name", "reach_target.zip".into()), ("bytes", bytes(&zip))];
    call("loadEpisodeZip", &episode).await.unwrap();
    let keyframe = [("model", "nope".into()), ("episode", "r".into()), ("index", 0.into())];
    let error = call("predictKeyframe", &keyframe).await.unwrap_err();
    assert!(error.contains("nope"), "{error}");
    let reset = [("task", "reach_target".into()), ("seed", (-1.5).into())];
    let error = call("simReset", &reset).await.unwrap_err();
    assert!(error.contains("-1.5"), "{error}");
    let reset = [("task", "reach_target".into()), ("seed", 3.into()), ("palette", "sepia".into())];
    let error = call("simReset", &reset).await.unwrap_err();
    assert!(error.contains("sepia") && error.contains("unseen"), "{error}");
}

#[wasm_bindgen_test]
async fn a_closed_loop_run_ends_within_25_steps() {
    ready_engine().await;
    let reset = |task: &str, seed: f64| [("task", task.into()), ("seed", seed.into())];
    let start = call("simReset", &reset("reach_target", 100_000.0)).await.unwrap();
    assert_eq!(length(&start, "cameras"), 4);
    let mut done = false;
    for _ in 0..25 {
        let step = call("simStep", &[("model", "tiny".into())]).await.unwrap();
        assert!(get(&step, "prediction.position").is_array());
        if get(&step, "result.done").as_bool().unwrap() {
            done = true;
            break;
        }
    }
    assert!(done, "the run ends by 25 steps");
    assert!(
        call("simReset", &reset("no_such_task", 0.0)).await.unwrap_err().contains("no_such_task")
    );
    // The same layout with distractors in held-out colours.
    let unseen =
        [("task", "reach_target".into()), ("seed", 100_000.into()), ("palette", "unseen".into())];
    let other = call("simReset", &unseen).await.unwrap();
    assert_eq!(length(&other, "cameras"), 4);
}

#[wasm_bindgen_test]
async fn a_dense_model_steps_the_dense_closed_loop_with_what_the_view_draws() {
    ready_engine().await;
    let (config, weights) = dense_model_files();
    let model =
        [("name", "dense".into()), ("configJson", config.into()), ("weights", bytes(&weights))];
    let info = call("loadModel", &model).await.unwrap();
    assert_eq!(get(&info, "control").as_string().unwrap(), "dense");
    assert_eq!(get(&info, "points").as_f64().unwrap(), 1200.0);
    let reset = [("task", "reach_target".into()), ("seed", 100_000.into())];
    let start = call("denseReset", &reset).await.unwrap();
    assert_eq!(length(&start, "cameras"), 2, "the front and wrist cameras");
    assert_eq!(get(&start, "stepLimit").as_f64().unwrap(), 80.0);
    assert_eq!(length(&start, "path"), 3, "the path starts at the gripper");
    let step = call("denseStep", &[("model", "dense".into())]).await.unwrap();
    let points = get(&step, "points").as_f64().unwrap() as u32;
    assert!(points > 100 && points <= 1200, "{points} points");
    assert_eq!(length(&step, "cloud.xyz"), 3 * points);
    assert_eq!(length(&step, "cloud.colors"), 3 * points);
    assert_eq!(length(&step, "cloud.targets"), 3 * points);
    let weights = floats(&step, "cloud.weights.direction");
    assert_eq!(weights.len() as u32, points);
    let total: f32 = weights.iter().sum();
    assert!((total - 1.0).abs() < 1e-3, "the direction weights sum to {total}");
    assert_eq!(get(&step, "result.steps").as_f64().unwrap(), 1.0);
    assert_eq!(length(&step, "cameras"), 2);
    let network_ms = get(&step, "networkMs").as_f64().unwrap();
    let step_ms = get(&step, "stepMs").as_f64().unwrap();
    assert!(
        network_ms > 0.0 && step_ms >= network_ms,
        "network {network_ms} ms, step {step_ms} ms"
    );
    // The path: the start, then the gripper after the step.
    let path = floats(&step, "path");
    assert_eq!(path.len(), 6);
    assert_eq!(&path[..3], &floats(&start, "path")[..]);
    for axis in 0..3 {
        let after = get(&step, &format!("gripper.position.{axis}")).as_f64().unwrap();
        assert!((path[3 + axis] as f64 - after).abs() < 1e-5, "axis {axis}");
    }
    // Each control mode refuses the other's requests, naming the model.
    let error = call("simStep", &[("model", "dense".into())]).await.unwrap_err();
    assert!(error.contains("`dense` is a dense-control model"), "{error}");
    let error = call("denseStep", &[("model", "tiny".into())]).await.unwrap_err();
    assert!(error.contains("`tiny` is a keyframe model"), "{error}");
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

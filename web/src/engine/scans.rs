//! Dropped files: the page passes every file of a drop (or a file picker) with its relative path; the
//! crate's importer decides what they are — RLBench episodes (a folder or a zip), an RGB-D scan with
//! a camera JSON, or a PLY / PCD cloud. A scan that misses the workspace bounds is moved into them
//! by the importer's fit (its centre to the bounds' centre); the page shows the offset and can undo
//! it in the view, and the prediction is reported in both frames.

use super::episodes::{LoadedEpisode, store};
use super::models::policy;
use super::{now_ms, to_js, with_state};
use crate::views::{Context, DropResult, PredictionView, ScanInfo};
use sgrv2::data::{FileMap, Observation, PointCloud, Scan, fit_into_bounds, import_scan};
use sgrv2::geometry::SceneBounds;
use std::rc::Rc;
use wasm_bindgen::prelude::*;

/// A dropped scan, as a world-frame cloud.
pub struct LoadedScan {
    /// Its points, the fit applied.
    cloud: PointCloud,
    /// The RGB-D observation it came from, for its image and proprioception.
    observation: Option<Observation>,
    /// The fit's translation.
    fit_offset: Option<[f64; 3]>,
    /// A line about it.
    summary: String,
    /// Decode time (ms).
    decode_ms: f64,
}

fn files_from(list: &js_sys::Array) -> Result<FileMap, JsError> {
    let mut files = FileMap::new("drop");
    for item in list.iter() {
        let field = |name: &str| js_sys::Reflect::get(&item, &name.into()).ok();
        let path = field("path").and_then(|p| p.as_string()).ok_or_else(|| {
            JsError::new("predictFiles: every file needs a `path` (its name or relative path)")
        })?;
        let bytes = field("bytes")
            .filter(|b| b.is_instance_of::<js_sys::Uint8Array>())
            .map(|b| js_sys::Uint8Array::from(b).to_vec())
            .ok_or_else(|| JsError::new(&format!("{path}: no bytes (expected a Uint8Array)")))?;
        files.insert(&path, bytes);
    }
    if files.is_empty() {
        return Err(JsError::new("the drop has no files"));
    }
    Ok(files)
}

/// Reads dropped files (`[{path, bytes}]`). Returns `{type: "episodes", episodes: [...]}` (stored
/// as `drop<n>:<k>`, n counting drops) or `{type: "scan", scan: {kind, summary, points, pointsInBounds, fitOffset,
/// decodeMs}}`; the scan is kept for [`predict_scan`].
#[wasm_bindgen(js_name = importFiles)]
pub fn import_files(list: js_sys::Array, bounds_json: Option<String>) -> Result<JsValue, JsError> {
    let started = now_ms();
    let files = files_from(&list)?;
    let scan = import_scan(&files).map_err(|e| JsError::new(&e.to_string()))?;
    let decode_ms = now_ms() - started;
    let summary = scan.summary();
    let mut cloud = scan.cloud().unwrap_or_default();
    let (kind, observation) = match scan {
        Scan::Episodes(episodes) => {
            let drop = with_state(|s| {
                s.drops += 1;
                s.drops
            });
            let infos = episodes
                .into_iter()
                .enumerate()
                .map(|(k, e)| store(format!("drop{drop}:{k}"), LoadedEpisode::new(e, decode_ms)))
                .collect();
            with_state(|s| s.scan = None);
            return to_js(&DropResult::Episodes { episodes: infos });
        }
        Scan::Observation(obs) => ("rgbd", Some(obs)),
        Scan::Cloud { .. } => ("cloud", None),
    };
    let bounds = match bounds_json {
        Some(text) => serde_json::from_str::<SceneBounds>(&text)
            .map_err(|e| JsError::new(&format!("bounds: {e}")))?,
        None => SceneBounds::RLBENCH,
    };
    let inside =
        |c: &PointCloud| c.xyz.iter().filter(|p| bounds.contains(p.map(f64::from))).count();
    let points_in_bounds = inside(&cloud);
    let fit = fit_into_bounds(&cloud.xyz, &bounds);
    if let Some(fit) = &fit {
        fit.apply(&mut cloud.xyz);
    }
    let fit_offset = fit.map(|f| f.offset);
    let info = ScanInfo {
        kind: kind.into(),
        summary: summary.clone(),
        points: cloud.len(),
        points_in_bounds,
        fit_offset,
        decode_ms,
    };
    let loaded = LoadedScan { cloud, observation, fit_offset, summary, decode_ms };
    with_state(|s| s.scan = Some(Rc::new(loaded)));
    to_js(&DropResult::Scan { scan: info })
}

/// Predicts on the dropped scan with model `model`.
#[wasm_bindgen(js_name = predictScan)]
pub async fn predict_scan(model: String) -> Result<JsValue, JsError> {
    let (scan, (backend, policy)) = with_state(|s| {
        let scan = s.scan.clone().ok_or_else(|| JsError::new("no scan has been dropped"))?;
        Ok::<_, JsError>((scan, policy(s, &model)?))
    })?;
    // A scan has no robot state: the gripper is taken as open at the start of an episode.
    let proprio = [1.0, 0.04, 0.04, 1.0];
    let prediction = policy
        .predict_cloud_async(&scan.cloud, proprio, &scan.summary)
        .await
        .map_err(|e| JsError::new(&e.to_string()))?;
    PredictionView::new(
        prediction,
        Context {
            source: scan.summary.clone(),
            backend,
            model: &model,
            truth: None,
            fit_offset: scan.fit_offset,
            decode_ms: scan.decode_ms,
            observation: scan.observation.as_ref(),
        },
    )
    .to_js()
}

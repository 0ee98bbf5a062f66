//! Dropped files: the page passes every file of a drop (or a file picker) with its relative path; the
//! crate's importer decides what they are — RLBench episodes (a folder or a zip), an RGB-D scan with
//! a camera JSON, or a PLY / PCD cloud. A scan that misses the workspace bounds is brought into them
//! by the crate's fit (levelled on its supporting plane, or moved when it has none); the page shows
//! the turn and offset and can undo them in the view, and the prediction is reported in both frames.

use super::episodes::{LoadedEpisode, store};
use super::models::policy;
use super::record::{Context, prediction_record};
use super::{js_error, now_ms, with_state};
use crate::protocol::{DropResult, DroppedFile, FitRecord, PredictionRecord, ScanInfo};
use sgrv2::data::rlbench::EpisodeImages;
use sgrv2::data::scan::import_scan_with;
use sgrv2::data::{
    BoundsFit, FileMap, FitMode, FittedScan, Observation, PointCloud, SCAN_PROPRIOCEPTION, Scan,
    fit_scan,
};
use sgrv2::geometry::SceneBounds;
use std::rc::Rc;
use wasm_bindgen::prelude::*;

/// A dropped scan, as a world-frame cloud.
pub struct LoadedScan {
    /// Its points, the fit applied.
    cloud: PointCloud,
    /// The RGB-D observation it came from, for its image.
    observation: Option<Observation>,
    /// How it was brought into the bounds.
    fit: Option<BoundsFit>,
    /// A line about it.
    summary: String,
    /// Decode time (ms).
    decode_ms: f64,
}

/// Reads dropped files. Episodes are stored as `drop<n>:<k>` (n counting drops); a scan is fitted
/// into `bounds` when it misses them and kept for [`predict_scan`].
pub fn import_files(dropped: Vec<DroppedFile>, bounds: SceneBounds) -> Result<DropResult, JsError> {
    let started = now_ms();
    let mut files = FileMap::new("drop");
    for file in dropped {
        files.insert(&file.path, file.bytes.to_vec());
    }
    if files.is_empty() {
        return Err(JsError::new("the drop has no files"));
    }
    let scan = import_scan_with(&files, EpisodeImages::Timeline).map_err(js_error)?;
    let decode_ms = now_ms() - started;
    let summary = scan.summary();
    let cloud = scan.cloud().unwrap_or_default();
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
            return Ok(DropResult::Episodes { episodes: infos });
        }
        Scan::Observation(obs) => ("rgbd", Some(obs)),
        Scan::Cloud { .. } => ("cloud", None),
    };
    let FittedScan { cloud, fit, points_in_bounds } = fit_scan(cloud, &bounds, FitMode::Level);
    let info = ScanInfo {
        kind,
        summary: summary.clone(),
        points: cloud.len(),
        points_in_bounds,
        fit: fit.as_ref().map(FitRecord::from),
        decode_ms,
    };
    let loaded = LoadedScan { cloud, observation, fit, summary, decode_ms };
    with_state(|s| s.scan = Some(Rc::new(loaded)));
    Ok(DropResult::Scan { scan: Box::new(info) })
}

/// Predicts on the dropped scan with model `model`.
pub async fn predict_scan(model: &str) -> Result<PredictionRecord, JsError> {
    let (scan, (backend, policy)) = with_state(|s| {
        let scan = s.scan.clone().ok_or_else(|| JsError::new("no scan has been dropped"))?;
        Ok::<_, JsError>((scan, policy(s, model)?))
    })?;
    let prediction = policy
        .predict_cloud_async(&scan.cloud, SCAN_PROPRIOCEPTION, &scan.summary)
        .await
        .map_err(js_error)?;
    Ok(prediction_record(
        prediction,
        Context {
            source: scan.summary.clone(),
            backend,
            model,
            truth: None,
            yaw_period: policy.config.network.yaw_label_period_degrees,
            fit: scan.fit.as_ref(),
            decode_ms: scan.decode_ms,
            observation: scan.observation.as_ref(),
        },
    ))
}

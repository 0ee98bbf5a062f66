//! The RLBench episode importer, for both dataset layouts:
//! `<task>/variation<v>/episodes/episode<k>/` (per-variation) and
//! `<task>/all_variations/episodes/episode<k>/` with `variation_number.pkl` (PerAct style).
//!
//! An episode folder holds `low_dim_obs.pkl` and, per camera, `<camera>_rgb/<t>.png` (8-bit RGB) and
//! `<camera>_depth/<t>.png` (24-bit depth between that frame's near and far).
//!
//! Decoding the images is most of an import (a 114-frame episode: 912 PNGs), and a keyframe timeline
//! predicts from only a few frames, so [`EpisodeImages::Timeline`] decodes just those: the keyframes
//! come from the pickle alone. Every frame's images must still be present.

use super::images::{DepthEncoding, decode_depth_png, decode_rgb_png};
use super::low_dim::{LowDimObservation, parse_low_dim, parse_variation_number};
use crate::data::{
    CameraView, DataError, Episode, FileMap, Observation, discover_keyframes, training_samples,
};
use crate::geometry::{Camera, PinholeIntrinsics, Pose};

/// Which frames of an episode get their camera images decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EpisodeImages {
    /// Every frame (training, evaluation, the command line).
    All,
    /// Only the frames a keyframe timeline predicts from: frame 0 and every keyframe but the last
    /// (the page's). The other frames keep their low-dimensional state and have no camera views.
    Timeline,
}

/// The cameras the policy uses, in the order their points are concatenated.
pub const RLBENCH_CAMERAS: [&str; 4] = ["front", "left_shoulder", "right_shoulder", "wrist"];

/// Where an episode sits inside a [`FileMap`], and what its path says about it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EpisodeLocation {
    /// The episode folder, relative to the map (empty when the map is the episode folder itself).
    pub root: String,
    /// The task, from `<task>/variation<v>/...` or `<task>/all_variations/...`.
    pub task: Option<String>,
    /// The variation, from the folder name (per-variation layout).
    pub variation: Option<u32>,
    /// The episode number `k` of `episode<k>`.
    pub index: Option<u32>,
}

/// Every episode folder in `files` (a folder holding `low_dim_obs.pkl`), sorted by task, variation and
/// episode number.
pub fn find_episodes(files: &FileMap) -> Vec<EpisodeLocation> {
    let mut found: Vec<EpisodeLocation> = files
        .paths()
        .filter_map(|p| {
            if p == "low_dim_obs.pkl" {
                Some(String::new())
            } else {
                p.strip_suffix("/low_dim_obs.pkl").map(str::to_string)
            }
        })
        .map(|root| locate(files, root))
        .collect();
    found.sort_by(|a, b| {
        (&a.task, a.variation, a.index, &a.root).cmp(&(&b.task, b.variation, b.index, &b.root))
    });
    found
}

fn locate(files: &FileMap, root: String) -> EpisodeLocation {
    let full = files.display(&root);
    let parts: Vec<&str> = full.split(['/', '\\']).filter(|s| !s.is_empty()).collect();
    let n = parts.len();
    let number = |s: &str, prefix: &str| s.strip_prefix(prefix).and_then(|d| d.parse::<u32>().ok());
    let index = parts.last().and_then(|s| number(s, "episode"));
    let (mut task, mut variation) = (None, None);
    if n >= 4 && parts[n - 2] == "episodes" {
        if parts[n - 3] == "all_variations" {
            task = Some(parts[n - 4].to_string());
        } else if let Some(v) = number(parts[n - 3], "variation") {
            variation = Some(v);
            task = Some(parts[n - 4].to_string());
        }
    }
    EpisodeLocation { root, task, variation, index }
}

fn join(root: &str, path: &str) -> String {
    if root.is_empty() { path.to_string() } else { format!("{root}/{path}") }
}

/// Reads one episode: the pickle, then every camera image of every frame.
pub fn import_episode(files: &FileMap, at: &EpisodeLocation) -> Result<Episode, DataError> {
    import_episode_with(files, at, EpisodeImages::All)
}

/// Reads one episode: the pickle, then the camera images of the frames `images` says.
pub fn import_episode_with(
    files: &FileMap,
    at: &EpisodeLocation,
    images: EpisodeImages,
) -> Result<Episode, DataError> {
    let pickle_path = join(&at.root, "low_dim_obs.pkl");
    let low_dim = parse_low_dim(files.require(&pickle_path)?, &files.display(&pickle_path))?;
    let mut variation = at.variation;
    let variation_path = join(&at.root, "variation_number.pkl");
    if let Some(bytes) = files.get(&variation_path) {
        variation = Some(parse_variation_number(bytes, &files.display(&variation_path))?);
    }
    for camera in RLBENCH_CAMERAS {
        for kind in ["rgb", "depth"] {
            let folder = format!("{camera}_{kind}");
            if !files.has_dir(&join(&at.root, &folder)) {
                return Err(DataError::MissingCamera {
                    episode: files.display(&at.root),
                    folder,
                    needed: RLBENCH_CAMERAS.map(|c| format!("{c}_rgb, {c}_depth")).join(", "),
                });
            }
        }
    }
    let name = files.display(&at.root);
    let mut warnings = Vec::new();
    if low_dim.iter().any(|o| o.ignore_collisions.is_none()) {
        warnings.push(format!(
            "{}: no `ignore_collisions` in some observations (an older RLBench); taken as 1.0",
            files.display(&pickle_path)
        ));
    }
    let frames: Vec<Observation> = low_dim
        .iter()
        .enumerate()
        .map(|(t, obs)| frame_state(obs, format!("{name} frame {t}")))
        .collect();
    let mut episode = Episode { name, task: at.task.clone(), variation, frames, warnings };
    let decoded: Vec<usize> = match images {
        EpisodeImages::All => (0..low_dim.len()).collect(),
        EpisodeImages::Timeline => {
            let keyframes = discover_keyframes(&episode);
            let mut starts: Vec<usize> =
                training_samples(&episode, &keyframes, None).iter().map(|s| s.frame).collect();
            starts.dedup();
            starts
        }
    };
    let mut sizes: Vec<Option<(u32, u32)>> = vec![None; RLBENCH_CAMERAS.len()];
    for t in decoded {
        episode.frames[t].cameras =
            camera_views(files, at, &low_dim[t], t, low_dim.len(), &mut sizes)?;
    }
    Ok(episode)
}

/// Frame `t`'s camera views, its images decoded; `sizes` holds each camera's image size so far.
fn camera_views(
    files: &FileMap,
    at: &EpisodeLocation,
    obs: &LowDimObservation,
    t: usize,
    frames: usize,
    sizes: &mut [Option<(u32, u32)>],
) -> Result<Vec<CameraView>, DataError> {
    let pickle = files.display(&join(&at.root, "low_dim_obs.pkl"));
    let mut cameras = Vec::with_capacity(RLBENCH_CAMERAS.len());
    for (c, name) in RLBENCH_CAMERAS.iter().enumerate() {
        let calibration = obs.cameras.get(*name).ok_or_else(|| DataError::Field {
            file: pickle.clone(),
            field: format!("_observations[{t}].misc.{name}_camera_extrinsics"),
            reason: "missing".into(),
        })?;
        let image = |kind: &str| -> Result<(String, &[u8]), DataError> {
            let path = join(&at.root, &format!("{name}_{kind}/{t}.png"));
            let shown = files.display(&path);
            match files.get(&path) {
                Some(bytes) => Ok((shown, bytes)),
                None => Err(DataError::MissingFrame { file: shown, frames, last: frames - 1 }),
            }
        };
        let (rgb_file, rgb_bytes) = image("rgb")?;
        let rgb = decode_rgb_png(rgb_bytes, &rgb_file, sizes[c])?;
        sizes[c] = Some((rgb.width, rgb.height));
        let (depth_file, depth_bytes) = image("depth")?;
        let encoding = DepthEncoding::Rlbench24 { near: calibration.near, far: calibration.far };
        let depth = decode_depth_png(depth_bytes, &depth_file, encoding, sizes[c])?;
        cameras.push(CameraView {
            name: name.to_string(),
            camera: Camera {
                width: rgb.width,
                height: rgb.height,
                intrinsics: PinholeIntrinsics::from_matrix(&calibration.intrinsics),
                extrinsics: calibration.extrinsics,
            },
            near: calibration.near,
            far: calibration.far,
            rgb,
            depth,
        });
    }
    Ok(cameras)
}

/// A frame's low-dimensional state, without camera views.
fn frame_state(obs: &LowDimObservation, label: String) -> Observation {
    Observation {
        label,
        cameras: Vec::new(),
        gripper_pose: Pose::from_array(obs.gripper_pose),
        gripper_open: obs.gripper_open,
        gripper_joint_positions: obs.gripper_joint_positions,
        joint_positions: obs.joint_positions.clone(),
        joint_velocities: obs.joint_velocities.clone(),
        ignore_collisions: obs.ignore_collisions.unwrap_or(true),
        task_low_dim_state: obs.task_low_dim_state.clone(),
    }
}

/// Reads the first episode under `dir` (the episode folder itself, or a folder above episodes).
#[cfg(not(target_arch = "wasm32"))]
pub fn import_episode_dir(dir: &std::path::Path) -> Result<Episode, DataError> {
    let files = FileMap::from_dir(dir)?;
    let at = find_episodes(&files).into_iter().next().ok_or_else(|| DataError::NoEpisode {
        root: dir.display().to_string(),
        searched: "the folder and every folder below it".into(),
    })?;
    import_episode(&files, &at)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_recognized() {
        let mut files = FileMap::new("/data");
        files.insert("reach_target/variation3/episodes/episode12/low_dim_obs.pkl", vec![]);
        files.insert("push_button/all_variations/episodes/episode0/low_dim_obs.pkl", vec![]);
        let found = find_episodes(&files);
        assert_eq!(found.len(), 2);
        assert_eq!(found[0].task.as_deref(), Some("push_button"));
        assert_eq!((found[0].variation, found[0].index), (None, Some(0)));
        assert_eq!(found[1].task.as_deref(), Some("reach_target"));
        assert_eq!((found[1].variation, found[1].index), (Some(3), Some(12)));
        assert_eq!(found[1].root, "reach_target/variation3/episodes/episode12");

        let mut own = FileMap::new("/x/reach_target/variation0/episodes/episode1");
        own.insert("low_dim_obs.pkl", vec![]);
        let found = find_episodes(&own);
        assert_eq!(found[0].root, "");
        assert_eq!((found[0].variation, found[0].index), (Some(0), Some(1)));
    }
}

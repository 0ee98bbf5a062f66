//! Writes episodes in RLBench's on-disk layout — `<camera>_rgb/<t>.png`, `<camera>_depth/<t>.png`
//! (24-bit depth between the camera's near and far) and `low_dim_obs.pkl` — so that the importer, and
//! RLBench's own loader, read them back.

use super::pickle_writer::{PickleValue, PickleWriter};
use crate::data::{DataError, Episode, FileMap, Observation};

/// The image fields RLBench keeps in a pickled observation (always `None` there: images live in PNGs).
const IMAGE_FIELDS: [&str; 5] = ["left_shoulder", "right_shoulder", "overhead", "wrist", "front"];

fn png_error(file: &str, e: png::EncodingError) -> DataError {
    DataError::Png { file: file.into(), reason: e.to_string() }
}

/// Encodes 8-bit RGB pixels as a PNG.
pub fn encode_rgb_png(
    width: u32,
    height: u32,
    rgb: &[u8],
    file: &str,
) -> Result<Vec<u8>, DataError> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(|e| png_error(file, e))?;
        writer.write_image_data(rgb).map_err(|e| png_error(file, e))?;
    }
    Ok(out)
}

/// RLBench's 24-bit depth code of metric depths between `near` and `far`, as RGB bytes.
pub fn encode_depth_24(metres: &[f32], near: f64, far: f64) -> Vec<u8> {
    let max = f64::from((1u32 << 24) - 1);
    metres
        .iter()
        .flat_map(|&z| {
            let code = ((f64::from(z) - near) / (far - near) * max).round().clamp(0.0, max) as u32;
            [(code >> 16) as u8, (code >> 8) as u8, code as u8]
        })
        .collect()
}

fn array(shape: &[usize], values: Vec<f64>) -> PickleValue {
    PickleValue::Array { shape: shape.to_vec(), values }
}

fn flat<const R: usize, const C: usize>(m: &[[f64; C]; R]) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

/// One observation as RLBench pickles it.
fn observation_object(obs: &Observation) -> PickleValue {
    let mut state: Vec<(String, PickleValue)> = Vec::new();
    for camera in IMAGE_FIELDS {
        for kind in ["rgb", "depth", "mask", "point_cloud"] {
            state.push((format!("{camera}_{kind}"), PickleValue::None));
        }
    }
    let n = obs.joint_velocities.len();
    let pose = obs.gripper_pose.to_array();
    let f = |v: f64| PickleValue::Float(v);
    state.extend([
        ("joint_velocities".to_string(), array(&[n], obs.joint_velocities.clone())),
        (
            "joint_positions".into(),
            array(&[obs.joint_positions.len()], obs.joint_positions.clone()),
        ),
        ("joint_forces".into(), array(&[n], vec![0.0; n])),
        ("gripper_open".into(), f(obs.gripper_open)),
        ("gripper_pose".into(), array(&[7], pose.to_vec())),
        ("gripper_matrix".into(), array(&[4, 4], flat(&obs.gripper_pose.to_matrix()))),
        ("gripper_joint_positions".into(), array(&[2], obs.gripper_joint_positions.to_vec())),
        ("gripper_touch_forces".into(), array(&[6], vec![0.0; 6])),
        (
            "task_low_dim_state".into(),
            array(&[obs.task_low_dim_state.len()], obs.task_low_dim_state.clone()),
        ),
        (
            "ignore_collisions".into(),
            array(&[1], vec![if obs.ignore_collisions { 1.0 } else { 0.0 }]),
        ),
    ]);
    let mut misc = Vec::new();
    for view in &obs.cameras {
        let name = &view.name;
        misc.push((
            format!("{name}_camera_extrinsics"),
            array(&[4, 4], flat(&view.camera.extrinsics)),
        ));
        misc.push((
            format!("{name}_camera_intrinsics"),
            array(&[3, 3], flat(&view.camera.intrinsics.to_matrix())),
        ));
        misc.push((format!("{name}_camera_near"), f(view.near)));
        misc.push((format!("{name}_camera_far"), f(view.far)));
    }
    state.push(("misc".into(), PickleValue::Dict(misc)));
    PickleValue::Object {
        module: "rlbench.backend.observation".into(),
        class: "Observation".into(),
        state,
    }
}

/// `low_dim_obs.pkl` of an episode.
pub fn low_dim_pickle(episode: &Episode) -> Vec<u8> {
    let demo = PickleValue::Object {
        module: "rlbench.demo".into(),
        class: "Demo".into(),
        state: vec![
            (
                "_observations".into(),
                PickleValue::List(episode.frames.iter().map(observation_object).collect()),
            ),
            ("random_seed".into(), PickleValue::None),
        ],
    };
    PickleWriter::dump(&demo)
}

/// A variation's `variation_descriptions.pkl`: the list of its instructions.
pub fn descriptions_pickle(descriptions: &[&str]) -> Vec<u8> {
    PickleWriter::dump(&PickleValue::List(
        descriptions.iter().map(|d| PickleValue::Str((*d).into())).collect(),
    ))
}

/// The files of an episode folder, by path relative to it.
pub fn episode_files(episode: &Episode) -> Result<FileMap, DataError> {
    let mut files = FileMap::new(episode.name.clone());
    for (t, obs) in episode.frames.iter().enumerate() {
        for view in &obs.cameras {
            let rgb_path = format!("{}_rgb/{t}.png", view.name);
            let (w, h) = (view.rgb.width, view.rgb.height);
            files.insert(&rgb_path, encode_rgb_png(w, h, &view.rgb.data, &rgb_path)?);
            let depth_path = format!("{}_depth/{t}.png", view.name);
            let code = encode_depth_24(&view.depth.metres, view.near, view.far);
            files.insert(
                &depth_path,
                encode_rgb_png(view.depth.width, view.depth.height, &code, &depth_path)?,
            );
        }
    }
    files.insert("low_dim_obs.pkl", low_dim_pickle(episode));
    Ok(files)
}

/// A task's variation folder in RLBench's layout, as files under `root` (for example
/// `push_button/variation0`): `variation_descriptions.pkl` and `episodes/episode<k>/...`. The one
/// folder writer: `sgrv2 generate` writes it to disk episode by episode, `sgrv2 site` zips it.
pub struct VariationFolder {
    root: String,
    files: FileMap,
}

impl VariationFolder {
    /// A folder at `root` whose `variation_descriptions.pkl` holds `descriptions`.
    pub fn new(root: &str, descriptions: &[&str]) -> Self {
        let mut files = FileMap::new(root.to_string());
        files.insert(
            &format!("{root}/variation_descriptions.pkl"),
            descriptions_pickle(descriptions),
        );
        Self { root: root.into(), files }
    }

    /// Adds `episode` as `episodes/episode<k>/`.
    pub fn add_episode(&mut self, k: usize, episode: &Episode) -> Result<(), DataError> {
        let episode_files = episode_files(episode)?;
        for path in episode_files.paths() {
            let bytes = episode_files.get(path).unwrap_or_default().to_vec();
            self.files.insert(&format!("{}/episodes/episode{k}/{path}", self.root), bytes);
        }
        Ok(())
    }

    /// The files added since the last call (paths start with `root`), leaving the folder empty, so
    /// that long datasets are written episode by episode.
    pub fn take_files(&mut self) -> FileMap {
        std::mem::replace(&mut self.files, FileMap::new(self.root.clone()))
    }
}

/// Writes every file of `files` under `dir`.
#[cfg(not(target_arch = "wasm32"))]
pub fn write_files(dir: &std::path::Path, files: &FileMap) -> Result<(), DataError> {
    for path in files.paths() {
        let target = dir.join(path);
        let io = |e: std::io::Error| DataError::Io {
            file: target.display().to_string(),
            reason: e.to_string(),
        };
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent).map_err(io)?;
        }
        std::fs::write(&target, files.get(path).unwrap_or_default()).map_err(io)?;
    }
    Ok(())
}

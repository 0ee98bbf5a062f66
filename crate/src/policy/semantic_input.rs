//! The semantic trunk's input from the cameras: the observation's images on the network's colour
//! scale `[-1, 1]` (blank, 0, where colour drop takes a sample's colours), then each encoder's own
//! preprocessing, CLIP's ([`super::clip_input`]) or ImageNet's ([`super::imagenet`]).

use super::clip_input::clip_input;
use super::imagenet::normalize_signed;
use crate::data::Observation;
use crate::model::ModelError;
use crate::model::semantic::{SemanticEncoder, SemanticNetwork};
use burn::prelude::*;

/// The images of `observation`'s cameras `cameras` (indices into its camera list, in that order)
/// on `[-1, 1]` (`u8 / 255 * 2 - 1`); all 0 when `blank` (colour drop). Fails unless every camera
/// has the first one's size.
///
/// # Shapes
/// `-> [cameras, 3, H, W]`.
pub fn camera_images(
    observation: &Observation,
    cameras: &[usize],
    blank: bool,
    device: &Device,
) -> Result<Tensor<4>, ModelError> {
    let cameras: Vec<_> = cameras.iter().filter_map(|&i| observation.cameras.get(i)).collect();
    let (width, height) = cameras.first().map_or((0, 0), |c| (c.rgb.width, c.rgb.height));
    let pixels = width as usize * height as usize;
    let odd = cameras.iter().find(|c| (c.rgb.width, c.rgb.height) != (width, height));
    if let Some(camera) = odd {
        return Err(ModelError::Config {
            field: format!("camera `{}`", camera.name),
            value: format!("{} x {}", camera.rgb.width, camera.rgb.height),
            reason: format!(
                "the semantic branch needs every camera at the first's {width} x {height}"
            ),
        });
    }
    if let Some(camera) = cameras.iter().find(|c| c.rgb.data.len() < 3 * pixels) {
        return Err(ModelError::Config {
            field: format!("camera `{}`", camera.name),
            value: format!("{} bytes of colour", camera.rgb.data.len()),
            reason: format!("a {width} x {height} RGB image has {}", 3 * pixels),
        });
    }
    if cameras.is_empty() || pixels == 0 {
        return Err(ModelError::Config {
            field: "cameras".into(),
            value: format!("{} of {width} x {height}", cameras.len()),
            reason: "the semantic branch needs camera images".into(),
        });
    }
    let values: Vec<f32> = if blank {
        vec![0.0; cameras.len() * 3 * pixels]
    } else {
        cameras
            .iter()
            .flat_map(|camera| {
                (0..3).flat_map(move |c| {
                    camera
                        .rgb
                        .data
                        .iter()
                        .skip(c)
                        .step_by(3)
                        .take(pixels)
                        .map(|&v| f32::from(v) / 255.0 * 2.0 - 1.0)
                })
            })
            .collect()
    };
    let shape = [cameras.len(), 3, height as usize, width as usize];
    Ok(Tensor::from_data(TensorData::new(values, shape), device))
}

/// The trunk's input from camera images on `[-1, 1]`.
///
/// # Shapes
/// `images: [B, 3, H, W]` -> `[B, 3, 256, 256]` (CLIP), `[B, 3, H, W]` (MobileNetV2).
pub fn trunk_input(encoder: SemanticEncoder, images: Tensor<4>) -> Tensor<4> {
    match encoder {
        SemanticEncoder::Clip => clip_input(images),
        SemanticEncoder::MobileNetV2 { .. } => normalize_signed(images),
    }
}

/// Every camera of `observation`, by index: what the keyframe network reads.
pub fn all_cameras(observation: &Observation) -> Vec<usize> {
    (0..observation.cameras.len()).collect()
}

/// The frozen trunk's maps of camera images on `[-1, 1]`, through the preprocessing of `model`'s
/// own encoder: what the semantic projection reads. Run it on a backend without autodiff (the
/// trunk then stays in eval mode, as the authors run it).
///
/// # Shapes
/// `images: [B * cameras, 3, H, W]` -> `[B * cameras, C, h, w]`.
pub fn camera_maps(
    model: &impl SemanticNetwork,
    images: Tensor<4>,
) -> Result<Tensor<4>, ModelError> {
    let encoder = model.semantic_encoder().ok_or_else(|| ModelError::Config {
        field: "semantic_encoder".into(),
        value: "null".into(),
        reason: "this network has no semantic trunk to run".into(),
    })?;
    model.semantic_maps(trunk_input(encoder, images))
}

//! The frozen semantic trunk's maps of every training sample, computed once before the first step,
//! for keyframe and dense training alike. The trunk is frozen and runs in eval mode, and neither
//! the SE(3) perturbation (which moves the points, not the pixels) nor anything else in training
//! changes the images it sees, except colour drop, which blanks them: so each sample has one map of
//! its cameras, and all share the map of blank images; a step only gathers them. Only the
//! projection after the trunk trains.

use super::error::TrainError;
use crate::data::Observation;
use crate::model::ModelError;
use crate::model::semantic::{PixelTaps, SemanticNetwork};
use crate::policy::semantic_input::{camera_images, camera_maps};
use burn::prelude::*;

/// One cloud of a batch, as the cache reads it.
pub struct CachedCloud<'a> {
    /// Its sample (the order of the frames the cache was made from).
    pub sample: usize,
    /// Whether colour drop blanked its images.
    pub blank: bool,
    /// Its points' pixels: the camera's position among the sample's cameras, and the pixel index.
    pub pixels: &'a [(u8, u32)],
}

/// Every sample's maps, as flat `[cameras, C, h, w]` arrays.
pub struct SemanticCache {
    /// Per sample: the maps of its cameras.
    maps: Vec<Vec<f32>>,
    /// The maps of blank images (colour drop), the same for every sample.
    blank: Vec<f32>,
    /// `[cameras, C, h, w]`.
    shape: [usize; 4],
    /// The cameras' `[H, W]`.
    image: [usize; 2],
}

impl SemanticCache {
    /// Runs `model`'s trunk (on a backend without autodiff, so in eval mode) on every sample's
    /// frame and cameras (indices into its camera list) of `frames`, and once on blank images.
    /// Every sample's cameras must agree in number and size.
    pub fn new<'a>(
        model: &impl SemanticNetwork,
        frames: impl ExactSizeIterator<Item = (&'a Observation, Vec<usize>)>,
        device: &Device,
    ) -> Result<Self, TrainError> {
        let mut maps = Vec::with_capacity(frames.len());
        let mut layout: Option<([usize; 4], [usize; 2])> = None;
        let mut blank = Vec::new();
        for (i, (observation, cameras)) in frames.enumerate() {
            let images = camera_images(observation, &cameras, false, device)?; // [cameras, 3, H, W]
            let [_, _, height, width] = images.dims();
            let map = camera_maps(model, images)?; // [cameras, C, h, w]
            let this = (map.dims(), [height, width]);
            let first = *layout.get_or_insert(this);
            if first != this {
                return Err(TrainError::Model(ModelError::Config {
                    field: format!("sample {i} ({})", observation.label),
                    value: format!("cameras and maps {this:?}"),
                    reason: format!("the first sample has {first:?}"),
                }));
            }
            maps.push(read_back(map)?);
            if blank.is_empty() {
                let images = camera_images(observation, &cameras, true, device)?;
                blank = read_back(camera_maps(model, images)?)?;
            }
        }
        let (shape, image) = layout.ok_or(TrainError::NoSamples)?;
        Ok(Self { maps, blank, shape, image })
    }

    /// A batch's maps, `[B * cameras, C, h, w]` on `device`, and the taps of its points' pixels.
    pub fn batch(
        &self,
        clouds: &[CachedCloud<'_>],
        device: &Device,
    ) -> Result<(Tensor<4>, PixelTaps), ModelError> {
        let [cameras, c, h, w] = self.shape;
        let values: Vec<f32> = clouds
            .iter()
            .flat_map(|e| {
                let maps = if e.blank { &self.blank } else { &self.maps[e.sample] };
                maps.iter().copied()
            })
            .collect();
        let b = clouds.len();
        let maps = Tensor::from_data(TensorData::new(values, [b * cameras, c, h, w]), device);
        let pixels: Vec<(u8, u32)> = clouds.iter().flat_map(|e| e.pixels.iter().copied()).collect();
        let taps = PixelTaps::new(&pixels, b, cameras, self.image, [h, w])?;
        Ok((maps, taps))
    }
}

/// A map's values, read back from the device.
fn read_back(map: Tensor<4>) -> Result<Vec<f32>, TrainError> {
    map.into_data().try_to_vec::<f32>().map_err(|e| {
        TrainError::Model(ModelError::Config {
            field: "semantic maps".into(),
            value: format!("{e:?}"),
            reason: "could not be read back".into(),
        })
    })
}

//! Where each point's pixel lies in the semantic map: the four bilinear taps, and their weights, of
//! torchvision's resize (`align_corners=False`) from the map's `h x w` to the camera image's
//! `H x W`, taken at the points' pixels only. The authors upsample the whole projected map to the
//! image and then gather the sampled pixels (their steps 7 and 10-11); reading each point's four
//! taps gives the same values (bilinear interpolation is one weighted sum per output pixel) at a
//! fraction of the work, which is what makes the branch cheap enough to train on a CPU.

use crate::model::ModelError;
use burn::prelude::*;

/// A camera image's pixel: the camera's index among the images, and the row-major pixel index
/// (the cloud's `PointCloud::pixel`).
pub type Pixel = (u8, u32);

/// The pixels of flat indices into a batch's stacked camera images, `camera * H * W + row * W +
/// column` (the authors' `sample_index`); fails, naming the index, on one outside the `cameras`
/// images of `[H, W]`.
pub fn pixels_from_flat(
    indices: &[i64],
    cameras: usize,
    [height, width]: [usize; 2],
) -> Result<Vec<Pixel>, ModelError> {
    let per_camera = height * width;
    indices
        .iter()
        .map(|&i| {
            let flat = usize::try_from(i).ok().filter(|&i| i < cameras * per_camera);
            let camera = flat.and_then(|f| u8::try_from(f / per_camera).ok());
            match (flat, camera) {
                (Some(f), Some(camera)) => Ok((camera, (f % per_camera) as u32)),
                _ => Err(ModelError::Config {
                    field: "sample_index".into(),
                    value: i.to_string(),
                    reason: format!("outside the {cameras} images of {height} x {width}"),
                }),
            }
        })
        .collect()
}

/// The bilinear taps of a batch's points in their maps.
#[derive(Clone, Debug, PartialEq)]
pub struct PixelTaps {
    /// Clouds in the batch (`B`).
    pub batch: usize,
    /// Points per cloud (`N`).
    pub points: usize,
    /// Maps per cloud, one per camera.
    pub cameras: usize,
    /// The map's `[h, w]`.
    pub map: [usize; 2],
    /// `[B * N * 4]` positions in the batch's maps flattened to `[B * cameras * h * w]`.
    pub index: Vec<i32>,
    /// `[B * N * 4]` the taps' weights, summing to 1 per point.
    pub weight: Vec<f32>,
}

/// torchvision's source coordinate of output `dst` when resizing `from` -> `to` samples
/// (`align_corners=False`): the two neighbours and the upper one's weight.
fn source(dst: usize, from: usize, to: usize) -> (usize, usize, f32) {
    let scale = from as f32 / to as f32;
    let src = (scale * (dst as f32 + 0.5) - 0.5).max(0.0);
    let low = (src as usize).min(from - 1);
    let high = (low + 1).min(from - 1);
    (low, high, src - low as f32)
}

impl PixelTaps {
    /// The taps of `pixels` (`[B * N]`, cloud by cloud) in maps of `map = [h, w]`, each resized to
    /// the cameras' `image = [H, W]`, with `cameras` maps per cloud. Fails on a pixel outside the
    /// image or a camera beyond `cameras`.
    ///
    /// # Shapes
    /// `pixels: [B * N]` -> `index`, `weight`: `[B * N * 4]`.
    pub fn new(
        pixels: &[Pixel],
        batch: usize,
        cameras: usize,
        image: [usize; 2],
        map: [usize; 2],
    ) -> Result<Self, ModelError> {
        let [height, width] = image;
        let [h, w] = map;
        if batch == 0 || !pixels.len().is_multiple_of(batch) || h == 0 || w == 0 {
            return Err(ModelError::InputShape {
                field: "semantic pixels".into(),
                got: pixels.len(),
                expected: batch.max(1),
                shape: format!("a multiple of it, [B * N], over maps of {h} x {w}"),
            });
        }
        let points = pixels.len() / batch;
        let mut index = Vec::with_capacity(4 * pixels.len());
        let mut weight = Vec::with_capacity(4 * pixels.len());
        for (i, &(camera, pixel)) in pixels.iter().enumerate() {
            let (camera, pixel) = (camera as usize, pixel as usize);
            if camera >= cameras || pixel >= height * width {
                return Err(ModelError::Config {
                    field: "semantic pixels".into(),
                    value: format!("point {i}: camera {camera}, pixel {pixel}"),
                    reason: format!("the images are {cameras} of {height} x {width}"),
                });
            }
            let (y0, y1, ly) = source(pixel / width, h, height);
            let (x0, x1, lx) = source(pixel % width, w, width);
            let base = ((i / points) * cameras + camera) * h;
            for (y, wy) in [(y0, 1.0 - ly), (y1, ly)] {
                for (x, wx) in [(x0, 1.0 - lx), (x1, lx)] {
                    index.push(((base + y) * w + x) as i32);
                    weight.push(wy * wx);
                }
            }
        }
        Ok(Self { batch, points, cameras, map, index, weight })
    }

    /// The taps as tensors on `device`.
    pub fn to_device(&self, device: &Device) -> TapTensors {
        let taps = self.index.len();
        TapTensors {
            index: Tensor::from_data(TensorData::new(self.index.clone(), [taps]), device),
            weight: Tensor::from_data(
                TensorData::new(self.weight.clone(), [1, self.batch, self.points, 4]),
                device,
            ),
            maps: self.batch * self.cameras,
            map: self.map,
        }
    }
}

/// [`PixelTaps`] on a device.
#[derive(Clone, Debug)]
pub struct TapTensors {
    /// `[B * N * 4]` positions in the flattened maps.
    pub index: Tensor<1, Int>,
    /// `[1, B, N, 4]` their weights.
    pub weight: Tensor<4>,
    /// Maps in the batch (`B * cameras`).
    pub maps: usize,
    /// The map's `[h, w]`.
    pub map: [usize; 2],
}

impl TapTensors {
    /// Each point's value of the maps, bilinearly read at its pixel.
    ///
    /// # Shapes
    /// `maps: [B * cameras, S, h, w]` -> `[B, S, N]`.
    pub fn read(&self, maps: Tensor<4>) -> Tensor<3> {
        let [count, s, h, w] = maps.dims();
        let [_, b, n, _] = self.weight.dims();
        let flat = maps.swap_dims(0, 1).reshape([s, count * h * w]); // [S, B * cameras * h * w]
        let taps = flat.select(1, self.index.clone()).reshape([s, b, n, 4]); // [S, B, N, 4]
        let points = (taps * self.weight.clone()).sum_dim(3).reshape([s, b, n]); // [S, B, N]
        points.swap_dims(0, 1) // [B, S, N]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taps_follow_torchvisions_source_coordinates() {
        // 8 -> 128: scale 1/16. Row 0 clamps to map row 0; row 8 sits at 0.03125 between 0 and 1;
        // the last row clamps its upper neighbour to 7.
        assert_eq!(source(0, 8, 128), (0, 1, 0.0));
        assert_eq!(source(8, 8, 128), (0, 1, 0.03125));
        assert_eq!(source(127, 8, 128), (7, 7, 0.46875));
        let taps = PixelTaps::new(&[(0, 0), (1, 8 * 128 + 127)], 1, 2, [128, 128], [8, 8]).unwrap();
        assert_eq!(taps.index[..4], [0, 1, 8, 9]);
        assert_eq!(taps.weight[..4], [1.0, 0.0, 0.0, 0.0]);
        // Camera 1 starts at row 64 of the flattened maps; (row 8, column 127).
        assert_eq!(taps.index[4..], [64 + 7, 64 + 7, 64 + 15, 64 + 15]);
        let sum: f32 = taps.weight[4..].iter().sum();
        assert!((sum - 1.0).abs() < 1e-6, "{sum}");
    }

    #[test]
    fn reading_the_taps_equals_resizing_the_maps_and_gathering_the_pixels() {
        use crate::model::semantic::resize::bilinear_resize;
        use burn::tensor::Distribution;
        let device = Device::flex();
        let (batch, cameras, side, channels) = (2, 3, 128, 5);
        // Every pixel once per cloud, in a scrambled order, for maps of 16 and 64 (MobileNetV2's
        // blocks 6 and 3 at 128 pixels) and 8 (CLIP's layer 4).
        let per_cloud = cameras * side * side;
        let pixels: Vec<Pixel> = (0..batch * per_cloud)
            .map(|i| {
                let j = (i % per_cloud * 7919 + i / per_cloud) % per_cloud;
                ((j / (side * side)) as u8, (j % (side * side)) as u32)
            })
            .collect();
        for map in [8, 16, 64] {
            let shape = [batch * cameras, channels, map, map];
            let maps = Tensor::<4>::random(shape, Distribution::Normal(0.0, 1.0), &device);
            let taps = PixelTaps::new(&pixels, batch, cameras, [side, side], [map, map]).unwrap();
            let read = taps.to_device(&device).read(maps.clone()); // [B, C, N]
            let read = read.into_data().try_to_vec::<f32>().unwrap();
            let full = bilinear_resize(maps, side).into_data().try_to_vec::<f32>().unwrap();
            let n = per_cloud;
            let mut error = 0.0f32;
            for (i, &(camera, pixel)) in pixels.iter().enumerate() {
                let (b, point) = (i / n, i % n);
                for c in 0..channels {
                    let image = b * cameras + camera as usize;
                    let want = full[(image * channels + c) * side * side + pixel as usize];
                    let got = read[(b * channels + c) * n + point];
                    error = error.max((want - got).abs());
                }
            }
            assert!(error < 1e-5, "maps of {map}: {error:e}");
        }
    }

    #[test]
    fn flat_indices_split_into_camera_and_pixel() {
        let pixels = pixels_from_flat(&[0, 17, 16 * 2 + 5], 3, [4, 4]).unwrap();
        assert_eq!(pixels, [(0, 0), (1, 1), (2, 5)]);
        let error = pixels_from_flat(&[48], 3, [4, 4]).unwrap_err().to_string();
        assert!(error.contains("sample_index") && error.contains("48"), "{error}");
        assert!(pixels_from_flat(&[-1], 3, [4, 4]).is_err());
    }

    #[test]
    fn a_pixel_outside_the_images_is_refused() {
        let error = PixelTaps::new(&[(2, 0)], 1, 2, [4, 4], [2, 2]).unwrap_err().to_string();
        assert!(error.contains("camera 2"), "{error}");
        assert!(PixelTaps::new(&[(0, 16)], 1, 1, [4, 4], [2, 2]).is_err());
    }
}

//! The point features the encoder's stem reads: the colour embedding, the proprioception's (keyframe
//! control) and, for a network with `point_normals`, the embedding of each point's surface normal
//! with the harmonics of its azimuth.

use super::activation::Activation;
use super::dense::DenseBlock;
use super::input::NetworkInput;
use super::sgrv2::RGB_CHANNELS;
use super::trace::Trace;
use burn::prelude::*;
use serde::{Deserialize, Serialize};

/// Surface-normal embedding width, for a network with `point_normals`.
// NOTE: the authors' input is position and colour. A 5 cm cube gets about 8 of 1,024 sampled
// points, and the network did not learn to read its yaw from their positions in 3,000-12,000 steps
// (docs/studies/rotation.md, sections 7-17); the normal, read from the full-resolution depth
// image at each point's pixel, shows the turn of a cube's side faces at 5 of those 8 points
// (`sgrv2 study yaw-cue`: 3.3 degrees median error from the normals alone).
pub const NORMAL_CHANNELS: usize = 32;

/// How a network with `point_normals` reads each point's normal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum NormalEncoding {
    /// The normal's three components.
    #[serde(rename = "raw")]
    Raw,
    /// The normal with the 2nd and 4th harmonics of its azimuth ([`normal_harmonics`]).
    #[serde(rename = "harmonics")]
    Harmonics,
}

impl NormalEncoding {
    /// Values per point the embedding reads.
    pub fn features(self) -> usize {
        match self {
            Self::Raw => 3,
            Self::Harmonics => 7,
        }
    }

    /// The encoding's name, as [`Self::from_name`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Raw => "raw",
            Self::Harmonics => "harmonics",
        }
    }

    /// The encoding by its name (`raw` or `harmonics`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "raw" => Some(Self::Raw),
            "harmonics" => Some(Self::Harmonics),
            _ => None,
        }
    }

    /// The values the embedding reads.
    ///
    /// # Shapes
    /// `normal: [B, N, 3]` -> `[B, N, self.features()]`.
    pub fn encode(self, normal: Tensor<3>) -> Tensor<3> {
        match self {
            Self::Raw => normal,
            Self::Harmonics => normal_harmonics(normal),
        }
    }
}

/// The point-wise embedding of the surface normals, for a network with `point_normals`.
pub fn normal_embedding(
    point_normals: Option<NormalEncoding>,
    device: &Device,
) -> Option<DenseBlock> {
    point_normals.map(|encoding| {
        DenseBlock::new(encoding.features(), NORMAL_CHANNELS, Activation::Identity, device)
    })
}

/// The normal `n` with the 2nd and 4th harmonics of its azimuth `phi`, scaled by the horizontal
/// length `r`: `[nx, ny, nz, r^2 cos 2phi, r^2 sin 2phi, r^4 cos 4phi, r^4 sin 4phi]`, as powers of
/// `nx + i ny`.
// NOTE: not the authors' (they have no normals). A cube's yaw label folds every 90 degrees and a
// gripper's every 180; as a function of the raw normal that label turns four times round the
// circle, which a linear read cannot follow. The harmonics make it linear: the logit of the bin at
// angle a can be `cos 4(phi - a)`. Neither encoding alone made the yaw learned in 3,000 steps (the
// block's own points read it as often as the rest: 36 % against 35-40 % within 10 degrees, `study
// yaw-probe`); with each point's yaw frame (`super::yaw_frames`) they do, and the shipped cube
// models read the harmonics (docs/studies/rotation.md, section 18).
///
/// # Shapes
/// `normal: [B, N, 3]` -> `[B, N, 7]`.
pub fn normal_harmonics(normal: Tensor<3>) -> Tensor<3> {
    let x = normal.clone().narrow(2, 0, 1);
    let y = normal.clone().narrow(2, 1, 1);
    let cos2 = x.clone() * x.clone() - y.clone() * y.clone(); // [B, N, 1]
    let sin2 = x * y * 2.0;
    let cos4 = cos2.clone() * cos2.clone() - sin2.clone() * sin2.clone();
    let sin4 = cos2.clone() * sin2.clone() * 2.0;
    Tensor::cat(vec![normal, cos2, sin2, cos4, sin4], 2)
}

/// The channels of the point features the stem reads: the colour embedding, `extra` (the
/// proprioception's, 0 for dense control) and the normals', when the network has them.
pub fn stem_channels(extra: usize, point_normals: Option<NormalEncoding>) -> usize {
    RGB_CHANNELS + extra + if point_normals.is_some() { NORMAL_CHANNELS } else { 0 }
}

/// The point features `[B, C, N]` from the point-wise embeddings `parts` (`[B, N, C_i]` each),
/// the normals' appended when the network has them.
///
/// # Shapes
/// `parts: [B, N, C_i]`, `input.normal: [B, N, 3]` -> `[B, sum C_i (+ 32), N]`.
pub fn point_features(
    mut parts: Vec<Tensor<3>>,
    normals: Option<(NormalEncoding, &DenseBlock)>,
    input: &NetworkInput,
    trace: &mut Trace,
) -> Tensor<3> {
    if let (Some((encoding, embed)), Some(normal)) = (normals, &input.normal) {
        let normal = embed.forward(encoding.encode(normal.clone())); // [B, N, 32]
        trace.record("normal_emb".into(), &normal);
        parts.push(normal);
    }
    Tensor::cat(parts, 2).swap_dims(1, 2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{BatchArrays, ModelError, SgrV2Config};
    use rand::{Rng, SeedableRng};

    #[test]
    fn a_network_with_normals_needs_them_and_reads_them() {
        let device = Device::flex();
        let mut config = SgrV2Config::tiny();
        config.point_normals = Some(NormalEncoding::Harmonics);
        let model = config.init(&device);
        let n = 256;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut draw =
            |len: usize| -> Vec<f32> { (0..len).map(|_| rng.random_range(-0.9..0.9)).collect() };
        let (xyz, rgb, normal, other) = (draw(3 * n), draw(3 * n), draw(3 * n), draw(3 * n));
        let proprio = [1.0, 0.04, 0.04, 0.5];
        let without = BatchArrays::cloud(&xyz, &rgb, None, &proprio);
        let err = NetworkInput::from_arrays(&config, &without, &device).unwrap_err();
        assert!(matches!(err, ModelError::NormalsMissing), "{err}");
        let short = BatchArrays::cloud(&xyz, &rgb, Some(&normal[..9]), &proprio);
        assert!(NetworkInput::from_arrays(&config, &short, &device).is_err());
        let run = |normal: &[f32]| {
            let arrays = BatchArrays::cloud(&xyz, &rgb, Some(normal), &proprio);
            let input = NetworkInput::from_arrays(&config, &arrays, &device).unwrap();
            model.forward(&input).point_targets.into_data().try_to_vec::<f32>().unwrap()
        };
        let (a, b) = (run(&normal), run(&other));
        assert!(a.iter().zip(&b).any(|(x, y)| (x - y).abs() > 1e-6), "the normals are not read");
        // A network without them ignores the normals it is given.
        let plain = SgrV2Config::tiny();
        let arrays = BatchArrays::cloud(&xyz, &rgb, Some(&normal), &proprio);
        assert!(NetworkInput::from_arrays(&plain, &arrays, &device).unwrap().normal.is_none());
    }

    #[test]
    fn the_harmonics_repeat_every_quarter_and_half_turn() {
        let device = Device::flex();
        let normal_at = |degrees: f64, z: f64| {
            let (s, c) = degrees.to_radians().sin_cos();
            let r = (1.0 - z * z).sqrt();
            [(c * r) as f32, (s * r) as f32, z as f32]
        };
        let normals: Vec<f32> = [(20.0, 0.0), (110.0, 0.0), (200.0, 0.0), (20.0, 0.6), (0.0, 1.0)]
            .iter()
            .flat_map(|&(a, z)| normal_at(a, z))
            .collect();
        let t = Tensor::<3>::from_data(TensorData::new(normals, [1, 5, 3]), &device);
        let h: Vec<f32> = normal_harmonics(t).into_data().try_to_vec::<f32>().unwrap();
        let k = NormalEncoding::Harmonics.features();
        let row = |i: usize| &h[i * k..(i + 1) * k];
        let close = |a: f32, b: f64| (f64::from(a) - b).abs() < 1e-5;
        // 20 degrees: cos 40, sin 40, cos 80, sin 80.
        let expected = [40f64.to_radians().cos(), 40f64.to_radians().sin()];
        assert!(close(row(0)[3], expected[0]) && close(row(0)[4], expected[1]), "{:?}", row(0));
        assert!(close(row(0)[5], 80f64.to_radians().cos()), "{:?}", row(0));
        // A quarter turn keeps the 4th harmonic and flips the 2nd; a half turn keeps both.
        for k in 3..5 {
            assert!(close(row(1)[k], -f64::from(row(0)[k])), "{:?}", row(1));
            assert!(close(row(2)[k], f64::from(row(0)[k])), "{:?}", row(2));
        }
        for k in 5..7 {
            assert!(close(row(1)[k], f64::from(row(0)[k])), "{:?}", row(1));
        }
        // A tilted normal's harmonics shrink with its horizontal length; an upright one has none.
        assert!(close(row(3)[5], 0.8f64.powi(4) * 80f64.to_radians().cos()), "{:?}", row(3));
        assert!(row(4)[3..].iter().all(|v| v.abs() < 1e-6), "{:?}", row(4));
    }
}

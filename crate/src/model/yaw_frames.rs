//! Each point's own yaw frame, from its surface normal (a network with `point_normals`): a point on
//! a vertical face predicts relative to the azimuth of its normal, and its prediction is turned back
//! into the world frame before the aggregation and the dense loss; a point on a level surface
//! predicts in the world frame.
//! - `point_yaw_frame_degrees`: the rotation's z-axis bins, the azimuth folded into the period. The
//!   z Euler angle is applied last, so a turn of the world about the vertical moves it, and its bins,
//!   by exactly that turn.
//! - `point_yaw_frame_degrees` in dense control: the continuous turn's component about the
//!   gripper's axis gains the point's frame yaw times a gain the point predicts.
//! - `point_offset_frame`: the horizontal part of the translation offset, the azimuth unfolded (the
//!   normal points out of its face, so a face's own frame has no symmetry to fold).
// NOTE: not the authors'. It is the rotation's counterpart of SGRv2's relative position: the points
// on a cube's side faces, whose normals' azimuths folded into 90 degrees are the cube's yaw, then
// share one relative target whatever the cube's turn, so they need not read the turn from their
// features. Without it the network did not learn a 5 cm cube's yaw in 3,000-12,000 steps, with or
// without normals among its inputs (docs/studies/rotation.md, sections 7-18).

use burn::prelude::*;

/// A normal whose horizontal length is at least this lies on a vertical face (about 30 degrees from
/// horizontal at most) and has a frame of its own.
pub const FRAME_MIN_HORIZONTAL: f32 = 0.85;

/// A point's yaw frame in degrees: the azimuth of its normal `n` folded into
/// `[-period / 2, period / 2)`, or `None` for a point on a level surface or without a normal.
pub fn frame_yaw_degrees(n: &[f32], period_degrees: f64) -> Option<f64> {
    let horizontal = (n[0] * n[0] + n[1] * n[1]).sqrt();
    if horizontal < FRAME_MIN_HORIZONTAL {
        return None;
    }
    let azimuth = f64::from(n[1]).atan2(f64::from(n[0])).to_degrees();
    Some((azimuth + period_degrees / 2.0).rem_euclid(period_degrees) - period_degrees / 2.0)
}

/// Each point's frame turn in rotation bins: [`frame_yaw_degrees`] rounded to a bin of
/// `360 / bins` degrees; 0 for a point without a frame.
///
/// # Shapes
/// `normal: [N * 3]` -> `[N]`.
pub fn frame_shifts(normal: &[f32], period_degrees: f64, bins: usize) -> Vec<i64> {
    let resolution = 360.0 / bins as f64;
    normal
        .chunks_exact(3)
        .map(|n| {
            frame_yaw_degrees(n, period_degrees).map_or(0, |y| (y / resolution).round() as i64)
        })
        .collect()
}

/// Each point's frame yaw in degrees ([`frame_yaw_degrees`]; 0 for a point without a frame), the
/// frame of dense control's continuous turn ([`turns_to_world`]).
///
/// # Shapes
/// `normal: [N * 3]` -> `[N]`.
pub fn frame_yaws(normal: &[f32], period_degrees: f64) -> Vec<f32> {
    normal
        .chunks_exact(3)
        .map(|n| frame_yaw_degrees(n, period_degrees).unwrap_or(0.0) as f32)
        .collect()
}

/// Dense control's per-point turns with their frame: the z component (the turn about the
/// gripper's axis, vertical when it points down) gains `gain * yaw`, the point's frame yaw in the
/// rotation unit (degrees) times a gain the point predicts; x and y stay. A cube's side-face
/// points share one gain whatever its turn: the step's share of the turn left, which a point reads
/// from how far it lies from the gripper.
///
/// # Shapes
/// `rotations: [B, N, 3]`, `gain: [B, N, 1]`, `yaws: [B, N, 1]` -> `[B, N, 3]`.
pub fn turns_to_world(rotations: Tensor<3>, gain: Tensor<3>, yaws: Tensor<3>) -> Tensor<3> {
    let xy = rotations.clone().narrow(2, 0, 2);
    let z = rotations.narrow(2, 2, 1) + gain * yaws;
    Tensor::cat(vec![xy, z], 2)
}

/// The frames a forward pass turns the points' predictions from (none: the world's).
#[derive(Clone, Copy, Debug, Default)]
pub struct PointFrames<'a> {
    /// `[B, N, bins]` the gather index of the z-axis rotation bins ([`world_index`]).
    pub yaw: Option<&'a Tensor<3, Int>>,
    /// `[B, N, 2]` the cosine and sine of the offsets' turn ([`offset_turns`]).
    pub offset: Option<&'a Tensor<3>>,
}

/// Each point's offset-frame turn as its cosine and sine: the azimuth of its normal, or no turn
/// (`[1, 0]`) for a point on a level surface or without a normal.
///
/// # Shapes
/// `normal: [N * 3]` -> `[N * 2]`.
pub fn offset_turns(normal: &[f32]) -> Vec<f32> {
    normal
        .chunks_exact(3)
        .flat_map(|n| {
            let horizontal = (n[0] * n[0] + n[1] * n[1]).sqrt();
            if horizontal < FRAME_MIN_HORIZONTAL {
                [1.0, 0.0]
            } else {
                [n[0] / horizontal, n[1] / horizontal]
            }
        })
        .collect()
}

/// The points' offsets turned from their frames into the world's: `x' = c x - s y`,
/// `y' = s x + c y`, `z' = z`.
///
/// # Shapes
/// `offset: [B, N, 3]`, `turns: [B, N, 2]` (cosine, sine) -> `[B, N, 3]`.
pub fn offsets_to_world(offset: Tensor<3>, turns: Tensor<3>) -> Tensor<3> {
    let axis = |t: &Tensor<3>, i: usize| t.clone().narrow(2, i, 1);
    let (x, y, z) = (axis(&offset, 0), axis(&offset, 1), axis(&offset, 2));
    let (c, s) = (axis(&turns, 0), axis(&turns, 1));
    let world_x = c.clone() * x.clone() - s.clone() * y.clone();
    let world_y = s * x + c * y;
    Tensor::cat(vec![world_x, world_y, z], 2)
}

/// The gather index that turns per-point distributions from their frames into the world's: world
/// bin `k` of a point turned by `s` bins reads its own bin `k - s` (modulo `bins`).
///
/// # Shapes
/// `shifts: [B * N]` -> `[B * N * bins]` (row-major `[B, N, bins]`).
pub fn world_index(shifts: &[i64], bins: usize) -> Vec<i32> {
    let m = bins as i64;
    shifts.iter().flat_map(|&s| (0..m).map(move |k| (k - s).rem_euclid(m) as i32)).collect()
}

/// The per-point distributions in the world frame.
///
/// # Shapes
/// `probs: [B, N, bins]`, `index: [B, N, bins]` -> `[B, N, bins]`.
pub fn to_world_frame(probs: Tensor<3>, index: Tensor<3, Int>) -> Tensor<3> {
    probs.gather(2, index)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cubes_four_faces_share_one_frame_and_level_points_keep_the_worlds() {
        let face = |degrees: f64| {
            let (s, c) = degrees.to_radians().sin_cos();
            [c as f32, s as f32, 0.0]
        };
        let normal: Vec<f32> =
            [face(20.0), face(110.0), face(-160.0), face(-70.0), [0.3, 0.0, 0.95], [0.0; 3]]
                .into_iter()
                .flatten()
                .collect();
        assert_eq!(frame_shifts(&normal, 90.0, 72), vec![4, 4, 4, 4, 0, 0]);
        // Over a whole turn each face keeps its own azimuth.
        assert_eq!(frame_shifts(&normal, 360.0, 72)[..4], [4, 22, -32, -14]);
    }

    #[test]
    fn a_dense_turn_gains_its_frame_yaw_about_the_axis_alone() {
        let device = Device::flex();
        let face = |degrees: f64| {
            let (s, c) = degrees.to_radians().sin_cos();
            [c as f32, s as f32, 0.0]
        };
        // Two faces of one cube turned by 20 degrees, a face at 130 (folded: 40), a level point.
        let normal: Vec<f32> = [face(20.0), face(-70.0), face(130.0), [0.0, 0.1, 0.99]]
            .into_iter()
            .flatten()
            .collect();
        let yaws = frame_yaws(&normal, 90.0);
        let expected = [20.0, 20.0, 40.0, 0.0];
        for (y, e) in yaws.iter().zip(expected) {
            assert!((y - e).abs() < 1e-4, "{yaws:?}");
        }
        let tensor =
            |v: Vec<f32>, c: usize| Tensor::<3>::from_data(TensorData::new(v, [1, 4, c]), &device);
        let rotations = tensor([1.0f32, -2.0, 0.5].repeat(4), 3);
        let gain = tensor(vec![0.1, 0.1, -0.2, 3.0], 1);
        let turned: Vec<f32> =
            turns_to_world(rotations, gain, tensor(yaws, 1)).into_data().try_to_vec().unwrap();
        let z = [0.5 + 2.0, 0.5 + 2.0, 0.5 - 8.0, 0.5];
        for (p, t) in turned.chunks(3).enumerate() {
            assert!((t[0] - 1.0).abs() < 1e-6 && (t[1] + 2.0).abs() < 1e-6, "{turned:?}");
            assert!((t[2] - z[p]).abs() < 1e-5, "point {p}: {t:?} vs z {}", z[p]);
        }
    }

    #[test]
    fn an_offset_turns_with_its_points_normal_and_level_points_keep_the_worlds() {
        let device = Device::flex();
        // A face looking along +y (a quarter turn), one looking along -x, a level point.
        let normal = [0.0, 1.0, 0.0, -2.0, 0.0, 0.0, 0.1, 0.0, 0.99];
        let turns = offset_turns(&normal);
        assert_eq!(turns, vec![0.0, 1.0, -1.0, 0.0, 1.0, 0.0]);
        // Each point's offset "0.1 along my normal, 0.2 up".
        let offset = Tensor::<3>::from_data(
            TensorData::new([0.1f32, 0.0, 0.2].repeat(3), [1, 3, 3]),
            &device,
        );
        let turns = Tensor::<3>::from_data(TensorData::new(turns, [1, 3, 2]), &device);
        let world: Vec<f32> = offsets_to_world(offset, turns).into_data().try_to_vec().unwrap();
        let expected = [0.0, 0.1, 0.2, -0.1, 0.0, 0.2, 0.1, 0.0, 0.2];
        for (w, e) in world.iter().zip(expected) {
            assert!((w - e).abs() < 1e-6, "{world:?}");
        }
    }

    #[test]
    fn a_network_turns_each_points_offset_by_its_frame() {
        use crate::model::point_features::NormalEncoding;
        use crate::model::{BatchArrays, NetworkInput, SgrV2Config};
        let device = Device::flex();
        let mut config = SgrV2Config::tiny();
        config.point_normals = Some(NormalEncoding::Harmonics);
        let model = config.init(&device);
        let n = 256;
        let xyz: Vec<f32> =
            (0..3 * n).map(|i| ((i * 37 % 101) as f32 / 101.0 - 0.5) * 0.6).collect();
        let rgb = vec![0.2f32; 3 * n];
        // Every other point on a vertical face looking along (i degrees); the rest level.
        let normal: Vec<f32> = (0..n)
            .flat_map(|i| {
                let (s, c) = (i as f32).to_radians().sin_cos();
                if i % 2 == 0 { [c, s, 0.0] } else { [0.0, 0.0, 1.0] }
            })
            .collect();
        let arrays = BatchArrays::cloud(&xyz, &rgb, Some(&normal), &[1.0, 0.04, 0.04, 1.0]);
        let offsets = |config: &SgrV2Config| -> Vec<f32> {
            let input = NetworkInput::from_arrays(config, &arrays, &device).unwrap();
            let targets: Vec<f32> =
                model.forward(&input).point_targets.into_data().try_to_vec().unwrap();
            targets.iter().zip(&xyz).map(|(t, p)| t - p).collect()
        };
        let world = offsets(&config);
        config.point_offset_frame = Some(true);
        let turned = offsets(&config);
        for (i, (w, t)) in world.chunks(3).zip(turned.chunks(3)).enumerate() {
            let (s, c) = if i % 2 == 0 { (i as f32).to_radians().sin_cos() } else { (0.0, 1.0) };
            let expected = [c * w[0] - s * w[1], s * w[0] + c * w[1], w[2]];
            for k in 0..3 {
                assert!((t[k] - expected[k]).abs() < 1e-5, "point {i}: {t:?} vs {expected:?}");
            }
        }
        assert!(world.iter().zip(&turned).any(|(a, b)| (a - b).abs() > 1e-3), "nothing turned");
    }

    #[test]
    fn the_world_index_turns_a_distribution_by_its_points_shift() {
        let device = Device::flex();
        let bins = 8;
        // Two points, each sure of its own bin 1; the second is turned by 3 bins, the third by -2.
        let mut probs = vec![0.0f32; 3 * bins];
        for p in 0..3 {
            probs[p * bins + 1] = 1.0;
        }
        let index = world_index(&[0, 3, -2], bins);
        let probs = Tensor::<3>::from_data(TensorData::new(probs, [1, 3, bins]), &device);
        let index = Tensor::<3, Int>::from_data(TensorData::new(index, [1, 3, bins]), &device);
        let world: Vec<f32> = to_world_frame(probs, index).into_data().try_to_vec().unwrap();
        let argmax = |p: usize| {
            (0..bins).max_by(|&a, &b| world[p * bins + a].total_cmp(&world[p * bins + b]))
        };
        assert_eq!([argmax(0), argmax(1), argmax(2)], [Some(1), Some(4), Some(7)]);
    }
}

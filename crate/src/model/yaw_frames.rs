//! Each point's own yaw frame, for a network with `point_yaw_frame_degrees` (and `point_normals`):
//! a point on a vertical face predicts the rotation's z-axis bins relative to the azimuth of its
//! surface normal, folded into the period, and its distribution is turned back into the world
//! frame before the aggregation and the dense loss; a point on a level surface predicts in the
//! world frame. The z Euler angle is applied last, so a turn of the world about the vertical moves
//! it, and its bins, by exactly that turn.
// NOTE: not the authors'. It is the rotation's counterpart of SGRv2's relative position: the points
// on a cube's side faces, whose normals' azimuths folded into 90 degrees are the cube's yaw, then
// share one relative target whatever the cube's turn, so they need not read the turn from their
// features. Without it the network did not learn a 5 cm cube's yaw in 3,000-12,000 steps, with or
// without normals among its inputs (docs/studies/rotation.md, sections 7-18).

use burn::prelude::*;

/// A normal whose horizontal length is at least this lies on a vertical face (about 30 degrees from
/// horizontal at most) and has a frame of its own.
pub const FRAME_MIN_HORIZONTAL: f32 = 0.85;

/// Each point's frame turn in rotation bins: the azimuth of its normal folded into
/// `[-period / 2, period / 2)` degrees and rounded to a bin of `360 / bins` degrees; 0 for a
/// point on a level surface or without a normal.
///
/// # Shapes
/// `normal: [N * 3]` -> `[N]`.
pub fn frame_shifts(normal: &[f32], period_degrees: f64, bins: usize) -> Vec<i64> {
    let resolution = 360.0 / bins as f64;
    normal
        .chunks_exact(3)
        .map(|n| {
            let horizontal = (n[0] * n[0] + n[1] * n[1]).sqrt();
            if horizontal < FRAME_MIN_HORIZONTAL {
                return 0;
            }
            let azimuth = f64::from(n[1]).atan2(f64::from(n[0])).to_degrees();
            let folded =
                (azimuth + period_degrees / 2.0).rem_euclid(period_degrees) - period_degrees / 2.0;
            (folded / resolution).round() as i64
        })
        .collect()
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

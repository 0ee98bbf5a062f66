//! The semantic branch made visible: every point's semantic features (the frozen trunk's map,
//! projected and read at the point's pixel) reduced to their first three principal components over
//! the cloud, each stretched to a colour channel. Points the trunk sees alike get alike colours.

use nalgebra::{DMatrix, SymmetricEigen};

/// Components kept, one per colour channel.
const COMPONENTS: usize = 3;

/// The colours of `points` points from their semantic features `features` (`[channels, points]`,
/// channel-major as the network holds them): the projections on the three leading principal axes,
/// each scaled from its lowest to its highest value over the cloud to 0-255, and each axis signed so
/// that its largest loading is positive (the same features give the same colours). Empty when there
/// are no features or fewer than two points.
pub fn principal_colours(features: &[f32], channels: usize, points: usize) -> Vec<[u8; 3]> {
    if channels == 0 || points < 2 || features.len() != channels * points {
        return Vec::new();
    }
    let mut centred =
        DMatrix::from_fn(points, channels, |p, c| f64::from(features[c * points + p]));
    let mean = centred.row_mean();
    for (c, mut column) in centred.column_iter_mut().enumerate() {
        column.add_scalar_mut(-mean[c]);
    }
    let covariance = centred.transpose() * &centred / (points - 1) as f64;
    let eigen = SymmetricEigen::new(covariance);
    let mut order: Vec<usize> = (0..channels).collect();
    order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
    let mut channels_out: [Vec<f64>; COMPONENTS] = std::array::from_fn(|_| vec![0.0; points]);
    for (k, out) in channels_out.iter_mut().enumerate() {
        let Some(&axis) = order.get(k) else { break };
        let mut v = eigen.eigenvectors.column(axis).into_owned();
        let largest = v.iter().copied().fold(0.0f64, |m, e| if e.abs() > m.abs() { e } else { m });
        if largest < 0.0 {
            v = -v;
        }
        let projected = &centred * v;
        let (lo, hi) = projected
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &e| (lo.min(e), hi.max(e)));
        let span = (hi - lo).max(1e-12);
        for (o, &e) in out.iter_mut().zip(projected.iter()) {
            *o = (e - lo) / span;
        }
    }
    (0..points)
        .map(|p| std::array::from_fn(|k| (channels_out[k][p] * 255.0).round() as u8))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Features of `points` points in two groups that differ along one channel.
    fn two_groups(points: usize) -> Vec<f32> {
        let channels = 4;
        let mut f = vec![0.0; channels * points];
        for p in 0..points {
            let group = if p < points / 2 { 1.0 } else { -1.0 };
            f[p] = group; // channel 0
            f[points + p] = 0.01 * (p % 3) as f32; // channel 1: small noise
        }
        f
    }

    #[test]
    fn two_groups_take_the_two_ends_of_the_first_channel() {
        let colours = principal_colours(&two_groups(10), 4, 10);
        assert_eq!(colours.len(), 10);
        let (a, b) = (colours[0][0], colours[9][0]);
        assert!(a.abs_diff(b) == 255, "the groups are {a} and {b} in red");
        assert!(colours[..5].iter().all(|c| c[0] == a) && colours[5..].iter().all(|c| c[0] == b));
    }

    #[test]
    fn permuting_the_points_permutes_their_colours() {
        let (channels, points) = (3, 7);
        let f: Vec<f32> = (0..channels * points).map(|i| ((i * 37) % 11) as f32 - 5.0).collect();
        let order = [3, 0, 6, 1, 5, 2, 4];
        let mut permuted = vec![0.0; f.len()];
        for c in 0..channels {
            for (to, &from) in order.iter().enumerate() {
                permuted[c * points + to] = f[c * points + from];
            }
        }
        let colours = principal_colours(&f, channels, points);
        let again = principal_colours(&permuted, channels, points);
        for (to, &from) in order.iter().enumerate() {
            // Equal up to the rounding of sums taken in another order.
            let close = (0..3).all(|k| again[to][k].abs_diff(colours[from][k]) <= 1);
            assert!(close, "point {from}: {:?} and {:?}", again[to], colours[from]);
        }
    }

    #[test]
    fn no_features_no_colours() {
        assert!(principal_colours(&[], 0, 0).is_empty());
        assert_eq!(principal_colours(&[1.0, 2.0, 3.0, 4.0], 2, 2).len(), 2);
        assert!(principal_colours(&[1.0, 2.0, 3.0], 2, 2).is_empty());
    }
}

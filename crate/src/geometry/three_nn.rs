//! Three nearest neighbours and inverse-distance weights, as the decoder's feature propagation uses
//! them (openpoints `three_nn` + `three_interpolate`): the 3 nearest coarse points by float32 squared
//! distance (lower index first on ties), `d = sqrt(d^2)`, weights `1 / (d + 1e-8)` normalized to sum 1.

use super::{Point, squared_distance};

/// The 3 nearest coarse points of every fine point.
#[derive(Clone, Debug, PartialEq)]
pub struct ThreeNearest {
    /// Indices into the coarse points, nearest first.
    pub indices: Vec<[u32; 3]>,
    /// Euclidean distances.
    pub distances: Vec<[f32; 3]>,
    /// Normalized inverse-distance weights, each row summing to 1.
    pub weights: Vec<[f32; 3]>,
}

/// For every fine point, its 3 nearest coarse points with interpolation weights.
///
/// With fewer than 3 coarse points the missing neighbours are index 0 at infinite distance, weight 0,
/// as in the kernel. The network always has at least 16 coarse points.
///
/// # Shapes
/// `fine: [N, 3]`, `coarse: [M, 3]` -> indices, distances and weights `[N, 3]`.
pub fn three_nearest(fine: &[Point], coarse: &[Point]) -> ThreeNearest {
    let mut out = ThreeNearest {
        indices: Vec::with_capacity(fine.len()),
        distances: Vec::with_capacity(fine.len()),
        weights: Vec::with_capacity(fine.len()),
    };
    for p in fine {
        let mut best = [f32::INFINITY; 3];
        let mut index = [0u32; 3];
        for (k, q) in coarse.iter().enumerate() {
            let d = squared_distance(p, q);
            if d < best[0] {
                best = [d, best[0], best[1]];
                index = [k as u32, index[0], index[1]];
            } else if d < best[1] {
                best = [best[0], d, best[1]];
                index = [index[0], k as u32, index[1]];
            } else if d < best[2] {
                best[2] = d;
                index[2] = k as u32;
            }
        }
        let distance = best.map(f32::sqrt);
        let recip = distance.map(|d| 1.0 / (d + 1e-8));
        let norm = recip[0] + recip[1] + recip[2];
        out.indices.push(index);
        out.distances.push(distance);
        out.weights.push(recip.map(|r| r / norm));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_first_with_inverse_distance_weights() {
        let coarse = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [3.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
        let r = three_nearest(&[[0.25, 0.0, 0.0]], &coarse);
        assert_eq!(r.indices, vec![[0, 1, 3]]);
        let d = r.distances[0];
        assert!((d[0] - 0.25).abs() < 1e-7 && (d[1] - 0.75).abs() < 1e-7);
        let w = r.weights[0];
        assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert!(w[0] > w[1] && w[1] > w[2]);
        // w0 / w1 = d1 / d0 = 3.
        assert!((w[0] / w[1] - 3.0).abs() < 1e-5);
    }

    #[test]
    fn ties_keep_the_lower_index_first() {
        let coarse = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]];
        let r = three_nearest(&[[0.0, 0.0, 0.0]], &coarse);
        assert_eq!(r.indices, vec![[0, 1, 2]]);
    }

    #[test]
    fn a_coincident_point_takes_almost_all_the_weight() {
        let coarse = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        let r = three_nearest(&[[1.0, 0.0, 0.0]], &coarse);
        assert_eq!(r.indices[0][0], 1);
        assert!(r.weights[0][0] > 0.999_999);
    }

    #[test]
    fn brute_force_agrees_on_random_points() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let coarse: Vec<Point> =
            (0..64).map(|_| [rng.random(), rng.random(), rng.random()]).collect();
        let fine: Vec<Point> =
            (0..256).map(|_| [rng.random(), rng.random(), rng.random()]).collect();
        let r = three_nearest(&fine, &coarse);
        for (i, p) in fine.iter().enumerate() {
            let mut order: Vec<u32> = (0..64).collect();
            order.sort_by(|&a, &b| {
                squared_distance(p, &coarse[a as usize])
                    .total_cmp(&squared_distance(p, &coarse[b as usize]))
                    .then(a.cmp(&b))
            });
            assert_eq!(r.indices[i], [order[0], order[1], order[2]]);
        }
    }
}

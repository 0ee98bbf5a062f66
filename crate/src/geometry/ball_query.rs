//! Ball query with the semantics of the authors' CUDA kernel (openpoints `ball_query`): for each
//! centre, scan the support points in index order and take the first `k` whose squared distance is
//! strictly below `radius^2` (`radius^2` computed in float32); fill the unused slots with the first
//! hit; a centre with no hit gets all zeros.

use super::{Point, squared_distance};

/// Neighbour indices for every centre, `k` per centre, row-major.
///
/// # Shapes
/// `support: [N, 3]`, `centres: [M, 3]` -> `[M * k]` indices into `support` (row `m` holds centre `m`'s
/// neighbours).
pub fn ball_query(support: &[Point], centres: &[Point], radius: f32, k: usize) -> Vec<u32> {
    let r2 = radius * radius;
    let mut out = vec![0u32; centres.len() * k];
    if k == 0 {
        return out;
    }
    for (row, centre) in out.chunks_exact_mut(k).zip(centres) {
        let mut hits = 0;
        for (j, p) in support.iter().enumerate() {
            if squared_distance(p, centre) < r2 {
                row[hits] = j as u32;
                hits += 1;
                if hits == k {
                    break;
                }
            }
        }
        if hits > 0 {
            let first = row[0];
            row[hits..].fill(first);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The definition, written the slow way: all hits in index order, truncated, padded.
    fn reference(support: &[Point], centres: &[Point], radius: f32, k: usize) -> Vec<u32> {
        let r2 = radius * radius;
        centres
            .iter()
            .flat_map(|c| {
                let hits: Vec<u32> = (0..support.len() as u32)
                    .filter(|&j| squared_distance(&support[j as usize], c) < r2)
                    .collect();
                (0..k).map(move |s| match hits.get(s) {
                    Some(&h) => h,
                    None => hits.first().copied().unwrap_or(0),
                })
            })
            .collect::<Vec<_>>()
    }

    #[test]
    fn first_hits_in_index_order_padded_with_the_first() {
        let support = [[0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.2, 0.0, 0.0]];
        let centres = [[0.0, 0.0, 0.0], [9.0, 9.0, 9.0]];
        let idx = ball_query(&support, &centres, 0.15, 4);
        assert_eq!(idx, vec![0, 2, 0, 0, 0, 0, 0, 0]);
    }

    #[test]
    fn radius_test_is_strict() {
        let support = [[1.0, 0.0, 0.0], [0.5, 0.0, 0.0]];
        assert_eq!(ball_query(&support, &[[0.0, 0.0, 0.0]], 1.0, 2), vec![1, 1]);
    }

    #[test]
    fn equals_the_definition_on_random_clouds_with_duplicates() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for (n, m, radius, k) in [(50, 10, 0.3, 8), (1000, 250, 0.1, 32), (4096, 1024, 0.2, 32)] {
            let mut support: Vec<Point> =
                (0..n).map(|_| [rng.random(), rng.random(), rng.random()]).collect();
            let copies: Vec<Point> = support.iter().step_by(3).copied().collect();
            support.extend(copies);
            let centres: Vec<Point> = support.iter().step_by(support.len() / m).copied().collect();
            assert_eq!(
                ball_query(&support, &centres, radius, k),
                reference(&support, &centres, radius, k),
                "n = {n}, radius = {radius}"
            );
        }
    }
}

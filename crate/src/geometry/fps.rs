//! Farthest point sampling with the semantics of the authors' CUDA kernel (openpoints
//! `furthest_point_sampling`): start at index 0; keep for every point its minimum squared distance to
//! the chosen set (starting at 1e10); pick the arg-max each step, the lowest index on exact ties.
//!
//! [`farthest_point_sample`] gives exactly the indices of [`farthest_point_sample_brute_force`] (the
//! `O(N x M)` loop of the kernel) but skips most of the work: the points are grouped into the leaves of
//! a k-d split, each leaf keeps the largest minimum distance of its points, and a leaf whose bounding
//! box is farther from the newly chosen point than that largest distance cannot change, so it is not
//! visited. The distances that are computed are the kernel's float32 expressions, so every comparison
//! decides as the kernel's does.

use super::{Point, squared_distance};

/// The kernel's initial "distance to the chosen set".
const INITIAL_DISTANCE: f32 = 1e10;

/// Points per k-d leaf. Measured on a 42,770-point RLBench frame (FPS to 4800): 32 -> 9.6 ms,
/// 64 -> 8.9 ms, 128 -> 10.3 ms, 256 -> 14.6 ms.
const LEAF_SIZE: usize = 64;

/// Relative safety margin on the leaf-skipping test, far above the float32 rounding of a squared
/// distance (about 3e-7 relative), so a skipped leaf could never have changed.
const SKIP_MARGIN: f64 = 1.0 - 1e-6;

/// Farthest point sampling: `count` indices into `points`, the first being 0.
///
/// When `count` exceeds the number of points, the kernel's behaviour continues: once every point has
/// been chosen all distances are 0 and index 0 repeats. An empty cloud gives no indices.
///
/// # Shapes
/// `points: [N, 3]` -> `[count]` indices into `points`.
pub fn farthest_point_sample(points: &[Point], count: usize) -> Vec<u32> {
    if points.is_empty() || count == 0 {
        return Vec::new();
    }
    if points.len() <= LEAF_SIZE {
        return farthest_point_sample_brute_force(points, count);
    }
    LeafSampler::new(points).sample(count)
}

/// The kernel's loop, `O(N x count)`: the reference that [`farthest_point_sample`] must equal.
///
/// # Shapes
/// `points: [N, 3]` -> `[count]` indices into `points`.
pub fn farthest_point_sample_brute_force(points: &[Point], count: usize) -> Vec<u32> {
    if points.is_empty() || count == 0 {
        return Vec::new();
    }
    let mut temp = vec![INITIAL_DISTANCE; points.len()];
    let mut chosen = Vec::with_capacity(count);
    let mut last = 0usize;
    chosen.push(0);
    for _ in 1..count {
        let centre = points[last];
        let (mut best, mut best_index) = (-1.0f32, 0usize);
        for (k, p) in points.iter().enumerate() {
            let d = squared_distance(p, &centre);
            let t = if d < temp[k] { d } else { temp[k] };
            temp[k] = t;
            if t > best {
                best = t;
                best_index = k;
            }
        }
        last = best_index;
        chosen.push(best_index as u32);
    }
    chosen
}

/// One leaf of the k-d split: a contiguous range of the reordered arrays.
struct Leaf {
    start: usize,
    end: usize,
    lower: [f32; 3],
    upper: [f32; 3],
    /// Largest minimum distance among the leaf's points.
    max_temp: f32,
    /// Position (in the reordered arrays) of the lowest-index point holding `max_temp`.
    argmax: usize,
}

impl Leaf {
    /// A lower bound of the squared distance from any point of the leaf to `p`.
    fn lower_bound_squared(&self, p: &Point) -> f64 {
        (0..3)
            .map(|i| {
                let gap = (f64::from(self.lower[i]) - f64::from(p[i]))
                    .max(f64::from(p[i]) - f64::from(self.upper[i]))
                    .max(0.0);
                gap * gap
            })
            .sum()
    }
}

/// The points reordered leaf by leaf (structure of arrays), with their minimum distances.
struct LeafSampler {
    xs: Vec<f32>,
    ys: Vec<f32>,
    zs: Vec<f32>,
    temp: Vec<f32>,
    original: Vec<u32>,
    leaves: Vec<Leaf>,
}

impl LeafSampler {
    fn new(points: &[Point]) -> Self {
        let mut order: Vec<u32> = (0..points.len() as u32).collect();
        let mut ranges = Vec::new();
        split(points, &mut order, 0, &mut ranges);
        let mut leaves = Vec::with_capacity(ranges.len());
        for &(start, end) in &ranges {
            // Inside a leaf, original index order: the first maximum found is the lowest index.
            order[start..end].sort_unstable();
            let mut lower = [f32::INFINITY; 3];
            let mut upper = [f32::NEG_INFINITY; 3];
            for &i in &order[start..end] {
                for a in 0..3 {
                    lower[a] = lower[a].min(points[i as usize][a]);
                    upper[a] = upper[a].max(points[i as usize][a]);
                }
            }
            leaves.push(Leaf {
                start,
                end,
                lower,
                upper,
                max_temp: INITIAL_DISTANCE,
                argmax: start,
            });
        }
        let coordinate = |a: usize| order.iter().map(|&i| points[i as usize][a]).collect();
        Self {
            xs: coordinate(0),
            ys: coordinate(1),
            zs: coordinate(2),
            temp: vec![INITIAL_DISTANCE; points.len()],
            original: order,
            leaves,
        }
    }

    fn sample(mut self, count: usize) -> Vec<u32> {
        let mut chosen = Vec::with_capacity(count);
        chosen.push(0u32);
        let start = self.original.iter().position(|&i| i == 0).unwrap_or(0);
        let mut centre = [self.xs[start], self.ys[start], self.zs[start]];
        for _ in 1..count {
            let mut best: Option<(f32, u32, usize)> = None;
            for leaf_index in 0..self.leaves.len() {
                let leaf = &self.leaves[leaf_index];
                let skip =
                    leaf.lower_bound_squared(&centre) * SKIP_MARGIN >= f64::from(leaf.max_temp);
                if !skip {
                    self.update_leaf(leaf_index, &centre);
                }
                let leaf = &self.leaves[leaf_index];
                let candidate = (leaf.max_temp, self.original[leaf.argmax], leaf.argmax);
                best = match best {
                    Some(b) if b.0 > candidate.0 || (b.0 == candidate.0 && b.1 < candidate.1) => {
                        Some(b)
                    }
                    _ => Some(candidate),
                };
            }
            let Some((_, index, position)) = best else {
                break;
            };
            chosen.push(index);
            centre = [self.xs[position], self.ys[position], self.zs[position]];
        }
        chosen
    }

    /// Lowers the leaf's distances by the distance to `centre`, then finds its new maximum.
    fn update_leaf(&mut self, leaf_index: usize, centre: &Point) {
        const LANES: usize = 8;
        let (start, end) = (self.leaves[leaf_index].start, self.leaves[leaf_index].end);
        let (xs, ys, zs) = (
            &self.xs[start..end],
            &self.ys[start..end],
            &self.zs[start..end],
        );
        let temp = &mut self.temp[start..end];
        let mut lanes = [f32::NEG_INFINITY; LANES];
        let chunks = temp.len() / LANES * LANES;
        for c in (0..chunks).step_by(LANES) {
            for (l, lane) in lanes.iter_mut().enumerate() {
                let i = c + l;
                let d = squared_distance(&[xs[i], ys[i], zs[i]], centre);
                let t = if d < temp[i] { d } else { temp[i] };
                temp[i] = t;
                *lane = if t > *lane { t } else { *lane };
            }
        }
        for i in chunks..temp.len() {
            let d = squared_distance(&[xs[i], ys[i], zs[i]], centre);
            let t = if d < temp[i] { d } else { temp[i] };
            temp[i] = t;
            lanes[0] = if t > lanes[0] { t } else { lanes[0] };
        }
        let max_temp = lanes
            .iter()
            .fold(f32::NEG_INFINITY, |m, &t| if t > m { t } else { m });
        let first = temp.iter().position(|&t| t == max_temp).unwrap_or(0);
        let leaf = &mut self.leaves[leaf_index];
        leaf.max_temp = max_temp;
        leaf.argmax = start + first;
    }
}

/// Splits `order[start..start + len]` at the median of its widest axis until the ranges hold at
/// most [`LEAF_SIZE`] points; pushes the leaf ranges in order.
fn split(points: &[Point], order: &mut [u32], offset: usize, ranges: &mut Vec<(usize, usize)>) {
    if order.len() <= LEAF_SIZE {
        ranges.push((offset, offset + order.len()));
        return;
    }
    let mut lower = [f32::INFINITY; 3];
    let mut upper = [f32::NEG_INFINITY; 3];
    for &i in order.iter() {
        for a in 0..3 {
            lower[a] = lower[a].min(points[i as usize][a]);
            upper[a] = upper[a].max(points[i as usize][a]);
        }
    }
    let axis = (0..3)
        .max_by(|&a, &b| (upper[a] - lower[a]).total_cmp(&(upper[b] - lower[b])))
        .unwrap_or(0);
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&i, &j| {
        points[i as usize][axis].total_cmp(&points[j as usize][axis])
    });
    let (left, right) = order.split_at_mut(mid);
    split(points, left, offset, ranges);
    split(points, right, offset + mid, ranges);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_cloud(n: usize, seed: u64) -> Vec<Point> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| [rng.random(), rng.random(), rng.random::<f32>() * 0.3])
            .collect()
    }

    #[test]
    fn starts_at_zero_and_picks_the_farthest() {
        let pts = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [5.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
        ];
        assert_eq!(farthest_point_sample_brute_force(&pts, 3), vec![0, 2, 3]);
        assert_eq!(farthest_point_sample(&pts, 3), vec![0, 2, 3]);
    }

    #[test]
    fn ties_take_the_lowest_index() {
        // Points 1 and 2 are equally far from 0.
        let pts = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]];
        assert_eq!(farthest_point_sample_brute_force(&pts, 2), vec![0, 1]);
    }

    #[test]
    fn fast_equals_brute_force_on_random_clouds() {
        for (n, m, seed) in [
            (65, 10, 1),
            (500, 100, 2),
            (3000, 3000, 3),
            (20_000, 1200, 4),
        ] {
            let pts = random_cloud(n, seed);
            assert_eq!(
                farthest_point_sample(&pts, m),
                farthest_point_sample_brute_force(&pts, m),
                "n = {n}, m = {m}"
            );
        }
    }

    #[test]
    fn fast_equals_brute_force_with_duplicates_and_oversampling() {
        let base = random_cloud(300, 7);
        // Every point three times, interleaved, plus a grid with exact distance ties.
        let mut pts: Vec<Point> = base.iter().cycle().take(900).copied().collect();
        pts.extend((0..400).map(|i| [(i % 20) as f32 * 0.25, (i / 20) as f32 * 0.25, 0.5]));
        for m in [50, 700, 1300, 1500] {
            assert_eq!(
                farthest_point_sample(&pts, m),
                farthest_point_sample_brute_force(&pts, m)
            );
        }
    }

    #[test]
    fn degenerate_inputs() {
        assert!(farthest_point_sample(&[], 5).is_empty());
        assert!(farthest_point_sample(&[[1.0, 2.0, 3.0]], 0).is_empty());
        assert_eq!(farthest_point_sample(&[[1.0, 2.0, 3.0]], 3), vec![0, 0, 0]);
        let same = vec![[0.5f32; 3]; 200];
        assert_eq!(farthest_point_sample(&same, 4), vec![0, 0, 0, 0]);
    }
}

//! Farthest point sampling with the semantics of the authors' CUDA kernel (openpoints
//! `furthest_point_sampling`): start at index 0; keep for every point its minimum squared distance to
//! the chosen set (starting at 1e10); pick the arg-max each step, the lowest index on exact ties.
//!
//! [`farthest_point_sample`] gives exactly the indices of [`farthest_point_sample_brute_force`] (the
//! `O(N x M)` loop of the kernel) but skips most of the work: the points sit in a tree
//! ([`super::fps_tree`]) whose every node keeps the largest minimum distance below it; a subtree
//! whose bounding box is farther from the newly chosen point than that largest distance cannot
//! change, so it is not visited, and the root holds the next arg-max. The distances that are computed are the kernel's float32 expressions, so
//! every comparison decides as the kernel's does.

use super::fps_tree::{LEAF_SIZE, Node, lowest_index, tree};
use super::{Point, squared_distance};

/// The kernel's initial "distance to the chosen set".
const INITIAL_DISTANCE: f32 = 1e10;

/// Factor on the box distance in the skipping test. Skipping is exact without it: the box corners are
/// coordinates of the node's own points and float32 rounding is monotone, so for every point q in the
/// box each `fl(q_a - p_a)^2` is at least the box gap's square on that axis, and summed in the same
/// order (`squared_distance`) the point's computed distance is at least the box's. The factor only
/// guards against a future change of either expression's order.
const SKIP_MARGIN: f32 = 1.0 - 1e-5;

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
    TreeSampler::new(points).sample(count)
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

/// Whether no point of `node` can come closer to `p` than its current minimum distance: the
/// squared distance from `p` to the box (see [`SKIP_MARGIN`]) is at least `max_temp`.
#[inline]
fn unaffected_by(node: &Node, p: &Point) -> bool {
    let gap = |a: usize| (node.lower[a] - p[a]).max(p[a] - node.upper[a]).max(0.0);
    let (gx, gy, gz) = (gap(0), gap(1), gap(2));
    (gx * gx + gy * gy + gz * gz) * SKIP_MARGIN >= node.max_temp
}

/// The points reordered by the tree (structure of arrays), with their minimum distances.
struct TreeSampler {
    xs: Vec<f32>,
    ys: Vec<f32>,
    zs: Vec<f32>,
    temp: Vec<f32>,
    original: Vec<u32>,
    nodes: Vec<Node>,
}

impl TreeSampler {
    fn new(points: &[Point]) -> Self {
        let (laid, nodes) = tree(points, INITIAL_DISTANCE);
        let coordinate = |a: usize| laid.iter().map(|(p, _)| p[a]).collect();
        Self {
            xs: coordinate(0),
            ys: coordinate(1),
            zs: coordinate(2),
            temp: vec![INITIAL_DISTANCE; points.len()],
            original: laid.iter().map(|&(_, i)| i).collect(),
            nodes,
        }
    }

    fn sample(mut self, count: usize) -> Vec<u32> {
        let mut chosen = Vec::with_capacity(count);
        chosen.push(0u32);
        let start = self.original.iter().position(|&i| i == 0).unwrap_or(0);
        let mut centre = [self.xs[start], self.ys[start], self.zs[start]];
        for _ in 1..count {
            self.visit(0, &centre);
            let root = &self.nodes[0];
            chosen.push(root.arg_index);
            let p = root.arg_position;
            centre = [self.xs[p], self.ys[p], self.zs[p]];
        }
        chosen
    }

    /// Lowers the minimum distances under node `n` by the distance to `centre`, skipping subtrees
    /// that cannot change, and refreshes the maxima on the way back up.
    fn visit(&mut self, n: usize, centre: &Point) {
        if unaffected_by(&self.nodes[n], centre) {
            return;
        }
        match self.nodes[n].children {
            None => self.update_leaf(n, centre),
            Some((left, right)) => {
                self.visit(left, centre);
                self.visit(right, centre);
                let (l, r) = (&self.nodes[left], &self.nodes[right]);
                let best = if r.max_temp > l.max_temp
                    || (r.max_temp == l.max_temp && r.arg_index < l.arg_index)
                {
                    r
                } else {
                    l
                };
                let (max_temp, arg_index, arg_position) =
                    (best.max_temp, best.arg_index, best.arg_position);
                let node = &mut self.nodes[n];
                node.max_temp = max_temp;
                node.arg_index = arg_index;
                node.arg_position = arg_position;
            }
        }
    }

    /// Lowers a leaf's distances by the distance to `centre`, then finds its new maximum.
    fn update_leaf(&mut self, n: usize, centre: &Point) {
        const LANES: usize = 8;
        let (start, end) = (self.nodes[n].start, self.nodes[n].end);
        let (xs, ys, zs) = (&self.xs[start..end], &self.ys[start..end], &self.zs[start..end]);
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
        let max_temp = lanes.iter().fold(f32::NEG_INFINITY, |m, &t| if t > m { t } else { m });
        let original = &self.original[start..end];
        let first = lowest_index(temp.len(), |k| original[k], |k| temp[k] == max_temp);
        let node = &mut self.nodes[n];
        node.max_temp = max_temp;
        node.arg_position = start + first;
        node.arg_index = self.original[start + first];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_cloud(n: usize, seed: u64) -> Vec<Point> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n).map(|_| [rng.random(), rng.random(), rng.random::<f32>() * 0.3]).collect()
    }

    #[test]
    fn starts_at_zero_and_picks_the_farthest() {
        let pts = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [5.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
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
        for (n, m, seed) in [(65, 10, 1), (500, 100, 2), (3000, 3000, 3), (20_000, 1200, 4)] {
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
            assert_eq!(farthest_point_sample(&pts, m), farthest_point_sample_brute_force(&pts, m));
        }
    }

    #[test]
    fn fast_equals_brute_force_on_a_dense_patch_and_far_apart_groups() {
        // A sparse table, a patch a hundred times denser (cells the grid must split further), and
        // a group a million units away (skipped on the first step: its lowest index must hold).
        let mut pts = random_cloud(3000, 8);
        pts.extend(
            random_cloud(2000, 9).iter().map(|p| [0.5 + p[0] * 0.01, 0.5 + p[1] * 0.01, 0.1]),
        );
        pts.extend(random_cloud(300, 10).iter().map(|p| [1e6 + p[0], p[1], p[2]]));
        for m in [2, 300, 2500] {
            assert_eq!(farthest_point_sample(&pts, m), farthest_point_sample_brute_force(&pts, m));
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

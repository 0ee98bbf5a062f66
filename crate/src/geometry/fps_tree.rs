//! The tree that farthest point sampling ([`super::fps`]) prunes with. The cloud is bucketed into a
//! uniform grid (a counting sort: no comparisons), a k-d tree is built over the grid's cells
//! (split at the median cell of the widest axis), and the few cells that hold many points (close
//! to a camera) are split further at the median point. Every node is a contiguous range of the
//! reordered points with its bounding box.
//!
//! Any tree gives the sampler's exact indices (its skipping test is exact, and a leaf finds the
//! lowest index among equal maxima); the tree's shape only decides how much is skipped.
//!
//! Why the grid: in training every example samples 1,200 of some 45,000 points, and a tree split
//! at the median point all the way down (a selection and a box pass per level) took longer to
//! build than the sampling took. pick_and_lift's frames (42,752 and 47,121 points -> 1,200), means
//! of 30 runs interleaved on this machine: 3.7 ms to build + 2.7 to sample before, 2.1 + 3.1 with
//! the grid. Its cells prune a little less well than median splits. Cells aimed at 16, 32 or 64
//! points came out at 0.76-0.81 of the time before, in paired runs, with no clear winner; 32 is
//! kept.

use super::Point;
use std::ops::Range;

/// Points per leaf, at most, where a cell can be split further. FPS 42,770 -> 4800 points of a real
/// RLBench frame, median of 20-30 runs on this project's 2-core machine (a tree split at the median
/// point throughout): leaf 16 -> 13.9 ms, 32 -> 11.7 ms, 64 -> 10.4 ms, 128 -> 10.2 ms, 256 -> 11.0
/// ms; 64 also suits the network's smaller clouds (4096 -> 1024 points).
pub(super) const LEAF_SIZE: usize = 64;

/// Points per occupied grid cell aimed at on a cloud of surfaces.
const CELL_POINTS: usize = 16;

/// A box's lower and upper corners.
type Bounds = ([f32; 3], [f32; 3]);

/// A box that holds nothing.
const EMPTY: Bounds = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);

/// A node of the tree: a contiguous range of the reordered points, its bounding box, and the
/// largest minimum distance inside it with the lowest original index holding it.
pub(super) struct Node {
    pub start: usize,
    pub end: usize,
    pub lower: [f32; 3],
    pub upper: [f32; 3],
    pub max_temp: f32,
    /// Original index of the lowest-index point holding `max_temp`.
    pub arg_index: u32,
    /// Its position in the reordered points.
    pub arg_position: usize,
    /// Child node indices; `None` for a leaf.
    pub children: Option<(usize, usize)>,
}

/// The tree over `points`: the points with their original indices, in the tree's order, and the
/// nodes, the root first. Every node starts at `max_temp = initial` with the lowest index below it.
///
/// # Shapes
/// `points: [N, 3]` -> `[N]` reordered points, nodes.
pub(super) fn tree(points: &[Point], initial: f32) -> (Vec<(Point, u32)>, Vec<Node>) {
    let bounds = bounding_box(points.iter());
    let (bucketed, ranges) = bucket(points, bounds);
    let mut cells: Vec<Cell> = ranges
        .into_iter()
        .map(|range| Cell {
            bounds: bounding_box(bucketed[range.clone()].iter().map(|(p, _)| p)),
            range,
        })
        .collect();
    let mut tree = Tree {
        bucketed: &bucketed,
        laid: Vec::with_capacity(points.len()),
        nodes: Vec::with_capacity(4 * points.len() / LEAF_SIZE + 2),
        initial,
    };
    tree.cells(&mut cells);
    let Tree { laid, mut nodes, .. } = tree;
    lowest_indices(&mut nodes, &laid);
    (laid, nodes)
}

/// The lowest `k < len` by `index(k)` among those for which `holds(k)`; 0 when none does.
pub(super) fn lowest_index(
    len: usize,
    index: impl Fn(usize) -> u32,
    holds: impl Fn(usize) -> bool,
) -> usize {
    (0..len).filter(|&k| holds(k)).min_by_key(|&k| index(k)).unwrap_or(0)
}

/// The bounding box of `points`.
fn bounding_box<'a>(points: impl Iterator<Item = &'a Point>) -> Bounds {
    let (mut lower, mut upper) = EMPTY;
    for p in points {
        grow(&mut lower, &mut upper, p);
    }
    (lower, upper)
}

#[inline]
fn grow(lower: &mut [f32; 3], upper: &mut [f32; 3], p: &Point) {
    for a in 0..3 {
        lower[a] = lower[a].min(p[a]);
        upper[a] = upper[a].max(p[a]);
    }
}

/// The union of two boxes.
fn union(a: &Bounds, b: &Bounds) -> Bounds {
    (std::array::from_fn(|k| a.0[k].min(b.0[k])), std::array::from_fn(|k| a.1[k].max(b.1[k])))
}

/// The widest axis of a box.
fn widest_axis((lower, upper): &Bounds) -> usize {
    (0..3).max_by(|&a, &b| (upper[a] - lower[a]).total_cmp(&(upper[b] - lower[b]))).unwrap_or(0)
}

/// The points, with their indices, bucketed into a grid over `bounds` cell by cell (each cell's in
/// index order), and the occupied cells' ranges of them.
fn bucket(points: &[Point], (lower, upper): Bounds) -> (Vec<(Point, u32)>, Vec<Range<usize>>) {
    let n = points.len();
    let extent: [f32; 3] = std::array::from_fn(|a| upper[a] - lower[a]);
    let mut widest = extent;
    widest.sort_by(|a, b| b.total_cmp(a));
    let wanted = (n / CELL_POINTS).max(1) as f32;
    // NOTE: the clouds are depth images' surfaces, so the cells are sized by the two widest
    // extents' area, not the box's volume.
    // A cloud along a line (one extent only) is cut along its length.
    let area_side = (widest[0] * widest[1] / wanted).sqrt();
    let mut side = if area_side > 0.0 { area_side } else { widest[0] / wanted };
    let counts = |side: f32| -> Option<[usize; 3]> {
        let dims = extent.map(|e| (e / side) as usize).map(|d| d.saturating_add(1));
        let cells = dims.iter().try_fold(1usize, |total, &d| total.checked_mul(d))?;
        (cells <= 8 * n + 8).then_some(dims)
    };
    // A side that is not a positive number (one point, or none finite) leaves one cell.
    let dims = match side > 0.0 {
        true => loop {
            match counts(side) {
                Some(dims) => break dims,
                None => side *= 2.0,
            }
        },
        false => [1; 3],
    };
    let cell = |p: &Point| {
        let at = |a: usize| (((p[a] - lower[a]) / side) as usize).min(dims[a] - 1);
        at(0) + dims[0] * (at(1) + dims[1] * at(2))
    };
    let keys: Vec<usize> = points.iter().map(cell).collect();
    let mut starts = vec![0usize; dims.iter().product::<usize>() + 1];
    for &k in &keys {
        starts[k + 1] += 1;
    }
    for k in 1..starts.len() {
        starts[k] += starts[k - 1];
    }
    let ranges = starts.windows(2).filter(|w| w[1] > w[0]).map(|w| w[0]..w[1]).collect();
    let mut bucketed = vec![([0.0; 3], 0u32); n];
    for (i, (&k, p)) in keys.iter().zip(points).enumerate() {
        bucketed[starts[k]] = (*p, i as u32);
        starts[k] += 1;
    }
    (bucketed, ranges)
}

/// An occupied grid cell: its range of the bucketed points and their box.
struct Cell {
    range: Range<usize>,
    bounds: Bounds,
}

/// The tree being built: the points laid out in its order as its leaves are reached.
struct Tree<'a> {
    bucketed: &'a [(Point, u32)],
    laid: Vec<(Point, u32)>,
    nodes: Vec<Node>,
    initial: f32,
}

impl Tree<'_> {
    /// The subtree over `cells`, split at the median cell centre of the widest axis until a node
    /// holds one cell or at most [`LEAF_SIZE`] points; a cell with more is split by
    /// [`split_points`]. Returns the subtree's node index.
    fn cells(&mut self, cells: &mut [Cell]) -> usize {
        let bounds = cells.iter().fold(EMPTY, |b, c| union(&b, &c.bounds));
        let start = self.laid.len();
        let index = push(&mut self.nodes, bounds, start, self.initial);
        let count: usize = cells.iter().map(|c| c.range.len()).sum();
        if cells.len() > 1 && count > LEAF_SIZE {
            let axis = widest_axis(&bounds);
            let centre = |c: &Cell| c.bounds.0[axis] + c.bounds.1[axis];
            let mid = cells.len() / 2;
            cells.select_nth_unstable_by(mid, |a, b| centre(a).total_cmp(&centre(b)));
            let (left, right) = cells.split_at_mut(mid);
            let children = (self.cells(left), self.cells(right));
            self.nodes[index].children = Some(children);
        } else {
            for c in cells.iter() {
                self.laid.extend_from_slice(&self.bucketed[c.range.clone()]);
            }
            split_points(&mut self.laid[start..], bounds, index, &mut self.nodes, self.initial);
        }
        self.nodes[index].end = self.laid.len();
        index
    }
}

/// A node over `bounds` whose points start at `start` (its end is set by the caller).
fn push(nodes: &mut Vec<Node>, (lower, upper): Bounds, start: usize, initial: f32) -> usize {
    nodes.push(Node {
        start,
        end: start,
        lower,
        upper,
        max_temp: initial,
        arg_index: 0,
        arg_position: start,
        children: None,
    });
    nodes.len() - 1
}

/// Splits node `index` over `points` (inside `bounds`) at the median of the widest axis, reordering
/// them in place, until at most [`LEAF_SIZE`] points remain.
fn split_points(
    points: &mut [(Point, u32)],
    bounds: Bounds,
    index: usize,
    nodes: &mut Vec<Node>,
    initial: f32,
) {
    let start = nodes[index].start;
    nodes[index].end = start + points.len();
    if points.len() <= LEAF_SIZE || bounds.0 == bounds.1 {
        return;
    }
    let axis = widest_axis(&bounds);
    let mid = points.len() / 2;
    points.select_nth_unstable_by(mid, |(p, _), (q, _)| p[axis].total_cmp(&q[axis]));
    let (left, right) = points.split_at_mut(mid);
    let mut child = |half: &mut [(Point, u32)], at: usize| {
        let bounds = bounding_box(half.iter().map(|(p, _)| p));
        let node = push(nodes, bounds, at, initial);
        split_points(half, bounds, node, nodes, initial);
        node
    };
    let children = (child(left, start), child(right, start + mid));
    nodes[index].children = Some(children);
}

/// Sets every node's arg to the lowest original index below it. Children come after their parent,
/// so one pass from the last node up suffices.
fn lowest_indices(nodes: &mut [Node], laid: &[(Point, u32)]) {
    for n in (0..nodes.len()).rev() {
        let (arg_index, arg_position) = match nodes[n].children {
            Some((l, r)) => {
                let (l, r) = (&nodes[l], &nodes[r]);
                let best = if r.arg_index < l.arg_index { r } else { l };
                (best.arg_index, best.arg_position)
            }
            None => {
                let (start, end) = (nodes[n].start, nodes[n].end);
                let k = lowest_index(end - start, |k| laid[start + k].1, |_| true);
                (laid.get(start + k).map_or(0, |p| p.1), start + k)
            }
        };
        nodes[n].arg_index = arg_index;
        nodes[n].arg_position = arg_position;
    }
}

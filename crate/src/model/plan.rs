//! The network's index work, done before any tensor op: the points of every stage (FPS), the
//! neighbours of every set abstraction and local aggregation (ball query) with their normalized
//! offsets, and the 3-NN interpolation of every decoder stage. All of it depends only on the input
//! positions, so it is plain Rust on the CPU (as DESIGN.md asks) and the tensor forward reads it as
//! ready-made index and offset tensors — no mid-forward reads back from a GPU.

use super::config::PointNextConfig;
use crate::geometry::{Point, ball_query, farthest_point_sample, three_nearest};
use burn::prelude::*;

/// One ball query: neighbour indices and their offsets `(p_j - c) / r`.
#[derive(Clone, Debug, PartialEq)]
pub struct Grouping {
    /// `[M * K]` indices into the support points, row `m` = centre `m`.
    pub indices: Vec<u32>,
    /// `[3, M, K]` channel-first normalized offsets.
    pub offsets: Vec<f32>,
}

/// The index work of one cloud.
#[derive(Clone, Debug, PartialEq)]
pub struct CloudPlan {
    /// Positions of every stage (stage 0 = the input).
    pub positions: Vec<Vec<Point>>,
    /// For stage `i >= 1`, the FPS indices into stage `i - 1` (`fps[0]` is empty).
    pub fps: Vec<Vec<u32>>,
    /// For every stage `i >= 1`, one grouping per block (block 0 groups stage `i - 1` around the new
    /// centres; the others group stage `i` around itself).
    pub groupings: Vec<Vec<Grouping>>,
    /// For decoder stage `j` (interpolating stage `j + 1` onto stage `j`): `[N_j]` neighbour triples.
    pub interpolation_indices: Vec<Vec<[u32; 3]>>,
    /// The matching normalized inverse-distance weights.
    pub interpolation_weights: Vec<Vec<[f32; 3]>>,
}

fn group(support: &[Point], centres: &[Point], radius: f32, k: usize) -> Grouping {
    let indices = ball_query(support, centres, radius, k);
    let m = centres.len();
    let mut offsets = vec![0.0f32; 3 * m * k];
    for (c, centre) in centres.iter().enumerate() {
        for s in 0..k {
            let p = support[indices[c * k + s] as usize];
            for a in 0..3 {
                offsets[(a * m + c) * k + s] = (p[a] - centre[a]) / radius;
            }
        }
    }
    Grouping { indices, offsets }
}

impl CloudPlan {
    /// Plans the backbone `config` over the cloud `xyz` (normalized units). With `decoder` false the
    /// interpolations are skipped.
    ///
    /// # Shapes
    /// `xyz: [N, 3]`; stage `i` then holds `N / prod(strides[..=i])` points.
    pub fn new(config: &PointNextConfig, xyz: &[Point], decoder: bool) -> Self {
        let stages = config.strides.len();
        let mut positions = vec![xyz.to_vec()];
        let mut fps = vec![Vec::new()];
        let mut groupings = vec![Vec::new()];
        for stage in 1..stages {
            let previous = &positions[stage - 1];
            let count = (previous.len() / config.strides[stage]).max(1);
            let chosen = farthest_point_sample(previous, count);
            let centres: Vec<Point> = chosen.iter().map(|&i| previous[i as usize]).collect();
            let mut blocks = Vec::with_capacity(config.blocks[stage]);
            for block in 0..config.blocks[stage] {
                let radius = config.block_radius(stage, block);
                let support = if block == 0 { previous.as_slice() } else { centres.as_slice() };
                blocks.push(group(support, &centres, radius, config.nsample));
            }
            fps.push(chosen);
            groupings.push(blocks);
            positions.push(centres);
        }
        let (mut interpolation_indices, mut interpolation_weights) = (Vec::new(), Vec::new());
        if decoder {
            for j in 0..stages - 1 {
                let nn = three_nearest(&positions[j], &positions[j + 1]);
                interpolation_indices.push(nn.indices);
                interpolation_weights.push(nn.weights);
            }
        }
        Self { positions, fps, groupings, interpolation_indices, interpolation_weights }
    }
}

/// The tensors of one strided stage `i >= 1`.
#[derive(Clone, Debug)]
pub struct StageTensors {
    /// FPS indices with batch offsets into the flattened `[B * N_{i-1}]`.
    pub fps: Tensor<1, Int>,
    /// Per block: neighbour indices with batch offsets, `[B * M * K]`.
    pub neighbours: Vec<Tensor<1, Int>>,
    /// Per block: normalized offsets `[B, 3, M, K]`.
    pub offsets: Vec<Tensor<4>>,
}

/// A batch's plans as tensors on the device the network runs on.
#[derive(Clone, Debug)]
pub struct BatchPlan {
    /// Batch size.
    pub batch: usize,
    /// Points per stage.
    pub stage_points: Vec<usize>,
    /// Stage `i >= 1` at index `i - 1`.
    pub strided: Vec<StageTensors>,
    /// Per decoder stage `j`: neighbour indices with batch offsets, `[B * N_j * 3]`.
    pub interpolation_indices: Vec<Tensor<1, Int>>,
    /// Per decoder stage `j`: weights `[B, 1, N_j, 3]`.
    pub interpolation_weights: Vec<Tensor<4>>,
}

fn offset_indices<'a>(
    per_cloud: impl Iterator<Item = &'a [u32]>,
    support: usize,
    device: &Device,
) -> Tensor<1, Int> {
    let flat: Vec<i32> = per_cloud
        .enumerate()
        .flat_map(|(b, idx)| idx.iter().map(move |&i| (b * support) as i32 + i as i32))
        .collect();
    let n = flat.len();
    Tensor::from_data(TensorData::new(flat, [n]), device)
}

impl BatchPlan {
    /// Stacks the plans of a batch (all from the same backbone and cloud size).
    ///
    /// # Shapes
    /// `plans: [B]` of clouds of `N` points -> index tensors `[B * ..]` with batch offsets, offsets
    /// `[B, 3, M, K]`, interpolation weights `[B, 1, N_j, 3]`.
    pub fn new(plans: &[CloudPlan], k: usize, device: &Device) -> Self {
        let batch = plans.len();
        let stage_points: Vec<usize> = plans[0].positions.iter().map(Vec::len).collect();
        let stages = stage_points.len();
        let mut strided = Vec::with_capacity(stages - 1);
        for stage in 1..stages {
            let previous = stage_points[stage - 1];
            let m = stage_points[stage];
            let fps =
                offset_indices(plans.iter().map(|p| p.fps[stage].as_slice()), previous, device);
            let blocks = plans[0].groupings[stage].len();
            let mut neighbours = Vec::with_capacity(blocks);
            let mut offsets = Vec::with_capacity(blocks);
            for block in 0..blocks {
                let support = if block == 0 { previous } else { m };
                let idx = plans.iter().map(|p| p.groupings[stage][block].indices.as_slice());
                neighbours.push(offset_indices(idx, support, device));
                let dp: Vec<f32> = plans
                    .iter()
                    .flat_map(|p| p.groupings[stage][block].offsets.iter().copied())
                    .collect();
                offsets.push(Tensor::from_data(TensorData::new(dp, [batch, 3, m, k]), device));
            }
            strided.push(StageTensors { fps, neighbours, offsets });
        }
        let mut interpolation_indices = Vec::new();
        let mut interpolation_weights = Vec::new();
        for j in 0..plans[0].interpolation_indices.len() {
            let coarse = stage_points[j + 1];
            let fine = stage_points[j];
            let flat: Vec<Vec<u32>> = plans
                .iter()
                .map(|p| p.interpolation_indices[j].iter().flatten().copied().collect())
                .collect();
            interpolation_indices.push(offset_indices(
                flat.iter().map(Vec::as_slice),
                coarse,
                device,
            ));
            let w: Vec<f32> = plans
                .iter()
                .flat_map(|p| p.interpolation_weights[j].iter().flatten().copied())
                .collect();
            interpolation_weights
                .push(Tensor::from_data(TensorData::new(w, [batch, 1, fine, 3]), device));
        }
        Self { batch, stage_points, strided, interpolation_indices, interpolation_weights }
    }
}

/// Gathers points of a channel-first feature tensor by flat indices that carry batch offsets.
///
/// # Shapes
/// `features: [B, C, N]`, `indices: [B * L]` (into `[B * N]`) -> `[B, C, L]`.
pub fn gather_points(features: Tensor<3>, indices: Tensor<1, Int>) -> Tensor<3> {
    let [b, c, n] = features.dims();
    let l = indices.dims()[0] / b;
    let flat = features.swap_dims(0, 1).reshape([c, b * n]); // [C, B * N]
    flat.select(1, indices).reshape([c, b, l]).swap_dims(0, 1) // [B, C, L]
}

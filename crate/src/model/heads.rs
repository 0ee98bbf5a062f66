//! SGRv2's per-point action heads and their aggregation (the authors' `trans_point_wise` with
//! `point_relative_pos`, `rot_grip_collision_point_wise`, and four softmax weight heads):
//! every point predicts a target position (its own position plus an offset) and rotation / gripper /
//! collision probabilities; learned weights, softmaxed over the points, average them into one action.

use super::activation::Activation;
use super::dense::DenseBlock;
use super::trace::Trace;
use super::yaw_frames::{PointFrames, offsets_to_world, to_world_frame};
use burn::prelude::*;
use burn::tensor::activation::softmax;

/// The aggregated action and the per-point predictions behind it.
#[derive(Clone, Debug)]
pub struct SgrV2Output {
    /// `[B, 3]` aggregated target position, normalized units.
    pub translation: Tensor<2>,
    /// `[B, 3, 72]` aggregated per-axis rotation bin probabilities.
    pub rotation_probs: Tensor<3>,
    /// `[B, 2]` aggregated gripper probabilities (index 1 = open).
    pub gripper_probs: Tensor<2>,
    /// `[B, 2]` aggregated collision probabilities (index 1 = ignore collisions).
    pub collision_probs: Tensor<2>,
    /// `[B, N, 3]` per-point target positions, clamped to `[-1, 1]`.
    pub point_targets: Tensor<3>,
    /// `[B, N]` translation weights (sum 1 over the points).
    pub point_weights_translation: Tensor<2>,
    /// `[B, N]` rotation weights.
    pub point_weights_rotation: Tensor<2>,
    /// `[B, N]` gripper weights.
    pub point_weights_gripper: Tensor<2>,
    /// `[B, N]` collision weights.
    pub point_weights_collision: Tensor<2>,
    /// Every point's own probabilities, for the dense losses.
    pub point_probs: PointProbs,
    /// `[B, S, N]` the per-point semantic features the encoder fused, with the semantic branch
    /// (set by [`super::SgrV2::forward_traced`]; the heads never see them).
    pub semantic: Option<Tensor<3>>,
}

/// Every point's probabilities (each group of the last head layer's logits softmaxed once, for the
/// aggregation and the dense losses alike).
#[derive(Clone, Debug)]
pub struct PointProbs {
    /// `3 x [B, N, bins]` per rotation axis (x, y, z).
    pub rotation: Vec<Tensor<3>>,
    /// `[B, N, 2]` gripper (index 1 = open).
    pub gripper: Tensor<3>,
    /// `[B, N, 2]` collision (index 1 = ignore).
    pub collision: Tensor<3>,
}

/// The heads, with the authors' field names.
#[derive(Module, Debug)]
pub struct PointHeads {
    /// Translation stem, `256 -> 256` + ReLU.
    pub f_trans_stem: DenseBlock,
    /// Offset layer 1, `256 -> 256` + ReLU.
    pub f_trans1: DenseBlock,
    /// Offset layer 2, `256 -> 3`.
    pub f_trans2: DenseBlock,
    /// Translation weight layer 1.
    pub f_attention1: DenseBlock,
    /// Translation weight layer 2, `256 -> 1`.
    pub f_attention2: DenseBlock,
    /// Rotation / gripper / collision stem.
    pub f_rot_grip_collision_stem: DenseBlock,
    /// Logit layer 1.
    pub f_rot_grip_collision1: DenseBlock,
    /// Logit layer 2, `256 -> 3 x 72 + 2 + 2`.
    pub f_rot_grip_collision2: DenseBlock,
    /// Rotation weight layer 1.
    pub f_rot_attention1: DenseBlock,
    /// Rotation weight layer 2.
    pub f_rot_attention2: DenseBlock,
    /// Gripper weight layer 1.
    pub f_grip_attention1: DenseBlock,
    /// Gripper weight layer 2.
    pub f_grip_attention2: DenseBlock,
    /// Collision weight layer 1.
    pub f_collision_attention1: DenseBlock,
    /// Collision weight layer 2.
    pub f_collision_attention2: DenseBlock,
    /// Bins per rotation axis.
    pub rotation_bins: usize,
    /// Ablation: targets are the offsets themselves, not offsets from the points.
    pub absolute_position: bool,
    /// Ablation: every point weighs `1 / N`.
    pub uniform_weights: bool,
}

/// Softmax over the points of a weight head's logits.
///
/// # Shapes
/// `logits: [B, N, 1]` -> `[B, N]`.
fn point_softmax(logits: Tensor<3>) -> Tensor<2> {
    let [b, n, _] = logits.dims();
    softmax(logits, 1).reshape([b, n])
}

/// The weighted average over the points.
///
/// # Shapes
/// `values: [B, N, C]`, `weights: [B, N]` -> `[B, C]`.
fn weighted_sum(values: Tensor<3>, weights: Tensor<2>) -> Tensor<2> {
    let [b, n, c] = values.dims();
    (values * weights.reshape([b, n, 1])).sum_dim(1).reshape([b, c])
}

/// How the heads are built: their width, the rotation bins, and the two ablations that change them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointHeadsConfig {
    /// Width of the point features the heads read.
    pub channels: usize,
    /// Bins per rotation axis.
    pub rotation_bins: usize,
    /// Ablation: targets are the offsets themselves, not offsets from the points.
    pub absolute_position: bool,
    /// Ablation: every point weighs `1 / N`.
    pub uniform_weights: bool,
}

impl PointHeadsConfig {
    /// The heads on `device`.
    pub fn init(self, device: &Device) -> PointHeads {
        let Self { channels, rotation_bins, absolute_position, uniform_weights } = self;
        let (relu, identity) = (Activation::Relu, Activation::Identity);
        let dense = |i, o, activation| DenseBlock::new(i, o, activation, device);
        let c = channels;
        PointHeads {
            f_trans_stem: dense(c, c, relu),
            f_trans1: dense(c, c, relu),
            f_trans2: dense(c, 3, identity),
            f_attention1: dense(c, c, relu),
            f_attention2: dense(c, 1, identity),
            f_rot_grip_collision_stem: dense(c, c, relu),
            f_rot_grip_collision1: dense(c, c, relu),
            f_rot_grip_collision2: dense(c, 3 * rotation_bins + 4, identity),
            f_rot_attention1: dense(c, c, relu),
            f_rot_attention2: dense(c, 1, identity),
            f_grip_attention1: dense(c, c, relu),
            f_grip_attention2: dense(c, 1, identity),
            f_collision_attention1: dense(c, c, relu),
            f_collision_attention2: dense(c, 1, identity),
            rotation_bins,
            absolute_position,
            uniform_weights,
        }
    }
}

impl PointHeads {
    fn weights(&self, first: &DenseBlock, second: &DenseBlock, stem: Tensor<3>) -> Tensor<2> {
        if self.uniform_weights {
            let [b, n, _] = stem.dims();
            return Tensor::ones([b, n], &stem.device()) / n as f64;
        }
        point_softmax(second.forward(first.forward(stem)))
    }

    /// The points' z-axis rotation bins and offsets are turned from their own frames into the
    /// world's by `frames` where given ([`super::yaw_frames`]).
    ///
    /// # Shapes
    /// `features: [B, N, C]`, `xyz: [B, N, 3]` (normalized), `frames`: see [`PointFrames`] ->
    /// [`SgrV2Output`].
    pub fn forward(
        &self,
        features: Tensor<3>,
        xyz: Tensor<3>,
        frames: PointFrames<'_>,
        trace: &mut Trace,
    ) -> SgrV2Output {
        let trans_stem = self.f_trans_stem.forward(features.clone()); // [B, N, C]
        trace.record("trans_stem".into(), &trans_stem);
        let offset = self.f_trans2.forward(self.f_trans1.forward(trans_stem.clone())); // [B, N, 3]
        let offset = match frames.offset {
            Some(turns) => offsets_to_world(offset, turns.clone()),
            None => offset,
        };
        let targets = if self.absolute_position { offset } else { offset + xyz };
        let point_targets = targets.clamp(-1.0, 1.0); // [B, N, 3]
        let w_trans = self.weights(&self.f_attention1, &self.f_attention2, trans_stem); // [B, N]
        let translation = weighted_sum(point_targets.clone(), w_trans.clone()).clamp(-1.0, 1.0);

        let rgc_stem = self.f_rot_grip_collision_stem.forward(features); // [B, N, C]
        trace.record("rgc_stem".into(), &rgc_stem);
        let hidden = self.f_rot_grip_collision1.forward(rgc_stem.clone()); // [B, N, C]

        // NOTE: the authors run the last layer once, `256 -> 3 x 72 + 4`, and slice its logits; the
        // groups are computed from the matching weight columns instead (the same sums), because
        // each slice's backward allocates the whole `[B, N, 220]` again.
        let bins = self.rotation_bins;
        let group = |start: usize, len: usize| {
            softmax(self.f_rot_grip_collision2.forward_outputs(hidden.clone(), start, len), 2)
        };
        let mut rotation: Vec<Tensor<3>> = (0..3).map(|a| group(a * bins, bins)).collect(); // 3 x [B, N, bins]
        if let Some(index) = frames.yaw {
            rotation[2] = to_world_frame(rotation[2].clone(), index.clone());
        }
        let point_probs =
            PointProbs { rotation, gripper: group(3 * bins, 2), collision: group(3 * bins + 2, 2) };
        // After the logits, as the authors order them: burn initialises a parameter when it is first
        // read, so this order keeps the initial weights of a seed.
        let w_rot = self.weights(&self.f_rot_attention1, &self.f_rot_attention2, rgc_stem.clone());
        let w_grip =
            self.weights(&self.f_grip_attention1, &self.f_grip_attention2, rgc_stem.clone());
        let w_coll =
            self.weights(&self.f_collision_attention1, &self.f_collision_attention2, rgc_stem);
        let axes: Vec<Tensor<2>> = point_probs
            .rotation
            .iter()
            .map(|p| weighted_sum(p.clone(), w_rot.clone())) // [B, bins]
            .collect();
        let rotation_probs = Tensor::stack(axes, 1); // [B, 3, bins]
        let gripper_probs = weighted_sum(point_probs.gripper.clone(), w_grip.clone()); // [B, 2]
        let collision_probs = weighted_sum(point_probs.collision.clone(), w_coll.clone()); // [B, 2]
        SgrV2Output {
            translation,
            rotation_probs,
            gripper_probs,
            collision_probs,
            point_targets,
            point_weights_translation: w_trans,
            point_weights_rotation: w_rot,
            point_weights_gripper: w_grip,
            point_weights_collision: w_coll,
            point_probs,
            semantic: None,
        }
    }
}

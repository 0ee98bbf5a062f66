//! Dense control's per-point heads and their aggregation (paper, section 3.2 and appendix A.2; the
//! authors never released them): on the cloud in the end-effector frame, every point predicts a
//! target relative to itself, `p_i + Δp(f_i)`, whose direction from the gripper (the origin) is the
//! direction of motion, a separate magnitude `m(f_i)`, a rotation vector and open / closed logits;
//! four learned weights, each softmaxed over the points, average them into one action.

use super::activation::Activation;
use super::dense::DenseBlock;
use super::yaw_frames::{offsets_to_world, turns_to_world};
use burn::prelude::*;
use burn::tensor::activation::softmax;

/// Guards the direction's normalization of a target at the gripper itself.
const DIRECTION_EPSILON: f64 = 1e-6;

/// The scale of a point's predicted frame gain (`turns_to_world`).
// NOTE: a step takes a share of the turn left, 10 degrees a frame at most of up to 45 (the fold):
// 0-0.3. The layer's fresh outputs are of order 1, which times a 45-degree frame yaw would start
// the rotation term (degrees squared) near 2,000 beside a total of about 10; a tenth starts it
// near the demonstrations' own turns.
const FRAME_GAIN_SCALE: f64 = 0.1;

/// The aggregated dense action and the per-point predictions behind it. Magnitude and rotation
/// are in the units the training targets use (see `train::dense_loss`).
#[derive(Clone, Debug)]
pub struct DenseOutput {
    /// `[B, 3]` the weighted mean of the points' unit directions (normalize it to act).
    pub direction: Tensor<2>,
    /// `[B, 1]` the weighted mean of the points' magnitudes.
    pub magnitude: Tensor<2>,
    /// `[B, 3]` the weighted mean of the points' rotation vectors.
    pub rotation: Tensor<2>,
    /// `[B, 2]` the weighted mean of the points' open probabilities (index 1 = open).
    pub open_probs: Tensor<2>,
    /// `[B, N, 3]` every point's target `p_i + Δp(f_i)` (end-effector frame, normalized units).
    pub point_targets: Tensor<3>,
    /// `[B, N, 3]` every point's unit direction.
    pub point_directions: Tensor<3>,
    /// `[B, N, 1]` every point's magnitude.
    pub point_magnitudes: Tensor<3>,
    /// `[B, N, 3]` every point's rotation vector.
    pub point_rotations: Tensor<3>,
    /// `[B, N, 2]` every point's open probabilities.
    pub point_open_probs: Tensor<3>,
    /// `[B, N]` direction weights (sum 1 over the points).
    pub weights_direction: Tensor<2>,
    /// `[B, N]` magnitude weights.
    pub weights_magnitude: Tensor<2>,
    /// `[B, N]` rotation weights.
    pub weights_rotation: Tensor<2>,
    /// `[B, N]` open-state weights.
    pub weights_open: Tensor<2>,
}

/// The heads: a translation stem that feeds the relative target and the magnitude, a rotation /
/// open stem, each head a 3-layer MLP as the paper's appendix says (the stem and two layers).
#[derive(Module, Debug)]
pub struct DenseHeads {
    /// Translation stem, `C -> C` + ReLU.
    pub f_trans_stem: DenseBlock,
    /// Relative target layer 1, `C -> C` + ReLU.
    pub f_trans1: DenseBlock,
    /// Relative target layer 2, `C -> 3`.
    pub f_trans2: DenseBlock,
    /// Magnitude layer 1.
    pub f_mag1: DenseBlock,
    /// Magnitude layer 2, `C -> 1`.
    pub f_mag2: DenseBlock,
    /// Rotation / open stem.
    pub f_rot_grip_stem: DenseBlock,
    /// Rotation / open layer 1.
    pub f_rot_grip1: DenseBlock,
    /// Rotation / open layer 2, `C -> 3 + 2` (`+ 1`, the frame gain, with `turn_frame`).
    pub f_rot_grip2: DenseBlock,
    /// The four weight heads (direction, magnitude, rotation, open), two layers each.
    pub f_attention: Vec<[DenseBlock; 2]>,
    /// Ablation: targets are the offsets themselves, not offsets from the points.
    pub absolute_position: bool,
    /// Ablation: every point weighs `1 / N`.
    pub uniform_weights: bool,
    /// Each point's turn about the gripper's axis gains its frame yaw times a gain it predicts
    /// (`point_yaw_frame_degrees`, `model::yaw_frames`).
    pub turn_frame: bool,
}

/// The weighted average over the points.
///
/// # Shapes
/// `values: [B, N, C]`, `weights: [B, N]` -> `[B, C]`.
fn weighted_sum(values: Tensor<3>, weights: Tensor<2>) -> Tensor<2> {
    let [b, n, c] = values.dims();
    (values * weights.reshape([b, n, 1])).sum_dim(1).reshape([b, c])
}

impl DenseHeads {
    /// The heads on point features `channels` wide, with the two ablations that change them and the
    /// turn's frame.
    pub fn new(
        channels: usize,
        absolute_position: bool,
        uniform_weights: bool,
        turn_frame: bool,
        device: &Device,
    ) -> Self {
        let (relu, identity) = (Activation::Relu, Activation::Identity);
        let dense = |i, o, activation| DenseBlock::new(i, o, activation, device);
        let c = channels;
        Self {
            f_trans_stem: dense(c, c, relu),
            f_trans1: dense(c, c, relu),
            f_trans2: dense(c, 3, identity),
            f_mag1: dense(c, c, relu),
            f_mag2: dense(c, 1, identity),
            f_rot_grip_stem: dense(c, c, relu),
            f_rot_grip1: dense(c, c, relu),
            f_rot_grip2: dense(c, 5 + usize::from(turn_frame), identity),
            f_attention: (0..4).map(|_| [dense(c, c, relu), dense(c, 1, identity)]).collect(),
            absolute_position,
            uniform_weights,
            turn_frame,
        }
    }

    /// Weight head `k`'s softmax over the points.
    ///
    /// # Shapes
    /// `stem: [B, N, C]` -> `[B, N]`.
    fn weights(&self, k: usize, stem: Tensor<3>) -> Tensor<2> {
        let [b, n, _] = stem.dims();
        if self.uniform_weights {
            return Tensor::ones([b, n], &stem.device()) / n as f64;
        }
        let [first, second] = &self.f_attention[k];
        softmax(second.forward(first.forward(stem)), 1).reshape([b, n])
    }

    /// `frame_yaws`: each point's frame yaw, read with `turn_frame` (which needs it);
    /// `offset_frames`: the cosine and sine of each point's offset frame, whose horizontal offset
    /// is turned by it into the end-effector frame (`offsets_to_world`) where given.
    ///
    /// # Shapes
    /// `features: [B, N, C]`, `xyz: [B, N, 3]` (end-effector frame, normalized), `frame_yaws:
    /// [B, N, 1]` (degrees), `offset_frames: [B, N, 2]` -> [`DenseOutput`].
    pub fn forward(
        &self,
        features: Tensor<3>,
        xyz: Tensor<3>,
        frame_yaws: Option<Tensor<3>>,
        offset_frames: Option<Tensor<3>>,
    ) -> DenseOutput {
        let trans_stem = self.f_trans_stem.forward(features.clone()); // [B, N, C]
        let mut offset = self.f_trans2.forward(self.f_trans1.forward(trans_stem.clone())); // [B, N, 3]
        if let Some(turns) = offset_frames {
            offset = offsets_to_world(offset, turns);
        }
        let point_targets = if self.absolute_position { offset } else { offset + xyz };
        let length = point_targets.clone().square().sum_dim(2).sqrt(); // [B, N, 1]
        let point_directions = point_targets.clone() / (length + DIRECTION_EPSILON); // [B, N, 3]
        let point_magnitudes = self.f_mag2.forward(self.f_mag1.forward(trans_stem.clone()));
        let rg_stem = self.f_rot_grip_stem.forward(features); // [B, N, C]
        let hidden = self.f_rot_grip1.forward(rg_stem.clone()); // [B, N, C]
        let mut point_rotations = self.f_rot_grip2.forward_outputs(hidden.clone(), 0, 3); // [B, N, 3]
        if let Some(yaws) = frame_yaws.filter(|_| self.turn_frame) {
            let gain = self.f_rot_grip2.forward_outputs(hidden.clone(), 5, 1) * FRAME_GAIN_SCALE;
            point_rotations = turns_to_world(point_rotations, gain, yaws);
        }
        let point_open_probs = softmax(self.f_rot_grip2.forward_outputs(hidden, 3, 2), 2);
        let weights_direction = self.weights(0, trans_stem.clone());
        let weights_magnitude = self.weights(1, trans_stem);
        let weights_rotation = self.weights(2, rg_stem.clone());
        let weights_open = self.weights(3, rg_stem);
        DenseOutput {
            direction: weighted_sum(point_directions.clone(), weights_direction.clone()),
            magnitude: weighted_sum(point_magnitudes.clone(), weights_magnitude.clone()),
            rotation: weighted_sum(point_rotations.clone(), weights_rotation.clone()),
            open_probs: weighted_sum(point_open_probs.clone(), weights_open.clone()),
            point_targets,
            point_directions,
            point_magnitudes,
            point_rotations,
            point_open_probs,
            weights_direction,
            weights_magnitude,
            weights_rotation,
            weights_open,
        }
    }
}

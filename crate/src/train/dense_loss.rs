//! Dense control's loss (paper, eq. 2 and appendix A.2): `10 * (L_dir + L_mag) + L_rot + L_open +
//! 0.3 * L_reg`, the first three mean squared errors, `L_open` the cross-entropy of the open state
//! and `L_reg` the smoothness of the points' targets, `1/N^2 sum_ij ||t_i - t_j||^2`. With dense
//! supervision each term but `L_reg` is the aggregated prediction's plus the points' own.

use super::loss::{aggregated_ce, point_nll};
use crate::data::DeltaAction;
use crate::model::DenseOutput;
use burn::prelude::*;

/// The paper's `beta_1` (direction and magnitude), `beta_2` (rotation), `beta_3` (open) and
/// `beta_4` (smoothness).
pub const BETA: [f64; 4] = [10.0, 1.0, 1.0, 0.3];

/// One action as the training targets: the direction of motion, whether there is one, the
/// magnitude in units of the step limit and the rotation vector in the dense network's rotation
/// unit.
///
/// NOTE: the paper leaves the scales open. Its benchmarks' controllers (ManiSkill2's normalized
/// delta-pose controller, robosuite's) take actions normalized by their step limits, so the
/// magnitude here is the motion over [`crate::data::MAX_STEP_METRES`] (in `[0, 1]`; metres would
/// give a 2 cm error a squared weight of 4e-4); the rotation is in
/// [`crate::policy::dense_input::ROTATION_UNIT_RADIANS`] (see its note).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenseTarget {
    /// Unit direction of the motion in the end-effector frame (zeros when still).
    pub direction: [f32; 3],
    /// 1 when the step moves, 0 when it only opens or closes the gripper.
    pub moving: f32,
    /// The motion's length over the step limit.
    pub magnitude: f32,
    /// The rotation vector over the rotation unit.
    pub rotation: [f32; 3],
    /// Open after the step.
    pub open: bool,
}

impl DenseTarget {
    /// The targets of `action`, the magnitude over `metres`, the rotation over `radians`.
    pub fn new(action: &DeltaAction, metres: f64, radians: f64) -> Self {
        let m = action.magnitude();
        let moving = action.moves();
        Self {
            direction: if moving { action.translation.map(|c| (c / m) as f32) } else { [0.0; 3] },
            moving: if moving { 1.0 } else { 0.0 },
            magnitude: (m / metres) as f32,
            rotation: action.rotation.map(|c| (c / radians) as f32),
            open: action.gripper_open,
        }
    }
}

/// A batch's targets on the device.
#[derive(Clone, Debug)]
pub struct DenseTargets {
    /// `[B, 3]` unit directions (zeros when still).
    pub direction: Tensor<2>,
    /// `[B, 1]` 1 when moving.
    pub moving: Tensor<2>,
    /// `[B, 1]` magnitudes.
    pub magnitude: Tensor<2>,
    /// `[B, 3]` rotation vectors.
    pub rotation: Tensor<2>,
    /// `[B]` 1 = open.
    pub open: Tensor<1, Int>,
}

impl DenseTargets {
    /// Stacks `targets` on `device`.
    pub fn new(targets: &[DenseTarget], device: &Device) -> Self {
        let b = targets.len();
        let floats = |v: Vec<f32>, c: usize| Tensor::from_data(TensorData::new(v, [b, c]), device);
        Self {
            direction: floats(targets.iter().flat_map(|t| t.direction).collect(), 3),
            moving: floats(targets.iter().map(|t| t.moving).collect(), 1),
            magnitude: floats(targets.iter().map(|t| t.magnitude).collect(), 1),
            rotation: floats(targets.iter().flat_map(|t| t.rotation).collect(), 3),
            open: Tensor::from_data(
                TensorData::new(targets.iter().map(|t| i32::from(t.open)).collect(), [b]),
                device,
            ),
        }
    }
}

/// The loss and its terms, each a scalar `[1]`, before the betas (the total has them).
#[derive(Clone, Debug)]
pub struct DenseLoss {
    /// `10 * (dir + mag) + rot + open + 0.3 * smoothness`.
    pub total: Tensor<1>,
    /// Direction MSE (steps that move only).
    pub direction: Tensor<1>,
    /// Magnitude MSE.
    pub magnitude: Tensor<1>,
    /// Rotation MSE.
    pub rotation: Tensor<1>,
    /// Open-state cross-entropy.
    pub open: Tensor<1>,
    /// Smoothness of the points' targets.
    pub smoothness: Tensor<1>,
}

/// `1/N^2 sum_ij ||t_i - t_j||^2`, computed as `2 (mean_i ||t_i||^2 - ||mean_i t_i||^2)`; mean
/// over the batch.
///
/// # Shapes
/// `targets: [B, N, 3]` -> `[1]`.
pub fn smoothness(targets: Tensor<3>) -> Tensor<1> {
    let squares = targets.clone().square().sum_dim(2).mean_dim(1); // [B, 1, 1]
    let centre = targets.mean_dim(1).square().sum_dim(2); // [B, 1, 1]
    ((squares - centre) * 2.0).mean()
}

/// Mean squared error over everything but the batch, masked per sample.
///
/// # Shapes
/// `error: [B, ...]` flattened to `[B, K]`, `mask: [B, 1]` -> `[1]` (sum over masked samples of
/// the mean over `K`, over the count of masked samples, at least 1).
fn masked_mse(error: Tensor<2>, mask: Tensor<2>) -> Tensor<1> {
    let per_sample = error.square().mean_dim(1) * mask.clone(); // [B, 1]
    per_sample.sum() / mask.sum().clamp_min(1.0)
}

/// The loss of `out` against `targets`, with the points' own terms when `dense_supervision`.
///
/// NOTE: the authors' keyframe code weights the points' terms by how near each point's target lies
/// to the truth; dense control's delta has no target position to be near, so each point's term
/// counts alike, as the paper's text has it ("the same loss formulation with the same ground-truth
/// labels"). A step that only opens or closes the gripper has no direction: it adds nothing to the
/// direction terms (and a magnitude of 0).
///
/// # Shapes
/// `out` of a batch of `B` clouds of `N` points -> scalars `[1]`.
pub fn dense_loss(out: &DenseOutput, targets: &DenseTargets, dense_supervision: bool) -> DenseLoss {
    let [b, n, _] = out.point_targets.dims();
    let moving = targets.moving.clone();
    let ones = Tensor::ones([b, 1], &moving.device());
    let mut direction =
        masked_mse(out.direction.clone() - targets.direction.clone(), moving.clone());
    let mut magnitude = masked_mse(out.magnitude.clone() - targets.magnitude.clone(), ones.clone());
    let mut rotation = masked_mse(out.rotation.clone() - targets.rotation.clone(), ones.clone());
    let mut open = aggregated_ce(out.open_probs.clone(), targets.open.clone());
    if dense_supervision {
        let per_point = |points: Tensor<3>, truth: Tensor<2>, mask: Tensor<2>| {
            let c = truth.dims()[1];
            let error = points - truth.reshape([b, 1, c]); // [B, N, C]
            masked_mse(error.reshape([b, n * c]), mask)
        };
        direction = direction
            + per_point(out.point_directions.clone(), targets.direction.clone(), moving.clone());
        magnitude = magnitude
            + per_point(out.point_magnitudes.clone(), targets.magnitude.clone(), ones.clone());
        rotation =
            rotation + per_point(out.point_rotations.clone(), targets.rotation.clone(), ones);
        open = open + point_nll(out.point_open_probs.clone(), targets.open.clone()).mean();
    }
    let smoothness = smoothness(out.point_targets.clone());
    let total = (direction.clone() + magnitude.clone()) * BETA[0]
        + rotation.clone() * BETA[1]
        + open.clone() * BETA[2]
        + smoothness.clone() * BETA[3];
    DenseLoss { total, direction, magnitude, rotation, open, smoothness }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value(t: Tensor<1>) -> f32 {
        t.into_scalar()
    }

    #[test]
    fn smoothness_is_zero_when_every_point_agrees_and_grows_with_one_that_does_not() {
        let device = Device::flex();
        let n = 10;
        let mut targets: Vec<f32> = [0.3f32, -0.2, 0.5].repeat(n);
        let agree = Tensor::<3>::from_data(TensorData::new(targets.clone(), [1, n, 3]), &device);
        assert!(value(smoothness(agree)).abs() < 1e-6);
        let mut last = 0.0;
        for shift in [0.1f32, 0.2, 0.4] {
            targets[0] = 0.3 + shift;
            let one_off =
                Tensor::<3>::from_data(TensorData::new(targets.clone(), [1, n, 3]), &device);
            let s = value(smoothness(one_off));
            // One point off by `shift`: 2 (n - 1) shift^2 / n^2 of the n^2 pairs.
            let expected = 2.0 * (n - 1) as f32 * shift * shift / (n * n) as f32;
            assert!((s - expected).abs() < 1e-5 && s > last, "{shift}: {s} vs {expected}");
            last = s;
        }
    }

    #[test]
    fn a_still_step_has_no_direction_and_a_moving_one_is_unit() {
        let still = DeltaAction { translation: [0.0; 3], rotation: [0.0; 3], gripper_open: false };
        let t = DenseTarget::new(&still, 0.03, 0.25);
        assert_eq!((t.direction, t.moving, t.magnitude), ([0.0; 3], 0.0, 0.0));
        let step = DeltaAction {
            translation: [0.0, 0.012, 0.016],
            rotation: [0.0, 0.0, 0.1],
            gripper_open: true,
        };
        let t = DenseTarget::new(&step, 0.03, 0.25);
        assert_eq!(t.moving, 1.0);
        assert!((t.direction[1] - 0.6).abs() < 1e-6 && (t.direction[2] - 0.8).abs() < 1e-6);
        assert!((t.magnitude - 0.02 / 0.03).abs() < 1e-6 && (t.rotation[2] - 0.4).abs() < 1e-6);
    }

    #[test]
    fn the_direction_term_skips_still_steps() {
        let device = Device::flex();
        let error = Tensor::<2>::from_data(
            TensorData::new(vec![1.0f32, 1.0, 1.0, 9.0, 9.0, 9.0], [2, 3]),
            &device,
        );
        let mask = Tensor::<2>::from_data(TensorData::new(vec![1.0f32, 0.0], [2, 1]), &device);
        assert!((value(masked_mse(error.clone(), mask)) - 1.0).abs() < 1e-6);
        let none = Tensor::<2>::zeros([2, 1], &device);
        assert_eq!(value(masked_mse(error, none)), 0.0);
    }
}

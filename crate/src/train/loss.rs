//! The training loss of SGRv2's keyframe control: `300 * L1(translation)` plus cross-entropies of the
//! aggregated rotation (x, y, z), gripper and collision probabilities (`-log(max(p_gt, 1e-7))`), and
//! with dense supervision the same terms per point, weighted by `softmax(-d_i / 0.1)` (translation) and
//! `softmax(-d_i / 0.3)` (the rest; the temperature is a training setting), `d_i` being the distance from point i's predicted target to the
//! truth in normalized units. With a yaw label period the z-axis terms read the folded bins
//! (`model::yaw_period`).

use crate::model::SgrV2Output;
use crate::model::yaw_period::{fold_labels, fold_point_probs, fold_probs};
use burn::prelude::*;
use burn::tensor::activation::softmax;

/// The weight of the translation term.
pub const TRANSLATION_WEIGHT: f64 = 300.0;
/// Probabilities are clamped to this before the log.
const EPSILON: f64 = 1e-7;
/// Temperature of the dense translation weights.
pub const DENSE_TEMPERATURE_TRANSLATION: f64 = 0.1;
/// The authors' temperature of the dense rotation / gripper / collision weights.
pub const DENSE_TEMPERATURE_OTHERS: f64 = 0.3;

/// The targets of a batch.
#[derive(Clone, Debug)]
pub struct Targets {
    /// `[B, 3]` normalized positions.
    pub translation: Tensor<2>,
    /// `[B, 3]` rotation bins.
    pub bins: Tensor<2, Int>,
    /// `[B]` 1 = open.
    pub gripper: Tensor<1, Int>,
    /// `[B]` 1 = ignore collisions.
    pub collision: Tensor<1, Int>,
}

/// The loss and its terms (each a scalar tensor of shape `[1]`).
#[derive(Clone, Debug)]
pub struct Loss {
    /// The sum of all terms.
    pub total: Tensor<1>,
    /// `300 * L1` of the aggregated translation.
    pub translation: Tensor<1>,
    /// Cross-entropy of the aggregated rotation, summed over the three axes.
    pub rotation: Tensor<1>,
    /// Cross-entropy of the aggregated gripper state.
    pub gripper: Tensor<1>,
    /// Cross-entropy of the aggregated collision flag.
    pub collision: Tensor<1>,
    /// The dense translation term (zero without dense supervision).
    pub dense_translation: Tensor<1>,
    /// The dense rotation + gripper + collision term.
    pub dense_others: Tensor<1>,
}

/// `-log(max(p, 1e-7))`.
pub(super) fn nll(p: Tensor<2>) -> Tensor<2> {
    p.clamp_min(EPSILON).log().neg()
}

/// Cross-entropy of aggregated probabilities, mean over the batch.
///
/// # Shapes
/// `probs: [B, C]`, `target: [B]` -> `[1]`.
pub(super) fn aggregated_ce(probs: Tensor<2>, target: Tensor<1, Int>) -> Tensor<1> {
    let [b] = target.dims();
    nll(probs.gather(1, target.reshape([b, 1]))).mean()
}

/// Per-point negative log-probability of the true class of one group.
///
/// # Shapes
/// `probs: [B, N, C]`, `target: [B]` -> `[B, N]`.
pub(super) fn point_nll(probs: Tensor<3>, target: Tensor<1, Int>) -> Tensor<2> {
    let [b, n, _] = probs.dims();
    let index = target.reshape([b, 1, 1]).expand([b, n, 1]);
    nll(probs.gather(2, index).reshape([b, n]))
}

/// Which per-point terms the loss adds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dense {
    /// None (the "no dense supervision" ablation).
    Off,
    /// Dense supervision, the rotation / gripper / collision terms weighted by
    /// `softmax(-d_i / temperature_others)`.
    On {
        /// The temperature of those weights (authors: [`DENSE_TEMPERATURE_OTHERS`]).
        temperature_others: f64,
    },
}

/// How the rotation bins are classes: `bins` per axis, and the z axis's bins a `yaw_period` apart
/// one class (`None`: each bin its own).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotationClasses {
    /// Bins per axis.
    pub bins: usize,
    /// The z axis's period in bins.
    pub yaw_period: Option<usize>,
}

impl RotationClasses {
    /// Each bin its own class (the authors').
    pub fn bins(bins: usize) -> Self {
        Self { bins, yaw_period: None }
    }

    /// Axis `a`'s label of `targets`, folded on the z axis.
    ///
    /// # Shapes
    /// `bins: [B, 3]` -> `[B]`.
    fn label(&self, bins: &Tensor<2, Int>, a: usize) -> Tensor<1, Int> {
        let [b, _] = bins.dims();
        let label = bins.clone().narrow(1, a, 1).reshape([b]);
        match self.yaw_period {
            Some(period) if a == 2 => fold_labels(label, period),
            _ => label,
        }
    }
}

/// The loss of `out` against `targets`, with the rotation `classes` and the per-point terms `dense`
/// names.
///
/// # Shapes
/// `out` of a batch of `B` clouds of `N` points; targets as [`Targets`] -> scalars `[1]`.
pub fn loss(out: &SgrV2Output, targets: &Targets, classes: RotationClasses, dense: Dense) -> Loss {
    let [b, n, _] = out.point_targets.dims();
    let bins = classes.bins;
    let translation =
        (out.translation.clone() - targets.translation.clone()).abs().mean() * TRANSLATION_WEIGHT;
    let rotation = (0..3)
        .map(|a| {
            let probs = out.rotation_probs.clone().narrow(1, a, 1).reshape([b, bins]);
            let probs = match classes.yaw_period {
                Some(period) if a == 2 => fold_probs(probs, period),
                _ => probs,
            };
            aggregated_ce(probs, classes.label(&targets.bins, a))
        })
        .reduce(|x, y| x + y)
        .unwrap_or_else(|| Tensor::zeros([1], &out.translation.device()));
    let gripper = aggregated_ce(out.gripper_probs.clone(), targets.gripper.clone());
    let collision = aggregated_ce(out.collision_probs.clone(), targets.collision.clone());
    let (dense_translation, dense_others) = if let Dense::On { temperature_others } = dense {
        let truth = targets.translation.clone().reshape([b, 1, 3]);
        let error = out.point_targets.clone() - truth; // [B, N, 3]
        let distance = error.clone().powf_scalar(2.0).sum_dim(2).sqrt().reshape([b, n]).detach();
        let w_t = softmax(distance.clone().neg() / DENSE_TEMPERATURE_TRANSLATION, 1);
        let w_o = softmax(distance.neg() / temperature_others, 1);
        let l1 = error.abs().mean_dim(2).reshape([b, n]); // [B, N]
        let dense_t = (l1 * w_t).sum_dim(1).mean() * TRANSLATION_WEIGHT;
        let probs = &out.point_probs;
        let mut per_point = point_nll(probs.gripper.clone(), targets.gripper.clone())
            + point_nll(probs.collision.clone(), targets.collision.clone());
        for (a, axis_probs) in probs.rotation.iter().enumerate() {
            let axis_probs = match classes.yaw_period {
                Some(period) if a == 2 => fold_point_probs(axis_probs.clone(), period),
                _ => axis_probs.clone(),
            };
            per_point = per_point + point_nll(axis_probs, classes.label(&targets.bins, a));
        }
        (dense_t, (per_point * w_o).sum_dim(1).mean())
    } else {
        let zero = Tensor::zeros([1], &out.translation.device());
        (zero.clone(), zero)
    };
    let total = translation.clone()
        + rotation.clone()
        + gripper.clone()
        + collision.clone()
        + dense_translation.clone()
        + dense_others.clone();
    Loss { total, translation, rotation, gripper, collision, dense_translation, dense_others }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::heads::PointProbs;

    fn floats<const D: usize>(v: Vec<f32>, shape: [usize; D]) -> Tensor<D> {
        Tensor::from_data(TensorData::new(v, shape), &Device::default())
    }

    fn ints<const D: usize>(v: Vec<i32>, shape: [usize; D]) -> Tensor<D, Int> {
        Tensor::from_data(TensorData::new(v, shape), &Device::default())
    }

    /// Two points, bins = 2: point 0 votes exactly at the truth with every probability right, point 1
    /// votes `far` away with every probability one half.
    fn two_points(far: f32) -> (SgrV2Output, Targets) {
        // Each group's class 0 is the truth: point 0 gives it 1, point 1 gives it 0.5.
        let group = || floats(vec![1.0, 0.0, 0.5, 0.5], [1, 2, 2]);
        let out = SgrV2Output {
            translation: floats(vec![0.0; 3], [1, 3]),
            rotation_probs: floats(vec![1.0, 0.0, 1.0, 0.0, 1.0, 0.0], [1, 3, 2]),
            gripper_probs: floats(vec![1.0, 0.0], [1, 2]),
            collision_probs: floats(vec![1.0, 0.0], [1, 2]),
            point_targets: floats(vec![0.0, 0.0, 0.0, far, 0.0, 0.0], [1, 2, 3]),
            point_weights_translation: floats(vec![0.5, 0.5], [1, 2]),
            point_weights_rotation: floats(vec![0.5, 0.5], [1, 2]),
            point_weights_gripper: floats(vec![0.5, 0.5], [1, 2]),
            point_weights_collision: floats(vec![0.5, 0.5], [1, 2]),
            point_probs: PointProbs {
                rotation: vec![group(), group(), group()],
                gripper: group(),
                collision: group(),
            },
            semantic: None,
        };
        let targets = Targets {
            translation: floats(vec![0.0; 3], [1, 3]),
            bins: ints(vec![0, 0, 0], [1, 3]),
            gripper: ints(vec![0], [1]),
            collision: ints(vec![0], [1]),
        };
        (out, targets)
    }

    fn dense_others(far: f32, dense: Dense) -> f64 {
        let (out, targets) = two_points(far);
        let v: f32 =
            loss(&out, &targets, RotationClasses::bins(2), dense).dense_others.into_scalar();
        f64::from(v)
    }

    #[test]
    fn the_dense_terms_weight_each_point_by_its_vote_distance_at_the_temperature_asked() {
        // Point 1 carries 5 groups of -ln 0.5 and the weight e^(-d/t) / (1 + e^(-d/t)).
        let expected = |t: f64| {
            let w = (-0.3 / t).exp() / (1.0 + (-0.3 / t).exp());
            w * 5.0 * std::f64::consts::LN_2
        };
        for t in [DENSE_TEMPERATURE_OTHERS, 0.1, 0.03] {
            let got = dense_others(0.3, Dense::On { temperature_others: t });
            assert!((got - expected(t)).abs() < 1e-5, "temperature {t}: {got} vs {}", expected(t));
        }
        // A sharper temperature moves the term onto the point that votes at the truth.
        assert!(expected(0.1) < expected(DENSE_TEMPERATURE_OTHERS) / 5.0);
        assert_eq!(dense_others(0.3, Dense::Off), 0.0);
    }

    #[test]
    fn with_a_yaw_period_mass_a_period_from_the_label_costs_nothing() {
        // 4 bins, the z label bin 1 and all the mass on bin 3, two bins (a period) away.
        let (mut out, mut targets) = two_points(0.0);
        let axis = |hot: usize| (0..4).map(move |k| if k == hot { 1.0 } else { 0.0 });
        let aggregated: Vec<f32> = axis(0).chain(axis(0)).chain(axis(3)).collect();
        out.rotation_probs = floats(aggregated, [1, 3, 4]);
        let points = |hot: usize| floats(axis(hot).chain(axis(hot)).collect(), [1, 2, 4]);
        out.point_probs.rotation = vec![points(0), points(0), points(3)];
        targets.bins = ints(vec![0, 0, 1], [1, 3]);
        let dense = Dense::On { temperature_others: DENSE_TEMPERATURE_OTHERS };
        let terms = |yaw_period| {
            let l = loss(&out, &targets, RotationClasses { bins: 4, yaw_period }, dense);
            let v = |t: Tensor<1>| f64::from(t.into_scalar::<f32>());
            (v(l.rotation), v(l.dense_others))
        };
        let (rotation, dense_period) = terms(Some(2));
        assert!(rotation.abs() < 1e-6, "{rotation}");
        // Per point too: only the gripper and collision halves of point 1 are left (ln 2).
        assert!((dense_period - std::f64::consts::LN_2).abs() < 1e-4, "{dense_period}");
        // Without the period the same prediction is wrong: -ln 1e-7 on the z axis.
        let (rotation, dense_others) = terms(None);
        assert!((rotation - 16.118).abs() < 1e-2, "{rotation}");
        assert!(dense_others > 10.0, "{dense_others}");
        // A period of 4 bins is every bin its own class again.
        assert_eq!(terms(Some(4)), terms(None));
    }
}

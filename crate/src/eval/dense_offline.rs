//! Dense control's offline errors against held-out demonstrations: at every frame, the policy's
//! delta action against the demonstrated one — the angle between the directions (steps that move),
//! the difference of the magnitudes, the angle between the turns, and the open state. The
//! demonstrated turn is the policy's kind (`dense_labels`: a step's, or the one left to the next
//! keyframe), shortened to what one step takes.

use crate::data::{DeltaAction, Episode, MAX_STEP_METRES, MAX_STEP_RADIANS, dense_labels};
use crate::geometry::Quaternion;
use crate::policy::{DensePolicy, PolicyError, read_sync};
use serde::{Deserialize, Serialize};

/// Mean errors over the frames of held-out demonstrations.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DenseOfflineReport {
    /// Frames compared.
    pub count: usize,
    /// Mean angle between predicted and demonstrated directions, over the frames that move
    /// (degrees).
    pub direction_error_deg: f64,
    /// Mean absolute difference of the step lengths (millimetres).
    pub magnitude_error_mm: f64,
    /// Mean angle between the predicted and demonstrated turns (degrees).
    pub rotation_error_deg: f64,
    /// Fraction with the right open state.
    pub open_accuracy: f64,
}

/// The angle between two vectors (degrees), `None` when one is zero.
fn angle_deg(a: &[f64; 3], b: &[f64; 3]) -> Option<f64> {
    let dot: f64 = (0..3).map(|i| a[i] * b[i]).sum();
    let (na, nb) = (a.iter().map(|c| c * c).sum::<f64>(), b.iter().map(|c| c * c).sum::<f64>());
    (na > 0.0 && nb > 0.0).then(|| (dot / (na * nb).sqrt()).clamp(-1.0, 1.0).acos().to_degrees())
}

/// Compares `policy`'s action with the demonstrated one at every frame of `episodes`, with
/// synchronous reads.
pub fn dense_offline(
    policy: &DensePolicy,
    episodes: &[Episode],
) -> Result<DenseOfflineReport, PolicyError> {
    read_sync(dense_offline_async(policy, episodes))
}

/// [`dense_offline`] with asynchronous reads (the page's evaluator on WebGPU).
pub async fn dense_offline_async(
    policy: &DensePolicy,
    episodes: &[Episode],
) -> Result<DenseOfflineReport, PolicyError> {
    let mut r = DenseOfflineReport::default();
    let mut moving = 0usize;
    for episode in episodes {
        let labels = dense_labels(episode, policy.config.dense_turn);
        for (frame, label) in labels.iter().enumerate() {
            let truth = label.clipped(MAX_STEP_METRES, MAX_STEP_RADIANS);
            let predicted: DeltaAction = policy.act_async(&episode.frames[frame]).await?.action;
            r.count += 1;
            if truth.moves()
                && let Some(a) = angle_deg(&predicted.translation, &truth.translation)
            {
                moving += 1;
                r.direction_error_deg += a;
            }
            r.magnitude_error_mm += 1000.0 * (predicted.magnitude() - truth.magnitude()).abs();
            let turn = |v: [f64; 3]| Quaternion::from_axis_angle(v);
            r.rotation_error_deg +=
                turn(predicted.rotation).angle_to(&turn(truth.rotation)).to_degrees();
            r.open_accuracy += f64::from(u8::from(predicted.gripper_open == truth.gripper_open));
        }
    }
    let n = r.count.max(1) as f64;
    r.direction_error_deg /= moving.max(1) as f64;
    r.magnitude_error_mm /= n;
    r.rotation_error_deg /= n;
    r.open_accuracy /= n;
    Ok(r)
}

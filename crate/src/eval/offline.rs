//! Offline evaluation against held-out demonstrations: from the start of each demonstration and from
//! every keyframe, the policy's next keyframe against the demonstrated one — position error, rotation
//! error, gripper and collision accuracy — per keyframe index and over all.

use crate::data::{Episode, KeyframeAction, discover_keyframes, training_samples};
use crate::geometry::pose::axis_rotation;
use crate::policy::{Policy, PolicyError, read_sync};
use serde::{Deserialize, Serialize};

/// Errors at one keyframe index (or over all of them).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct KeyframeMetrics {
    /// Predictions compared.
    pub count: usize,
    /// Mean distance between predicted and demonstrated positions (metres).
    pub position_error_m: f64,
    /// Mean geodesic angle between predicted and demonstrated rotations (degrees; with the policy's
    /// yaw label period, to the nearest of the demonstrated rotation's turns by whole periods).
    pub rotation_error_deg: f64,
    /// Fraction with the right gripper state.
    pub gripper_accuracy: f64,
    /// Fraction with the right collision flag.
    pub collision_accuracy: f64,
}

/// How one predicted keyframe compares with the demonstrated one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeyframeError {
    /// Distance between the positions (metres).
    pub position_m: f64,
    /// Geodesic angle between the rotations (degrees).
    pub rotation_deg: f64,
    /// Whether the gripper state is right.
    pub gripper_right: bool,
    /// Whether the collision flag is right.
    pub collision_right: bool,
}

impl KeyframeError {
    /// Compares `predicted` with `truth`; with a `yaw_period` (degrees) the rotation to the nearest
    /// of `truth`'s turns about the vertical by whole periods, which grasp a symmetric object alike.
    pub fn between(
        predicted: &KeyframeAction,
        truth: &KeyframeAction,
        yaw_period: Option<f64>,
    ) -> Self {
        let (a, t) = (predicted, truth);
        // Without a period, one whole turn: the truth itself.
        let period = yaw_period.unwrap_or(360.0);
        let rotation_deg = (0..(360.0 / period).round().max(1.0) as usize)
            .map(|k| axis_rotation(2, (k as f64 * period).to_radians()).compose(&t.rotation))
            .map(|turned| a.rotation.angle_to(&turned).to_degrees())
            .fold(f64::INFINITY, f64::min);
        Self {
            position_m: (0..3).map(|i| (a.position[i] - t.position[i]).powi(2)).sum::<f64>().sqrt(),
            rotation_deg,
            gripper_right: a.gripper_open == t.gripper_open,
            collision_right: a.ignore_collisions == t.ignore_collisions,
        }
    }
}

impl KeyframeMetrics {
    fn add(&mut self, e: &KeyframeError) {
        self.count += 1;
        self.position_error_m += e.position_m;
        self.rotation_error_deg += e.rotation_deg;
        self.gripper_accuracy += f64::from(u8::from(e.gripper_right));
        self.collision_accuracy += f64::from(u8::from(e.collision_right));
    }

    fn finish(mut self) -> Self {
        let n = self.count.max(1) as f64;
        self.position_error_m /= n;
        self.rotation_error_deg /= n;
        self.gripper_accuracy /= n;
        self.collision_accuracy /= n;
        self
    }
}

/// Offline results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OfflineReport {
    /// Over all predictions.
    pub overall: KeyframeMetrics,
    /// By keyframe index (0 = the first keyframe of a demonstration).
    pub per_keyframe: Vec<KeyframeMetrics>,
}

impl OfflineReport {
    /// The report of `(keyframe index, error)` pairs.
    pub fn from_errors(errors: impl IntoIterator<Item = (usize, KeyframeError)>) -> Self {
        let mut overall = KeyframeMetrics::default();
        let mut per_keyframe: Vec<KeyframeMetrics> = Vec::new();
        for (step, error) in errors {
            overall.add(&error);
            if per_keyframe.len() <= step {
                per_keyframe.resize(step + 1, KeyframeMetrics::default());
            }
            per_keyframe[step].add(&error);
        }
        Self {
            overall: overall.finish(),
            per_keyframe: per_keyframe.into_iter().map(KeyframeMetrics::finish).collect(),
        }
    }
}

/// Compares `policy`'s keyframes with `episodes`' (no demo augmentation: the start frame and each
/// keyframe are the inputs), with synchronous reads.
pub fn offline(policy: &Policy, episodes: &[Episode]) -> Result<OfflineReport, PolicyError> {
    read_sync(offline_async(policy, episodes))
}

/// [`offline`] with asynchronous reads (the page's evaluator on WebGPU).
pub async fn offline_async(
    policy: &Policy,
    episodes: &[Episode],
) -> Result<OfflineReport, PolicyError> {
    let yaw_period = policy.config.network.yaw_label_period_degrees;
    let mut errors = Vec::new();
    for episode in episodes {
        let keyframes = discover_keyframes(episode);
        for sample in training_samples(episode, &keyframes, None) {
            let p = policy.predict_async(&episode.frames[sample.frame], sample.step).await?;
            errors
                .push((sample.step, KeyframeError::between(&p.action, &sample.action, yaw_period)));
        }
    }
    Ok(OfflineReport::from_errors(errors))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::tasks::top_down;

    #[test]
    fn a_yaw_period_measures_the_rotation_to_the_nearest_equivalent_grasp() {
        let grasp = |yaw: f64| KeyframeAction {
            position: [0.0; 3],
            rotation: top_down(yaw.to_radians()),
            gripper_open: false,
            ignore_collisions: false,
        };
        let (predicted, truth) = (grasp(44.0), grasp(-44.0));
        let plain = KeyframeError::between(&predicted, &truth, None).rotation_deg;
        let cube = KeyframeError::between(&predicted, &truth, Some(90.0)).rotation_deg;
        assert!((plain - 88.0).abs() < 1e-6, "{plain}");
        assert!((cube - 2.0).abs() < 1e-6, "{cube}");
        // A period does not hide a wrong read within it.
        let off = KeyframeError::between(&grasp(30.0), &truth, Some(90.0)).rotation_deg;
        assert!((off - 16.0).abs() < 1e-6, "{off}");
    }
}

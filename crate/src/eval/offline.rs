//! Offline evaluation against held-out demonstrations: from the start of each demonstration and from
//! every keyframe, the policy's next keyframe against the demonstrated one — position error, rotation
//! error, gripper and collision accuracy — per keyframe index and over all.

use crate::data::{Episode, discover_keyframes, training_samples};
use crate::model::{Policy, PolicyError};
use serde::{Deserialize, Serialize};

/// Errors at one keyframe index (or over all of them).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct KeyframeMetrics {
    /// Predictions compared.
    pub count: usize,
    /// Mean distance between predicted and demonstrated positions (metres).
    pub position_error_m: f64,
    /// Mean geodesic angle between predicted and demonstrated rotations (degrees).
    pub rotation_error_deg: f64,
    /// Fraction with the right gripper state.
    pub gripper_accuracy: f64,
    /// Fraction with the right collision flag.
    pub collision_accuracy: f64,
}

impl KeyframeMetrics {
    fn add(&mut self, position: f64, rotation: f64, gripper: bool, collision: bool) {
        self.count += 1;
        self.position_error_m += position;
        self.rotation_error_deg += rotation;
        self.gripper_accuracy += f64::from(u8::from(gripper));
        self.collision_accuracy += f64::from(u8::from(collision));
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

/// Compares `policy`'s keyframes with `episodes`' (no demo augmentation: the start frame and each
/// keyframe are the inputs).
pub fn offline(policy: &Policy, episodes: &[Episode]) -> Result<OfflineReport, PolicyError> {
    let mut overall = KeyframeMetrics::default();
    let mut per_keyframe: Vec<KeyframeMetrics> = Vec::new();
    for episode in episodes {
        let keyframes = discover_keyframes(episode);
        for sample in training_samples(episode, &keyframes, None) {
            let p = policy.predict(&episode.frames[sample.frame], sample.step)?;
            let (a, t) = (&p.action, &sample.action);
            let position =
                (0..3).map(|i| (a.position[i] - t.position[i]).powi(2)).sum::<f64>().sqrt();
            let rotation = a.rotation.angle_to(&t.rotation).to_degrees();
            let (g, c) =
                (a.gripper_open == t.gripper_open, a.ignore_collisions == t.ignore_collisions);
            overall.add(position, rotation, g, c);
            if per_keyframe.len() <= sample.step {
                per_keyframe.resize(sample.step + 1, KeyframeMetrics::default());
            }
            per_keyframe[sample.step].add(position, rotation, g, c);
        }
    }
    Ok(OfflineReport {
        overall: overall.finish(),
        per_keyframe: per_keyframe.into_iter().map(KeyframeMetrics::finish).collect(),
    })
}

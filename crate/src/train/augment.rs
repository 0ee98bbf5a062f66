//! The authors' data augmentation for keyframe training: a random SE(3) perturbation about the
//! keyframe — a translation of up to +-0.125 m per axis and a yaw of up to +-45 degrees in 5-degree
//! steps about the keyframe position — applied to the points and the target together (re-drawn when
//! the moved target would leave the bounds), and colour drop (all colours of a sample zeroed with
//! probability 0.4).

use crate::data::KeyframeAction;
use crate::geometry::{Point, Quaternion, SceneBounds, pose::axis_rotation};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The augmentation's ranges.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Augmentation {
    /// Largest translation per axis (metres).
    pub translation: f64,
    /// Largest yaw (degrees).
    pub yaw_degrees: f64,
    /// Yaw step (degrees).
    pub yaw_step_degrees: f64,
    /// Probability of dropping a sample's colours.
    pub colour_drop: f64,
}

impl Default for Augmentation {
    fn default() -> Self {
        Self { translation: 0.125, yaw_degrees: 45.0, yaw_step_degrees: 5.0, colour_drop: 0.4 }
    }
}

impl Augmentation {
    /// No augmentation (evaluation, ablations of it).
    pub fn none() -> Self {
        Self { translation: 0.0, yaw_degrees: 0.0, yaw_step_degrees: 5.0, colour_drop: 0.0 }
    }
}

/// One drawn perturbation: `p -> R (p - pivot) + pivot + t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Perturbation {
    /// Translation (metres).
    pub translation: [f64; 3],
    /// Yaw about the vertical through `pivot` (radians).
    pub yaw: f64,
    /// The keyframe position it turns about.
    pub pivot: [f64; 3],
}

/// Tries before giving up on keeping the target inside the bounds (then: no perturbation).
const TRIES: usize = 10;

impl Perturbation {
    /// The identity.
    pub fn identity(pivot: [f64; 3]) -> Self {
        Self { translation: [0.0; 3], yaw: 0.0, pivot }
    }

    /// Draws a perturbation about `action`'s position that keeps it inside `bounds`.
    pub fn draw(
        aug: &Augmentation,
        action: &KeyframeAction,
        bounds: &SceneBounds,
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let steps = (aug.yaw_degrees / aug.yaw_step_degrees).floor() as i64;
        for _ in 0..TRIES {
            let translation = std::array::from_fn(|_| {
                if aug.translation > 0.0 {
                    rng.random_range(-aug.translation..=aug.translation)
                } else {
                    0.0
                }
            });
            let yaw = if steps > 0 {
                (rng.random_range(-steps..=steps) as f64 * aug.yaw_step_degrees).to_radians()
            } else {
                0.0
            };
            let p = Self { translation, yaw, pivot: action.position };
            if bounds.contains(p.apply(action.position)) {
                return p;
            }
        }
        Self::identity(action.position)
    }

    /// Moves a point.
    #[inline]
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.yaw.sin_cos();
        let d = [p[0] - self.pivot[0], p[1] - self.pivot[1], p[2] - self.pivot[2]];
        [
            c * d[0] - s * d[1] + self.pivot[0] + self.translation[0],
            s * d[0] + c * d[1] + self.pivot[1] + self.translation[1],
            d[2] + self.pivot[2] + self.translation[2],
        ]
    }

    /// Moves a point in f32.
    pub fn apply_point(&self, p: &Point) -> Point {
        self.apply(p.map(f64::from)).map(|x| x as f32)
    }

    /// Moves the target: its position, and its rotation turned by the yaw (canonical form).
    pub fn apply_action(&self, a: &KeyframeAction) -> KeyframeAction {
        let turn: Quaternion = axis_rotation(2, self.yaw);
        KeyframeAction {
            position: self.apply(a.position),
            rotation: turn.compose(&a.rotation).canonical(),
            ..*a
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn action() -> KeyframeAction {
        KeyframeAction {
            position: [0.2, 0.1, 0.9],
            rotation: Quaternion([0.0, 1.0, 0.0, 0.0]),
            gripper_open: true,
            ignore_collisions: false,
        }
    }

    #[test]
    fn points_and_target_move_together() {
        let p = Perturbation { translation: [0.1, -0.05, 0.02], yaw: 0.5, pivot: [0.2, 0.1, 0.9] };
        let a = action();
        let moved = p.apply_action(&a);
        let expected = [0.3, 0.05, 0.92];
        assert!((0..3).all(|i| (moved.position[i] - expected[i]).abs() < 1e-12), "{moved:?}");
        // A point 10 cm from the pivot stays 10 cm from the moved target.
        let q = p.apply([0.3, 0.1, 0.9]);
        let d: f64 = (0..3).map(|i| (q[i] - moved.position[i]).powi(2)).sum::<f64>().sqrt();
        assert!((d - 0.1).abs() < 1e-12);
        assert!(moved.rotation.angle_to(&a.rotation) > 0.49);
    }

    #[test]
    fn drawn_perturbations_stay_in_range_and_bounds() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let bounds = SceneBounds::RLBENCH;
        for _ in 0..200 {
            let p = Perturbation::draw(&Augmentation::default(), &action(), &bounds, &mut rng);
            assert!(p.translation.iter().all(|t| t.abs() <= 0.125));
            let steps = p.yaw.to_degrees() / 5.0;
            assert!(
                (steps - steps.round()).abs() < 1e-9 && p.yaw.to_degrees().abs() <= 45.0 + 1e-9
            );
            assert!(bounds.contains(p.apply(action().position)));
        }
        let none = Perturbation::draw(&Augmentation::none(), &action(), &bounds, &mut rng);
        assert_eq!(none, Perturbation::identity(action().position));
    }
}

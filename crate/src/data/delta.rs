//! Dense control's action (paper, section 3): the gripper's motion to the next frame, expressed in
//! the gripper's own frame (the end-effector frame the dense policy's cloud is in), and its open state
//! after the motion. A demonstration's frames give one action per frame pair, so the suite's
//! episodes, recorded at one frame per 2 cm or 10 degrees of motion at most, are dense
//! demonstrations as they are.

use super::{Episode, discover_keyframes};
use crate::geometry::{Pose, Quaternion};
use serde::{Deserialize, Serialize};

/// The longest motion of one step (metres); the dense closed loop shortens longer ones to it. The
/// suite's demonstrations move at most 2 cm a frame.
pub const MAX_STEP_METRES: f64 = 0.03;

/// The largest turn of one step (radians, 15 degrees); the demonstrations turn at most 10 a frame.
pub const MAX_STEP_RADIANS: f64 = 15.0 * std::f64::consts::PI / 180.0;

/// The cameras a dense policy sees (the paper: a front and a wrist camera).
pub const DENSE_CAMERAS: [&str; 2] = ["front", "wrist"];

/// A step shorter than this (metres) does not move the gripper.
pub const STILL_METRES: f64 = 1e-6;

/// The gripper's motion in one control step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DeltaAction {
    /// The tip's displacement (metres), in the gripper's frame before the step.
    pub translation: [f64; 3],
    /// The turn (rotation vector: axis times radians), in the gripper's frame before the step.
    pub rotation: [f64; 3],
    /// Whether the gripper is open after the step.
    pub gripper_open: bool,
}

impl DeltaAction {
    /// The action that takes the gripper from `from` to `to`, open or not after it.
    pub fn between(from: &Pose, to: &Pose, gripper_open: bool) -> Self {
        let relative = from.inverse().compose(to);
        Self {
            translation: relative.position,
            rotation: relative.rotation.to_axis_angle(),
            gripper_open,
        }
    }

    /// The gripper pose after the step from `pose`.
    pub fn apply(&self, pose: &Pose) -> Pose {
        let relative = Pose {
            position: self.translation,
            rotation: Quaternion::from_axis_angle(self.rotation),
        };
        let mut next = pose.compose(&relative);
        next.rotation = next.rotation.normalized();
        next
    }

    /// The displacement's length (metres).
    pub fn magnitude(&self) -> f64 {
        self.translation.iter().map(|c| c * c).sum::<f64>().sqrt()
    }

    /// Whether the step moves the gripper at all (longer than [`STILL_METRES`]); one that does not
    /// only opens or closes it, and has no direction.
    pub fn moves(&self) -> bool {
        self.magnitude() > STILL_METRES
    }

    /// The turn's angle (radians).
    pub fn angle(&self) -> f64 {
        self.rotation.iter().map(|c| c * c).sum::<f64>().sqrt()
    }

    /// The same action with its displacement and turn shortened to at most `metres` and `radians`
    /// (each scaled on its own, the direction and axis kept).
    pub fn clipped(&self, metres: f64, radians: f64) -> Self {
        let scale = |v: [f64; 3], length: f64, limit: f64| {
            if length > limit { v.map(|c| c * limit / length) } else { v }
        };
        Self {
            translation: scale(self.translation, self.magnitude(), metres),
            rotation: scale(self.rotation, self.angle(), radians),
            gripper_open: self.gripper_open,
        }
    }
}

/// The action of every frame of `episode` but the last: frame `t`'s observation is paired with the
/// motion to frame `t + 1` and the open state there.
pub fn dense_actions(episode: &Episode) -> Vec<DeltaAction> {
    episode
        .frames
        .windows(2)
        .map(|w| {
            // NOTE: as for keyframes (`keyframe_action`), 0.5 is the threshold of RLBench's exact
            // 0.0 / 1.0 open state.
            DeltaAction::between(&w[0].gripper_pose, &w[1].gripper_pose, w[1].gripper_open > 0.5)
        })
        .collect()
}

/// What a dense action's turn is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DenseTurn {
    /// The turn to the next frame (the paper's delta rotation).
    #[default]
    Step,
    /// The turn left to the next keyframe's orientation, of which one step takes at most
    /// [`MAX_STEP_RADIANS`].
    // NOTE: not the paper's. The suite's expert turns evenly along a motion, so a step's turn is
    // the turn left over the frames left: a cube's side faces give the turn left (their normals'
    // azimuth in the gripper's frame, `model::yaw_frames`), the frames left only the distance to
    // where the motion ends. The turn left alone is what those faces show (docs/studies/rotation.md,
    // section 26).
    ToKeyframe,
}

/// The actions of `episode` as a dense policy with `turn` learns them: [`dense_actions`], with
/// [`DenseTurn::ToKeyframe`] each one's turn the one left from its frame to the next keyframe's
/// orientation ([`discover_keyframes`]; the last frame's after the last keyframe).
pub fn dense_labels(episode: &Episode, turn: DenseTurn) -> Vec<DeltaAction> {
    let mut actions = dense_actions(episode);
    if turn == DenseTurn::ToKeyframe {
        let keyframes = discover_keyframes(episode);
        let last = episode.frames.len().saturating_sub(1);
        for (t, action) in actions.iter_mut().enumerate() {
            let k = keyframes.iter().copied().find(|&k| k > t).unwrap_or(last);
            let (from, to) = (&episode.frames[t].gripper_pose, &episode.frames[k].gripper_pose);
            action.rotation = DeltaAction::between(from, to, action.gripper_open).rotation;
        }
    }
    actions
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(position: [f64; 3], euler: [f64; 3]) -> Pose {
        Pose { position, rotation: Quaternion::from_euler_xyz(euler) }
    }

    #[test]
    fn an_action_between_two_poses_takes_the_first_to_the_second() {
        let a = pose([0.2, -0.1, 1.0], [3.1, 0.1, -0.4]);
        let b = pose([0.25, -0.08, 0.97], [3.0, 0.05, -0.2]);
        let action = DeltaAction::between(&a, &b, false);
        let reached = action.apply(&a);
        for i in 0..3 {
            assert!((reached.position[i] - b.position[i]).abs() < 1e-12);
        }
        assert!(reached.rotation.angle_to(&b.rotation) < 1e-9);
        let d: f64 = (0..3).map(|i| (b.position[i] - a.position[i]).powi(2)).sum::<f64>().sqrt();
        assert!((action.magnitude() - d).abs() < 1e-12);
        assert!((action.angle() - a.rotation.angle_to(&b.rotation)).abs() < 1e-9);
    }

    #[test]
    fn the_action_is_in_the_gripper_frame() {
        // A gripper pointing down (180 degrees about x): a move down in the world is +z for it.
        let a = pose([0.0, 0.0, 1.0], [std::f64::consts::PI, 0.0, 0.0]);
        let b = pose([0.0, 0.0, 0.9], [std::f64::consts::PI, 0.0, 0.0]);
        let t = DeltaAction::between(&a, &b, true).translation;
        assert!((t[2] - 0.1).abs() < 1e-12 && t[0].abs() < 1e-12 && t[1].abs() < 1e-12, "{t:?}");
    }

    #[test]
    fn clipping_shortens_without_turning() {
        let action = DeltaAction {
            translation: [0.3, 0.4, 0.0],
            rotation: [0.0, 0.0, 1.0],
            gripper_open: true,
        };
        let c = action.clipped(0.05, 0.25);
        assert!((c.magnitude() - 0.05).abs() < 1e-12 && (c.angle() - 0.25).abs() < 1e-12);
        assert!((c.translation[0] / c.translation[1] - 0.75).abs() < 1e-12);
        assert_eq!(action.clipped(1.0, 2.0), action);
    }
}

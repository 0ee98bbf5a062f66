//! A closed-loop episode step by step, for looking at a failure (`sgrv2 eval --trace`): per step
//! where the gripper was, what the policy did (a dense delta or a keyframe), what came of it and
//! where every object of the scene stood afterwards.

use super::closed_loop::{ClosedLoopEpisode, ClosedLoopStep};
use super::dense_closed_loop::{DenseEpisode, DenseStep};
use crate::data::{DeltaAction, KeyframeAction, Observation};
use crate::sim::StepResult;
use crate::sim::scene::Scene;
use serde::Serialize;

/// One step of an episode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TraceStep {
    /// The episode's seed.
    pub seed: u64,
    /// Steps taken, this one included (1 for the first).
    pub step: usize,
    /// The gripper's tip before the step (world, metres).
    pub gripper_position: [f64; 3],
    /// The gripper's rotation before the step (Euler XYZ, degrees; a top-down grasp at yaw `y` reads
    /// `[180, 0, 180 + y]`).
    pub gripper_euler_deg: [f64; 3],
    /// The policy's action.
    pub action: TracedAction,
    /// What stopped the motion, if anything did.
    pub blocked: Option<String>,
    /// The task's success condition after the step.
    pub success: bool,
    /// Every object after the step: its name, centre (metres) and yaw about the vertical (degrees).
    pub objects: Vec<TracedObject>,
}

/// The action of a [`TraceStep`], as its control mode has it.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum TracedAction {
    /// Dense control: the motion in the gripper's frame and the open state after it.
    Dense(DeltaAction),
    /// Keyframe control: the pose the gripper is sent to.
    Keyframe {
        /// The keyframe's tip (world, metres).
        position: [f64; 3],
        /// Its rotation (Euler XYZ, degrees, as `gripper_euler_deg`).
        euler_deg: [f64; 3],
        /// Whether the gripper is open there.
        gripper_open: bool,
        /// Whether the motion there may ignore collisions.
        ignore_collisions: bool,
    },
}

impl From<&KeyframeAction> for TracedAction {
    fn from(a: &KeyframeAction) -> Self {
        Self::Keyframe {
            position: a.position,
            euler_deg: a.rotation.to_euler_xyz().map(f64::to_degrees),
            gripper_open: a.gripper_open,
            ignore_collisions: a.ignore_collisions,
        }
    }
}

/// An object's place in a [`TraceStep`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TracedObject {
    /// The scene's name for it.
    pub name: String,
    /// Its centre (world, metres).
    pub position: [f64; 3],
    /// Its yaw (degrees).
    pub yaw_deg: f64,
}

impl TraceStep {
    /// The record of `step` of the dense `episode`, taken just after the step.
    pub fn dense(episode: &DenseEpisode, step: &DenseStep) -> Self {
        let action = TracedAction::Dense(step.prediction.action);
        Self::after(episode.seed(), episode.env().scene(), &step.observation, action, &step.result)
    }

    /// The record of `step` of the keyframe `episode`, taken just after the step.
    pub fn keyframe(episode: &ClosedLoopEpisode, step: &ClosedLoopStep) -> Self {
        let action = TracedAction::from(&step.prediction.action);
        Self::after(episode.seed(), episode.env().scene(), &step.observation, action, &step.result)
    }

    /// The record of a step from `observation` that took `action` to `result` and left `scene`.
    fn after(
        seed: u64,
        scene: &Scene,
        observation: &Observation,
        action: TracedAction,
        result: &StepResult,
    ) -> Self {
        let gripper = observation.gripper_pose;
        let objects = (0..scene.objects.len())
            .map(|i| {
                let pose = scene.object_pose(i);
                TracedObject {
                    name: scene.objects[i].name.clone(),
                    position: pose.position,
                    yaw_deg: pose.rotation.to_euler_xyz()[2].to_degrees(),
                }
            })
            .collect();
        Self {
            seed,
            step: result.steps,
            gripper_position: gripper.position,
            gripper_euler_deg: gripper.rotation.to_euler_xyz().map(f64::to_degrees),
            action,
            blocked: result.blocked.clone(),
            success: result.success,
            objects,
        }
    }
}

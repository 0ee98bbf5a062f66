//! A dense closed-loop episode step by step, for looking at a failure (`sgrv2 eval --trace`): per
//! step where the gripper was, what the policy did, what came of it and where every object of the
//! scene stood afterwards.

use super::dense_closed_loop::{DenseEpisode, DenseStep};
use crate::data::DeltaAction;
use serde::Serialize;

/// One step of a dense episode.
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
    pub action: DeltaAction,
    /// What stopped the motion, if anything did.
    pub blocked: Option<String>,
    /// The task's success condition after the step.
    pub success: bool,
    /// Every object after the step: its name, centre (metres) and yaw about the vertical (degrees).
    pub objects: Vec<TracedObject>,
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
    /// The record of `step` of `episode`, taken just after the step.
    pub fn new(episode: &DenseEpisode, step: &DenseStep) -> Self {
        let gripper = step.observation.gripper_pose;
        let scene = episode.env().scene();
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
            seed: episode.seed(),
            step: step.result.steps,
            gripper_position: gripper.position,
            gripper_euler_deg: gripper.rotation.to_euler_xyz().map(f64::to_degrees),
            action: step.prediction.action,
            blocked: step.result.blocked.clone(),
            success: step.result.success,
            objects,
        }
    }
}

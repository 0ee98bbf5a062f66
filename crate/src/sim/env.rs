//! The closed-loop environment: `reset(seed)`, `observe()`, `step(keyframe_action)`, as RLBench's
//! evaluation runs a policy — a keyframe is executed by moving the gripper there (straight line,
//! collisions checked unless the action ignores them), then opening or closing it; an action the
//! robot cannot carry out ends the episode as a failure; the episode ends at success or after 25
//! keyframe steps.

use super::motion::{actuate, move_to};
use super::render::render_rig;
use super::rig::rig;
use super::scene::Scene;
use super::tasks::{Palette, Task, reset};
use crate::data::{KeyframeAction, Observation};
use crate::geometry::{Pose, SceneBounds};
use serde::{Deserialize, Serialize};

/// Keyframe steps before an episode ends, as in RLBench's evaluation.
pub const MAX_STEPS: usize = 25;

/// Arm joints RLBench records (not simulated here: the suite moves the gripper kinematically).
const ARM_JOINTS: usize = 7;

/// What a step did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepResult {
    /// The task's success condition holds.
    pub success: bool,
    /// The episode is over (success, a failed action, or the step limit).
    pub done: bool,
    /// Why the action could not be carried out, if it could not.
    pub blocked: Option<String>,
    /// Keyframe steps taken so far.
    pub steps: usize,
}

/// The per-frame signals that are not in the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameSignals {
    /// The same value for every arm joint (RLBench's keyframe heuristic reads these).
    pub joint_speed: f64,
    /// The planner flag of the current motion.
    pub ignore_collisions: bool,
}

/// Records the robot's state as an RLBench observation, with the rig's views when `render` is set.
pub fn observation(
    task: &dyn Task,
    scene: &Scene,
    label: String,
    signals: FrameSignals,
    render: bool,
) -> Observation {
    let cameras = if render { render_rig(scene, &rig(&scene.gripper.pose)) } else { Vec::new() };
    let g = &scene.gripper;
    Observation {
        label,
        cameras,
        gripper_pose: g.pose,
        gripper_open: if g.open { 1.0 } else { 0.0 },
        gripper_joint_positions: [g.gap / 2.0, g.gap / 2.0],
        joint_positions: vec![0.0; ARM_JOINTS],
        joint_velocities: vec![signals.joint_speed; ARM_JOINTS],
        ignore_collisions: signals.ignore_collisions,
        task_low_dim_state: task.low_dim_state(scene),
    }
}

/// One task episode in closed loop.
pub struct Env {
    task: &'static dyn Task,
    seed: u64,
    palette: Palette,
    scene: Scene,
    steps: usize,
    last: Option<StepResult>,
}

impl Env {
    /// The task's episode for `seed`, its distractors coloured from `palette`.
    pub fn new(task: &'static dyn Task, seed: u64, palette: Palette) -> Self {
        Self { task, seed, palette, scene: reset(task, seed, palette), steps: 0, last: None }
    }

    /// Starts over with a new seed (the same palette).
    pub fn reset(&mut self, seed: u64) {
        *self = Self::new(self.task, seed, self.palette);
    }

    /// The task.
    pub fn task(&self) -> &'static dyn Task {
        self.task
    }

    /// The scene as it is now.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Keyframe steps taken (the policy's time feature).
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// What the cameras and the robot's sensors see now.
    pub fn observe(&self) -> Observation {
        let label = format!("{} seed {} step {}", self.task.name(), self.seed, self.steps);
        let signals = FrameSignals { joint_speed: 0.0, ignore_collisions: false };
        observation(self.task, &self.scene, label, signals, true)
    }

    /// Executes one keyframe action.
    pub fn step(&mut self, action: &KeyframeAction) -> StepResult {
        if let Some(last) = self.last.as_ref().filter(|l| l.done) {
            return last.clone();
        }
        self.steps += 1;
        let target = Pose { position: action.position, rotation: action.rotation.normalized() };
        let moved = move_to(
            &mut self.scene,
            &target,
            action.ignore_collisions,
            &SceneBounds::RLBENCH,
            |_, _, _| {},
        );
        let blocked = moved.err().map(|b| b.to_string());
        if blocked.is_none() {
            actuate(&mut self.scene, action.gripper_open);
        }
        let success = blocked.is_none() && self.task.success(&self.scene);
        let result = StepResult {
            success,
            done: success || blocked.is_some() || self.steps >= MAX_STEPS,
            blocked,
            steps: self.steps,
        };
        self.last = Some(result.clone());
        result
    }
}

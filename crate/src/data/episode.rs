//! The data the policy consumes and produces: an [`Episode`] of [`Observation`]s (per-camera RGB-D with
//! calibration, and the robot's proprioception), and the [`KeyframeAction`] it predicts.

use crate::geometry::{Camera, Pose, Quaternion};
use serde::{Deserialize, Serialize};

/// An 8-bit RGB image, row-major, 3 bytes per pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbImage {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `height * width * 3` bytes.
    pub data: Vec<u8>,
}

impl RgbImage {
    /// The colour of pixel index `i` (row-major).
    #[inline]
    pub fn pixel(&self, i: usize) -> [u8; 3] {
        [self.data[3 * i], self.data[3 * i + 1], self.data[3 * i + 2]]
    }
}

/// A metric depth image (metres along the optical axis), row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthImage {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `height * width` depths in metres, all finite.
    pub metres: Vec<f32>,
}

/// One camera's view in one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraView {
    /// The camera's name (`front`, `left_shoulder`, `right_shoulder`, `wrist` in RLBench).
    pub name: String,
    /// Calibration for this frame (the wrist camera moves with the gripper).
    pub camera: Camera,
    /// Near clipping distance of the depth encoding (metres).
    pub near: f64,
    /// Far clipping distance of the depth encoding (metres).
    pub far: f64,
    /// Colour.
    pub rgb: RgbImage,
    /// Depth, pixel-aligned with `rgb`.
    pub depth: DepthImage,
}

/// One time step of a demonstration or a closed-loop run.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// A name for messages and pictures, e.g. `episode0 frame 12`.
    pub label: String,
    /// The camera views, in the order the point cloud concatenates them.
    pub cameras: Vec<CameraView>,
    /// Gripper tip pose in the world frame.
    pub gripper_pose: Pose,
    /// 1.0 open, 0.0 closed (RLBench's float; compared exactly by the keyframe heuristic).
    pub gripper_open: f64,
    /// Finger joint positions (metres).
    pub gripper_joint_positions: [f64; 2],
    /// Arm joint positions (radians).
    pub joint_positions: Vec<f64>,
    /// Arm joint velocities (drive the keyframe heuristic).
    pub joint_velocities: Vec<f64>,
    /// The motion planner's ignore-collisions flag.
    pub ignore_collisions: bool,
    /// Task-specific state (for reach_target, the target position).
    pub task_low_dim_state: Vec<f64>,
}

/// A demonstration: the frames in order, with where they came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    /// Where the episode was read from (folder path, or path inside a drop).
    pub name: String,
    /// The task, when the folder layout tells it (`<task>/variation<v>/episodes/episode<k>`).
    pub task: Option<String>,
    /// The variation, from the folder name or `variation_number.pkl`.
    pub variation: Option<u32>,
    /// The frames (read with `rlbench::EpisodeImages::Timeline`, only the timeline's frames have
    /// camera views).
    pub frames: Vec<Observation>,
    /// Things that were accepted but deserve a look (e.g. an old pickle without `ignore_collisions`).
    pub warnings: Vec<String>,
}

/// The policy's output: the next keyframe of the gripper.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeyframeAction {
    /// Gripper tip position (metres, world frame).
    pub position: [f64; 3],
    /// Gripper orientation, canonical (`w >= 0`).
    pub rotation: Quaternion,
    /// Whether the gripper is open at the keyframe.
    pub gripper_open: bool,
    /// Whether the motion to the keyframe may ignore collisions.
    pub ignore_collisions: bool,
}

impl KeyframeAction {
    /// The authors' 9-vector `[x, y, z, qx, qy, qz, qw, gripper_open, ignore_collisions]`.
    pub fn to_vec9(&self) -> [f64; 9] {
        let [x, y, z] = self.position;
        let [qx, qy, qz, qw] = self.rotation.0;
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        [x, y, z, qx, qy, qz, qw, flag(self.gripper_open), flag(self.ignore_collisions)]
    }

    /// The gripper pose of the keyframe.
    pub fn pose(&self) -> Pose {
        Pose { position: self.position, rotation: self.rotation }
    }
}

//! Demonstrations: the expert's keyframes executed with the same kinematics as the closed loop,
//! recorded as RLBench records them — intermediate frames along each motion (so demo augmentation has
//! starts), the arm at rest (joint velocities 0) on arriving at a keyframe and moving (0.4) between,
//! and a gripper change shown on the frame after the arrival. RLBench's keyframe heuristic then
//! recovers exactly the expert's keyframes: a stop is a keyframe unless the gripper changes on the next
//! frame (then that frame is), segments of at least 6 frames keep stops clear of the heuristic's
//! 4-frame buffer, and the last frame ends the last motion.

use super::detours::{Detour, with_detours};
use super::env::{FrameSignals, observation};
use super::motion::{actuate, move_to};
use super::scene::Scene;
use super::tasks::{Palette, Task, Waypoint, distance, reset};
use crate::data::{Episode, Observation};
use crate::geometry::{Pose, SceneBounds};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

/// Joint speed recorded while the arm moves (above the heuristic's 0.1).
const MOVING: f64 = 0.4;
/// Fewest frames per motion.
const MIN_FRAMES: usize = 6;
/// Metres of motion per recorded frame.
const METRES_PER_FRAME: f64 = 0.02;
/// Radians of rotation per recorded frame.
const RADIANS_PER_FRAME: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// The frames a motion from `from` to `to` takes at the demonstrations' pace ([`METRES_PER_FRAME`],
/// [`RADIANS_PER_FRAME`]), one at least; the dense expert steps at it too.
pub(super) fn frames_at_pace(from: &Pose, to: &Pose) -> usize {
    ((distance(from.position, to.position) / METRES_PER_FRAME).ceil() as usize)
        .max((from.rotation.angle_to(&to.rotation) / RADIANS_PER_FRAME).ceil() as usize)
        .max(1)
}

/// A recorded demonstration.
#[derive(Clone, Debug)]
pub struct Demonstration {
    /// The frames, as the importer would read them.
    pub episode: Episode,
    /// The frame of every expert keyframe.
    pub keyframes: Vec<usize>,
    /// The expert's keyframes.
    pub waypoints: Vec<Waypoint>,
    /// Whether the task was done at the end.
    pub success: bool,
}

/// Why a demonstration could not be recorded.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DemoError {
    /// The expert's motion was blocked (a bug in the expert or the scene).
    #[error("{task} seed {seed}: the expert's keyframe {keyframe} cannot be reached: {reason}")]
    Blocked {
        /// The task.
        task: String,
        /// The seed.
        seed: u64,
        /// Which keyframe.
        keyframe: usize,
        /// Why.
        reason: String,
    },
}

/// Records the expert of `task` on the scene of `seed`.
pub fn demonstrate(task: &'static dyn Task, seed: u64) -> Result<Demonstration, DemoError> {
    record_demonstration(task, seed, true)
}

/// The episodes of [`demonstrate`] for each seed of `seeds`, in order.
pub fn demonstration_episodes(
    task: &'static dyn Task,
    seeds: impl IntoIterator<Item = u64>,
) -> Result<Vec<Episode>, DemoError> {
    seeds.into_iter().map(|seed| demonstrate(task, seed).map(|d| d.episode)).collect()
}

/// Records the expert; with `render` false the frames carry the robot's signals but no camera views
/// (what keyframe discovery reads, at a fraction of the cost).
pub fn record_demonstration(
    task: &'static dyn Task,
    seed: u64,
    render: bool,
) -> Result<Demonstration, DemoError> {
    record_in_scene(task, seed, reset(task, seed, Palette::Training), render)
}

/// Records the expert of `task` on the scene of `seed` with a detour before each grasp
/// ([`super::detours`], drawn from a generator seeded by `seed`); with `render` false, without
/// camera views.
pub fn demonstrate_with_detours(
    task: &'static dyn Task,
    seed: u64,
    detour: &Detour,
    render: bool,
) -> Result<Demonstration, DemoError> {
    let scene = reset(task, seed, Palette::Training);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let waypoints = with_detours(&task.expert(&scene), detour, &mut rng);
    record_waypoints(task, seed, scene, waypoints, render)
}

/// Records the expert of `task` on `scene`, the scene of `seed` as a study changed it (the episode
/// and any error are named by `seed`).
pub fn record_in_scene(
    task: &'static dyn Task,
    seed: u64,
    scene: Scene,
    render: bool,
) -> Result<Demonstration, DemoError> {
    let waypoints = task.expert(&scene);
    record_waypoints(task, seed, scene, waypoints, render)
}

/// Records `waypoints` executed on `scene` as a demonstration of `task` at `seed`.
fn record_waypoints(
    task: &'static dyn Task,
    seed: u64,
    mut scene: Scene,
    waypoints: Vec<Waypoint>,
    render: bool,
) -> Result<Demonstration, DemoError> {
    let name = format!("{} seed {seed}", task.name());
    let mut frames: Vec<Observation> = Vec::new();
    let record = |scene: &Scene, speed: f64, ignore: bool, frames: &mut Vec<Observation>| {
        let label = format!("{name} frame {}", frames.len());
        let signals = FrameSignals { joint_speed: speed, ignore_collisions: ignore };
        frames.push(observation(task, scene, label, signals, render));
    };
    record(&scene, 0.0, false, &mut frames);
    let mut keyframes = Vec::with_capacity(waypoints.len());
    for (k, w) in waypoints.iter().enumerate() {
        let n = MIN_FRAMES.max(frames_at_pace(&scene.gripper.pose, &w.pose));
        // Record a frame each time the motion passes the next n-th of its substeps.
        let mut recorded = 0;
        let mut pending: Vec<Scene> = Vec::new();
        move_to(&mut scene, &w.pose, w.ignore_collisions, &SceneBounds::RLBENCH, |s, k, total| {
            while recorded < n && k * n >= (recorded + 1) * total {
                recorded += 1;
                pending.push(s.clone());
            }
        })
        .map_err(|b| DemoError::Blocked {
            task: task.name().into(),
            seed,
            keyframe: k,
            reason: b.to_string(),
        })?;
        let last = pending.len();
        for (i, s) in pending.iter().enumerate() {
            let speed = if i + 1 == last { 0.0 } else { MOVING };
            record(s, speed, w.ignore_collisions, &mut frames);
        }
        if w.gripper_open != scene.gripper.open {
            actuate(&mut scene, w.gripper_open);
            record(&scene, 0.0, w.ignore_collisions, &mut frames);
        }
        keyframes.push(frames.len() - 1);
    }
    let success = task.success(&scene);
    let episode = Episode {
        name,
        task: Some(task.name().into()),
        variation: Some(0),
        frames,
        warnings: Vec::new(),
    };
    Ok(Demonstration { episode, keyframes, waypoints, success })
}

#[cfg(test)]
mod tests {
    use super::demonstrate;
    use crate::data::{DeltaAction, DenseTurn, dense_actions, dense_labels, discover_keyframes};
    use crate::geometry::Quaternion;
    use crate::sim::task_by_name;

    #[test]
    fn a_turn_to_the_keyframe_is_what_the_steps_left_turn_together() {
        let demo = demonstrate(task_by_name("pick_and_lift").unwrap(), 3).unwrap();
        let episode = &demo.episode;
        let (steps, left) =
            (dense_labels(episode, DenseTurn::Step), dense_labels(episode, DenseTurn::ToKeyframe));
        assert_eq!(steps, dense_actions(episode));
        let keyframes = discover_keyframes(episode);
        assert_eq!(keyframes, demo.keyframes);
        let approach = keyframes[0];
        // Frame 0's turn left is every step's turn to the approach, composed.
        let mut pose = episode.frames[0].gripper_pose;
        for action in &steps[..approach] {
            pose = action.apply(&pose);
        }
        let composed = DeltaAction::between(&episode.frames[0].gripper_pose, &pose, true);
        let turn = |v: [f64; 3]| Quaternion::from_axis_angle(v);
        assert!(turn(left[0].rotation).angle_to(&turn(composed.rotation)) < 1e-9);
        assert!(left[0].angle() > 5f64.to_radians(), "seed 3's block needs a turn");
        // Translations and open states are the steps'; on the approach keyframe the next is the grasp.
        for (s, l) in steps.iter().zip(&left) {
            assert_eq!((s.translation, s.gripper_open), (l.translation, l.gripper_open));
        }
        let at = |t: usize| episode.frames[t].gripper_pose;
        let next = DeltaAction::between(&at(approach), &at(keyframes[1]), true).rotation;
        assert_eq!(left[approach].rotation, next);
    }
}

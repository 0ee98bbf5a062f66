//! The task suite: each task builds a randomized scene from a seed, knows its scripted expert (the
//! keyframes an RLBench demonstration would have) and its success condition. Names follow RLBench's
//! tasks where the task matches.

mod open_drawer;
mod pick_and_lift;
mod push_button;
mod put_item_in_drawer;
mod reach_target;
mod slide_block_to_color_target;
mod stack_blocks;
mod turn_tap;

pub use super::palette::{Palette, colour, other_colours};
use super::robot::START_POSE;
use super::scene::{Gripper, MAX_GAP, Object, ObjectKind, Scene};
use super::shapes::Shape;
use crate::geometry::{Pose, Quaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// One keyframe of an expert: where the gripper goes, whether it is open there, and whether the
/// motion there may ignore collisions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Waypoint {
    /// Gripper tip pose.
    pub pose: Pose,
    /// Open at the keyframe.
    pub gripper_open: bool,
    /// The motion to it may ignore collisions.
    pub ignore_collisions: bool,
}

/// A task of the suite.
pub trait Task: Sync {
    /// RLBench-style name (`reach_target`).
    fn name(&self) -> &'static str;
    /// One line for `sgrv2 generate --list`.
    fn description(&self) -> &'static str;
    /// The instruction RLBench would store in `variation_descriptions.pkl`.
    fn instruction(&self) -> &'static str;
    /// A randomized initial scene, its distractors coloured from `palette`.
    fn scene(&self, rng: &mut ChaCha8Rng, palette: Palette) -> Scene;
    /// The expert's keyframes from the initial scene.
    fn expert(&self, scene: &Scene) -> Vec<Waypoint>;
    /// Whether the task is done.
    fn success(&self, scene: &Scene) -> bool;
    /// RLBench's `task_low_dim_state` (object positions the task is about).
    fn low_dim_state(&self, scene: &Scene) -> Vec<f64>;
    /// How the expert's gripper yaw answers a turn of the whole scene (the training perturbation's
    /// rotation label follows it).
    fn expert_yaw(&self) -> ExpertYaw;
}

/// How an expert's keyframe yaw answers a turn of the whole scene about the vertical: what the
/// expert would do in the turned scene, and so the rotation label a yaw-perturbed training example
/// must carry for the label to stay a function of what the cloud shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExpertYaw {
    /// The yaw turns with the scene (the authors' augmentation; right when the object the gripper
    /// aligns with shows its orientation and has no symmetry the expert folds).
    #[default]
    Turns,
    /// The yaw stays whatever the scene's turn (a target with no orientation, such as a sphere or a
    /// round button: the expert always points the same way).
    Fixed,
    /// The yaw turns with the scene, then by whole periods back to within half a period of a
    /// gripper pointing down at yaw 0 ([`top_down`]`(0)`): the expert's fold of a symmetric
    /// object's yaw (a cube every 90 degrees).
    TurnsModulo {
        /// The object's symmetry (degrees).
        period_degrees: f64,
    },
}

/// Every task, in `--list` order.
pub fn all_tasks() -> [&'static dyn Task; 8] {
    [
        &reach_target::ReachTarget,
        &push_button::PushButton,
        &pick_and_lift::PickAndLift,
        &slide_block_to_color_target::SlideBlockToColorTarget,
        &stack_blocks::StackBlocks,
        &open_drawer::OpenDrawer,
        &put_item_in_drawer::PutItemInDrawer,
        &turn_tap::TurnTap,
    ]
}

/// The task called `name`.
pub fn task_by_name(name: &str) -> Option<&'static dyn Task> {
    all_tasks().into_iter().find(|t| t.name() == name)
}

/// The initial scene of `task` for `seed`, its distractors coloured from `palette`.
pub fn reset(task: &dyn Task, seed: u64, palette: Palette) -> Scene {
    task.scene(&mut ChaCha8Rng::seed_from_u64(seed), palette)
}

pub use crate::geometry::bounds::TABLE_TOP;

/// The room (floor, walls, ceiling) and the wooden table with its white rim, the gripper at RLBench's
/// start pose, open.
pub fn base_scene() -> Scene {
    let at = |p: [f64; 3]| Pose { position: p, rotation: Quaternion::IDENTITY };
    let solid = |name: &str, half: [f64; 3], p: [f64; 3], c: [f64; 3]| {
        Object::new(name, Shape::Box { half }, at(p), c, ObjectKind::Static)
    };
    let wall = [0.0, 0.22, 0.24];
    Scene {
        objects: vec![
            solid("floor", [6.0, 6.0, 0.05], [0.0, 0.0, -0.05], [0.83, 0.81, 0.76]),
            solid("ceiling", [6.0, 6.0, 0.05], [0.0, 0.0, 3.05], [0.9, 0.9, 0.9]),
            solid("wall_back", [0.05, 6.0, 3.0], [-2.55, 0.0, 1.5], wall),
            solid("wall_front", [0.05, 6.0, 3.0], [3.05, 0.0, 1.5], wall),
            solid("wall_left", [6.0, 0.05, 3.0], [0.0, 2.55, 1.5], wall),
            solid("wall_right", [6.0, 0.05, 3.0], [0.0, -2.55, 1.5], wall),
            solid("table", [0.8, 0.75, 0.025], [0.2, 0.0, TABLE_TOP - 0.025], [0.78, 0.63, 0.35]),
            solid(
                "table_rim",
                [0.82, 0.77, 0.02],
                [0.2, 0.0, TABLE_TOP - 0.03],
                [0.95, 0.95, 0.93],
            ),
            solid("table_base", [0.7, 0.65, 0.36], [0.2, 0.0, 0.36], [0.6, 0.6, 0.6]),
        ],
        links: Vec::new(),
        gripper: Gripper { pose: START_POSE, open: true, gap: MAX_GAP },
        held: None,
    }
}

/// A gripper pointing straight down whose fingers close across yaw `yaw` (radians): at yaw 0 it is
/// RLBench's `[0, 1, 0, 0]`.
pub fn top_down(yaw: f64) -> Quaternion {
    Quaternion::from_euler_xyz([std::f64::consts::PI, 0.0, std::f64::consts::PI + yaw])
}

/// A waypoint.
pub fn waypoint(position: [f64; 3], rotation: Quaternion, open: bool, ignore: bool) -> Waypoint {
    Waypoint { pose: Pose { position, rotation }, gripper_open: open, ignore_collisions: ignore }
}

/// `n` positions on the table, uniform in `x` x `y`, at least `apart` from each other.
pub fn spread(
    rng: &mut ChaCha8Rng,
    n: usize,
    x: [f64; 2],
    y: [f64; 2],
    apart: f64,
) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(n);
    let mut attempts = 0;
    while out.len() < n {
        attempts += 1;
        let p = [rng.random_range(x[0]..x[1]), rng.random_range(y[0]..y[1])];
        let free =
            out.iter().all(|q| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() >= apart);
        // A region too small for `n` points apart still gives `n` points, after many tries.
        if free || attempts > 10_000 {
            out.push(p);
        }
    }
    out
}

/// A cube of side `side` resting on the table at `xy` with yaw `yaw`.
pub fn cube(
    name: &str,
    xy: [f64; 2],
    yaw: f64,
    side: f64,
    c: [f64; 3],
    kind: ObjectKind,
) -> Object {
    let pose = Pose {
        position: [xy[0], xy[1], TABLE_TOP + side / 2.0],
        rotation: Quaternion::from_euler_xyz([0.0, 0.0, yaw]),
    };
    Object::new(name, Shape::Box { half: [side / 2.0; 3] }, pose, c, kind)
}

/// The horizontal distance between two points.
pub fn planar_distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// The distance between two points.
pub fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

/// A point `dz` above `p`.
pub fn above(p: [f64; 3], dz: f64) -> [f64; 3] {
    [p[0], p[1], p[2] + dz]
}

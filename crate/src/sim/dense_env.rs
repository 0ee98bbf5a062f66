//! Dense control's closed loop: every step the policy gives a [`DeltaAction`] (a motion in the
//! gripper's frame and the open state after it); the gripper moves by it in small substeps, meets the
//! scene as it goes (pushables and buttons give way, anything else stops it: there is no planner to
//! refuse the motion), then opens or closes. The episode ends at success or at the task's step limit.

use super::env::{FrameSignals, StepResult, observation};
use super::motion::{Blocked, Contact, actuate, advance, interpolate, substeps};
use super::render::render_rig;
use super::rig::rig;
use super::scene::Scene;
use super::tasks::{Palette, Task, reset};
use crate::data::{DENSE_CAMERAS, DeltaAction, MAX_STEP_METRES, MAX_STEP_RADIANS, Observation};
use crate::geometry::SceneBounds;

/// Steps before an episode of `task` ends: twice its longest demonstration to success (seeds 0-49,
/// one action per frame; 36, 41, 63, 73, 84, 44, 98 and 45 steps in `--list` order), rounded up to
/// ten, so that a policy has room to correct itself but not to wander for ever.
pub fn step_limit(task: &dyn Task) -> usize {
    match task.name() {
        "reach_target" => 80,
        "push_button" => 90,
        "pick_and_lift" => 130,
        "slide_block_to_color_target" => 150,
        "stack_blocks" => 170,
        "open_drawer" => 90,
        "put_item_in_drawer" => 200,
        _ => 90,
    }
}

/// One task episode under dense control.
pub struct DenseEnv {
    task: &'static dyn Task,
    seed: u64,
    palette: Palette,
    scene: Scene,
    steps: usize,
    last: Option<StepResult>,
}

impl DenseEnv {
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

    /// Steps taken.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// What the front and wrist cameras and the robot's sensors see now.
    pub fn observe(&self) -> Observation {
        let label = format!("{} seed {} dense step {}", self.task.name(), self.seed, self.steps);
        let signals = FrameSignals { joint_speed: 0.0, ignore_collisions: false };
        let mut obs = observation(self.task, &self.scene, label, signals, false);
        let cameras: Vec<_> = rig(&self.scene.gripper.pose)
            .into_iter()
            .filter(|c| DENSE_CAMERAS.contains(&c.name))
            .collect();
        obs.cameras = render_rig(&self.scene, &cameras);
        obs
    }

    /// Executes one action (shortened to [`MAX_STEP_METRES`] and [`MAX_STEP_RADIANS`]): the gripper
    /// opens or closes first, then moves. A motion that meets an obstacle slides along it where it
    /// met it from above and stops where it cannot; one that leaves the workspace is not made.
    /// `blocked` says what it met, and the episode goes on.
    // NOTE: the gripper acts before the arm, as a controller that waits for its gripper does. The
    // experts never move while they open or close (that frame pair is still), so their replays are
    // the same either way; a policy, which does not see whether it has closed yet (no
    // proprioception), blends the still close with the lift after it. Moving first, the
    // pick_and_lift and stack_blocks policies with the yaw frame rose 1.3-1.7 cm (medians) in the
    // step that closed (seeds 100000-100049), and a grasp needs the tip within 5 mm of the cube's centre height
    // (`sim::motion::actuate`; docs/studies/rotation.md, section 26).
    pub fn step(&mut self, action: &DeltaAction) -> StepResult {
        if let Some(last) = self.last.as_ref().filter(|l| l.done) {
            return last.clone();
        }
        self.steps += 1;
        let action = action.clipped(MAX_STEP_METRES, MAX_STEP_RADIANS);
        actuate(&mut self.scene, action.gripper_open);
        let blocked = self.move_by(&action).err().map(|b| b.to_string());
        let success = self.task.success(&self.scene);
        let result = StepResult {
            success,
            done: success || self.steps >= step_limit(self.task),
            blocked,
            steps: self.steps,
        };
        self.last = Some(result.clone());
        result
    }

    /// Moves the gripper by `action` substep by substep. A substep that meets an obstacle is tried
    /// again at the gripper's present height: the motion slides along what it met from above (the
    /// table, a base), and stops only where that is blocked too. The first contact is reported.
    // NOTE: a physics simulator's table, as in ManiSkill2 where the paper runs dense control,
    // cancels the motion into it and lets the gripper slide; stopping dead at the first contact, as
    // keyframe execution refuses a colliding motion, refused every later action with some downward
    // component. Measured on the shipped push_button model (50 seeds): 14 successes either way, the
    // failures still end pressing on the table beside the button, so its failures are the
    // policy's aim, not the contact model.
    fn move_by(&mut self, action: &DeltaAction) -> Result<(), Blocked> {
        let start = self.scene.gripper.pose;
        let target = action.apply(&start);
        if !SceneBounds::RLBENCH.contains(target.position) {
            return Err(Blocked::OutOfReach);
        }
        let total = substeps(&start, &target);
        let mut contact = None;
        for k in 1..=total {
            let pose = interpolate(&start, &target, k as f64 / total as f64);
            let Err(blocked) = advance(&mut self.scene, pose, Contact::Yielding) else { continue };
            let mut level = pose;
            level.position[2] = self.scene.gripper.pose.position[2];
            contact.get_or_insert(blocked);
            advance(&mut self.scene, level, Contact::Yielding)?;
        }
        contact.map_or(Ok(()), Err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::dense_actions;
    use crate::sim::demo::record_demonstration;
    use crate::sim::{all_tasks, task_by_name};

    /// The environment of `task` at `seed` after the expert's actions before the one `stop` picks,
    /// with the expert's actions and that index.
    fn replayed_until(
        task: &str,
        seed: u64,
        stop: impl Fn(&[DeltaAction]) -> usize,
    ) -> (DenseEnv, Vec<DeltaAction>, usize) {
        let task = task_by_name(task).unwrap();
        let demo = record_demonstration(task, seed, false).unwrap();
        let actions = dense_actions(&demo.episode);
        let until = stop(&actions);
        let mut env = DenseEnv::new(task, seed, Palette::Training);
        for action in &actions[..until] {
            env.step(action);
        }
        (env, actions, until)
    }

    /// The index of the first action that closes the gripper.
    fn first_close(actions: &[DeltaAction]) -> usize {
        actions.iter().position(|a| !a.gripper_open).unwrap()
    }

    #[test]
    fn a_step_that_closes_and_lifts_grasps_first() {
        let (mut env, actions, close) = replayed_until("pick_and_lift", 4, first_close);
        assert!(!actions[close].moves(), "the expert closes standing still");
        let block = env.scene().find("block").unwrap();
        let before = env.scene().object_pose(block).position[2];
        // The close and the lift after it in one step.
        let both = DeltaAction { gripper_open: false, ..actions[close + 1] };
        assert!(both.moves());
        let r = env.step(&both);
        assert_eq!((r.blocked, env.scene().held_object()), (None, Some(block)));
        let after = env.scene().object_pose(block).position[2];
        assert!(after - before > 0.01, "the block rose {} m", after - before);
    }

    #[test]
    fn a_held_cube_lowered_too_far_stops_on_the_one_below() {
        let (mut env, _, _) = replayed_until("stack_blocks", 2, |actions| {
            let grasp = first_close(actions);
            grasp + actions[grasp..].iter().position(|a| a.gripper_open).unwrap()
        });
        let (red, blue) =
            (env.scene().find("red_block").unwrap(), env.scene().find("blue_block").unwrap());
        assert_eq!(env.scene().held_object(), Some(red));
        // 3 cm further down (the gripper points down: its +z), still closed.
        let down =
            DeltaAction { translation: [0.0, 0.0, 0.03], rotation: [0.0; 3], gripper_open: false };
        let r = env.step(&down);
        assert_eq!(
            r.blocked.as_deref(),
            Some("the held `red_block` would press into `blue_block`")
        );
        let (r_box, b_box) = (env.scene().object_box(red), env.scene().object_box(blue));
        let gap = (r_box.centre.z - r_box.half[2]) - (b_box.centre.z + b_box.half[2]);
        assert!(
            gap > -0.001 && gap < 0.01,
            "the red cube's bottom is {gap} m above the blue's top"
        );
        let open = DeltaAction { translation: [0.0; 3], gripper_open: true, ..down };
        assert!(env.step(&open).success);
    }

    #[test]
    fn replaying_a_demonstration_s_actions_does_the_task_on_its_path_within_half_the_limit() {
        for task in all_tasks() {
            let mut longest = 0;
            for seed in 0..50 {
                let demo = record_demonstration(task, seed, false).unwrap();
                let actions = dense_actions(&demo.episode);
                let mut env = DenseEnv::new(task, seed, Palette::Training);
                let mut last = None;
                for (t, action) in actions.iter().enumerate() {
                    let r = env.step(action);
                    assert_eq!(r.blocked, None, "{} seed {seed} step {t}", task.name());
                    if r.done {
                        last = Some(r);
                        break;
                    }
                    let want = demo.episode.frames[t + 1].gripper_pose;
                    let got = env.scene().gripper.pose;
                    for i in 0..3 {
                        let off = (got.position[i] - want.position[i]).abs();
                        assert!(off < 1e-9, "{} seed {seed} step {t}: {got:?}", task.name());
                    }
                    assert!(got.rotation.angle_to(&want.rotation) < 1e-6);
                    last = Some(r);
                }
                let last = last.unwrap();
                assert!(last.success, "{} seed {seed}: {last:?}", task.name());
                longest = longest.max(last.steps);
            }
            assert!(2 * longest <= step_limit(task), "{}: longest {longest}", task.name());
        }
    }

    #[test]
    fn an_obstacle_stops_the_gripper_and_the_episode_goes_on() {
        let task = crate::sim::task_by_name("pick_and_lift").unwrap();
        let mut env = DenseEnv::new(task, 3, Palette::Training);
        // The gripper points down, so +z in its frame is down in the world: drive it into the table.
        let down =
            DeltaAction { translation: [0.0, 0.0, 0.03], rotation: [0.0; 3], gripper_open: true };
        let mut blocked = None;
        for _ in 0..60 {
            let r = env.step(&down);
            assert!(!r.done, "{r:?}");
            if r.blocked.is_some() {
                blocked = r.blocked;
                break;
            }
        }
        let blocked = blocked.expect("the table stops the gripper");
        assert!(blocked.contains("`table`") || blocked.contains("outside"), "{blocked}");
        let z = env.scene().gripper.pose.position[2];
        let r = env.step(&down);
        assert_eq!(env.scene().gripper.pose.position[2], z, "{r:?}");
        assert_eq!(r.steps, env.steps());
        // Down and sideways at once: the table takes the downward part, the gripper slides.
        let before = env.scene().gripper.pose.position;
        let slant = DeltaAction { translation: [0.02, 0.0, 0.02], ..down };
        let aim = slant.apply(&env.scene().gripper.pose).position;
        assert!(aim[2] < before[2] - 0.01, "the slant aims into the table: {aim:?}");
        let r = env.step(&slant);
        assert!(r.blocked.as_ref().is_some_and(|b| b.contains("`table`")), "{r:?}");
        let after = env.scene().gripper.pose.position;
        assert!((after[0] - aim[0]).abs() < 1e-9 && (after[1] - aim[1]).abs() < 1e-9, "{after:?}");
        assert!((after[0] - before[0]).abs() > 0.01, "slid from {before:?} to {after:?}");
        assert!((after[2] - before[2]).abs() < 1e-9, "height {} -> {}", before[2], after[2]);
    }

    #[test]
    fn a_motion_into_an_object_s_side_stops_there() {
        let task = crate::sim::task_by_name("push_button").unwrap();
        let mut env = DenseEnv::new(task, 3, Palette::Training);
        let base = env.scene().position_of("button_base");
        // World motions through the gripper's frame, the gripper closed.
        let toward = |env: &DenseEnv, world: [f64; 3], limit: f64| {
            let p = env.scene().gripper.pose;
            let d = std::array::from_fn(|i| world[i] - p.position[i]);
            let translation = p.rotation.inverse().rotate(d);
            DeltaAction { translation, rotation: [0.0; 3], gripper_open: false }
                .clipped(limit, MAX_STEP_RADIANS)
        };
        // Beside the base, the fingertips level with its middle, then straight at it.
        let beside = [base[0] - 0.12, base[1], base[2]];
        for _ in 0..60 {
            let r = env.step(&toward(&env, beside, MAX_STEP_METRES));
            assert_eq!(r.blocked, None, "on the way to {beside:?}: {r:?}");
        }
        let p = env.scene().gripper.pose.position;
        assert!((0..3).all(|i| (p[i] - beside[i]).abs() < 1e-6), "at {p:?}, not {beside:?}");
        let mut met = None;
        for _ in 0..10 {
            met = env.step(&toward(&env, [base[0], base[1], beside[2]], 0.02)).blocked.or(met);
        }
        assert!(met.is_some_and(|b| b.contains("`button_base`")), "the base stops the gripper");
        let x = env.scene().gripper.pose.position[0];
        assert!(
            x < base[0] - 0.04,
            "the gripper stopped at x {x}, the base's centre is {}",
            base[0]
        );
    }

    #[test]
    fn table_is_cropped_and_the_points_go_to_the_objects() {
        use crate::policy::dense_input::{dense_bounds, dense_points};
        use crate::sim::task_by_name;
        let task = task_by_name("push_button").unwrap();
        let config = crate::policy::PolicyConfig::dense(crate::model::SgrV2Config::tiny());
        assert_eq!(config.bounds, dense_bounds());
        for seed in 100_000..100_004 {
            let env = DenseEnv::new(task, seed, Palette::Training);
            let obs = env.observe();
            let button = env.scene().position_of("button");
            let near = |bounds: &SceneBounds| {
                let p = dense_points(&obs, &DENSE_CAMERAS, bounds, &config.sampling).unwrap();
                assert!(p.cloud.xyz.iter().all(|q| bounds.contains(q.map(f64::from))));
                p.cloud
                    .xyz
                    .iter()
                    .filter(|q| {
                        (0..3).map(|i| (q[i] as f64 - button[i]).powi(2)).sum::<f64>()
                            < 0.04f64.powi(2)
                    })
                    .count()
            };
            let (with_table, without) = (near(&SceneBounds::RLBENCH), near(&config.bounds));
            assert!(with_table < 20 && without > 100, "seed {seed}: {with_table} -> {without}");
        }
        // The flat target squares on the table stay in the cloud.
        let task = task_by_name("slide_block_to_color_target").unwrap();
        let env = DenseEnv::new(task, 100_000, Palette::Training);
        let target = env.scene().position_of("target");
        let obs = env.observe();
        let p = dense_points(&obs, &DENSE_CAMERAS, &config.bounds, &config.sampling).unwrap();
        let on_target = p.cloud.xyz.iter().filter(|q| {
            (q[0] as f64 - target[0]).abs() < 0.05 && (q[1] as f64 - target[1]).abs() < 0.05
        });
        assert!(on_target.count() > 20, "the green square keeps its points");
    }
}

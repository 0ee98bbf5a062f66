//! The dense expert: the task's expert acting from any state, as DAgger labels a policy's own
//! rollouts. It keeps the expert's waypoints ([`Task::expert`]) and the next one not yet reached,
//! and steps toward it at the demonstrations' pace (2 cm or 10 degrees a step at most, the motion's
//! straight line). From a state the demonstrations never show it goes back to what it has not
//! done: an object that is not held when it should be is grasped again (the plan re-made from the
//! scene as it is, the object where it lies now), and a gripper closed too early opens again. A
//! held object is put where the plan puts it, wherever the fingers hold it.
//!
//! A waypoint where the gripper closes or opens (a grasp, a release) is reached by a descent from
//! the waypoint before it, and the expert follows that descent through a funnel round its line:
//! inside ([`FUNNEL_METRES`] across at the bottom, widening by [`FUNNEL_SLOPE`] a metre of height)
//! it heads for the contact, outside it climbs toward the line to where the funnel takes it in.
//! So the label changes little between nearby states, as a policy that aims within a centimetre
//! needs: a descent 1 cm off its line still goes down, one 4 cm off climbs.

use super::demo::frames_at_pace;
use super::motion::interpolate;
use super::scene::{ObjectKind, Scene};
use super::tasks::{ExpertYaw, Task, Waypoint, distance};
use crate::data::DeltaAction;
use crate::geometry::{Pose, Quaternion};

/// How near (metres) a graspable object's centre must be to a closing waypoint's tip for the
/// close to be a grasp of it.
pub const GRASP_NEAR: f64 = 0.02;
/// The funnel's half-width at the contact (metres), across its line: within it, and no more than
/// [`GRASP_ABOVE_METRES`] or [`RELEASE_ABOVE_METRES`] above the contact, the contact is reached.
// NOTE: a grasp needs the cube between the fingers, about 1.8 cm of play along them and 2 cm
// across (`motion::actuate`).
pub const FUNNEL_METRES: f64 = 0.008;
/// How much wider the funnel is per metre above the contact.
// NOTE: 0.2 (3.2 cm across 12 cm up) labels states 2-3 cm off the line "diagonally down to the
// contact" where the demonstrations go straight down from the line's top; with it stack_blocks'
// DAgger round fell to 0 % on seeds 100000-100049, with 0.05 it gave 28 % (pick_and_lift 72 -> 82 %;
// docs/studies/rotation.md, section 28).
pub const FUNNEL_SLOPE: f64 = 0.05;
/// How far above a grasp (metres) the tip may close.
// NOTE: a grasp needs the tip within 5 mm of the object's centre height (`motion::actuate`).
pub const GRASP_ABOVE_METRES: f64 = 0.003;
/// How far above a release (metres) the tip may open: the held object then falls that far.
pub const RELEASE_ABOVE_METRES: f64 = 0.004;
/// How close (metres) the tip must be to a waypoint that is no contact.
pub const REACHED_METRES: f64 = 0.01;
/// How close the gripper's orientation must be to a waypoint's (radians, 5 degrees).
pub const REACHED_RADIANS: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// The plan's grasp.
#[derive(Clone, Copy, Debug)]
struct Grasp {
    /// The waypoint where the gripper closes.
    waypoint: usize,
    /// The object it grasps.
    object: usize,
    /// The object's centre in the gripper's frame at that waypoint.
    offset: [f64; 3],
}

/// The expert of a task, acting from whatever state a rollout is in.
pub struct DenseExpert {
    task: &'static dyn Task,
    waypoints: Vec<Waypoint>,
    /// The waypoint it heads for.
    next: usize,
    /// The first waypoint where the gripper closes on a graspable object (the one nearest the tip,
    /// within [`GRASP_NEAR`], at planning time). A close on nothing (to press, to push) or on a
    /// handle is no grasp here.
    grasp: Option<Grasp>,
}

impl DenseExpert {
    /// The expert of `task` from `scene`, the episode's first state.
    pub fn new(task: &'static dyn Task, scene: &Scene) -> Self {
        let mut expert = Self { task, waypoints: Vec::new(), next: 0, grasp: None };
        expert.plan(scene);
        expert
    }

    /// The index of the waypoint it heads for now (as many as there are waypoints when done).
    pub fn next(&self) -> usize {
        self.next
    }

    /// The pose of the waypoint it heads for, if any is left (corrected for how the object is
    /// held).
    pub fn heading(&self, scene: &Scene) -> Option<Pose> {
        self.target(scene, self.next).map(|w| w.pose)
    }

    /// Re-makes the waypoints from `scene` (the objects where they are now). Where the task's
    /// expert folds a symmetric object's yaw ([`ExpertYaw::TurnsModulo`]), each waypoint turns by
    /// whole periods about the gripper's axis to the nearest of its equals: the first to the
    /// gripper's present orientation, each later one to the one before.
    // NOTE: the expert's fold is about yaw 0 and a rollout's gripper may stand at any yaw: a cube at
    // 44 degrees is grasped at 44 and at -46 alike. Turning to the fold's choice would label two
    // states that look the same (the cube's faces, every 90 degrees) with turns 90 degrees apart.
    fn plan(&mut self, scene: &Scene) {
        self.waypoints = self.task.expert(scene);
        if let ExpertYaw::TurnsModulo { period_degrees } = self.task.expert_yaw() {
            let mut previous = scene.gripper.pose.rotation;
            for w in &mut self.waypoints {
                let turned = |k: f64| {
                    let about_axis = [0.0, 0.0, k * period_degrees.to_radians()];
                    w.pose.rotation.compose(&Quaternion::from_axis_angle(about_axis))
                };
                let turns = (360.0 / period_degrees).round().max(1.0) as i32;
                let nearest = (0..turns)
                    .map(|k| turned(f64::from(k)))
                    .min_by(|a, b| previous.angle_to(a).total_cmp(&previous.angle_to(b)));
                if let Some(rotation) = nearest {
                    w.pose.rotation = rotation;
                    previous = rotation;
                }
            }
        }
        let close = (0..self.waypoints.len())
            .find(|&k| self.open_before(k) && !self.waypoints[k].gripper_open);
        self.grasp = close.and_then(|k| {
            let at = self.waypoints[k].pose;
            let d = |i: usize| distance(scene.object_pose(i).position, at.position);
            (0..scene.objects.len())
                .filter(|&i| scene.objects[i].kind == ObjectKind::Graspable && d(i) <= GRASP_NEAR)
                .min_by(|&a, &b| d(a).total_cmp(&d(b)))
                .map(|object| Grasp {
                    waypoint: k,
                    object,
                    offset: at.inverse().apply(scene.object_pose(object).position),
                })
        });
    }

    /// The open state on the way to waypoint `k` (that of the waypoint before; open at the start).
    fn open_before(&self, k: usize) -> bool {
        if k == 0 { true } else { self.waypoints[k - 1].gripper_open }
    }

    /// Waypoint `k`; while the grasped object is held, moved so that the object is where the plan
    /// has it (the fingers may hold it off the planned grasp by a few millimetres).
    fn target(&self, scene: &Scene, k: usize) -> Option<Waypoint> {
        let mut w = *self.waypoints.get(k)?;
        if let Some(g) = self.grasp.filter(|g| scene.held_object() == Some(g.object)) {
            let held = scene.gripper.pose.inverse().apply(scene.object_pose(g.object).position);
            let shift = w.pose.rotation.rotate(std::array::from_fn(|i| g.offset[i] - held[i]));
            w.pose.position = std::array::from_fn(|i| w.pose.position[i] + shift[i]);
        }
        Some(w)
    }

    /// The funnel of the descent to waypoint `k`, if `k` is a contact (its open state differs
    /// from the way to it).
    fn funnel(&self, scene: &Scene, k: usize) -> Option<Funnel> {
        let w = self.waypoints.get(k)?;
        if k == 0 || w.gripper_open == self.open_before(k) {
            return None;
        }
        let (from, to) = (self.target(scene, k - 1)?, self.target(scene, k)?);
        let above = if w.gripper_open { RELEASE_ABOVE_METRES } else { GRASP_ABOVE_METRES };
        Some(Funnel { top: from.pose.position, contact: to.pose, above })
    }

    /// The expert's action from `scene`: a step toward the next waypoint not yet reached, or, on
    /// reaching one whose open state differs, the open or close there (standing still).
    pub fn act(&mut self, scene: &Scene) -> DeltaAction {
        let gripper = scene.gripper;
        // Each pass moves `next` by one at most, back or on; the bound only guards the loop.
        for _ in 0..=2 * self.waypoints.len() + 2 {
            if let Some(grasp) = self.grasp {
                let (k, holding) = (grasp.waypoint, scene.held_object() == Some(grasp.object));
                if holding && self.next <= k {
                    self.next = k + 1;
                }
                let released = self.waypoints.get(self.next).is_some_and(|w| w.gripper_open)
                    && self
                        .funnel(scene, self.next)
                        .is_some_and(|f| f.inside(gripper.pose.position));
                // Past the grasp, closed on the way, and nothing held.
                let lost = self.next > k && !self.open_before(self.next) && !holding;
                if lost && released {
                    // Opened at the release (by the expert's label or the policy's own).
                    self.next += 1;
                    continue;
                }
                if lost {
                    // The grasp failed or the object fell: grasp again, from where it lies now.
                    self.plan(scene);
                    self.next = self.grasp.map_or(0, |g| g.waypoint.saturating_sub(1));
                    continue;
                }
                if !holding && self.next <= k {
                    // Nothing is held yet: the plan follows the object if it was pushed.
                    let next = self.next;
                    self.plan(scene);
                    self.next = next.min(self.waypoints.len());
                }
            }
            let Some(target) = self.target(scene, self.next) else {
                return still(gripper.open);
            };
            let before = self.open_before(self.next);
            let at = match self.funnel(scene, self.next) {
                Some(funnel) => {
                    if !funnel.reached(&gripper.pose) {
                        let aim = funnel.aim(gripper.pose.position);
                        return toward(&gripper.pose, &aim, before);
                    }
                    true
                }
                None => {
                    let entered = self
                        .funnel(scene, self.next + 1)
                        .is_some_and(|f| f.entered(gripper.pose.position));
                    if entered {
                        // Already on the descent the waypoint starts.
                        self.next += 1;
                        continue;
                    }
                    reached(&gripper.pose, &target.pose)
                }
            };
            if !at {
                return toward(&gripper.pose, &target.pose, before);
            }
            if gripper.open != target.gripper_open {
                return still(target.gripper_open);
            }
            self.next += 1;
        }
        still(gripper.open)
    }
}

/// The funnel round a descent's line, from its top to the contact.
#[derive(Clone, Copy, Debug)]
struct Funnel {
    top: [f64; 3],
    contact: Pose,
    /// How far above the contact it is reached.
    above: f64,
}

impl Funnel {
    /// The descent's length, its unit direction up the line, and `p`'s height along it above the
    /// contact (negative below) and distance across it.
    fn measure(&self, p: [f64; 3]) -> (f64, [f64; 3], f64, f64) {
        let c = self.contact.position;
        let line: [f64; 3] = std::array::from_fn(|i| self.top[i] - c[i]);
        let length = distance(self.top, c).max(1e-9);
        let up = line.map(|v| v / length);
        let along = (0..3).map(|i| (p[i] - c[i]) * up[i]).sum::<f64>();
        let across = distance(p, std::array::from_fn(|i| c[i] + along * up[i]));
        (length, up, along, across)
    }

    /// Whether `p` is inside: below the top and within the funnel's width at its height.
    fn inside(&self, p: [f64; 3]) -> bool {
        let (length, _, along, across) = self.measure(p);
        along <= length + REACHED_METRES && across <= FUNNEL_METRES + FUNNEL_SLOPE * along.max(0.0)
    }

    /// Whether `p` is inside and [`REACHED_METRES`] down from the top at least: on the descent,
    /// its top skipped.
    fn entered(&self, p: [f64; 3]) -> bool {
        let (length, _, along, _) = self.measure(p);
        self.inside(p) && along <= length - REACHED_METRES
    }

    /// Whether `pose` is at the contact.
    fn reached(&self, pose: &Pose) -> bool {
        let (_, _, along, across) = self.measure(pose.position);
        along <= self.above
            && across <= FUNNEL_METRES
            && pose.rotation.angle_to(&self.contact.rotation) <= REACHED_RADIANS
    }

    /// Where the gripper at `p` heads: the contact from inside, from outside the point on the line
    /// at the height where the funnel is as wide as `p` is off it (no higher than the top).
    fn aim(&self, p: [f64; 3]) -> Pose {
        if self.inside(p) {
            return self.contact;
        }
        let (length, up, _, across) = self.measure(p);
        let height = ((across - FUNNEL_METRES) / FUNNEL_SLOPE).clamp(0.0, length);
        let c = self.contact.position;
        Pose { position: std::array::from_fn(|i| c[i] + height * up[i]), ..self.contact }
    }
}

/// Whether `pose` is at `waypoint`'s pose.
fn reached(pose: &Pose, waypoint: &Pose) -> bool {
    distance(pose.position, waypoint.position) <= REACHED_METRES
        && pose.rotation.angle_to(&waypoint.rotation) <= REACHED_RADIANS
}

/// No motion, the gripper `open` after it.
fn still(open: bool) -> DeltaAction {
    DeltaAction { translation: [0.0; 3], rotation: [0.0; 3], gripper_open: open }
}

/// One step along the straight line from `from` to `to`: the line cut into as many equal steps
/// as its length at 2 cm and its turn at 10 degrees a step need.
fn toward(from: &Pose, to: &Pose, open: bool) -> DeltaAction {
    let steps = frames_at_pace(from, to) as f64;
    DeltaAction::between(from, &interpolate(from, to, 1.0 / steps), open)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::tasks::planar_distance;
    use crate::sim::{DenseEnv, Palette, task_by_name};

    /// Runs the expert in the dense environment of `task` at `seed` after `first` (actions of
    /// another's), to the episode's end; whether it succeeded.
    fn expert_finishes(task: &str, seed: u64, first: &[DeltaAction]) -> bool {
        let task = task_by_name(task).unwrap();
        let mut env = DenseEnv::new(task, seed, Palette::Training);
        let mut expert = DenseExpert::new(task, env.scene());
        for action in first {
            env.step(action);
        }
        loop {
            let action = expert.act(env.scene());
            let r = env.step(&action);
            if r.done {
                return r.success;
            }
        }
    }

    #[test]
    fn from_the_start_the_expert_solves_its_tasks() {
        for task in crate::sim::all_tasks() {
            for seed in 0..4 {
                assert!(expert_finishes(task.name(), seed, &[]), "{} seed {seed}", task.name());
            }
        }
    }

    #[test]
    fn after_a_close_beside_the_cube_the_expert_opens_climbs_and_grasps_it() {
        // 6 cm down and 9 cm aside, then closed on nothing.
        let aside = |open| DeltaAction {
            translation: [0.0, 0.03, 0.02],
            rotation: [0.0; 3],
            gripper_open: open,
        };
        let first = [aside(true), aside(true), aside(true), aside(false)];
        let task = task_by_name("stack_blocks").unwrap();
        let mut env = DenseEnv::new(task, 1, Palette::Training);
        for action in &first {
            env.step(action);
        }
        assert_eq!((env.scene().gripper.open, env.scene().held_object()), (false, None));
        let mut expert = DenseExpert::new(task, env.scene());
        assert!(expert.act(env.scene()).gripper_open, "it opens first");
        for seed in 0..3 {
            assert!(expert_finishes("stack_blocks", seed, &first), "seed {seed}");
        }
    }

    #[test]
    fn a_descent_off_its_line_goes_on_down_near_it_and_climbs_back_far_from_it() {
        let task = task_by_name("pick_and_lift").unwrap();
        // The expert halfway down its descent to the grasp (the next waypoint is the grasp).
        let halfway = || {
            let mut env = DenseEnv::new(task, 2, Palette::Training);
            let mut expert = DenseExpert::new(task, env.scene());
            while expert.next() == 0 {
                let action = expert.act(env.scene());
                env.step(&action);
            }
            for _ in 0..3 {
                let action = expert.act(env.scene());
                env.step(&action);
            }
            assert_eq!(expert.next(), 1);
            (env, expert)
        };
        // Pushed across the fingers (the gripper's x) by `metres`: the height after the label.
        let pushed = |metres: f64| {
            let (mut env, mut expert) = halfway();
            let push = DeltaAction {
                translation: [metres, 0.0, 0.0],
                rotation: [0.0; 3],
                gripper_open: true,
            };
            env.step(&push);
            let (before, label) = (env.scene().gripper.pose, expert.act(env.scene()));
            assert!(label.gripper_open);
            let after = label.apply(&before);
            let block = env.scene().position_of("block");
            let off = |p: [f64; 3]| planar_distance(p, block);
            assert!(off(after.position) < off(before.position), "it heads back to the line");
            after.position[2] - before.position[2]
        };
        assert!(pushed(0.01) < 0.0, "1 cm off, it goes on down");
        assert!(pushed(0.04) > 0.0, "4 cm off, it climbs");
    }

    #[test]
    fn a_gripper_turned_past_half_a_period_turns_on_to_the_cube_s_next_face() {
        let task = task_by_name("pick_and_lift").unwrap();
        let mut scene = crate::sim::tasks::reset(task, 6, Palette::Training);
        let fold = task.expert(&scene)[0].pose.rotation;
        // The gripper turned 80 degrees about its axis from the task's grasp: 10 from the next face.
        let turn = Quaternion::from_axis_angle([0.0, 0.0, 80f64.to_radians()]);
        scene.gripper.pose.rotation = fold.compose(&turn);
        let expert = DenseExpert::new(task, &scene);
        let heading = expert.heading(&scene).unwrap().rotation;
        let degrees = scene.gripper.pose.rotation.angle_to(&heading).to_degrees();
        assert!((degrees - 10.0).abs() < 1e-6, "it turns {degrees} degrees, not 80 back");
    }

    #[test]
    fn a_cube_held_off_centre_is_put_where_the_plan_puts_it() {
        let task = task_by_name("stack_blocks").unwrap();
        let mut env = DenseEnv::new(task, 1, Palette::Training);
        let mut expert = DenseExpert::new(task, env.scene());
        // The expert to its grasp's height, then 2.5 mm higher (still within the grasp's reach).
        loop {
            let action = expert.act(env.scene());
            if action.translation == [0.0; 3] {
                break;
            }
            env.step(&action);
        }
        let up = DeltaAction {
            translation: [0.0, 0.0, -0.0025],
            rotation: [0.0; 3],
            gripper_open: true,
        };
        env.step(&up);
        loop {
            let action = expert.act(env.scene());
            let r = env.step(&action);
            if r.done {
                assert!(r.success, "{r:?}");
                break;
            }
        }
        let (red, blue) =
            (env.scene().position_of("red_block"), env.scene().position_of("blue_block"));
        let planar = planar_distance(red, blue);
        assert!(planar < 0.002, "the red cube {planar} m off the blue one's centre");
    }

    #[test]
    fn on_the_demonstrations_path_the_expert_moves_as_they_do() {
        use crate::data::dense_actions;
        use crate::sim::demo::record_demonstration;
        let task = task_by_name("stack_blocks").unwrap();
        let demo = record_demonstration(task, 3, false).unwrap();
        let actions = dense_actions(&demo.episode);
        let mut env = DenseEnv::new(task, 3, Palette::Training);
        let mut expert = DenseExpert::new(task, env.scene());
        for (t, demo_action) in actions.iter().enumerate() {
            let action = expert.act(env.scene());
            assert_eq!(action.gripper_open, demo_action.gripper_open, "step {t}");
            if demo_action.moves() {
                let cos =
                    (0..3).map(|i| action.translation[i] * demo_action.translation[i]).sum::<f64>()
                        / (action.magnitude() * demo_action.magnitude());
                assert!(
                    cos > 0.999,
                    "step {t}: direction off by acos {cos}: {action:?} against {demo_action:?}, next {}, gripper {:?}, held {:?}",
                    expert.next(),
                    env.scene().gripper,
                    env.scene().held_object()
                );
            }
            env.step(demo_action);
        }
        assert!(env.step(&still(true)).success);
    }
}

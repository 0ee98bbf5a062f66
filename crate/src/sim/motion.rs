//! Keyframe execution, kinematically: the gripper moves to the keyframe pose along a straight line
//! (position interpolated, rotation slerped) in small substeps; with collision checking on, touching an
//! obstacle stops the motion (RLBench's planner would fail); with it off, the gripper passes, pushes
//! pushable objects and presses buttons; under dense control pushables and buttons give way and
//! anything else stops the gripper. Held objects and grasped handles follow the gripper. Then
//! the gripper opens or closes: closing grasps what sits between the fingers, opening drops what was
//! held onto whatever is below it.

use super::robot::{FINGER_LENGTH, gripper_boxes};
use super::scene::{Held, Joint, MAX_GAP, ObjectKind, Scene};
use crate::geometry::{Pose, Quaternion, SceneBounds};
use nalgebra::{Unit, UnitQuaternion, Vector3};

/// Substep length along the path.
const STEP_METRES: f64 = 0.005;
/// Substep angle.
const STEP_RADIANS: f64 = 2.0 * std::f64::consts::PI / 180.0;
/// Overlap deeper than this counts as a collision.
const CONTACT_MARGIN: f64 = 0.001;
/// A grasped handle slips out when the gripper strays this far from it.
const SLIP_DISTANCE: f64 = 0.03;
/// Grasping needs the gripper's closing axis within this angle of the normal of a face the fingers
/// can close on (degrees).
// NOTE: the rule was "the object's half width along the closing axis within 1.16 of its face's",
// 10 degrees for a cube but 1.5 for the tap's and the drawer's handles (1 cm half thick, 5.5-6 cm
// half long), tighter than the policy's 5-degree rotation bins: the expert's own keyframes snapped
// to the bins grasped in 28 of 50 seeds of open_drawer and of turn_tap (`tests/suite.rs`). A
// parallel gripper closing on a bar a few degrees off squares it up instead.
const ALIGNMENT_DEGREES: f64 = 10.0;

/// Why a motion stopped short.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Blocked {
    /// The motion would end outside the workspace (a keyframe, or a dense step).
    OutOfReach,
    /// The gripper would touch this object.
    Collision(String),
    /// The object the gripper holds (first) would press into another (second).
    HeldCollision(String, String),
}

impl std::fmt::Display for Blocked {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Blocked::OutOfReach => write!(f, "the motion would end outside the workspace"),
            Blocked::Collision(name) => write!(f, "the gripper would hit `{name}`"),
            Blocked::HeldCollision(held, name) => {
                write!(f, "the held `{held}` would press into `{name}`")
            }
        }
    }
}

fn unit(q: &Quaternion) -> UnitQuaternion<f64> {
    let [x, y, z, w] = q.normalized().0;
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
}

fn from_unit(q: UnitQuaternion<f64>) -> Quaternion {
    Quaternion([q.i, q.j, q.k, q.w])
}

/// The pose a fraction `s` of the way from `a` to `b` (exactly `b` at the end).
pub fn interpolate(a: &Pose, b: &Pose, s: f64) -> Pose {
    if s >= 1.0 {
        return *b;
    }
    let position = std::array::from_fn(|i| a.position[i] + (b.position[i] - a.position[i]) * s);
    let rotation = from_unit(unit(&a.rotation).slerp(&unit(&b.rotation), s));
    Pose { position, rotation }
}

/// The number of substeps of the motion from `a` to `b`.
pub fn substeps(a: &Pose, b: &Pose) -> usize {
    let d: f64 = (0..3).map(|i| (b.position[i] - a.position[i]).powi(2)).sum::<f64>().sqrt();
    let angle = a.rotation.angle_to(&b.rotation);
    ((d / STEP_METRES).ceil().max((angle / STEP_RADIANS).ceil()) as usize).max(1)
}

/// How the gripper meets the objects on its way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contact {
    /// Touching an obstacle stops the motion (a keyframe planned with collision checking).
    Checked,
    /// The gripper passes through, pushing pushables and pressing buttons (a keyframe planned with
    /// collisions ignored).
    Ignored,
    /// Pushables and buttons give way as with [`Contact::Ignored`]; anything else stops the motion
    /// (dense control, where no planner decides and the gripper meets the scene as it moves).
    Yielding,
}

impl Contact {
    /// Keyframe execution's mode for the action's collision flag.
    pub fn planned(ignore_collisions: bool) -> Self {
        if ignore_collisions { Self::Ignored } else { Self::Checked }
    }
}

/// Moves the gripper to `pose` in one substep, applying the interactions; fails (leaving the scene
/// as it was) when the gripper, or the object it holds, would touch an obstacle that `contact` does
/// not let it pass.
pub fn advance(scene: &mut Scene, pose: Pose, contact: Contact) -> Result<(), Blocked> {
    let previous = scene.gripper.pose;
    let mut moved = scene.gripper;
    moved.pose = pose;
    let held_link = match scene.held {
        Some(Held::Link { link, .. }) => Some(link),
        _ => None,
    };
    if contact != Contact::Ignored {
        let hand = gripper_boxes(&moved);
        // NOTE: a held object is checked too (it was carried through others before): it may leave
        // a contact it starts in (a cube lifted off the table) but not press into a new one, so a
        // cube lowered onto another stops on it, as it would under physics.
        let carried = match scene.held {
            Some(Held::Object { index, relative }) => {
                let shape = &scene.objects[index].shape;
                Some((index, scene.object_box(index), shape.bounding_box(&pose.compose(&relative))))
            }
            _ => None,
        };
        for i in 0..scene.objects.len() {
            let o = &scene.objects[i];
            let gives_way = contact == Contact::Yielding
                && matches!(o.kind, ObjectKind::Pushable | ObjectKind::Button);
            let exempt = o.kind == ObjectKind::Marker
                || gives_way
                || scene.held_object() == Some(i)
                || (held_link.is_some() && o.link == held_link);
            if exempt {
                continue;
            }
            let b = scene.object_box(i);
            if hand.iter().any(|h| h.overlaps(&b, CONTACT_MARGIN)) {
                return Err(Blocked::Collision(o.name.clone()));
            }
            if let Some((index, before, after)) = &carried
                && after.overlaps(&b, CONTACT_MARGIN)
                && !before.overlaps(&b, CONTACT_MARGIN)
            {
                return Err(Blocked::HeldCollision(
                    scene.objects[*index].name.clone(),
                    o.name.clone(),
                ));
            }
        }
    }
    scene.gripper = moved;
    match scene.held {
        Some(Held::Object { index, relative }) => {
            scene.objects[index].pose = pose.compose(&relative)
        }
        Some(Held::Link { handle, link, grasp, value }) => {
            follow_link(scene, handle, link, &grasp, value);
        }
        None => {}
    }
    if contact != Contact::Checked {
        push_and_press(scene, &previous);
    }
    Ok(())
}

/// A grasped handle's joint follows the gripper: a slide by its displacement along the axis, a turn
/// by its rotation about the axis. The handle slips out if the gripper strays from it.
fn follow_link(scene: &mut Scene, handle: usize, link: usize, grasp: &Pose, value: f64) {
    let gripper = scene.gripper.pose;
    let l = &mut scene.links[link];
    l.value = match l.joint {
        Joint::Prismatic { axis } => {
            let d: f64 = (0..3).map(|i| (gripper.position[i] - grasp.position[i]) * axis[i]).sum();
            (value + d).clamp(l.min, l.max)
        }
        Joint::Revolute { axis, .. } => {
            let relative = unit(&gripper.rotation) * unit(&grasp.rotation).inverse();
            let axis = Unit::new_normalize(Vector3::from(axis));
            (value + twist_angle(&relative, &axis)).clamp(l.min, l.max)
        }
    };
    let centre = Vector3::from(scene.object_pose(handle).position);
    if (Vector3::from(gripper.position) - centre).norm() > SLIP_DISTANCE {
        scene.held = None;
    }
}

/// The signed angle of the twist of `q` about `axis` (swing-twist decomposition).
fn twist_angle(q: &UnitQuaternion<f64>, axis: &Unit<Vector3<f64>>) -> f64 {
    let v = Vector3::new(q.i, q.j, q.k);
    let p = axis.into_inner() * v.dot(axis);
    let twist = nalgebra::Quaternion::new(q.w, p.x, p.y, p.z);
    if twist.norm() < 1e-12 {
        return 0.0;
    }
    let twist = UnitQuaternion::from_quaternion(twist);
    twist.angle() * twist.axis().map_or(1.0, |a| a.dot(axis).signum())
}

/// With collisions ignored (or yielding): pushables the gripper overlaps move with its horizontal displacement,
/// buttons whose cap holds the gripper tip go down as far as the tip moves down.
fn push_and_press(scene: &mut Scene, previous: &Pose) {
    let hand = gripper_boxes(&scene.gripper);
    let now = scene.gripper.pose.position;
    let shift = [now[0] - previous.position[0], now[1] - previous.position[1], 0.0];
    let tip = Vector3::from(now);
    for i in 0..scene.objects.len() {
        match scene.objects[i].kind {
            ObjectKind::Pushable => {
                let b = scene.object_box(i);
                if hand.iter().any(|h| h.overlaps(&b, 0.0)) {
                    let p = &mut scene.objects[i].pose.position;
                    for a in 0..2 {
                        p[a] += shift[a];
                    }
                }
            }
            ObjectKind::Button => {
                let b = scene.object_box(i);
                if let Some(link) = scene.objects[i].link
                    && b.contains(&tip, 0.002)
                {
                    let down = (previous.position[2] - now[2]).max(0.0);
                    let l = &mut scene.links[link];
                    l.value = (l.value + down).min(l.max);
                }
            }
            _ => {}
        }
    }
}

/// Moves the gripper to `target` along a straight line, calling `on_substep(scene, k, total)` after
/// every substep `k` of `total`. Fails outside `bounds`, or on contact when collisions are checked.
pub fn move_to(
    scene: &mut Scene,
    target: &Pose,
    ignore_collisions: bool,
    bounds: &SceneBounds,
    mut on_substep: impl FnMut(&Scene, usize, usize),
) -> Result<(), Blocked> {
    if !bounds.contains(target.position) || target.rotation.norm() < 1e-9 {
        return Err(Blocked::OutOfReach);
    }
    let start = scene.gripper.pose;
    let total = substeps(&start, target);
    for k in 1..=total {
        let pose = interpolate(&start, target, k as f64 / total as f64);
        advance(scene, pose, Contact::planned(ignore_collisions))?;
        on_substep(scene, k, total);
    }
    Ok(())
}

/// Opens or closes the gripper. Closing grasps the graspable object or handle between the fingers
/// (centred within 2 cm across, within the finger length, narrower than the gap and aligned with the
/// closing axis); opening drops a held object onto the support below it.
pub fn actuate(scene: &mut Scene, open: bool) {
    if open == scene.gripper.open {
        return;
    }
    scene.gripper.open = open;
    if open {
        if let Some(index) = scene.held_object() {
            drop_onto_support(scene, index);
        }
        scene.held = None;
        scene.gripper.gap = MAX_GAP;
        return;
    }
    let pose = scene.gripper.pose;
    let r = unit(&pose.rotation);
    let closing = r * Vector3::y();
    let tip = Vector3::from(pose.position);
    let mut best: Option<(usize, f64, f64)> = None;
    for i in 0..scene.objects.len() {
        let kind = scene.objects[i].kind;
        if kind != ObjectKind::Graspable && kind != ObjectKind::Handle {
            continue;
        }
        let b = scene.object_box(i);
        let local = r.inverse() * (b.centre - tip);
        let within = local.x.abs() <= 0.02
            && local.y.abs() <= scene.gripper.gap / 2.0
            && local.z <= 0.005
            && local.z >= -FINGER_LENGTH;
        let half_width = b.half_width_along(&closing);
        let aligned = (0..3).any(|a| {
            b.axes.column(a).dot(&closing).abs() >= ALIGNMENT_DEGREES.to_radians().cos()
                && 2.0 * b.half[a] <= MAX_GAP
        });
        if within && aligned && 2.0 * half_width <= MAX_GAP {
            let distance = local.norm();
            if best.is_none_or(|(_, d, _)| distance < d) {
                best = Some((i, distance, half_width));
            }
        }
    }
    match best {
        Some((index, _, half_width)) => {
            scene.gripper.gap = 2.0 * half_width;
            scene.held = Some(match scene.objects[index].link {
                Some(link) => {
                    Held::Link { handle: index, link, grasp: pose, value: scene.links[link].value }
                }
                None => Held::Object {
                    index,
                    relative: pose.inverse().compose(&scene.objects[index].pose),
                },
            });
        }
        None => scene.gripper.gap = 0.0,
    }
}

/// Puts a released object upright (its yaw kept) on the highest surface below its centre.
fn drop_onto_support(scene: &mut Scene, index: usize) {
    let b = scene.object_box(index);
    let centre = b.centre;
    let bottom = centre.z - b.half_width_along(&Vector3::z());
    let mut support = f64::NEG_INFINITY;
    for i in 0..scene.objects.len() {
        let o = &scene.objects[i];
        if i == index || o.kind == ObjectKind::Marker {
            continue;
        }
        let s = scene.object_box(i);
        let probe = Vector3::new(centre.x, centre.y, s.centre.z);
        let top = s.centre.z + s.half_width_along(&Vector3::z());
        if s.contains(&probe, 0.0) && top <= bottom + 0.02 && top > support {
            support = top;
        }
    }
    let pose = scene.objects[index].pose;
    let x_axis = unit(&pose.rotation) * Vector3::x();
    let yaw = x_axis.y.atan2(x_axis.x);
    let upright = from_unit(UnitQuaternion::from_euler_angles(0.0, 0.0, yaw));
    let mut dropped = Pose { position: pose.position, rotation: upright };
    let half_height =
        scene.objects[index].shape.bounding_box(&dropped).half_width_along(&Vector3::z());
    if support.is_finite() {
        dropped.position[2] = support + half_height;
    }
    scene.objects[index].pose = dropped;
}

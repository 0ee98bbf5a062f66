//! The robot as the cameras see it: the gripper (hand and two fingers, open or closed) and a simple
//! white arm from a base behind the table to the gripper, as renderable parts; the gripper's boxes for
//! collision tests; RLBench's start pose.

use super::scene::Gripper;
use super::shapes::{OrientedBox, Shape};
use crate::geometry::{Pose, Quaternion};
use nalgebra::{UnitQuaternion, Vector3};

/// A renderable part: a solid at a pose with a colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Part {
    /// The solid.
    pub shape: Shape,
    /// Its pose.
    pub pose: Pose,
    /// Linear RGB in `[0, 1]`.
    pub colour: [f64; 3],
}

/// RLBench's first gripper pose of the sample episodes: above the table, pointing down and tilted.
pub const START_POSE: Pose = Pose {
    position: [0.2785, -0.0082, 1.4719],
    rotation: Quaternion([0.0, 0.992_668_9, 0.0, 0.120_865_4]),
};

/// Finger length along the approach axis (from the tip back to the hand).
pub const FINGER_LENGTH: f64 = 0.05;
const FINGER_HALF: [f64; 3] = [0.01, 0.005, FINGER_LENGTH / 2.0];
const HAND_HALF: [f64; 3] = [0.015, 0.1, 0.025];
const FLANGE_LENGTH: f64 = 0.08;
/// The arm's shoulder (top of the base column), behind the table.
const SHOULDER: [f64; 3] = [-0.32, 0.0, 1.08];
const UPPER_ARM: f64 = 0.42;
const FOREARM: f64 = 0.42;

const WHITE: [f64; 3] = [0.92, 0.92, 0.92];
const DARK: [f64; 3] = [0.18, 0.18, 0.2];

fn local(gripper: &Gripper, offset: [f64; 3]) -> Pose {
    gripper.pose.compose(&Pose { position: offset, rotation: Quaternion::IDENTITY })
}

/// The gripper's solids in the world: two fingers and the hand.
pub fn gripper_boxes(gripper: &Gripper) -> [OrientedBox; 3] {
    let y = gripper.gap / 2.0 + FINGER_HALF[1];
    let z = -FINGER_HALF[2];
    [
        OrientedBox::new(&local(gripper, [0.0, y, z]), FINGER_HALF),
        OrientedBox::new(&local(gripper, [0.0, -y, z]), FINGER_HALF),
        OrientedBox::new(&local(gripper, [0.0, 0.0, -FINGER_LENGTH - HAND_HALF[2]]), HAND_HALF),
    ]
}

/// A cylinder from `a` to `b`.
fn rod(a: Vector3<f64>, b: Vector3<f64>, radius: f64, colour: [f64; 3]) -> Part {
    let d = b - a;
    let q = UnitQuaternion::rotation_between(&Vector3::z(), &d)
        .unwrap_or_else(|| UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0));
    let c = (a + b) / 2.0;
    Part {
        shape: Shape::Cylinder { radius, half_height: d.norm() / 2.0 },
        pose: Pose { position: [c.x, c.y, c.z], rotation: Quaternion([q.i, q.j, q.k, q.w]) },
        colour,
    }
}

fn ball(p: Vector3<f64>, radius: f64, colour: [f64; 3]) -> Part {
    Part {
        shape: Shape::Sphere { radius },
        pose: Pose { position: [p.x, p.y, p.z], rotation: Quaternion::IDENTITY },
        colour,
    }
}

/// The elbow of a two-link arm from the shoulder to the wrist, bent upwards.
fn elbow(shoulder: Vector3<f64>, wrist: Vector3<f64>) -> Vector3<f64> {
    let d = wrist - shoulder;
    let dist = d.norm().max(1e-6);
    let u = d / dist;
    let up = Vector3::z() - u * u.z;
    let v = if up.norm() > 1e-6 { up.normalize() } else { Vector3::x() };
    if dist >= UPPER_ARM + FOREARM {
        return shoulder + d / 2.0;
    }
    let a = (dist * dist + UPPER_ARM * UPPER_ARM - FOREARM * FOREARM) / (2.0 * dist);
    let h = (UPPER_ARM * UPPER_ARM - a * a).max(0.0).sqrt();
    shoulder + u * a + v * h
}

/// Everything of the robot that is drawn: fingers, hand, flange, forearm, upper arm, base.
pub fn robot_parts(gripper: &Gripper) -> Vec<Part> {
    let boxes = gripper_boxes(gripper);
    let to_pose = |b: &OrientedBox| {
        let q = UnitQuaternion::from_matrix(&b.axes);
        Pose {
            position: [b.centre.x, b.centre.y, b.centre.z],
            rotation: Quaternion([q.i, q.j, q.k, q.w]),
        }
    };
    let mut parts: Vec<Part> = boxes
        .iter()
        .enumerate()
        .map(|(i, b)| Part {
            shape: Shape::Box { half: b.half.into() },
            pose: to_pose(b),
            colour: if i < 2 { DARK } else { WHITE },
        })
        .collect();
    let at = |z: f64| {
        let p = local(gripper, [0.0, 0.0, z]).position;
        Vector3::from(p)
    };
    let flange_start = at(-FINGER_LENGTH - 2.0 * HAND_HALF[2]);
    let wrist = at(-FINGER_LENGTH - 2.0 * HAND_HALF[2] - FLANGE_LENGTH);
    let shoulder = Vector3::from(SHOULDER);
    let e = elbow(shoulder, wrist);
    parts.push(rod(flange_start, wrist, 0.04, WHITE));
    parts.push(ball(wrist, 0.05, DARK));
    parts.push(rod(wrist, e, 0.045, WHITE));
    parts.push(ball(e, 0.06, DARK));
    parts.push(rod(e, shoulder, 0.055, WHITE));
    parts.push(ball(shoulder, 0.065, DARK));
    parts.push(rod(shoulder, Vector3::new(SHOULDER[0], SHOULDER[1], 0.75), 0.07, WHITE));
    parts
}

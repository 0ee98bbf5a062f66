//! A task-suite scene: coloured solids on the RLBench table, articulated parts (drawers, taps,
//! buttons) as joints with a value, and the gripper with whatever it holds.

use super::shapes::{OrientedBox, Shape};
use crate::geometry::{Pose, Quaternion};
use nalgebra::{Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// How an object takes part in the task.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ObjectKind {
    /// Fixed furniture (table, room, cabinet body): an obstacle.
    Static,
    /// Can be grasped, carried and released; an obstacle while on the table.
    Graspable,
    /// Moves when pushed with collisions ignored; an obstacle otherwise.
    Pushable,
    /// A grasp point of a joint (drawer handle, tap handle); an obstacle unless held.
    Handle,
    /// A button cap: pressed by moving into it with collisions ignored; an obstacle otherwise.
    Button,
    /// Seen but not solid (targets, markers).
    Marker,
}

/// A joint of an articulated part.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Joint {
    /// Slides along a unit axis.
    Prismatic {
        /// World direction of increasing value.
        axis: [f64; 3],
    },
    /// Turns about an axis through a pivot (value in radians).
    Revolute {
        /// World axis.
        axis: [f64; 3],
        /// A point on the axis.
        pivot: [f64; 3],
    },
}

/// An articulated part's joint and its state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Link {
    /// The joint.
    pub joint: Joint,
    /// Current value (metres or radians).
    pub value: f64,
    /// Lower limit.
    pub min: f64,
    /// Upper limit.
    pub max: f64,
}

impl Link {
    /// The world transform the joint applies at its current value.
    pub fn transform(&self) -> Pose {
        match self.joint {
            Joint::Prismatic { axis } => {
                Pose { position: axis.map(|a| a * self.value), rotation: Quaternion::IDENTITY }
            }
            Joint::Revolute { axis, pivot } => {
                let q = UnitQuaternion::from_axis_angle(
                    &Unit::new_normalize(Vector3::from(axis)),
                    self.value,
                );
                let p = Vector3::from(pivot);
                let moved = p - q * p;
                Pose {
                    position: [moved.x, moved.y, moved.z],
                    rotation: Quaternion([q.i, q.j, q.k, q.w]),
                }
            }
        }
    }
}

/// One solid of the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Object {
    /// A name for messages and task checks (`target`, `block_red`, `drawer_handle`, ...).
    pub name: String,
    /// The solid.
    pub shape: Shape,
    /// Its pose (for a part of a link: at joint value 0).
    pub pose: Pose,
    /// Linear RGB colour in `[0, 1]`.
    pub colour: [f64; 3],
    /// Its role.
    pub kind: ObjectKind,
    /// The articulated part it belongs to.
    pub link: Option<usize>,
}

impl Object {
    /// An object of `kind` at `pose`, not on a link.
    pub fn new(name: &str, shape: Shape, pose: Pose, colour: [f64; 3], kind: ObjectKind) -> Self {
        Self { name: name.into(), shape, pose, colour, kind, link: None }
    }

    /// The same object as a part of link `link`.
    pub fn on_link(mut self, link: usize) -> Self {
        self.link = Some(link);
        self
    }
}

/// What the gripper holds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Held {
    /// A free object, with its pose in the gripper frame.
    Object {
        /// Index into the scene's objects.
        index: usize,
        /// The object's pose relative to the gripper.
        relative: Pose,
    },
    /// The handle of a link, grasped at a gripper pose and joint value.
    Link {
        /// The handle object.
        handle: usize,
        /// The link.
        link: usize,
        /// The gripper pose at the grasp.
        grasp: Pose,
        /// The joint value at the grasp.
        value: f64,
    },
}

/// The gripper: tip pose (RLBench's `gripper_pose`), open state, finger gap.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gripper {
    /// Tip pose; its z axis is the approach direction, the fingers close along its y axis.
    pub pose: Pose,
    /// Whether the gripper is open.
    pub open: bool,
    /// The gap between the fingers (metres).
    pub gap: f64,
}

/// The largest gap between the fingers.
pub const MAX_GAP: f64 = 0.08;

/// A scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// The solids.
    pub objects: Vec<Object>,
    /// Articulated parts.
    pub links: Vec<Link>,
    /// The gripper.
    pub gripper: Gripper,
    /// What it holds.
    pub held: Option<Held>,
}

impl Scene {
    /// The world pose of object `i` (its link's transform applied).
    pub fn object_pose(&self, i: usize) -> Pose {
        let o = &self.objects[i];
        match o.link.and_then(|l| self.links.get(l)) {
            Some(link) => link.transform().compose(&o.pose),
            None => o.pose,
        }
    }

    /// The oriented bounding box of object `i` in the world.
    pub fn object_box(&self, i: usize) -> OrientedBox {
        self.objects[i].shape.bounding_box(&self.object_pose(i))
    }

    /// The index of the object called `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.name == name)
    }

    /// The world position of the object called `name` (origin when there is none).
    pub fn position_of(&self, name: &str) -> [f64; 3] {
        self.find(name).map(|i| self.object_pose(i).position).unwrap_or([0.0; 3])
    }

    /// The index of the held free object, if any.
    pub fn held_object(&self) -> Option<usize> {
        match self.held {
            Some(Held::Object { index, .. }) => Some(index),
            _ => None,
        }
    }
}

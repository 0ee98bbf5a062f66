//! `turn_tap`: grasp the tap's handle and turn it a quarter turn (the gripper rotates 90 degrees about
//! the vertical while holding it).

use super::{ExpertYaw, Palette, TABLE_TOP, Task, Waypoint, above, base_scene, top_down, waypoint};
use crate::geometry::{Pose, Quaternion};
use crate::sim::scene::{Joint, Link, Object, ObjectKind, Scene};
use crate::sim::shapes::Shape;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::FRAC_PI_2;

const BASE_RADIUS: f64 = 0.03;
const BASE_HALF_HEIGHT: f64 = 0.06;
/// Turned far enough (80 degrees).
const TURNED: f64 = 80.0 * std::f64::consts::PI / 180.0;

/// The task.
pub struct TurnTap;

impl Task for TurnTap {
    fn name(&self) -> &'static str {
        "turn_tap"
    }

    fn description(&self) -> &'static str {
        "grasp the tap's handle and turn it a quarter turn (3 keyframes, a 90-degree rotation)"
    }

    fn instruction(&self) -> &'static str {
        "turn the tap"
    }

    fn scene(&self, rng: &mut ChaCha8Rng, _palette: Palette) -> Scene {
        let mut scene = base_scene();
        let (x, y) = (rng.random_range(0.05..0.4), rng.random_range(-0.3..0.3));
        let yaw: f64 = rng.random_range(-0.6..0.6);
        let metal = [0.75, 0.75, 0.78];
        let base =
            Pose { position: [x, y, TABLE_TOP + BASE_HALF_HEIGHT], rotation: Quaternion::IDENTITY };
        let shape = Shape::Cylinder { radius: BASE_RADIUS, half_height: BASE_HALF_HEIGHT };
        scene.objects.push(Object::new("tap_base", shape, base, metal, ObjectKind::Static));
        let (s, c) = yaw.sin_cos();
        let spout = Pose {
            position: [x - 0.06 * c, y - 0.06 * s, TABLE_TOP + 2.0 * BASE_HALF_HEIGHT - 0.02],
            rotation: Quaternion::from_euler_xyz([0.0, 0.0, yaw]),
        };
        let spout_shape = Shape::Box { half: [0.04, 0.012, 0.012] };
        scene.objects.push(Object::new("tap_spout", spout_shape, spout, metal, ObjectKind::Static));
        let top = TABLE_TOP + 2.0 * BASE_HALF_HEIGHT;
        scene.links.push(Link {
            joint: Joint::Revolute { axis: [0.0, 0.0, 1.0], pivot: [x, y, top] },
            value: 0.0,
            min: 0.0,
            max: std::f64::consts::PI,
        });
        let handle = Pose {
            position: [x, y, top + 0.02],
            rotation: Quaternion::from_euler_xyz([0.0, 0.0, yaw + FRAC_PI_2]),
        };
        let bar = Shape::Box { half: [0.06, 0.01, 0.01] };
        scene.objects.push(
            Object::new("tap_handle", bar, handle, [0.9, 0.1, 0.1], ObjectKind::Handle).on_link(0),
        );
        scene
    }

    fn expert(&self, scene: &Scene) -> Vec<Waypoint> {
        let i = scene.find("tap_handle").unwrap_or(0);
        let handle = scene.object_pose(i);
        let bar_yaw = handle.rotation.to_euler_xyz()[2];
        let grasp = top_down(bar_yaw);
        let turned = top_down(bar_yaw + FRAC_PI_2);
        vec![
            waypoint(above(handle.position, 0.1), grasp, true, false),
            waypoint(handle.position, grasp, false, false),
            waypoint(handle.position, turned, false, false),
        ]
    }

    fn success(&self, scene: &Scene) -> bool {
        scene.links.first().is_some_and(|l| l.value >= TURNED)
    }

    fn low_dim_state(&self, scene: &Scene) -> Vec<f64> {
        let mut v = scene.position_of("tap_handle").to_vec();
        v.push(scene.links.first().map_or(0.0, |l| l.value));
        v
    }

    fn expert_yaw(&self) -> ExpertYaw {
        ExpertYaw::Turns
    }
}

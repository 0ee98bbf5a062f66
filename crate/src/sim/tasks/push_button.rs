//! `push_button`: close the gripper above the button, then press its cap down (a contact motion, so
//! collisions are ignored for it).

use super::{
    ExpertYaw, Palette, TABLE_TOP, Task, Waypoint, above, base_scene, colour, top_down, waypoint,
};
use crate::geometry::{Pose, Quaternion};
use crate::sim::scene::{Joint, Link, Object, ObjectKind, Scene};
use crate::sim::shapes::Shape;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

const BASE_HALF: [f64; 3] = [0.04, 0.04, 0.01];
const CAP_RADIUS: f64 = 0.025;
const CAP_HALF_HEIGHT: f64 = 0.01;
/// How far the cap travels.
const TRAVEL: f64 = 0.012;
/// Pressed when the cap went down this far.
const PRESSED: f64 = 0.006;

/// The task.
pub struct PushButton;

impl Task for PushButton {
    fn name(&self) -> &'static str {
        "push_button"
    }

    fn description(&self) -> &'static str {
        "close the gripper and press the red button (2 keyframes, a contact keyframe)"
    }

    fn instruction(&self) -> &'static str {
        "push the red button"
    }

    fn scene(&self, rng: &mut ChaCha8Rng, _palette: Palette) -> Scene {
        let mut scene = base_scene();
        let (x, y) = (rng.random_range(0.0..0.4), rng.random_range(-0.3..0.3));
        let at = |z: f64| Pose { position: [x, y, z], rotation: Quaternion::IDENTITY };
        let base = Shape::Box { half: BASE_HALF };
        let base_z = TABLE_TOP + BASE_HALF[2];
        scene.objects.push(Object::new(
            "button_base",
            base,
            at(base_z),
            [0.2; 3],
            ObjectKind::Static,
        ));
        scene.links.push(Link {
            joint: Joint::Prismatic { axis: [0.0, 0.0, -1.0] },
            value: 0.0,
            min: 0.0,
            max: TRAVEL,
        });
        let cap = Shape::Cylinder { radius: CAP_RADIUS, half_height: CAP_HALF_HEIGHT };
        let cap_z = base_z + BASE_HALF[2] + CAP_HALF_HEIGHT;
        scene.objects.push(
            Object::new("button", cap, at(cap_z), colour("red"), ObjectKind::Button).on_link(0),
        );
        scene
    }

    fn expert(&self, scene: &Scene) -> Vec<Waypoint> {
        let cap = scene.position_of("button");
        let top = above(cap, CAP_HALF_HEIGHT);
        vec![
            waypoint(above(top, 0.1), top_down(0.0), false, false),
            waypoint(above(top, -0.009), top_down(0.0), false, true),
        ]
    }

    fn success(&self, scene: &Scene) -> bool {
        scene.links.first().is_some_and(|l| l.value >= PRESSED)
    }

    fn low_dim_state(&self, scene: &Scene) -> Vec<f64> {
        scene.position_of("button").to_vec()
    }

    fn expert_yaw(&self) -> ExpertYaw {
        ExpertYaw::Fixed
    }
}

//! `pick_and_lift`: grasp the red block (its yaw random, so the grasp must turn to match it) among two
//! blocks of other colours, and lift it to the green marker.

use super::{
    ExpertYaw, Palette, Task, Waypoint, above, base_scene, colour, cube, distance, other_colours,
    spread, top_down, waypoint,
};
use crate::geometry::{Pose, Quaternion};
use crate::sim::scene::{Object, ObjectKind, Scene};
use crate::sim::shapes::Shape;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Block side.
pub const SIDE: f64 = 0.05;
/// Lifted when the block's centre is this close to the marker.
const LIFTED: f64 = 0.05;

/// The yaw of a block, folded into the +-45 degrees a square grasp can take.
pub fn grasp_yaw(object: &Pose) -> f64 {
    let [_, _, c] = object.rotation.to_euler_xyz();
    let quarter = std::f64::consts::FRAC_PI_2;
    c - (c / quarter).round() * quarter
}

/// The task.
pub struct PickAndLift;

impl Task for PickAndLift {
    fn name(&self) -> &'static str {
        "pick_and_lift"
    }

    fn description(&self) -> &'static str {
        "grasp the red block, yaw-matched, among distractors and lift it to the marker (3 keyframes)"
    }

    fn instruction(&self) -> &'static str {
        "pick up the red block and lift it up to the target"
    }

    fn scene(&self, rng: &mut ChaCha8Rng, palette: Palette) -> Scene {
        let mut scene = base_scene();
        let spots = spread(rng, 3, [0.0, 0.4], [-0.3, 0.3], 0.12);
        let mut names = vec!["red"];
        // The lift marker is green: distractors take other colours.
        let mut others = other_colours(rng, "red", 3);
        others.retain(|c| *c != "green");
        names.extend(others.into_iter().take(2).map(|c| palette.paint(c)));
        for (i, (spot, c)) in spots.iter().zip(&names).enumerate() {
            let yaw = rng.random_range(-0.8..0.8);
            let name = if i == 0 { "block".to_string() } else { format!("distractor_{i}") };
            scene.objects.push(cube(&name, *spot, yaw, SIDE, colour(c), ObjectKind::Graspable));
        }
        let marker = [
            rng.random_range(0.05..0.35),
            rng.random_range(-0.25..0.25),
            rng.random_range(0.95..1.1),
        ];
        let pose = Pose { position: marker, rotation: Quaternion::IDENTITY };
        let sphere = Shape::Sphere { radius: 0.02 };
        scene.objects.push(Object::new(
            "lift_target",
            sphere,
            pose,
            colour("green"),
            ObjectKind::Marker,
        ));
        scene
    }

    fn expert(&self, scene: &Scene) -> Vec<Waypoint> {
        let i = scene.find("block").unwrap_or(0);
        let block = scene.object_pose(i);
        let grasp = top_down(grasp_yaw(&block));
        vec![
            waypoint(above(block.position, 0.12), grasp, true, false),
            waypoint(block.position, grasp, false, false),
            waypoint(scene.position_of("lift_target"), grasp, false, false),
        ]
    }

    fn success(&self, scene: &Scene) -> bool {
        let held = scene.held_object() == scene.find("block");
        held && distance(scene.position_of("block"), scene.position_of("lift_target")) <= LIFTED
    }

    fn low_dim_state(&self, scene: &Scene) -> Vec<f64> {
        [scene.position_of("block"), scene.position_of("lift_target")].concat()
    }

    fn expert_yaw(&self) -> ExpertYaw {
        ExpertYaw::TurnsModulo { period_degrees: 90.0 }
    }
}

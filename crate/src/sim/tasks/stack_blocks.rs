//! `stack_blocks`: put the red block on the blue one; two blocks of other colours are distractors.
//! Both target blocks have random yaws, so the grasp and the placing turn to match them.

use super::pick_and_lift::{SIDE, grasp_yaw};
use super::{
    ExpertYaw, Palette, Task, Waypoint, above, base_scene, colour, cube, other_colours,
    planar_distance, spread, top_down, waypoint,
};
use crate::sim::scene::{ObjectKind, Scene};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The task.
pub struct StackBlocks;

impl Task for StackBlocks {
    fn name(&self) -> &'static str {
        "stack_blocks"
    }

    fn description(&self) -> &'static str {
        "stack the red block on the blue one among distractors (6 keyframes, two gripper changes)"
    }

    fn instruction(&self) -> &'static str {
        "stack the red block on top of the blue block"
    }

    fn scene(&self, rng: &mut ChaCha8Rng, palette: Palette) -> Scene {
        let mut scene = base_scene();
        let spots = spread(rng, 4, [0.0, 0.4], [-0.3, 0.3], 0.13);
        let mut extra = other_colours(rng, "red", 4);
        extra.retain(|c| *c != "blue");
        let names = [
            ("red_block", "red"),
            ("blue_block", "blue"),
            ("distractor_0", palette.paint(extra[0])),
            ("distractor_1", palette.paint(extra[1])),
        ];
        for ((name, c), spot) in names.iter().zip(&spots) {
            let yaw = rng.random_range(-0.8..0.8);
            scene.objects.push(cube(name, *spot, yaw, SIDE, colour(c), ObjectKind::Graspable));
        }
        scene
    }

    fn expert(&self, scene: &Scene) -> Vec<Waypoint> {
        let red = scene.object_pose(scene.find("red_block").unwrap_or(0));
        let blue = scene.object_pose(scene.find("blue_block").unwrap_or(0));
        let pick = top_down(grasp_yaw(&red));
        let place = top_down(grasp_yaw(&blue));
        let on_blue = above(blue.position, SIDE + 0.003);
        vec![
            waypoint(above(red.position, 0.12), pick, true, false),
            waypoint(red.position, pick, false, false),
            waypoint(above(red.position, 0.15), pick, false, false),
            waypoint(above(on_blue, 0.1), place, false, false),
            waypoint(on_blue, place, true, true),
            waypoint(above(on_blue, 0.12), place, true, false),
        ]
    }

    fn success(&self, scene: &Scene) -> bool {
        let red = scene.position_of("red_block");
        let blue = scene.position_of("blue_block");
        scene.held_object().is_none()
            && planar_distance(red, blue) <= SIDE / 2.0
            && (red[2] - blue[2] - SIDE).abs() <= 0.01
    }

    fn low_dim_state(&self, scene: &Scene) -> Vec<f64> {
        [scene.position_of("red_block"), scene.position_of("blue_block")].concat()
    }

    fn expert_yaw(&self) -> ExpertYaw {
        ExpertYaw::TurnsModulo { period_degrees: 90.0 }
    }
}

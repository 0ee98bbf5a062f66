//! `slide_block_to_color_target`: push the block across the table onto the green one of four coloured
//! squares. The gripper closes behind the block, lowers, and pushes (contact: collisions ignored).

use super::pick_and_lift::SIDE;
use super::{
    ExpertYaw, Palette, TABLE_TOP, Task, Waypoint, base_scene, colour, cube, other_colours, spread,
    top_down, waypoint,
};
use crate::geometry::{Pose, Quaternion};
use crate::sim::scene::{Object, ObjectKind, Scene};
use crate::sim::shapes::Shape;
use rand_chacha::ChaCha8Rng;

/// Half side of a target square.
const SQUARE: f64 = 0.05;
/// How far behind the block's centre the tip starts the push.
const BEHIND: f64 = 0.07;
/// How far behind the block's centre the tip is while pushing: half the block and half a finger.
const CONTACT: f64 = SIDE / 2.0 + 0.01;

/// The task.
pub struct SlideBlockToColorTarget;

fn horizontal_unit(from: [f64; 3], to: [f64; 3]) -> [f64; 2] {
    let d = [to[0] - from[0], to[1] - from[1]];
    let n = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-9);
    [d[0] / n, d[1] / n]
}

impl Task for SlideBlockToColorTarget {
    fn name(&self) -> &'static str {
        "slide_block_to_color_target"
    }

    fn description(&self) -> &'static str {
        "push the block onto the green square among three other colours (3 keyframes, a push)"
    }

    fn instruction(&self) -> &'static str {
        "slide the block to the green target"
    }

    fn scene(&self, rng: &mut ChaCha8Rng, palette: Palette) -> Scene {
        let mut scene = base_scene();
        let spots = spread(rng, 5, [0.0, 0.42], [-0.32, 0.32], 0.16);
        let mut names = vec!["green"];
        names.extend(other_colours(rng, "green", 3).into_iter().map(|c| palette.paint(c)));
        for (i, (spot, c)) in spots[1..].iter().zip(&names).enumerate() {
            let name = if i == 0 { "target".to_string() } else { format!("square_{c}") };
            let pose = Pose {
                position: [spot[0], spot[1], TABLE_TOP + 0.001],
                rotation: Quaternion::IDENTITY,
            };
            let square = Shape::Box { half: [SQUARE, SQUARE, 0.001] };
            scene.objects.push(Object::new(&name, square, pose, colour(c), ObjectKind::Marker));
        }
        scene.objects.push(cube(
            "block",
            spots[0],
            0.0,
            SIDE,
            [0.55, 0.35, 0.2],
            ObjectKind::Pushable,
        ));
        scene
    }

    fn expert(&self, scene: &Scene) -> Vec<Waypoint> {
        let block = scene.position_of("block");
        let target = scene.position_of("target");
        let d = horizontal_unit(block, target);
        // The closed fingers face the push: the closing axis across the push direction.
        let yaw = d[1].atan2(d[0]);
        let grip = top_down(yaw);
        let z = block[2];
        let start = [block[0] - d[0] * BEHIND, block[1] - d[1] * BEHIND, z];
        let end = [target[0] - d[0] * CONTACT, target[1] - d[1] * CONTACT, z];
        vec![
            waypoint([start[0], start[1], z + 0.1], grip, false, false),
            waypoint(start, grip, false, false),
            waypoint(end, grip, false, true),
        ]
    }

    fn success(&self, scene: &Scene) -> bool {
        let block = scene.position_of("block");
        let target = scene.position_of("target");
        (block[0] - target[0]).abs() <= SQUARE && (block[1] - target[1]).abs() <= SQUARE
    }

    fn low_dim_state(&self, scene: &Scene) -> Vec<f64> {
        [scene.position_of("block"), scene.position_of("target")].concat()
    }

    fn expert_yaw(&self) -> ExpertYaw {
        ExpertYaw::Turns
    }
}

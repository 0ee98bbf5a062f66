//! `slide_block_to_color_target`: push the block across the table onto the green one of four
//! coloured squares. The gripper closes behind the block, lowers, and pushes (contact: collisions
//! ignored).
//!
//! As in RLBench, the block and the squares are one rigid layout (RLBench's task model holds them
//! and the push's waypoints at fixed places), and the whole layout is placed on the table turned
//! by any yaw (RLBench's default for a task base, a whole turn).
// NOTE: the layout's geometry is ours (RLBench's lives in its `.ttm` model, which we do not have):
// the green square 17 cm ahead of the block, the others behind it, to its left, and ahead-left, so
// that no turn of the layout is another turn of it. Before, the block and the squares were placed
// independently anywhere on the table, a relation five demonstrations do not teach (the rotation
// study, section 21: 32 % on fresh seeds, every success a push within 45 degrees of a
// demonstration's).

use super::pick_and_lift::SIDE;
use super::{
    ExpertYaw, Palette, TABLE_TOP, Task, Waypoint, base_scene, colour, cube, other_colours,
    top_down, waypoint,
};
use crate::geometry::{Pose, Quaternion};
use crate::sim::scene::{Object, ObjectKind, Scene};
use crate::sim::shapes::Shape;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Half side of a target square.
const SQUARE: f64 = 0.05;
/// How far behind the block's centre the tip starts the push.
const BEHIND: f64 = 0.07;
/// How far behind the block's centre the tip is while pushing: half the block and half a finger.
const CONTACT: f64 = SIDE / 2.0 + 0.01;

/// The squares' centres in the layout's frame (the block at the origin): the green target first.
const LAYOUT: [[f64; 2]; 4] = [[0.17, 0.0], [-0.17, 0.0], [0.0, 0.17], [0.17, 0.17]];
/// Where the block's and the squares' centres may stand on the table (`x`, `y` ranges).
const REGION: [[f64; 2]; 2] = [[-0.05, 0.5], [-0.38, 0.38]];

/// The task.
pub struct SlideBlockToColorTarget;

/// The squares' centres (the green target first) of the layout placed with its block at `block` and
/// turned by `yaw` radians.
fn placed(block: [f64; 2], yaw: f64) -> [[f64; 2]; 4] {
    let (s, c) = yaw.sin_cos();
    LAYOUT.map(|[x, y]| [block[0] + c * x - s * y, block[1] + s * x + c * y])
}

/// Whether a centre is inside [`REGION`].
fn inside(p: [f64; 2]) -> bool {
    (REGION[0][0]..=REGION[0][1]).contains(&p[0]) && (REGION[1][0]..=REGION[1][1]).contains(&p[1])
}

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
        let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        // Every turn fits somewhere: the squares' centres span at most 38 cm at any turn, the
        // region 55 x 76 cm.
        let (block, squares) = loop {
            let block = [
                rng.random_range(REGION[0][0]..REGION[0][1]),
                rng.random_range(REGION[1][0]..REGION[1][1]),
            ];
            let squares = placed(block, yaw);
            if squares.iter().all(|&p| inside(p)) {
                break (block, squares);
            }
        };
        let mut names = vec!["green"];
        names.extend(other_colours(rng, "green", 3).into_iter().map(|c| palette.paint(c)));
        for (i, (spot, c)) in squares.iter().zip(&names).enumerate() {
            let name = if i == 0 { "target".to_string() } else { format!("square_{c}") };
            let pose = Pose {
                position: [spot[0], spot[1], TABLE_TOP + 0.001],
                rotation: Quaternion::from_euler_xyz([0.0, 0.0, yaw]),
            };
            let square = Shape::Box { half: [SQUARE, SQUARE, 0.001] };
            scene.objects.push(Object::new(&name, square, pose, colour(c), ObjectKind::Marker));
        }
        scene.objects.push(cube(
            "block",
            block,
            yaw,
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
        let target = scene.object_pose(scene.find("target").unwrap_or(0));
        // The block's centre inside the square, in the square's own (turned) frame.
        let [x, y, _] = target.inverse().apply(scene.position_of("block"));
        x.abs() <= SQUARE && y.abs() <= SQUARE
    }

    fn low_dim_state(&self, scene: &Scene) -> Vec<f64> {
        [scene.position_of("block"), scene.position_of("target")].concat()
    }

    fn expert_yaw(&self) -> ExpertYaw {
        ExpertYaw::Turns
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_layout_is_rigid_turned_and_on_the_table() {
        let mut yaws = Vec::new();
        for seed in 0..200 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let scene = SlideBlockToColorTarget.scene(&mut rng, Palette::Training);
            let block = scene.object_pose(scene.find("block").unwrap());
            let yaw = block.rotation.to_euler_xyz()[2];
            // The target first, then the other squares, as the scene adds them.
            let squares: Vec<[f64; 2]> = (scene.objects.iter())
                .filter(|o| o.name == "target" || o.name.starts_with("square_"))
                .map(|o| [o.pose.position[0], o.pose.position[1]])
                .collect();
            let expected = placed([block.position[0], block.position[1]], yaw);
            assert_eq!(squares.len(), 4);
            for (s, e) in squares.iter().zip(&expected) {
                assert!((s[0] - e[0]).abs() < 1e-9 && (s[1] - e[1]).abs() < 1e-9, "seed {seed}");
                assert!(inside(*s), "seed {seed}: {s:?}");
            }
            assert!(!SlideBlockToColorTarget.success(&scene), "seed {seed} starts solved");
            yaws.push(yaw);
        }
        // Turned by any yaw: every quarter of the turn is drawn.
        for q in 0..4 {
            let lo = -std::f64::consts::PI + q as f64 * std::f64::consts::FRAC_PI_2;
            assert!(yaws.iter().any(|y| (lo..lo + std::f64::consts::FRAC_PI_2).contains(y)));
        }
    }

    #[test]
    fn success_is_read_in_the_turned_squares_frame() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut scene = SlideBlockToColorTarget.scene(&mut rng, Palette::Training);
        let target = scene.find("target").unwrap();
        let yaw = 30f64.to_radians();
        scene.objects[target].pose.rotation = Quaternion::from_euler_xyz([0.0, 0.0, yaw]);
        let square = scene.object_pose(target);
        let block = scene.find("block").unwrap();
        // In the square's own axes: 4.5 cm along one, inside; 4.5 cm along both, inside too (and
        // outside were the turn's sign wrong: 1.6 and 6.1 cm off in that frame); 6 cm, outside.
        for (along, across, solved) in
            [(0.045, 0.0, true), (0.045, 0.045, true), (0.06, 0.0, false), (0.0, -0.06, false)]
        {
            let [x, y, _] = square.apply([along, across, 0.0]);
            let p = &mut scene.objects[block].pose.position;
            (p[0], p[1]) = (x, y);
            assert_eq!(SlideBlockToColorTarget.success(&scene), solved, "{along} {across}");
        }
    }
}

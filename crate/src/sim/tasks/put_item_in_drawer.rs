//! `put_item_in_drawer`: pick the yellow item from the table and put it in the open drawer (placing
//! into the drawer is a contact motion: collisions ignored).

use super::open_drawer::{TRAVEL, add_cabinet, cabinet_of};
use super::pick_and_lift::grasp_yaw;
use super::{
    ExpertYaw, Palette, TABLE_TOP, Task, Waypoint, above, base_scene, colour, cube, top_down,
    waypoint,
};
use crate::sim::scene::{ObjectKind, Scene};
use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

const ITEM: f64 = 0.04;
/// How far the drawer is open at the start.
const OPEN: f64 = 0.18;

/// The task.
pub struct PutItemInDrawer;

impl Task for PutItemInDrawer {
    fn name(&self) -> &'static str {
        "put_item_in_drawer"
    }

    fn description(&self) -> &'static str {
        "pick the yellow item and put it in the open drawer (6 keyframes, a contact placing)"
    }

    fn instruction(&self) -> &'static str {
        "put the item in the drawer"
    }

    fn scene(&self, rng: &mut ChaCha8Rng, _palette: Palette) -> Scene {
        let mut scene = base_scene();
        let cabinet = add_cabinet(&mut scene, rng, OPEN.min(TRAVEL));
        // The item lies on the table clear of the cabinet and of the open drawer (with room for the
        // hand around it).
        let (floor, _) = cabinet.exposed_floor(OPEN);
        let clear = |xy: [f64; 2]| {
            let d = |p: [f64; 3]| ((xy[0] - p[0]).powi(2) + (xy[1] - p[1]).powi(2)).sqrt();
            d(cabinet.centre) >= 0.4 && d(floor) >= 0.3
        };
        let mut xy = [0.0, 0.0];
        for _ in 0..10_000 {
            xy = [rng.random_range(-0.1..0.45), rng.random_range(-0.4..0.4)];
            if clear(xy) {
                break;
            }
        }
        let yaw = rng.random_range(-0.8..0.8);
        scene.objects.push(cube("item", xy, yaw, ITEM, colour("yellow"), ObjectKind::Graspable));
        scene
    }

    fn expert(&self, scene: &Scene) -> Vec<Waypoint> {
        let item = scene.object_pose(scene.find("item").unwrap_or(0));
        let pick = top_down(grasp_yaw(&item));
        let cabinet = cabinet_of(scene);
        let open = scene.links.first().map_or(OPEN, |l| l.value);
        let (floor, _) = cabinet.exposed_floor(open);
        // The hand's long axis across the drawer, clear of its front and of the cabinet.
        let place = top_down(cabinet.yaw);
        let drop = above(floor, 0.005 + ITEM / 2.0 + 0.005);
        // The first approach stays above the cabinet, whatever side the item lies on.
        vec![
            waypoint(above(item.position, 0.25), pick, true, false),
            waypoint(item.position, pick, false, false),
            waypoint(above(item.position, 0.2), pick, false, false),
            waypoint(above(drop, 0.15), place, false, false),
            waypoint(drop, place, true, true),
            waypoint(above(drop, 0.15), place, true, false),
        ]
    }

    fn success(&self, scene: &Scene) -> bool {
        let Some(i) = scene.find("item") else { return false };
        let cabinet = cabinet_of(scene);
        let open = scene.links.first().map_or(0.0, |l| l.value);
        let (floor, half_length) = cabinet.exposed_floor(open);
        let p = Vector3::from(scene.object_pose(i).position) - Vector3::from(floor);
        let axis = Vector3::from(cabinet.pull_axis());
        let lateral = Vector3::z().cross(&axis);
        scene.held_object().is_none()
            && p.dot(&axis).abs() <= half_length
            && p.dot(&lateral).abs() <= 0.11
            && p.z.abs() <= 0.03
            && scene.object_pose(i).position[2] > TABLE_TOP + 0.02
    }

    fn low_dim_state(&self, scene: &Scene) -> Vec<f64> {
        [scene.position_of("item"), scene.position_of("drawer_handle")].concat()
    }

    fn expert_yaw(&self) -> ExpertYaw {
        ExpertYaw::TurnsModulo { period_degrees: 90.0 }
    }
}

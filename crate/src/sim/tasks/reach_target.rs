//! `reach_target`: reach the red sphere; two spheres of other colours float nearby as distractors.
//! As in RLBench, the spheres hang in the air above the table and the target's position is the task's
//! low-dimensional state.

use super::{
    ExpertYaw, Palette, Task, Waypoint, base_scene, colour, distance, other_colours, top_down,
    waypoint,
};
use crate::geometry::{Pose, Quaternion};
use crate::sim::scene::{Object, ObjectKind, Scene};
use crate::sim::shapes::Shape;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Sphere radius (RLBench's reach_target spheres are 5 cm across).
const RADIUS: f64 = 0.025;
/// The tip must come this close to the target's centre.
const REACHED: f64 = 0.03;

/// The task.
pub struct ReachTarget;

impl Task for ReachTarget {
    fn name(&self) -> &'static str {
        "reach_target"
    }

    fn description(&self) -> &'static str {
        "reach the red sphere among two distractor spheres (1 keyframe)"
    }

    fn instruction(&self) -> &'static str {
        "reach the red target"
    }

    fn scene(&self, rng: &mut ChaCha8Rng, palette: Palette) -> Scene {
        let mut scene = base_scene();
        let names = ["target", "distractor_0", "distractor_1"];
        let mut colours = vec!["red"];
        colours.extend(other_colours(rng, "red", 2).into_iter().map(|c| palette.paint(c)));
        let mut placed: Vec<[f64; 3]> = Vec::new();
        while placed.len() < 3 {
            let p = [
                rng.random_range(-0.05..0.45),
                rng.random_range(-0.35..0.35),
                rng.random_range(0.80..1.15),
            ];
            if placed.iter().all(|q| distance(p, *q) >= 0.12) {
                placed.push(p);
            }
        }
        for ((name, c), p) in names.iter().zip(&colours).zip(&placed) {
            let pose = Pose { position: *p, rotation: Quaternion::IDENTITY };
            let sphere = Shape::Sphere { radius: RADIUS };
            scene.objects.push(Object::new(name, sphere, pose, colour(c), ObjectKind::Marker));
        }
        scene
    }

    fn expert(&self, scene: &Scene) -> Vec<Waypoint> {
        vec![waypoint(scene.position_of("target"), top_down(0.0), true, false)]
    }

    fn success(&self, scene: &Scene) -> bool {
        distance(scene.gripper.pose.position, scene.position_of("target")) <= REACHED
    }

    fn low_dim_state(&self, scene: &Scene) -> Vec<f64> {
        scene.position_of("target").to_vec()
    }

    fn expert_yaw(&self) -> ExpertYaw {
        ExpertYaw::Fixed
    }
}

//! `open_drawer`: grasp the drawer's handle (a contact grasp: collisions ignored) and pull the drawer
//! open. The cabinet faces the robot at a random yaw, so the grasp turns with it.

use super::{ExpertYaw, Palette, TABLE_TOP, Task, Waypoint, above, base_scene, top_down, waypoint};
use crate::geometry::{Pose, Quaternion};
use crate::sim::scene::{Joint, Link, Object, ObjectKind, Scene};
use crate::sim::shapes::Shape;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// How far the drawer slides.
pub const TRAVEL: f64 = 0.2;
/// Open enough.
const OPENED: f64 = 0.15;
/// The pull of the expert.
const PULL: f64 = 0.18;
const BODY_HALF: [f64; 3] = [0.12, 0.15, 0.1];
const WOOD: [f64; 3] = [0.62, 0.45, 0.3];
const METAL: [f64; 3] = [0.7, 0.72, 0.75];

/// Where a cabinet stands and which way its drawer opens.
#[derive(Clone, Copy, Debug)]
pub struct Cabinet {
    /// Centre of the body.
    pub centre: [f64; 3],
    /// Yaw of the cabinet (0: the drawer opens towards -x, the robot).
    pub yaw: f64,
}

impl Cabinet {
    /// A point given in the cabinet frame (x pointing away from the robot at yaw 0).
    pub fn at(&self, local: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.yaw.sin_cos();
        [
            self.centre[0] + c * local[0] - s * local[1],
            self.centre[1] + s * local[0] + c * local[1],
            self.centre[2] + local[2],
        ]
    }

    /// The direction the drawer opens.
    pub fn pull_axis(&self) -> [f64; 3] {
        let (s, c) = self.yaw.sin_cos();
        [-c, -s, 0.0]
    }

    /// The cabinet's rotation.
    pub fn rotation(&self) -> Quaternion {
        Quaternion::from_euler_xyz([0.0, 0.0, self.yaw])
    }

    /// The gripper pointing down with its fingers closing along the pull axis.
    pub fn grasp(&self) -> Quaternion {
        top_down(self.yaw - std::f64::consts::FRAC_PI_2)
    }
}

/// Handle centre in the cabinet frame, drawer closed.
const HANDLE: [f64; 3] = [-0.23, 0.0, 0.02];
/// The front face of the body along the cabinet's x.
const FRONT: f64 = -BODY_HALF[0];

impl Cabinet {
    /// The centre of the part of the drawer's floor that is out of the body when the drawer is open
    /// by `open` (world), and that part's half length along the pull axis.
    pub fn exposed_floor(&self, open: f64) -> ([f64; 3], f64) {
        (self.at([FRONT - open / 2.0, 0.0, -0.045]), open / 2.0)
    }
}

/// Adds a cabinet with a drawer (link 0 of the scene) open by `open`; returns where it stands.
pub fn add_cabinet(scene: &mut Scene, rng: &mut ChaCha8Rng, open: f64) -> Cabinet {
    let cabinet = Cabinet {
        centre: [
            rng.random_range(0.3..0.45),
            rng.random_range(-0.2..0.2),
            TABLE_TOP + BODY_HALF[2],
        ],
        yaw: rng.random_range(-0.5..0.5),
    };
    let r = cabinet.rotation();
    let pose = |local: [f64; 3]| Pose { position: cabinet.at(local), rotation: r };
    let part = |name: &str, half: [f64; 3], local: [f64; 3], c: [f64; 3], kind: ObjectKind| {
        Object::new(name, Shape::Box { half }, pose(local), c, kind)
    };
    scene.objects.push(part("cabinet", BODY_HALF, [0.0; 3], WOOD, ObjectKind::Static));
    let link = scene.links.len();
    scene.links.push(Link {
        joint: Joint::Prismatic { axis: cabinet.pull_axis() },
        value: open,
        min: 0.0,
        max: TRAVEL,
    });
    let drawer = [
        ("drawer_front", [0.01, 0.13, 0.06], [-0.13, 0.0, 0.0], WOOD, ObjectKind::Static),
        ("drawer_bottom", [0.11, 0.12, 0.005], [-0.01, 0.0, -0.05], WOOD, ObjectKind::Static),
        ("drawer_side_0", [0.11, 0.005, 0.03], [-0.01, 0.12, -0.02], WOOD, ObjectKind::Static),
        ("drawer_side_1", [0.11, 0.005, 0.03], [-0.01, -0.12, -0.02], WOOD, ObjectKind::Static),
        ("handle_post_0", [0.045, 0.008, 0.008], [-0.185, 0.045, 0.02], METAL, ObjectKind::Static),
        ("handle_post_1", [0.045, 0.008, 0.008], [-0.185, -0.045, 0.02], METAL, ObjectKind::Static),
        ("drawer_handle", [0.01, 0.055, 0.01], HANDLE, METAL, ObjectKind::Handle),
    ];
    for (name, half, local, c, kind) in drawer {
        scene.objects.push(part(name, half, local, c, kind).on_link(link));
    }
    cabinet
}

/// The cabinet of a scene built by [`add_cabinet`], read back from its body's pose.
pub fn cabinet_of(scene: &Scene) -> Cabinet {
    let body = scene.object_pose(scene.find("cabinet").unwrap_or(0));
    Cabinet { centre: body.position, yaw: body.rotation.to_euler_xyz()[2] }
}

/// The task.
pub struct OpenDrawer;

impl Task for OpenDrawer {
    fn name(&self) -> &'static str {
        "open_drawer"
    }

    fn description(&self) -> &'static str {
        "grasp the handle of the yawed cabinet's drawer and pull it open (3 keyframes, a contact grasp)"
    }

    fn instruction(&self) -> &'static str {
        "open the drawer"
    }

    fn scene(&self, rng: &mut ChaCha8Rng, _palette: Palette) -> Scene {
        let mut scene = base_scene();
        add_cabinet(&mut scene, rng, 0.0);
        scene
    }

    fn expert(&self, scene: &Scene) -> Vec<Waypoint> {
        let cabinet = cabinet_of(scene);
        let handle = scene.position_of("drawer_handle");
        let a = cabinet.pull_axis();
        let pulled = std::array::from_fn(|i| handle[i] + a[i] * PULL);
        let grasp = cabinet.grasp();
        vec![
            waypoint(above(handle, 0.1), grasp, true, false),
            waypoint(handle, grasp, false, true),
            waypoint(pulled, grasp, false, false),
        ]
    }

    fn success(&self, scene: &Scene) -> bool {
        scene.links.first().is_some_and(|l| l.value >= OPENED)
    }

    fn low_dim_state(&self, scene: &Scene) -> Vec<f64> {
        let mut v = scene.position_of("drawer_handle").to_vec();
        v.push(scene.links.first().map_or(0.0, |l| l.value));
        v
    }

    fn expert_yaw(&self) -> ExpertYaw {
        ExpertYaw::Turns
    }
}

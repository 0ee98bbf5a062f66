//! A ray-casting renderer for the rig: per pixel, the ray through `((u - cx) / fx, (v - cy) / fy, 1)`
//! in the camera frame, the nearest solid it meets, Lambertian shading for the colour, and the
//! camera-frame z of the hit for the depth — the depth that RLBench's unprojection expects, so the
//! stored cameras put every point back on the surface it came from.

use super::rig::RigCamera;
use super::robot::{Part, robot_parts};
use super::scene::Scene;
use super::shapes::Shape;
use crate::data::{CameraView, DepthImage, RgbImage};
use nalgebra::{Matrix3, Vector3};

/// Direction the light comes from (normalized at use): above, slightly in front of the table.
const LIGHT: [f64; 3] = [0.35, 0.25, 1.0];
const AMBIENT: f64 = 0.45;
const DIFFUSE: f64 = 0.55;

/// Renders one camera.
pub fn render_camera(scene: &Scene, camera: &RigCamera) -> CameraView {
    let parts = solids(scene);
    render_parts(&parts, camera)
}

/// Renders the four cameras of the rig.
pub fn render_rig(scene: &Scene, cameras: &[RigCamera]) -> Vec<CameraView> {
    let parts = solids(scene);
    cameras.iter().map(|c| render_parts(&parts, c)).collect()
}

/// Every solid in view: the scene's objects and the robot.
fn solids(scene: &Scene) -> Vec<Part> {
    let mut parts: Vec<Part> = (0..scene.objects.len())
        .map(|i| Part {
            shape: scene.objects[i].shape,
            pose: scene.object_pose(i),
            colour: scene.objects[i].colour,
        })
        .collect();
    parts.extend(robot_parts(&scene.gripper));
    parts
}

/// A part ready for ray casting: its rotation as a matrix, and a bounding sphere to skip it fast.
struct Placed {
    shape: Shape,
    rotation: Matrix3<f64>,
    position: Vector3<f64>,
    radius: f64,
    colour: [f64; 3],
}

fn place(part: &Part) -> Placed {
    let r = part.pose.rotation.to_matrix();
    Placed {
        shape: part.shape,
        rotation: Matrix3::from_fn(|i, j| r[i][j]),
        position: Vector3::from(part.pose.position),
        radius: part.shape.bounding_radius(),
        colour: part.colour,
    }
}

/// Whether the ray can meet the sphere at `centre` of `radius` (ignoring where along the ray).
fn may_hit(origin: &Vector3<f64>, dir: &Vector3<f64>, centre: &Vector3<f64>, radius: f64) -> bool {
    let oc = centre - origin;
    let along = oc.dot(dir);
    let closest = oc.norm_squared() - along * along / dir.norm_squared();
    along > -radius * dir.norm() && closest <= radius * radius
}

/// The nearest part the ray meets: distance along `dir`, normal, index.
fn cast(
    placed: &[Placed],
    origin: &Vector3<f64>,
    dir: &Vector3<f64>,
) -> Option<(f64, Vector3<f64>, usize)> {
    let mut best: Option<(f64, Vector3<f64>, usize)> = None;
    for (i, part) in placed.iter().enumerate() {
        if !may_hit(origin, dir, &part.position, part.radius) {
            continue;
        }
        let hit = part.shape.intersect_local(&part.rotation, &part.position, origin, dir, 1e-9);
        if let Some((t, n)) = hit
            && best.is_none_or(|(b, _, _)| t < b)
        {
            best = Some((t, n, i));
        }
    }
    best
}

/// The ray of pixel (`u`, `v`): the camera centre and the world direction whose camera-frame z is 1.
fn pixel_ray(rig: &RigCamera, u: usize, v: usize) -> (Vector3<f64>, Vector3<f64>) {
    let e = &rig.camera.extrinsics;
    let k = &rig.camera.intrinsics;
    let d_cam = [(u as f64 - k.cx) / k.fx, (v as f64 - k.cy) / k.fy, 1.0];
    let dir = Vector3::from_fn(|r, _| (0..3).map(|c| e[r][c] * d_cam[c]).sum::<f64>());
    (Vector3::new(e[0][3], e[1][3], e[2][3]), dir)
}

/// For every pixel (row-major), the scene object its ray meets first (`None` for the robot or
/// nothing): what each depth value is a measurement of.
pub fn hit_objects(scene: &Scene, rig: &RigCamera) -> Vec<Option<usize>> {
    let placed: Vec<Placed> = solids(scene).iter().map(place).collect();
    let (w, h) = (rig.camera.width as usize, rig.camera.height as usize);
    (0..w * h)
        .map(|i| {
            let (origin, dir) = pixel_ray(rig, i % w, i / w);
            cast(&placed, &origin, &dir).map(|(_, _, p)| p).filter(|&p| p < scene.objects.len())
        })
        .collect()
}

fn render_parts(parts: &[Part], rig: &RigCamera) -> CameraView {
    let placed: Vec<Placed> = parts.iter().map(place).collect();
    let cam = &rig.camera;
    let light = Vector3::from(LIGHT).normalize();
    let (w, h) = (cam.width as usize, cam.height as usize);
    let mut rgb = Vec::with_capacity(w * h * 3);
    let mut depth = Vec::with_capacity(w * h);
    for v in 0..h {
        for u in 0..w {
            let (origin, dir) = pixel_ray(rig, u, v);
            let (t, n, colour) = match cast(&placed, &origin, &dir) {
                Some((t, n, i)) => (t, n, placed[i].colour),
                None => (rig.far, -dir.normalize(), [0.0; 3]),
            };
            let n = if n.dot(&dir) > 0.0 { -n } else { n };
            let shade = AMBIENT + DIFFUSE * n.dot(&light).max(0.0);
            rgb.extend(colour.map(|c| (c * shade * 255.0).round().clamp(0.0, 255.0) as u8));
            depth.push(t.clamp(rig.near, rig.far) as f32);
        }
    }
    CameraView {
        name: rig.name.to_string(),
        camera: cam.clone(),
        near: rig.near,
        far: rig.far,
        rgb: RgbImage { width: cam.width, height: cam.height, data: rgb },
        depth: DepthImage { width: cam.width, height: cam.height, metres: depth },
    }
}

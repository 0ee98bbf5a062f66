//! Dense control's input (paper, appendix A.1): the front and wrist cameras' points, cropped to the
//! workspace above the table in the world frame, down-sampled to 1,200 by farthest point sampling, and brought into
//! the end-effector frame, the gripper at the origin, where every point's target `p_i + Δp_i` is a
//! position relative to the gripper.

use super::preprocess::{NetworkPoints, Perturb, PointSource, preprocess};
use crate::data::{DataError, DenseTurn, Observation, PointSampling};
use crate::geometry::bounds::TABLE_TOP;
use crate::geometry::{Pose, SceneBounds};
use crate::model::semantic::taps::Pixel;

/// Points a dense policy sees (the paper's 1,200).
pub const DENSE_POINTS: usize = 1200;

/// The unit of the rotation the dense network predicts (radians): one degree for a step's turn, ten
/// for the turn left to a keyframe.
// NOTE: the paper leaves the unit open. In units of the 15-degree step limit the demonstrations'
// turns (0.5 degrees a frame on average) gave targets of about 0.03, a squared error of 1e-3
// beside a total loss near 1, which the trained networks ignored (offline error 0.487 degrees a
// frame with 5 and with 50 demonstrations, the demonstrations' own mean turn). In degrees the term
// is about 0.4 and the network is pushed to turn; on pick_and_lift that alone did not make the
// cube's yaw read (README, "Dense control"). The turn left to a keyframe is up to 45 degrees on the
// cube tasks: in tens of degrees its targets are of order 1, as the other terms'.
pub fn rotation_unit_radians(turn: DenseTurn) -> f64 {
    match turn {
        DenseTurn::Step => 1f64.to_radians(),
        DenseTurn::ToKeyframe => 10f64.to_radians(),
    }
}

/// How far above the table top a dense policy's cloud starts (metres): the table is cropped away,
/// what lies on it (a target square 2 mm thick) stays.
// NOTE: the paper's dense cloud is 1,200 points by FPS; FPS over the RLBench workspace spends them
// on the table, a metre square, about 3 cm apart. Measured on push_button's first frames (seeds
// 100000-100003): 6-9 of the 1,200 points lie within 4 cm of the button with the table, 123-135
// without it (the `table_is_cropped` test in `sim::dense_env`). The objects stand on the table, so its height is still
// seen in their bottoms.
pub const DENSE_FLOOR_ABOVE_TABLE: f64 = 0.0005;

/// The workspace a dense policy crops its cloud to: the authors' bounds above the table top.
pub fn dense_bounds() -> SceneBounds {
    let mut bounds = SceneBounds::RLBENCH;
    bounds.min[2] = TABLE_TOP + DENSE_FLOOR_ABOVE_TABLE;
    bounds
}

/// Where a dense policy's cloud starts in x when it leaves the robot's base out (metres): in front
/// of the suite robot's shoulder column (a cylinder of 7 cm radius at x = -0.32, `sim::robot`).
// NOTE: a fixed vertical cylinder's normals, turned into the gripper's frame, read as a compass of
// the gripper's yaw. pick_and_lift's policy with the yaw frame put 80-99 % of its rotation weight
// on points 15 cm or more from the tip, the heaviest on the column's front (x -0.30 to -0.25), and
// 0.1 % on the cube; cropped here, 84-88 % went to the cube (docs/studies/rotation.md, section 26).
pub const DENSE_MIN_X_WITHOUT_BASE: f64 = -0.24;

/// Normalized units per metre in the end-effector frame.
// NOTE: the paper does not say how the end-effector frame is scaled; the keyframe cloud's scale (the
// 1 m workspace to [-1, 1], 2 units a metre) keeps the ball-query radius of 0.1 at 5 cm.
pub const UNITS_PER_METRE: f64 = 2.0;

/// A world point (metres) in the end-effector frame of `gripper`, normalized units.
pub fn to_end_effector(gripper: &Pose, p: [f64; 3]) -> [f64; 3] {
    gripper.inverse().apply(p).map(|c| c * UNITS_PER_METRE)
}

/// A point of the end-effector frame of `gripper` (normalized units) back in the world (metres).
pub fn from_end_effector(gripper: &Pose, q: [f64; 3]) -> [f64; 3] {
    gripper.apply(q.map(|c| c / UNITS_PER_METRE))
}

/// The cameras of `obs` (indices into its camera list, in its order) that are named in `cameras`:
/// the ones a dense policy reads. The error names the observation when none is.
pub fn dense_cameras(obs: &Observation, cameras: &[&str]) -> Result<Vec<usize>, DataError> {
    let seen: Vec<usize> = (0..obs.cameras.len())
        .filter(|&i| cameras.contains(&obs.cameras[i].name.as_str()))
        .collect();
    if seen.is_empty() {
        let names: Vec<&str> = obs.cameras.iter().map(|c| c.name.as_str()).collect();
        return Err(DataError::Field {
            file: obs.label.clone(),
            field: "cameras".into(),
            reason: format!("has {names:?}, none of {cameras:?} that dense control reads"),
        });
    }
    Ok(seen)
}

/// The pixels of a cloud taken from the cameras `seen` (`cloud.pixel`: the camera's index in the
/// observation, the pixel's index), the camera given by its position among `seen` instead: what
/// the semantic taps read from the maps of those cameras alone. A pixel of another camera cannot
/// come from [`dense_points`]; it would read the first camera.
pub fn seen_pixels(pixels: &[Pixel], seen: &[usize]) -> Vec<Pixel> {
    pixels
        .iter()
        .map(|&(camera, pixel)| {
            let at = seen.iter().position(|&c| c == usize::from(camera)).unwrap_or(0);
            (at as u8, pixel)
        })
        .collect()
}

/// The network's points of `obs` under dense control: the cameras named in `cameras` (the
/// others ignored), cropped to `bounds`, sampled, in the end-effector frame of the observation's
/// gripper pose, normals turned into it (`cloud` stays in world metres for the viewer).
///
/// # Shapes
/// `-> xyz, rgb, normal: [sampling.points * 3]`.
pub fn dense_points(
    obs: &Observation,
    cameras: &[&str],
    bounds: &SceneBounds,
    sampling: &PointSampling,
) -> Result<NetworkPoints, DataError> {
    let seen = dense_cameras(obs, cameras)?;
    let source = PointSource::Cameras { obs, cameras: &seen };
    let mut points = preprocess(source, bounds, sampling, Perturb::default())?;
    let gripper = obs.gripper_pose;
    points.xyz = points
        .cloud
        .xyz
        .iter()
        .flat_map(|p| to_end_effector(&gripper, p.map(f64::from)).map(|c| c as f32))
        .collect();
    let turn = gripper.rotation.inverse();
    points.normal = points
        .normal
        .chunks_exact(3)
        .flat_map(|n| turn.rotate(std::array::from_fn(|a| f64::from(n[a]))).map(|c| c as f32))
        .collect();
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Quaternion;

    #[test]
    fn the_end_effector_frame_round_trips_and_puts_the_gripper_at_the_origin() {
        let gripper = Pose {
            position: [0.25, -0.1, 0.9],
            rotation: Quaternion::from_euler_xyz([3.0, 0.2, -0.7]),
        };
        assert!(to_end_effector(&gripper, gripper.position).iter().all(|c| c.abs() < 1e-12));
        let p = [0.4, 0.05, 0.78];
        let back = from_end_effector(&gripper, to_end_effector(&gripper, p));
        assert!((0..3).all(|i| (back[i] - p[i]).abs() < 1e-12), "{back:?}");
        // Distances scale by the units, whatever the gripper's turn.
        let q = to_end_effector(&gripper, p);
        let d: f64 = (0..3).map(|i| (p[i] - gripper.position[i]).powi(2)).sum::<f64>().sqrt();
        let e: f64 = q.iter().map(|c| c * c).sum::<f64>().sqrt();
        assert!((e - d * UNITS_PER_METRE).abs() < 1e-12);
    }
}

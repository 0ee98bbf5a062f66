//! A visible, reversible fit of a scan into the workspace bounds: a scan in its own frame (a phone's
//! PLY around the origin, a depth camera's frame) is moved — turned and translated, never scaled — so
//! the policy's crop sees it as it would see RLBench's table; a prediction made in the fitted frame is
//! taken back with [`BoundsFit::undo_action`].
//!
//! The rule of [`fit_into_bounds`]: a cloud with at least [`FIT_MIN_INSIDE_POINTS`] points inside the
//! bounds, which are also at least [`FIT_MIN_INSIDE_FRACTION`] of its finite points, is taken as already
//! in the workspace and left alone (`None`). Otherwise, with [`FitMode::Level`] (the default), its
//! supporting plane ([`supporting_plane`]) is turned level, normal up, and set at the table's height
//! ([`TABLE_TOP`]), the plane's own median point over the bounds' centre; a cloud with no such plane,
//! or with [`FitMode::Move`], is only translated, its median to the bounds' centre. The centre is
//! the per-axis **median**, not the bounding-box centre: a scan's few stray points (depth noise, a far
//! wall, a sensor's maximum-range returns) move a bounding box arbitrarily but a median hardly at all.

use super::import_scan::grouped;
use super::plane::supporting_plane;
use crate::data::{KeyframeAction, PointCloud};
use crate::geometry::bounds::TABLE_TOP;
use crate::geometry::{Point, Pose, Quaternion, SceneBounds};
use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;
use std::fmt;

/// The least share of a cloud's points inside the bounds for it to count as in the workspace.
pub const FIT_MIN_INSIDE_FRACTION: f64 = 0.25;

/// The least number of a cloud's points inside the bounds for it to count as in the workspace.
pub const FIT_MIN_INSIDE_POINTS: usize = 64;

/// How a scan that misses the bounds is brought into them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FitMode {
    /// Its supporting plane made the table (turned and moved); moved only when it has none.
    #[default]
    Level,
    /// Moved only, never turned.
    Move,
    /// Left in its own coordinates.
    Off,
}

/// The levelling part of a fit: the plane that was made the table.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Levelled {
    /// Points of the scan on the plane.
    pub inliers: usize,
    /// The angle the scan was turned by (degrees).
    pub degrees: f64,
}

/// A rigid motion applied to a whole scan.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BoundsFit {
    /// Scan frame to workspace frame: `p' = R p + t`.
    pub transform: Pose,
    /// The plane, when the scan was levelled.
    pub levelled: Option<Levelled>,
}

/// The per-axis median of `points`.
fn median(points: impl Iterator<Item = [f64; 3]>) -> [f64; 3] {
    let points: Vec<[f64; 3]> = points.collect();
    std::array::from_fn(|a| {
        let mut values: Vec<f64> = points.iter().map(|p| p[a]).collect();
        let middle = values.len() / 2;
        *values.select_nth_unstable_by(middle, f64::total_cmp).1
    })
}

/// A scan's cloud as the policy takes it: brought into the bounds by [`fit_into_bounds`].
#[derive(Clone, Debug, PartialEq)]
pub struct FittedScan {
    /// The cloud, the fit applied.
    pub cloud: PointCloud,
    /// The fit (`None`: left as it was).
    pub fit: Option<BoundsFit>,
    /// Its points inside the bounds as given, before the fit.
    pub points_in_bounds: usize,
}

/// `cloud` brought into `bounds` with `mode`: what the page and `sgrv2 predict` predict on.
pub fn fit_scan(mut cloud: PointCloud, bounds: &SceneBounds, mode: FitMode) -> FittedScan {
    let (fit, points_in_bounds) = fit_and_count(&cloud.xyz, bounds, mode);
    if let Some(fit) = &fit {
        fit.apply(&mut cloud.xyz);
    }
    FittedScan { cloud, fit, points_in_bounds }
}

/// The fit that brings `xyz` into `bounds`, or `None` when it is in them already (see the module's
/// rule), has no finite point, or `mode` is [`FitMode::Off`].
pub fn fit_into_bounds(xyz: &[Point], bounds: &SceneBounds, mode: FitMode) -> Option<BoundsFit> {
    fit_and_count(xyz, bounds, mode).0
}

/// [`fit_into_bounds`] and the number of points inside `bounds` as given.
fn fit_and_count(xyz: &[Point], bounds: &SceneBounds, mode: FitMode) -> (Option<BoundsFit>, usize) {
    let finite: Vec<[f64; 3]> =
        xyz.iter().filter(|p| p.iter().all(|c| c.is_finite())).map(|p| p.map(f64::from)).collect();
    let inside = finite.iter().filter(|p| bounds.contains(**p)).count();
    if mode == FitMode::Off || finite.is_empty() {
        return (None, inside);
    }
    (fit_finite(&finite, inside, bounds, mode), inside)
}

/// The fit of the finite points `finite`, `inside` of them inside `bounds`.
fn fit_finite(
    finite: &[[f64; 3]],
    inside: usize,
    bounds: &SceneBounds,
    mode: FitMode,
) -> Option<BoundsFit> {
    if inside >= FIT_MIN_INSIDE_POINTS
        && inside as f64 >= FIT_MIN_INSIDE_FRACTION * finite.len() as f64
    {
        return None;
    }
    let centre = bounds.centre();
    let plane = match mode {
        FitMode::Level => supporting_plane(finite),
        FitMode::Move | FitMode::Off => None,
    };
    let Some(plane) = plane else {
        let m = median(finite.iter().copied());
        let position = std::array::from_fn(|a| centre[a] - m[a]);
        return Some(BoundsFit {
            transform: Pose { position, rotation: Quaternion::IDENTITY },
            levelled: None,
        });
    };
    let turn = UnitQuaternion::rotation_between(&Vector3::from(plane.normal), &Vector3::z())
        // The normal points straight down: half a turn about x.
        .unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
    let rotation = Quaternion::from_xyzw([turn.i, turn.j, turn.k, turn.w]);
    let on_plane =
        finite.iter().filter(|p| plane.distance(**p).abs() <= super::plane::PLANE_TOLERANCE);
    let m = median(on_plane.map(|p| rotation.rotate(*p)));
    let height = rotation.rotate(plane.centre)[2];
    let position = [centre[0] - m[0], centre[1] - m[1], TABLE_TOP - height];
    let levelled = Levelled { inliers: plane.inliers, degrees: turn.angle().to_degrees() };
    Some(BoundsFit { transform: Pose { position, rotation }, levelled: Some(levelled) })
}

impl BoundsFit {
    /// Moves points into the bounds' frame.
    pub fn apply(&self, xyz: &mut [Point]) {
        move_points(&self.transform, xyz);
    }

    /// Moves points back to the scan's own frame.
    pub fn undo(&self, xyz: &mut [Point]) {
        move_points(&self.transform.inverse(), xyz);
    }

    /// A position of the scan's frame in the bounds' frame.
    pub fn apply_position(&self, p: [f64; 3]) -> [f64; 3] {
        move_position(&self.transform.to_matrix(), p)
    }

    /// A position of the bounds' frame (a predicted keyframe) in the scan's own frame.
    pub fn undo_position(&self, p: [f64; 3]) -> [f64; 3] {
        move_position(&self.transform.inverse().to_matrix(), p)
    }

    /// A predicted keyframe in the scan's own frame: its position and orientation taken back; the
    /// flags stay.
    pub fn undo_action(&self, action: &KeyframeAction) -> KeyframeAction {
        let pose = Pose { position: action.position, rotation: action.rotation };
        let scan = self.transform.inverse().compose(&pose);
        KeyframeAction { position: scan.position, rotation: scan.rotation.canonical(), ..*action }
    }

    /// The homogeneous matrix from the bounds' frame back to the scan's own, column-major (as WebGL
    /// takes a model matrix).
    pub fn undo_matrix(&self) -> [f64; 16] {
        let m = self.transform.inverse().to_matrix();
        std::array::from_fn(|i| m[i % 4][i / 4])
    }
}

/// `p` moved by the homogeneous matrix `m` (row-major).
fn move_position(m: &[[f64; 4]; 4], p: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|r| m[r][0] * p[0] + m[r][1] * p[1] + m[r][2] * p[2] + m[r][3])
}

/// Every point moved by `pose`, its matrix made once.
fn move_points(pose: &Pose, xyz: &mut [Point]) {
    let m = pose.to_matrix();
    for p in xyz {
        *p = move_position(&m, p.map(f64::from)).map(|c| c as f32);
    }
}

impl fmt::Display for BoundsFit {
    /// E.g. `moved by (+0.120, -0.300, +0.950) m to fit the workspace`, or `levelled onto the table
    /// (its plane of 3,600 points to z = 0.750 m): turned by 38.2° and moved by (...) m`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [x, y, z] = self.transform.position;
        match self.levelled {
            None => write!(f, "moved by ({x:+.3}, {y:+.3}, {z:+.3}) m to fit the workspace"),
            Some(Levelled { inliers, degrees }) => write!(
                f,
                "levelled onto the table (its plane of {} points to z = {TABLE_TOP:.3} m): \
                 turned by {degrees:.1}° and moved by ({x:+.3}, {y:+.3}, {z:+.3}) m",
                grouped(inliers)
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::axis_rotation;
    use crate::geometry::{Quaternion, squared_distance};

    /// `n` points on a line along x through `start`, 1 mm apart.
    fn line(start: [f32; 3], n: usize) -> Vec<Point> {
        (0..n).map(|i| [start[0] + i as f32 * 0.001, start[1], start[2]]).collect()
    }

    /// A 60 x 60 cm table top (1 cm grid, 1 mm of noise) with a 5 cm cube on it, in the table's frame
    /// (z up, the top at z = 0); the cube's points come after the table's 3,600.
    fn table_scene() -> Vec<[f64; 3]> {
        let noise = |i: usize| ((i * 7919 % 101) as f64 / 100.0 - 0.5) * 0.002;
        let mut points: Vec<[f64; 3]> = (0..3600)
            .map(|i| [(i % 60) as f64 * 0.01 - 0.3, (i / 60) as f64 * 0.01 - 0.3, noise(i)])
            .collect();
        for i in 0..36 {
            let (u, v) = ((i % 6) as f64 * 0.01, (i / 6) as f64 * 0.01);
            points.extend([[u, v, 0.05], [u, 0.0, v], [0.0, u, v]]);
        }
        points
    }

    #[test]
    fn a_cloud_in_the_workspace_is_left_alone() {
        let b = SceneBounds::RLBENCH;
        for mode in [FitMode::Level, FitMode::Move] {
            assert_eq!(fit_into_bounds(&line([0.0, 0.0, 1.0], 100), &b, mode), None);
            // 64 inside of 256 (25%): still in; 63 inside is not.
            let mut cloud = line([0.0, 0.0, 1.0], 64);
            cloud.extend(line([5.0, 5.0, 5.0], 192));
            assert_eq!(fit_into_bounds(&cloud, &b, mode), None);
            cloud.remove(0);
            assert!(fit_into_bounds(&cloud, &b, mode).is_some());
            assert_eq!(fit_into_bounds(&[], &b, mode), None);
            assert_eq!(fit_into_bounds(&[[f32::NAN; 3]], &b, mode), None);
        }
    }

    #[test]
    fn the_median_goes_to_the_centre_despite_outliers() {
        let b = SceneBounds::RLBENCH;
        // A scan around the origin, with a few stray points far away and a NaN.
        let mut cloud: Vec<Point> = (0..101).map(|i| [i as f32 * 0.001, -0.2, 0.1]).collect();
        cloud.extend([[40.0, 40.0, 40.0], [50.0, -60.0, 70.0], [f32::NAN, 0.0, 0.0]]);
        let fit = fit_into_bounds(&cloud, &b, FitMode::Move).unwrap();
        assert_eq!((fit.transform.rotation, fit.levelled), (Quaternion::IDENTITY, None));
        let expected = [0.2 - 0.051, 0.0 + 0.2, 1.1 - 0.1];
        let offset = fit.transform.position;
        let close = offset.iter().zip(expected).all(|(o, e)| (o - e).abs() < 1e-6);
        assert!(close, "{offset:?}");
        let mut moved = cloud.clone();
        fit.apply(&mut moved);
        assert!(moved[..101].iter().all(|p| b.contains(p.map(f64::from))));
        assert_eq!(
            fit_into_bounds(&moved, &b, FitMode::Move),
            None,
            "a fitted cloud needs no second fit"
        );
        fit.undo(&mut moved);
        for (p, q) in moved.iter().zip(&cloud).take(103) {
            assert!(squared_distance(p, q) < 1e-10, "{p:?} vs {q:?}");
        }
    }

    #[test]
    fn a_tilted_table_top_is_levelled_onto_the_table_within_5_mm_and_1_degree() {
        let b = SceneBounds::RLBENCH;
        // As a depth camera sees it in its own frame (z forward): 2.2 m away, pitched 55 degrees and
        // rolled 8, so it misses the workspace.
        let camera = Pose {
            position: [0.1, -0.2, 2.2],
            rotation: axis_rotation(0, 55f64.to_radians())
                .compose(&axis_rotation(1, 8f64.to_radians())),
        };
        let scene = table_scene();
        let cloud: Vec<Point> = scene
            .iter()
            .map(|&p| {
                let q = camera.rotation.rotate(p);
                std::array::from_fn(|a| (q[a] + camera.position[a]) as f32)
            })
            .collect();
        let fit = fit_into_bounds(&cloud, &b, FitMode::Level).unwrap();
        let levelled = fit.levelled.expect("the table is found");
        assert!((3500..=3636).contains(&levelled.inliers), "{levelled:?}");
        let mut moved = cloud.clone();
        fit.apply(&mut moved);
        // Every table point within 5 mm of z = 0.75 (their noise is 1 mm), the cube above it.
        let worst =
            moved[..3600].iter().map(|p| (f64::from(p[2]) - TABLE_TOP).abs()).fold(0.0, f64::max);
        assert!(worst < 0.005, "table points up to {worst} m off z = 0.75");
        assert!(moved[3600..].iter().all(|p| f64::from(p[2]) > TABLE_TOP - 0.005));
        // The table's normal within 1 degree of up.
        let up = fit.transform.rotation.compose(&camera.rotation).rotate([0.0, 0.0, 1.0]);
        assert!(up[2].clamp(-1.0, 1.0).acos().to_degrees() < 1.0, "normal {up:?}");
        // The table over the bounds' centre, inside the workspace.
        let inside = moved.iter().filter(|p| b.contains(p.map(f64::from))).count();
        assert_eq!(inside, moved.len());
        assert!(fit.to_string().starts_with("levelled onto the table"), "{fit}");
        fit.undo(&mut moved);
        assert!(moved.iter().zip(&cloud).all(|(p, q)| squared_distance(p, q) < 1e-10));
        // Without levelling the same scan is only moved.
        let moved_only = fit_into_bounds(&cloud, &b, FitMode::Move).unwrap();
        assert_eq!(
            (moved_only.levelled, moved_only.transform.rotation),
            (None, Quaternion::IDENTITY)
        );
    }

    #[test]
    fn positions_and_actions_go_back_to_the_scan_frame() {
        let fit = BoundsFit {
            transform: Pose { position: [0.5, -1.0, 2.0], rotation: Quaternion::IDENTITY },
            levelled: None,
        };
        let p = [0.1, 0.2, 0.3];
        let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12);
        assert!(close(fit.undo_position(fit.apply_position(p)), p));
        assert!(close(fit.apply_position(p), [0.6, -0.8, 2.3]));
        let action = KeyframeAction {
            position: [0.6, -0.8, 2.3],
            rotation: Quaternion::IDENTITY,
            gripper_open: true,
            ignore_collisions: false,
        };
        let back = fit.undo_action(&action);
        assert!(close(back.position, p), "{:?}", back.position);
        assert_eq!((back.rotation, back.gripper_open), (action.rotation, true));
        assert_eq!(fit.to_string(), "moved by (+0.500, -1.000, +2.000) m to fit the workspace");
        // A turned fit takes the orientation back too, and its matrix is the inverse transform.
        let turn = axis_rotation(2, 0.5);
        let fit = BoundsFit {
            transform: Pose { position: [0.5, -1.0, 2.0], rotation: turn },
            levelled: None,
        };
        let moved = fit.apply_position(p);
        assert!(close(fit.undo_position(moved), p));
        let back = fit.undo_action(&KeyframeAction { position: moved, rotation: turn, ..action });
        assert!(close(back.position, p) && back.rotation.angle_to(&Quaternion::IDENTITY) < 1e-9);
        let m = fit.undo_matrix();
        let undone: [f64; 3] = std::array::from_fn(|r| {
            (0..3).map(|c| m[c * 4 + r] * moved[c]).sum::<f64>() + m[12 + r]
        });
        assert!(close(undone, p), "{undone:?}");
    }
}

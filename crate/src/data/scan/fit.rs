//! A visible, reversible fit of a scan into the workspace bounds: a scan in its own frame (a phone's
//! PLY around the origin, a depth camera's frame) is moved — translated only, never scaled or turned —
//! so the policy's crop sees it; a prediction made in the moved frame is moved back with
//! [`BoundsFit::undo_position`].
//!
//! The rule of [`fit_into_bounds`]: a cloud with at least [`FIT_MIN_INSIDE_POINTS`] points inside the
//! bounds, which are also at least [`FIT_MIN_INSIDE_FRACTION`] of its finite points, is taken as already
//! in the workspace and left alone (`None`). Otherwise the cloud's centre goes to the bounds' centre.
//! The centre is the per-axis **median**, not the bounding-box centre: a scan's few stray points (depth
//! noise, a far wall, a sensor's maximum-range returns) move a bounding box arbitrarily but a median
//! hardly at all, so the median lands in the bulk of the scene that the crop should keep.

use crate::data::KeyframeAction;
use crate::geometry::{Point, SceneBounds};
use std::fmt;

/// The least share of a cloud's points inside the bounds for it to count as in the workspace.
pub const FIT_MIN_INSIDE_FRACTION: f64 = 0.25;

/// The least number of a cloud's points inside the bounds for it to count as in the workspace.
pub const FIT_MIN_INSIDE_POINTS: usize = 64;

/// A translation applied to a whole scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundsFit {
    /// World translation (metres) added to every point.
    pub offset: [f64; 3],
}

/// The fit that moves `xyz` into `bounds`, or `None` when it is in them already (see the module's
/// rule) or has no finite point.
pub fn fit_into_bounds(xyz: &[Point], bounds: &SceneBounds) -> Option<BoundsFit> {
    let finite: Vec<[f64; 3]> =
        xyz.iter().filter(|p| p.iter().all(|c| c.is_finite())).map(|p| p.map(f64::from)).collect();
    if finite.is_empty() {
        return None;
    }
    let inside = finite.iter().filter(|p| bounds.contains(**p)).count();
    if inside >= FIT_MIN_INSIDE_POINTS
        && inside as f64 >= FIT_MIN_INSIDE_FRACTION * finite.len() as f64
    {
        return None;
    }
    let centre = bounds.centre();
    let offset = std::array::from_fn(|a| {
        let mut values: Vec<f64> = finite.iter().map(|p| p[a]).collect();
        let middle = values.len() / 2;
        let (_, median, _) = values.select_nth_unstable_by(middle, f64::total_cmp);
        centre[a] - *median
    });
    Some(BoundsFit { offset })
}

impl BoundsFit {
    /// Moves points into the bounds' frame.
    pub fn apply(&self, xyz: &mut [Point]) {
        for p in xyz {
            *p = std::array::from_fn(|a| (f64::from(p[a]) + self.offset[a]) as f32);
        }
    }

    /// Moves points back to the scan's own frame.
    pub fn undo(&self, xyz: &mut [Point]) {
        for p in xyz {
            *p = std::array::from_fn(|a| (f64::from(p[a]) - self.offset[a]) as f32);
        }
    }

    /// A position of the scan's frame in the bounds' frame.
    pub fn apply_position(&self, p: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|a| p[a] + self.offset[a])
    }

    /// A position of the bounds' frame (a predicted keyframe) in the scan's own frame.
    pub fn undo_position(&self, p: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|a| p[a] - self.offset[a])
    }

    /// A predicted keyframe in the scan's own frame: its position moved back; rotation and flags stay
    /// (the fit only translates).
    pub fn undo_action(&self, action: &KeyframeAction) -> KeyframeAction {
        KeyframeAction { position: self.undo_position(action.position), ..*action }
    }
}

impl fmt::Display for BoundsFit {
    /// E.g. `moved by (+0.120, -0.300, +0.950) m to fit the workspace`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [x, y, z] = self.offset;
        write!(f, "moved by ({x:+.3}, {y:+.3}, {z:+.3}) m to fit the workspace")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Quaternion;

    /// `n` points on a line along x through `start`, 1 mm apart.
    fn line(start: [f32; 3], n: usize) -> Vec<Point> {
        (0..n).map(|i| [start[0] + i as f32 * 0.001, start[1], start[2]]).collect()
    }

    #[test]
    fn a_cloud_in_the_workspace_is_left_alone() {
        let b = SceneBounds::RLBENCH;
        assert_eq!(fit_into_bounds(&line([0.0, 0.0, 1.0], 100), &b), None);
        // 64 inside of 256 (25%): still in; 63 inside is not.
        let mut cloud = line([0.0, 0.0, 1.0], 64);
        cloud.extend(line([5.0, 5.0, 5.0], 192));
        assert_eq!(fit_into_bounds(&cloud, &b), None);
        cloud.remove(0);
        assert!(fit_into_bounds(&cloud, &b).is_some());
        assert_eq!(fit_into_bounds(&[], &b), None);
        assert_eq!(fit_into_bounds(&[[f32::NAN; 3]], &b), None);
    }

    #[test]
    fn the_median_goes_to_the_centre_despite_outliers() {
        let b = SceneBounds::RLBENCH;
        // A scan around the origin, with a few stray points far away and a NaN.
        let mut cloud: Vec<Point> = (0..101).map(|i| [i as f32 * 0.001, -0.2, 0.1]).collect();
        cloud.extend([[40.0, 40.0, 40.0], [50.0, -60.0, 70.0], [f32::NAN, 0.0, 0.0]]);
        let fit = fit_into_bounds(&cloud, &b).unwrap();
        let expected = [0.2 - 0.051, 0.0 + 0.2, 1.1 - 0.1];
        let close = fit.offset.iter().zip(expected).all(|(o, e)| (o - e).abs() < 1e-6);
        assert!(close, "{:?}", fit.offset);
        let mut moved = cloud.clone();
        fit.apply(&mut moved);
        assert!(moved[..101].iter().all(|p| b.contains(p.map(f64::from))));
        assert_eq!(fit_into_bounds(&moved, &b), None, "a fitted cloud needs no second fit");
        fit.undo(&mut moved);
        for (p, q) in moved.iter().zip(&cloud).take(103) {
            for a in 0..3 {
                assert!((p[a] - q[a]).abs() < 1e-5, "{p:?} vs {q:?}");
            }
        }
    }

    #[test]
    fn positions_and_actions_go_back_to_the_scan_frame() {
        let fit = BoundsFit { offset: [0.5, -1.0, 2.0] };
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
    }
}

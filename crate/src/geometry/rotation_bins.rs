//! The discrete rotation of the action: 72 bins of 5 degrees per extrinsic x-y-z Euler angle, as the
//! authors' `quaternion_to_discrete_euler` / `discrete_euler_to_quaternion` define them.
//!
//! Quaternion -> bins: Euler degrees `+ 180`, divided by 5, rounded (numpy's `around`: half to even),
//! 72 wraps to 0. Bins -> quaternion: `bin * 5 - 180` degrees, then `from_euler('xyz')`.

use super::Quaternion;
use serde::{Deserialize, Serialize};

/// Degrees per rotation bin.
pub const ROTATION_RESOLUTION_DEG: f64 = 5.0;

/// Bins per Euler axis: `360 / 5`.
pub const ROTATION_BINS: usize = 72;

/// The bin of each extrinsic Euler angle `[x, y, z]`, each in `0..72`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct RotationBins(pub [u8; 3]);

impl RotationBins {
    /// The bins of a rotation (any sign or scale of the quaternion gives the same bins).
    pub fn from_quaternion(q: &Quaternion) -> Self {
        let euler = q.canonical().to_euler_xyz();
        Self(euler.map(|a| {
            let bin = ((a.to_degrees() + 180.0) / ROTATION_RESOLUTION_DEG).round_ties_even();
            // NOTE: the authors assert the shifted angle lies in [0, 360]; a bin outside is only
            // reachable by rounding noise at the ends, so it is clamped instead.
            let bin = bin.clamp(0.0, ROTATION_BINS as f64) as usize;
            (bin % ROTATION_BINS) as u8
        }))
    }

    /// The Euler angles of the bin centres, in degrees: `bin * 5 - 180`.
    pub fn to_euler_deg(&self) -> [f64; 3] {
        self.0.map(|b| f64::from(b) * ROTATION_RESOLUTION_DEG - 180.0)
    }

    /// The rotation at the bin centres, in the authors' form (scipy's `as_quat`, not canonicalized).
    pub fn to_quaternion(&self) -> Quaternion {
        Quaternion::from_euler_xyz(self.to_euler_deg().map(f64::to_radians))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::axis_rotation;
    use proptest::prelude::*;

    #[test]
    fn identity_is_the_middle_bin() {
        assert_eq!(
            RotationBins::from_quaternion(&Quaternion::IDENTITY),
            RotationBins([36, 36, 36])
        );
        let q = RotationBins([36, 36, 36]).to_quaternion();
        assert!(q.angle_to(&Quaternion::IDENTITY) < 1e-12);
    }

    #[test]
    fn ninety_degrees_about_each_axis() {
        // +90 degrees: (90 + 180) / 5 = 54; -90 degrees: 18.
        for axis in 0..3 {
            let mut expected = [36u8; 3];
            expected[axis] = 54;
            let q = axis_rotation(axis, std::f64::consts::FRAC_PI_2);
            assert_eq!(RotationBins::from_quaternion(&q), RotationBins(expected), "axis {axis}");
            assert!(RotationBins(expected).to_quaternion().angle_to(&q) < 1e-12);
            expected[axis] = 18;
            let q = axis_rotation(axis, -std::f64::consts::FRAC_PI_2);
            assert_eq!(RotationBins::from_quaternion(&q), RotationBins(expected), "axis {axis}");
        }
    }

    #[test]
    fn one_hundred_eighty_degrees_wraps_to_bin_zero() {
        // +180 about x: 360 / 5 = 72, which wraps to 0 (= -180 degrees, the same rotation).
        let q = axis_rotation(0, std::f64::consts::PI);
        assert_eq!(RotationBins::from_quaternion(&q).0[0], 0);
        assert_eq!(RotationBins([0, 36, 36]).to_euler_deg(), [-180.0, 0.0, 0.0]);
        assert!(RotationBins([0, 36, 36]).to_quaternion().angle_to(&q) < 1e-12);
        // 177.6 degrees rounds up to the wrap too; 177.4 stays in bin 71.
        assert_eq!(RotationBins::from_quaternion(&axis_rotation(2, 177.6f64.to_radians())).0[2], 0);
        assert_eq!(
            RotationBins::from_quaternion(&axis_rotation(2, 177.4f64.to_radians())).0[2],
            71
        );
    }

    #[test]
    fn rlbench_gripper_pointing_down() {
        // The first gripper pose of the sample reach_target episode: about 166 degrees about y,
        // which in extrinsic x-y-z reads as (180, 14, 180) -> bins (0, 39, 0).
        let q = Quaternion([-1.776_5e-6, 0.992_668_9, 9.6e-9, 0.120_865_4]);
        let bins = RotationBins::from_quaternion(&q);
        assert_eq!(bins, RotationBins([0, 39, 0]));
        assert!(bins.to_quaternion().angle_to(&q) < 2.6f64.to_radians());
    }

    #[test]
    fn rounding_is_half_to_even_like_numpy() {
        // 2.5 degrees -> (182.5) / 5 = 36.5 -> 36 (even); 7.5 degrees -> 37.5 -> 38.
        assert_eq!(RotationBins::from_quaternion(&axis_rotation(2, 2.5f64.to_radians())).0[2], 36);
        assert_eq!(RotationBins::from_quaternion(&axis_rotation(2, 7.5f64.to_radians())).0[2], 38);
    }

    proptest! {
        #[test]
        fn bins_round_trip(x in 0u8..72, y in 19u8..54, z in 0u8..72) {
            // The middle angle stays inside (-90, 90) degrees, away from gimbal lock.
            let bins = RotationBins([x, y, z]);
            prop_assert_eq!(RotationBins::from_quaternion(&bins.to_quaternion()), bins);
            prop_assert_eq!(RotationBins::from_quaternion(&bins.to_quaternion().canonical()), bins);
        }

        #[test]
        fn bin_centre_is_within_half_a_bin_per_axis(
            q in prop::array::uniform4(-1.0f64..1.0)
                .prop_filter("non-degenerate", |q| q.iter().map(|c| c * c).sum::<f64>() > 1e-3)
        ) {
            let q = Quaternion(q);
            let bins = RotationBins::from_quaternion(&q);
            // Three axes, each off by at most 2.5 degrees: at most 3 x 2.5 degrees in all.
            prop_assert!(bins.to_quaternion().angle_to(&q) <= 7.5f64.to_radians() + 1e-9);
        }
    }
}

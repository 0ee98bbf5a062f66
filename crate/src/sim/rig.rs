//! RLBench's standard camera rig at 128 x 128 (`reference/rlbench-format.md`): front, left and right
//! shoulder fixed in the world, the wrist camera riding on the gripper at a constant offset.

use crate::geometry::{Camera, FocalConvention, PinholeIntrinsics, Pose};

/// Image side of every camera.
pub const RESOLUTION: u32 = 128;

/// A camera of the rig with its depth range.
#[derive(Clone, Debug, PartialEq)]
pub struct RigCamera {
    /// RLBench's name.
    pub name: &'static str,
    /// Calibration (for the wrist camera, at the current gripper pose).
    pub camera: Camera,
    /// Near distance of the depth encoding.
    pub near: f64,
    /// Far distance of the depth encoding.
    pub far: f64,
}

const FRONT: [[f64; 4]; 4] = [
    [0.0, -0.42262, -0.90631, 1.35],
    [-1.0, 0.0, 0.0, 0.0],
    [0.0, 0.90631, -0.42262, 1.58],
    [0.0, 0.0, 0.0, 1.0],
];
const LEFT_SHOULDER: [[f64; 4]; 4] = [
    [0.17365, 0.89254, 0.4162, -0.175],
    [0.98481, -0.15738, -0.07339, 0.2],
    [0.0, 0.42262, -0.90631, 1.98],
    [0.0, 0.0, 0.0, 1.0],
];
const RIGHT_SHOULDER: [[f64; 4]; 4] = [
    [-0.17365, 0.89254, 0.4162, -0.175],
    [0.98481, 0.15738, 0.07339, -0.2],
    [0.0, 0.42262, -0.90631, 1.98],
    [0.0, 0.0, 0.0, 1.0],
];
/// The wrist camera in the gripper-tip frame (5 degrees of tilt about the camera's x).
const WRIST_IN_GRIPPER: [[f64; 4]; 4] = [
    [0.0, -0.996_195, 0.087_156, -0.05],
    [1.0, 0.0, 0.0, 0.002],
    [0.0, 0.087_156, 0.996_195, -0.0921],
    [0.0, 0.0, 0.0, 1.0],
];

fn camera(fov_deg: f64, extrinsics: [[f64; 4]; 4]) -> Camera {
    Camera {
        width: RESOLUTION,
        height: RESOLUTION,
        intrinsics: PinholeIntrinsics::from_fov(
            RESOLUTION,
            RESOLUTION,
            fov_deg.to_radians(),
            FocalConvention::Negative,
        ),
        extrinsics,
    }
}

/// The four cameras for a gripper at `gripper`, in the policy's order.
pub fn rig(gripper: &Pose) -> [RigCamera; 4] {
    [
        RigCamera { name: "front", camera: camera(40.0, FRONT), near: 0.01, far: 4.5 },
        RigCamera {
            name: "left_shoulder",
            camera: camera(40.0, LEFT_SHOULDER),
            near: 0.01,
            far: 3.2,
        },
        RigCamera {
            name: "right_shoulder",
            camera: camera(40.0, RIGHT_SHOULDER),
            near: 0.01,
            far: 3.2,
        },
        RigCamera {
            name: "wrist",
            camera: camera(60.0, gripper.transform_matrix(&WRIST_IN_GRIPPER)),
            near: 0.01,
            far: 3.5,
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intrinsics_are_rlbench_s() {
        let [front, _, _, wrist] = rig(&super::super::robot::START_POSE);
        assert!((front.camera.intrinsics.fx + 175.8386).abs() < 1e-3);
        assert!((wrist.camera.intrinsics.fx + 110.8512).abs() < 1e-3);
        assert_eq!(front.camera.intrinsics.cx, 64.0);
    }

    /// The mirror-symmetry `train::augment`'s mirror rests on: each fixed camera mirrored across
    /// `y = 0` is a camera of the rig (front itself, each shoulder the other) with its image's x
    /// reversed (which a point cloud does not see).
    #[test]
    fn the_fixed_cameras_are_mirror_symmetric_about_y_0() {
        let mirrored = |e: &[[f64; 4]; 4]| {
            let mut m = *e;
            m[1] = e[1].map(|v| -v); // y of the position and of every axis
            for row in &mut m[..3] {
                row[0] = -row[0]; // the image's x reversed
            }
            m
        };
        for (camera, partner) in [(FRONT, FRONT), (LEFT_SHOULDER, RIGHT_SHOULDER)] {
            let m = mirrored(&camera);
            let gap = (0..3)
                .flat_map(|i| (0..4).map(move |j| (i, j)))
                .map(|(i, j)| (m[i][j] - partner[i][j]).abs())
                .fold(0.0, f64::max);
            assert!(gap < 1e-4, "{gap}");
        }
        // The wrist camera sits 2 mm off its gripper's closing plane.
        assert!(WRIST_IN_GRIPPER[1][3].abs() <= 0.002);
    }
}

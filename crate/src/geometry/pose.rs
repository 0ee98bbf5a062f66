//! Rigid poses and quaternions in RLBench's conventions: quaternions in **x, y, z, w** order, Euler
//! angles **extrinsic x-y-z** (scipy's `from_euler('xyz', ...)`: `R = Rz(c) Ry(b) Rx(a)`), and the
//! canonical form with `w >= 0` that the authors' targets use.

use nalgebra::{Matrix3, Matrix4, Quaternion as NaQuaternion, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// A rotation as a quaternion, stored `[x, y, z, w]` as RLBench stores it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Quaternion(pub [f64; 4]);

impl Quaternion {
    /// The identity rotation.
    pub const IDENTITY: Self = Self([0.0, 0.0, 0.0, 1.0]);

    /// From `[x, y, z, w]`.
    pub fn from_xyzw(q: [f64; 4]) -> Self {
        Self(q)
    }

    /// `[x, y, z, w]`.
    pub fn xyzw(&self) -> [f64; 4] {
        self.0
    }

    /// The norm `sqrt(x^2 + y^2 + z^2 + w^2)`.
    pub fn norm(&self) -> f64 {
        self.0.iter().map(|c| c * c).sum::<f64>().sqrt()
    }

    /// Unit length (the identity for a zero or non-finite quaternion).
    pub fn normalized(&self) -> Self {
        let n = self.norm();
        if n.is_finite() && n > 0.0 { Self(self.0.map(|c| c / n)) } else { Self::IDENTITY }
    }

    /// Unit length with `w >= 0`: the authors' target form (`q` and `-q` are the same rotation).
    pub fn canonical(&self) -> Self {
        let q = self.normalized();
        if q.0[3] < 0.0 { Self(q.0.map(|c| -c)) } else { q }
    }

    fn unit(&self) -> UnitQuaternion<f64> {
        let [x, y, z, w] = self.normalized().0;
        UnitQuaternion::new_unchecked(NaQuaternion::new(w, x, y, z))
    }

    fn from_unit(q: UnitQuaternion<f64>) -> Self {
        Self([q.i, q.j, q.k, q.w])
    }

    /// The 3 x 3 rotation matrix, row-major.
    pub fn to_matrix(&self) -> [[f64; 3]; 3] {
        let m = self.unit().to_rotation_matrix().into_inner();
        std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
    }

    /// From a rotation matrix (row-major); the nearest rotation if it is not exactly orthonormal.
    pub fn from_matrix(m: &[[f64; 3]; 3]) -> Self {
        let m = Matrix3::from_fn(|r, c| m[r][c]);
        Self::from_unit(UnitQuaternion::from_matrix(&m))
    }

    /// Extrinsic x-y-z Euler angles `[a, b, c]` in radians, `R = Rz(c) Ry(b) Rx(a)`, with `a, c` in
    /// `[-pi, pi]` and `b` in `[-pi/2, pi/2]` (scipy's `as_euler('xyz')`).
    pub fn to_euler_xyz(&self) -> [f64; 3] {
        let (a, b, c) = self.unit().euler_angles();
        [a, b, c]
    }

    /// From extrinsic x-y-z Euler angles in radians (scipy's `from_euler('xyz', ...)`).
    pub fn from_euler_xyz(e: [f64; 3]) -> Self {
        Self::from_unit(UnitQuaternion::from_euler_angles(e[0], e[1], e[2]))
    }

    /// The rotation `self * other` (apply `other` first).
    pub fn compose(&self, other: &Self) -> Self {
        Self::from_unit(self.unit() * other.unit())
    }

    /// The geodesic angle between two rotations, in radians, in `[0, pi]`.
    pub fn angle_to(&self, other: &Self) -> f64 {
        self.unit().angle_to(&other.unit())
    }

    /// Rotates a vector.
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        let r = self.unit() * Vector3::from(v);
        [r.x, r.y, r.z]
    }

    /// The inverse rotation.
    pub fn inverse(&self) -> Self {
        Self::from_unit(self.unit().inverse())
    }

    /// The rotation vector (axis times angle in radians, the angle in `[0, pi]`).
    pub fn to_axis_angle(&self) -> [f64; 3] {
        let v = self.unit().scaled_axis();
        [v.x, v.y, v.z]
    }

    /// From a rotation vector (axis times angle in radians; zero is the identity).
    pub fn from_axis_angle(v: [f64; 3]) -> Self {
        Self::from_unit(UnitQuaternion::from_scaled_axis(Vector3::from(v)))
    }
}

/// A rigid pose: position (metres) and orientation, as RLBench's `gripper_pose` (7 values).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position `[x, y, z]`.
    pub position: [f64; 3],
    /// Orientation.
    pub rotation: Quaternion,
}

impl Pose {
    /// From RLBench's 7 values `[x, y, z, qx, qy, qz, qw]`.
    pub fn from_array(p: [f64; 7]) -> Self {
        Self { position: [p[0], p[1], p[2]], rotation: Quaternion([p[3], p[4], p[5], p[6]]) }
    }

    /// RLBench's 7 values `[x, y, z, qx, qy, qz, qw]`.
    pub fn to_array(&self) -> [f64; 7] {
        let [x, y, z] = self.position;
        let [qx, qy, qz, qw] = self.rotation.0;
        [x, y, z, qx, qy, qz, qw]
    }

    /// The homogeneous 4 x 4 matrix, row-major.
    pub fn to_matrix(&self) -> [[f64; 4]; 4] {
        let r = self.rotation.to_matrix();
        let t = self.position;
        [
            [r[0][0], r[0][1], r[0][2], t[0]],
            [r[1][0], r[1][1], r[1][2], t[1]],
            [r[2][0], r[2][1], r[2][2], t[2]],
            [0.0, 0.0, 0.0, 1.0],
        ]
    }

    /// From a homogeneous matrix (row-major); the rotation block is projected to the nearest rotation.
    pub fn from_matrix(m: &[[f64; 4]; 4]) -> Self {
        let r: [[f64; 3]; 3] = std::array::from_fn(|i| [m[i][0], m[i][1], m[i][2]]);
        Self { position: [m[0][3], m[1][3], m[2][3]], rotation: Quaternion::from_matrix(&r) }
    }

    /// The pose `self * other` (a pose expressed in `self`'s frame, brought to `self`'s parent frame).
    pub fn compose(&self, other: &Self) -> Self {
        let p = self.rotation.rotate(other.position);
        Self {
            position: std::array::from_fn(|i| self.position[i] + p[i]),
            rotation: self.rotation.compose(&other.rotation),
        }
    }

    /// A point of this pose's frame in the parent frame: `R p + t`.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = self.rotation.rotate(p);
        std::array::from_fn(|i| r[i] + self.position[i])
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Self {
        let [x, y, z, w] = self.rotation.normalized().0;
        let rotation = Quaternion([-x, -y, -z, w]);
        let p = rotation.rotate(self.position);
        Self { position: p.map(|c| -c), rotation }
    }

    /// This pose applied to a matrix in its frame: `self.to_matrix() * m`.
    pub fn transform_matrix(&self, m: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
        let a = Matrix4::from_fn(|r, c| self.to_matrix()[r][c]);
        let b = Matrix4::from_fn(|r, c| m[r][c]);
        let p = a * b;
        std::array::from_fn(|r| std::array::from_fn(|c| p[(r, c)]))
    }
}

/// The rotation about one axis (`0` = x, `1` = y, `2` = z) by `angle` radians.
pub fn axis_rotation(axis: usize, angle: f64) -> Quaternion {
    let v = match axis {
        0 => Vector3::x_axis(),
        1 => Vector3::y_axis(),
        _ => Vector3::z_axis(),
    };
    Quaternion::from_unit(UnitQuaternion::from_rotation_matrix(&Rotation3::from_axis_angle(
        &v, angle,
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
    }

    fn same_rotation(a: Quaternion, b: Quaternion) -> bool {
        a.angle_to(&b) < 1e-9
    }

    #[test]
    fn axis_angle_round_trips_and_matches_the_axis_rotations() {
        for axis in 0..3 {
            let mut v = [0.0; 3];
            v[axis] = 0.7;
            assert!(same_rotation(Quaternion::from_axis_angle(v), axis_rotation(axis, 0.7)));
        }
        let q = Quaternion::from_euler_xyz([0.3, -1.1, 2.5]);
        assert!(same_rotation(Quaternion::from_axis_angle(q.to_axis_angle()), q));
        assert!(same_rotation(q.compose(&q.inverse()), Quaternion::IDENTITY));
        assert_eq!(Quaternion::IDENTITY.to_axis_angle(), [0.0; 3]);
    }

    #[test]
    fn ninety_degrees_about_each_axis() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let expected = [[h, 0.0, 0.0, h], [0.0, h, 0.0, h], [0.0, 0.0, h, h]];
        for axis in 0..3 {
            let mut e = [0.0; 3];
            e[axis] = FRAC_PI_2;
            let q = Quaternion::from_euler_xyz(e);
            assert!(close(&q.0, &expected[axis], 1e-12), "{axis}: {q:?}");
            assert!(close(&q.to_euler_xyz(), &e, 1e-12));
            assert!(same_rotation(axis_rotation(axis, FRAC_PI_2), q));
        }
    }

    #[test]
    fn euler_is_extrinsic_xyz() {
        // Extrinsic x-y-z: first about world x, then world y, then world z: R = Rz Ry Rx.
        let (a, b, c) = (0.3, -0.4, 1.1);
        let composed =
            axis_rotation(2, c).compose(&axis_rotation(1, b)).compose(&axis_rotation(0, a));
        assert!(same_rotation(Quaternion::from_euler_xyz([a, b, c]), composed));
    }

    #[test]
    fn canonical_form_has_non_negative_w() {
        let q = Quaternion([0.0, 0.0, 0.6, -0.8]);
        assert_eq!(q.canonical(), Quaternion([-0.0, -0.0, -0.6, 0.8]));
        assert!(same_rotation(q, q.canonical()));
    }

    #[test]
    fn pose_matrix_round_trip_and_composition() {
        let p = Pose::from_array([0.1, -0.2, 0.9, 0.0, 0.992_668_9, 0.0, 0.120_865_4]);
        let back = Pose::from_matrix(&p.to_matrix());
        assert!(close(&back.position, &p.position, 1e-12));
        assert!(same_rotation(back.rotation, p.rotation));
        let offset = Pose { position: [0.0, 0.0, 0.1], rotation: axis_rotation(2, PI / 3.0) };
        let m = p.transform_matrix(&offset.to_matrix());
        let composed = p.compose(&offset).to_matrix();
        for r in 0..4 {
            assert!(close(&m[r], &composed[r], 1e-12));
        }
        let identity = p.compose(&p.inverse());
        assert!(close(&identity.position, &[0.0; 3], 1e-12));
        assert!(identity.rotation.angle_to(&Quaternion::IDENTITY) < 1e-9);
    }

    fn unit_quaternion() -> impl Strategy<Value = Quaternion> {
        prop::array::uniform4(-1.0f64..1.0)
            .prop_filter("non-degenerate", |q| q.iter().map(|c| c * c).sum::<f64>() > 1e-3)
            .prop_map(|q| Quaternion(q).normalized())
    }

    proptest! {
        #[test]
        fn quaternion_matrix_round_trip(q in unit_quaternion()) {
            prop_assert!(same_rotation(Quaternion::from_matrix(&q.to_matrix()), q));
        }

        #[test]
        fn quaternion_euler_round_trip(q in unit_quaternion()) {
            let e = q.to_euler_xyz();
            prop_assert!(e[1].abs() <= FRAC_PI_2 + 1e-12 && e[0].abs() <= PI && e[2].abs() <= PI);
            prop_assert!(Quaternion::from_euler_xyz(e).angle_to(&q) < 1e-6);
        }

        #[test]
        fn euler_quaternion_round_trip_away_from_gimbal_lock(
            a in -3.1f64..3.1, b in -1.5f64..1.5, c in -3.1f64..3.1
        ) {
            let e = Quaternion::from_euler_xyz([a, b, c]).to_euler_xyz();
            prop_assert!(close(&e, &[a, b, c], 1e-9), "{:?}", e);
        }

        #[test]
        fn canonical_is_the_same_rotation(q in unit_quaternion()) {
            let c = q.canonical();
            prop_assert!(c.0[3] >= 0.0 && (c.norm() - 1.0).abs() < 1e-12);
            prop_assert!(same_rotation(c, q));
        }
    }
}

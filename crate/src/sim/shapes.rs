//! The solids scenes are made of — oriented boxes, spheres and capped cylinders — with what the
//! renderer and the kinematics need of them: ray intersection with the surface normal, a bounding
//! box for collision tests, and the separating-axis overlap test of two oriented boxes.

use crate::geometry::Pose;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// A solid in its own frame (centred at the origin).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// A box with these half extents along its x, y, z axes.
    Box {
        /// Half extents (metres).
        half: [f64; 3],
    },
    /// A sphere.
    Sphere {
        /// Radius (metres).
        radius: f64,
    },
    /// A capped cylinder along its z axis.
    Cylinder {
        /// Radius (metres).
        radius: f64,
        /// Half of the length along z (metres).
        half_height: f64,
    },
}

/// An oriented box in the world: centre, axes (columns), half extents.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientedBox {
    /// Centre.
    pub centre: Vector3<f64>,
    /// Rotation; its columns are the box axes.
    pub axes: Matrix3<f64>,
    /// Half extents along the axes.
    pub half: Vector3<f64>,
}

impl OrientedBox {
    /// The box of `half` extents at `pose`.
    pub fn new(pose: &Pose, half: [f64; 3]) -> Self {
        let r = pose.rotation.to_matrix();
        Self {
            centre: Vector3::from(pose.position),
            axes: Matrix3::from_fn(|i, j| r[i][j]),
            half: Vector3::from(half),
        }
    }

    /// Whether the two boxes overlap by more than `margin` (separating-axis test, 15 axes).
    pub fn overlaps(&self, other: &Self, margin: f64) -> bool {
        let t = other.centre - self.centre;
        let mut axes: Vec<Vector3<f64>> = Vec::with_capacity(15);
        for i in 0..3 {
            axes.push(self.axes.column(i).into_owned());
            axes.push(other.axes.column(i).into_owned());
        }
        for i in 0..3 {
            for j in 0..3 {
                let c = self.axes.column(i).cross(&other.axes.column(j));
                if c.norm_squared() > 1e-12 {
                    axes.push(c.normalize());
                }
            }
        }
        axes.iter().all(|axis| {
            let ra: f64 = (0..3).map(|i| self.half[i] * self.axes.column(i).dot(axis).abs()).sum();
            let rb: f64 =
                (0..3).map(|i| other.half[i] * other.axes.column(i).dot(axis).abs()).sum();
            t.dot(axis).abs() < ra + rb - margin
        })
    }

    /// The half width of the box measured along `direction` (a unit vector).
    pub fn half_width_along(&self, direction: &Vector3<f64>) -> f64 {
        (0..3).map(|i| self.half[i] * self.axes.column(i).dot(direction).abs()).sum()
    }

    /// Whether the world point lies inside (within `margin` outside the faces).
    pub fn contains(&self, p: &Vector3<f64>, margin: f64) -> bool {
        let local = self.axes.transpose() * (p - self.centre);
        (0..3).all(|i| local[i].abs() <= self.half[i] + margin)
    }
}

impl Shape {
    /// The oriented box bounding the shape at `pose`.
    pub fn bounding_box(&self, pose: &Pose) -> OrientedBox {
        let half = match *self {
            Shape::Box { half } => half,
            Shape::Sphere { radius } => [radius; 3],
            Shape::Cylinder { radius, half_height } => [radius, radius, half_height],
        };
        OrientedBox::new(pose, half)
    }

    /// The radius of a sphere about the shape's centre that contains it.
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Shape::Box { half } => {
                (half[0] * half[0] + half[1] * half[1] + half[2] * half[2]).sqrt()
            }
            Shape::Sphere { radius } => radius,
            Shape::Cylinder { radius, half_height } => {
                (radius * radius + half_height * half_height).sqrt()
            }
        }
    }

    /// The nearest hit of the ray `origin + t direction` (t > `t_min`) with the shape at `pose`:
    /// the distance `t` and the world normal at the hit.
    pub fn intersect(
        &self,
        pose: &Pose,
        origin: &Vector3<f64>,
        direction: &Vector3<f64>,
        t_min: f64,
    ) -> Option<(f64, Vector3<f64>)> {
        let r = pose.rotation.to_matrix();
        let rot = Matrix3::from_fn(|i, j| r[i][j]);
        self.intersect_local(&rot, &Vector3::from(pose.position), origin, direction, t_min)
    }

    /// [`Shape::intersect`] with the pose given as a rotation matrix and a position.
    pub fn intersect_local(
        &self,
        rot: &Matrix3<f64>,
        position: &Vector3<f64>,
        origin: &Vector3<f64>,
        direction: &Vector3<f64>,
        t_min: f64,
    ) -> Option<(f64, Vector3<f64>)> {
        let o = rot.transpose() * (origin - position);
        let d = rot.transpose() * direction;
        let (t, n) = match *self {
            Shape::Box { half } => intersect_box(&o, &d, &Vector3::from(half), t_min)?,
            Shape::Sphere { radius } => intersect_sphere(&o, &d, radius, t_min)?,
            Shape::Cylinder { radius, half_height } => {
                intersect_cylinder(&o, &d, radius, half_height, t_min)?
            }
        };
        Some((t, rot * n))
    }
}

fn intersect_box(
    o: &Vector3<f64>,
    d: &Vector3<f64>,
    half: &Vector3<f64>,
    t_min: f64,
) -> Option<(f64, Vector3<f64>)> {
    let (mut near, mut far) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut near_axis, mut far_axis) = (0, 0);
    for a in 0..3 {
        if d[a].abs() < 1e-15 {
            if o[a].abs() > half[a] {
                return None;
            }
            continue;
        }
        let t1 = (-half[a] - o[a]) / d[a];
        let t2 = (half[a] - o[a]) / d[a];
        let (lo, hi) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
        if lo > near {
            near = lo;
            near_axis = a;
        }
        if hi < far {
            far = hi;
            far_axis = a;
        }
        if near > far {
            return None;
        }
    }
    let (t, axis) = if near > t_min { (near, near_axis) } else { (far, far_axis) };
    if t <= t_min || !t.is_finite() {
        return None;
    }
    let mut n = Vector3::zeros();
    let p = o + d * t;
    n[axis] = p[axis].signum();
    Some((t, n))
}

fn intersect_sphere(
    o: &Vector3<f64>,
    d: &Vector3<f64>,
    radius: f64,
    t_min: f64,
) -> Option<(f64, Vector3<f64>)> {
    let a = d.norm_squared();
    let b = o.dot(d);
    let c = o.norm_squared() - radius * radius;
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    let t = [(-b - s) / a, (-b + s) / a].into_iter().find(|&t| t > t_min)?;
    Some((t, (o + d * t) / radius))
}

fn intersect_cylinder(
    o: &Vector3<f64>,
    d: &Vector3<f64>,
    radius: f64,
    half_height: f64,
    t_min: f64,
) -> Option<(f64, Vector3<f64>)> {
    let mut best: Option<(f64, Vector3<f64>)> = None;
    let mut take = |t: f64, n: Vector3<f64>| {
        if t > t_min && best.is_none_or(|(b, _)| t < b) {
            best = Some((t, n));
        }
    };
    // The side.
    let a = d.x * d.x + d.y * d.y;
    if a > 1e-15 {
        let b = o.x * d.x + o.y * d.y;
        let c = o.x * o.x + o.y * o.y - radius * radius;
        let disc = b * b - a * c;
        if disc >= 0.0 {
            for t in [(-b - disc.sqrt()) / a, (-b + disc.sqrt()) / a] {
                let p = o + d * t;
                if p.z.abs() <= half_height {
                    take(t, Vector3::new(p.x / radius, p.y / radius, 0.0));
                }
            }
        }
    }
    // The caps.
    if d.z.abs() > 1e-15 {
        for (z, nz) in [(half_height, 1.0), (-half_height, -1.0)] {
            let t = (z - o.z) / d.z;
            let p = o + d * t;
            if p.x * p.x + p.y * p.y <= radius * radius {
                take(t, Vector3::new(0.0, 0.0, nz));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Quaternion, pose::axis_rotation};

    fn at(p: [f64; 3]) -> Pose {
        Pose { position: p, rotation: Quaternion::IDENTITY }
    }

    #[test]
    fn rays_hit_each_shape_at_the_right_distance() {
        let o = Vector3::new(0.0, 0.0, 2.0);
        let d = Vector3::new(0.0, 0.0, -1.0);
        let (t, n) =
            Shape::Box { half: [0.1, 0.1, 0.5] }.intersect(&at([0.0; 3]), &o, &d, 0.0).unwrap();
        assert!((t - 1.5).abs() < 1e-12 && n == Vector3::new(0.0, 0.0, 1.0));
        let (t, _) =
            Shape::Sphere { radius: 0.25 }.intersect(&at([0.0, 0.0, 0.5]), &o, &d, 0.0).unwrap();
        assert!((t - 1.25).abs() < 1e-12);
        let cyl = Shape::Cylinder { radius: 0.1, half_height: 0.2 };
        let (t, n) = cyl.intersect(&at([0.0; 3]), &o, &d, 0.0).unwrap();
        assert!((t - 1.8).abs() < 1e-12 && n.z == 1.0);
        // From the side, through a cylinder lying along x.
        let lying =
            Pose { position: [0.0; 3], rotation: axis_rotation(1, std::f64::consts::FRAC_PI_2) };
        let side = Vector3::new(0.0, 2.0, 0.0);
        let (t, _) = cyl.intersect(&lying, &side, &Vector3::new(0.0, -1.0, 0.0), 0.0).unwrap();
        assert!((t - 1.9).abs() < 1e-12);
        assert!(cyl.intersect(&at([1.0, 0.0, 0.0]), &o, &d, 0.0).is_none());
    }

    #[test]
    fn oriented_boxes_overlap_by_separating_axes() {
        let a = OrientedBox::new(&at([0.0; 3]), [0.1, 0.1, 0.1]);
        let b = OrientedBox::new(&at([0.15, 0.0, 0.0]), [0.1, 0.1, 0.1]);
        let c = OrientedBox::new(&at([0.25, 0.0, 0.0]), [0.1, 0.1, 0.1]);
        assert!(a.overlaps(&b, 0.0) && !a.overlaps(&c, 0.0));
        // A box turned 45 degrees about z reaches 0.1 sqrt(2) along x.
        let turned = Pose {
            position: [0.235, 0.0, 0.0],
            rotation: axis_rotation(2, std::f64::consts::FRAC_PI_4),
        };
        assert!(a.overlaps(&OrientedBox::new(&turned, [0.1, 0.1, 0.1]), 0.0));
        let turned = Pose { position: [0.245, 0.0, 0.0], ..turned };
        assert!(!a.overlaps(&OrientedBox::new(&turned, [0.1, 0.1, 0.1]), 0.0));
        let w = OrientedBox::new(&Pose { position: [0.0; 3], ..turned }, [0.1, 0.1, 0.1]);
        assert!((w.half_width_along(&Vector3::x()) - 0.1 * 2f64.sqrt()).abs() < 1e-12);
    }
}

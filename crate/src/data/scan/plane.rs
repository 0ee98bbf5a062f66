//! The supporting plane of a scan (the table or floor it was taken over): RANSAC over point triples,
//! then a least-squares refit of the best plane's inliers, its normal pointed to the side where the
//! objects stand.
//!
//! The rule: the plane with the most points within [`PLANE_TOLERANCE`] wins if they are at least
//! [`PLANE_MIN_FRACTION`] of the cloud. Its normal points to the side with more points between
//! [`PLANE_TOLERANCE`] and [`OBJECT_HEIGHT`] off the plane (the objects on a table; a floor far below
//! a table top is farther than that), and on a tie to the side of the origin (a cloud in its camera's
//! frame has the camera there, above what it looks at). The search is seeded, so the same cloud
//! always gives the same plane.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Distance (metres) within which a point is on the plane: a depth camera's noise at 1-2 m.
pub const PLANE_TOLERANCE: f64 = 0.01;
/// The least share of the cloud on the plane for it to count as the support.
pub const PLANE_MIN_FRACTION: f64 = 0.2;
/// How far above the plane (metres) a point still counts as an object standing on it.
pub const OBJECT_HEIGHT: f64 = 0.5;
/// RANSAC's triples: with a fifth of the points on the plane, a miss has odds below 1e-3.
const TRIALS: usize = 1000;
/// Points the search scores (an even stride through bigger clouds); the refit uses all.
const SCORED_POINTS: usize = 20_000;
/// The seed of the triples.
const SEED: u64 = 0x5eed_91a1e;

/// A plane found in a cloud.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal, pointing to the objects' side.
    pub normal: [f64; 3],
    /// The centroid of its inliers (a point on it).
    pub centre: [f64; 3],
    /// How many of the cloud's points lie on it.
    pub inliers: usize,
}

impl Plane {
    /// Signed distance of `p` from the plane (positive on the normal's side).
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        (0..3).map(|a| self.normal[a] * (p[a] - self.centre[a])).sum()
    }
}

/// The supporting plane of `points` (finite, metres), or `None` when no plane holds
/// [`PLANE_MIN_FRACTION`] of them.
pub fn supporting_plane(points: &[[f64; 3]]) -> Option<Plane> {
    if points.len() < 3 {
        return None;
    }
    let stride = points.len().div_ceil(SCORED_POINTS);
    let scored: Vec<Vector3<f64>> = points.iter().step_by(stride).map(|&p| p.into()).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let mut best: Option<(usize, Vector3<f64>, Vector3<f64>)> = None;
    for _ in 0..TRIALS {
        let [a, b, c] = [0; 3].map(|_| scored[rng.random_range(0..scored.len())]);
        let Some(normal) = (b - a).cross(&(c - a)).try_normalize(1e-9) else {
            continue;
        };
        let count =
            scored.iter().filter(|p| normal.dot(&(*p - a)).abs() <= PLANE_TOLERANCE).count();
        if best.is_none_or(|(n, _, _)| count > n) {
            best = Some((count, normal, a));
        }
    }
    let (_, mut normal, mut origin) = best?;
    let all: Vec<Vector3<f64>> = points.iter().map(|&p| p.into()).collect();
    let mut inliers = Vec::new();
    // Two refits: the least-squares plane of the inliers, then of the inliers of that plane.
    for _ in 0..2 {
        inliers =
            all.iter().filter(|p| normal.dot(&(*p - origin)).abs() <= PLANE_TOLERANCE).collect();
        (normal, origin) = least_squares_plane(&inliers)?;
    }
    if (inliers.len() as f64) < PLANE_MIN_FRACTION * points.len() as f64 {
        return None;
    }
    let side = |sign: f64| {
        all.iter()
            .map(|p| sign * normal.dot(&(p - origin)))
            .filter(|d| *d > PLANE_TOLERANCE && *d <= OBJECT_HEIGHT)
            .count()
    };
    let (above, below) = (side(1.0), side(-1.0));
    if below > above || (below == above && normal.dot(&origin) > 0.0) {
        normal = -normal;
    }
    Some(Plane { normal: normal.into(), centre: origin.into(), inliers: inliers.len() })
}

/// The plane through the centroid of `points` whose normal is their covariance's least eigenvector.
fn least_squares_plane(points: &[&Vector3<f64>]) -> Option<(Vector3<f64>, Vector3<f64>)> {
    if points.len() < 3 {
        return None;
    }
    let centroid = points.iter().copied().sum::<Vector3<f64>>() / points.len() as f64;
    let covariance = points
        .iter()
        .map(|p| (*p - centroid) * (*p - centroid).transpose())
        .fold(Matrix3::zeros(), |acc, m| acc + m);
    let eigen = SymmetricEigen::new(covariance);
    let least = eigen.eigenvalues.imin();
    let normal = eigen.eigenvectors.column(least).into_owned().try_normalize(1e-12)?;
    Some((normal, centroid))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 50 x 50 cm grid at height `z` (1 cm apart) and a 5 cm cube's top face 5 cm above it.
    fn table_with_a_box(z: f64) -> Vec<[f64; 3]> {
        let mut points: Vec<[f64; 3]> = (0..2500)
            .map(|i| [(i % 50) as f64 * 0.01 - 0.25, (i / 50) as f64 * 0.01 - 0.25, z])
            .collect();
        points.extend((0..25).map(|i| [(i % 5) as f64 * 0.01, (i / 5) as f64 * 0.01, z + 0.05]));
        points
    }

    #[test]
    fn a_flat_table_gives_its_plane_with_the_normal_to_the_box() {
        let plane = supporting_plane(&table_with_a_box(-1.0)).unwrap();
        assert_eq!(plane.inliers, 2500);
        assert!((plane.normal[2] - 1.0).abs() < 1e-9, "{:?}", plane.normal);
        assert!((plane.centre[2] + 1.0).abs() < 1e-9);
        // The same table seen from below: the box is on the other side, so the normal turns.
        let flipped: Vec<[f64; 3]> =
            table_with_a_box(-1.0).iter().map(|p| [p[0], p[1], -p[2]]).collect();
        assert!((supporting_plane(&flipped).unwrap().normal[2] + 1.0).abs() < 1e-9);
    }

    #[test]
    fn an_empty_plane_points_to_the_origin_and_scattered_points_have_none() {
        let bare: Vec<[f64; 3]> = table_with_a_box(2.0).into_iter().take(2500).collect();
        assert!((supporting_plane(&bare).unwrap().normal[2] + 1.0).abs() < 1e-9, "towards z = 0");
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let scattered: Vec<[f64; 3]> =
            (0..3000).map(|_| [0; 3].map(|_| rng.random_range(-1.0..1.0))).collect();
        assert_eq!(supporting_plane(&scattered), None);
        assert_eq!(supporting_plane(&[[0.0; 3], [1.0, 0.0, 0.0]]), None);
    }
}

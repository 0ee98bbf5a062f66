//! Down-sampling a cropped cloud to the network's input size, as the authors do in training and at
//! inference: farthest point sampling to 4800 points, then a random 4096 of those (with replacement
//! when fewer than 4096 remain). A deterministic mode (plain FPS to 4096) serves tests and parity.

use crate::geometry::{Point, farthest_point_sample};
use rand::SeedableRng;
use rand::seq::index;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How many points are sampled, and how.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointSampling {
    /// Points after the FPS stage (authors: 4800); taken as at least `points`.
    pub fps_points: usize,
    /// Points the network sees (authors: 4096).
    pub points: usize,
    /// `Some(seed)`: FPS then a seeded random subset; `None`: FPS straight to `points`.
    pub seed: Option<u64>,
}

impl Default for PointSampling {
    fn default() -> Self {
        Self { fps_points: 4800, points: 4096, seed: Some(0) }
    }
}

impl PointSampling {
    /// The deterministic mode: plain FPS to `points`.
    pub fn deterministic(points: usize) -> Self {
        Self { fps_points: points, points, seed: None }
    }

    /// Indices into `xyz` of the sampled points, exactly `self.points` of them (repeats only when the
    /// cloud is smaller than that). Empty when the cloud is.
    ///
    /// # Shapes
    /// `xyz: [N, 3]` -> `[points]` indices into `xyz`.
    pub fn sample(&self, xyz: &[Point]) -> Vec<u32> {
        let n = xyz.len();
        if n == 0 || self.points == 0 {
            return Vec::new();
        }
        let Some(seed) = self.seed else {
            if n <= self.points {
                return (0..self.points).map(|i| (i % n) as u32).collect();
            }
            return farthest_point_sample(xyz, self.points);
        };
        let fps_points = self.fps_points.max(self.points);
        let kept: Vec<u32> = if n > fps_points {
            farthest_point_sample(xyz, fps_points)
        } else {
            (0..n as u32).collect()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // The authors draw with replacement when the cloud has no more points than the network sees.
        if kept.len() > self.points {
            index::sample(&mut rng, kept.len(), self.points).iter().map(|i| kept[i]).collect()
        } else {
            use rand::Rng;
            (0..self.points).map(|_| kept[rng.random_range(0..kept.len())]).collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize) -> Vec<Point> {
        (0..n).map(|i| [i as f32 * 0.01, 0.0, 0.0]).collect()
    }

    #[test]
    fn fps_then_a_seeded_distinct_subset() {
        let xyz = line(6000);
        let s = PointSampling { fps_points: 480, points: 409, seed: Some(3) };
        let a = s.sample(&xyz);
        assert_eq!(a.len(), 409);
        assert_eq!(a, s.sample(&xyz), "same seed, same sample");
        let fps: std::collections::HashSet<u32> =
            farthest_point_sample(&xyz, 480).into_iter().collect();
        let distinct: std::collections::HashSet<u32> = a.iter().copied().collect();
        assert_eq!(distinct.len(), 409);
        assert!(distinct.is_subset(&fps));
        assert_ne!(a, PointSampling { seed: Some(4), ..s }.sample(&xyz));
    }

    #[test]
    fn small_clouds_are_sampled_with_replacement() {
        let xyz = line(100);
        let a = PointSampling::default().sample(&xyz);
        assert_eq!(a.len(), 4096);
        assert!(a.iter().all(|&i| i < 100));
        let d = PointSampling::deterministic(4096).sample(&xyz);
        assert_eq!(d.len(), 4096);
        assert!(PointSampling::default().sample(&[]).is_empty());
    }

    #[test]
    fn deterministic_mode_is_plain_fps() {
        let xyz = line(5000);
        assert_eq!(PointSampling::deterministic(64).sample(&xyz), farthest_point_sample(&xyz, 64));
    }
}

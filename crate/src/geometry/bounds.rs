//! The scene bounds: the workspace box the policy sees, the inclusive crop, and the mapping of that box
//! to the network's normalized units `[-1, 1]`.

use serde::{Deserialize, Serialize};

/// The height of RLBench's table top (world z, metres): the floor of the workspace's scenes, where a
/// levelled scan's supporting plane is put.
pub const TABLE_TOP: f64 = 0.75;

/// An axis-aligned box in world coordinates (metres).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneBounds {
    /// Lower corner `[x, y, z]`.
    pub min: [f64; 3],
    /// Upper corner `[x, y, z]`.
    pub max: [f64; 3],
}

impl SceneBounds {
    /// The authors' RLBench workspace `[-0.3, -0.5, 0.6] .. [0.7, 0.5, 1.6]`: 1 m per axis, so one
    /// normalized unit is 0.5 m.
    pub const RLBENCH: Self = Self { min: [-0.3, -0.5, 0.6], max: [0.7, 0.5, 1.6] };

    /// Builds bounds from `[x_min, y_min, z_min, x_max, y_max, z_max]`, as the authors' configs list them.
    pub fn from_array(b: [f64; 6]) -> Self {
        Self { min: [b[0], b[1], b[2]], max: [b[3], b[4], b[5]] }
    }

    /// Whether a point is inside, boundaries included (the authors crop with `>=` and `<=`).
    #[inline]
    pub fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|i| p[i] >= self.min[i] && p[i] <= self.max[i])
    }

    /// The centre of the box.
    pub fn centre(&self) -> [f64; 3] {
        std::array::from_fn(|i| (self.min[i] + self.max[i]) / 2.0)
    }

    /// The edge lengths of the box.
    pub fn size(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.max[i] - self.min[i])
    }

    /// World metres to normalized units: `2 (p - (min + max) / 2) / (max - min)`.
    #[inline]
    pub fn normalize(&self, p: [f64; 3]) -> [f32; 3] {
        std::array::from_fn(|i| {
            (2.0 * (p[i] - (self.min[i] + self.max[i]) / 2.0) / (self.max[i] - self.min[i])) as f32
        })
    }

    /// Normalized units back to world metres: `(max - min) / 2 * t + (max + min) / 2`.
    #[inline]
    pub fn denormalize(&self, t: [f32; 3]) -> [f64; 3] {
        std::array::from_fn(|i| {
            (self.max[i] - self.min[i]) / 2.0 * f64::from(t[i]) + (self.max[i] + self.min[i]) / 2.0
        })
    }
}

impl Default for SceneBounds {
    fn default() -> Self {
        Self::RLBENCH
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crop_is_inclusive() {
        let b = SceneBounds::RLBENCH;
        assert!(b.contains([-0.3, -0.5, 0.6]));
        assert!(b.contains([0.7, 0.5, 1.6]));
        assert!(!b.contains([0.7 + 1e-12, 0.0, 1.0]));
        assert!(!b.contains([0.0, 0.0, f64::NAN]));
    }

    #[test]
    fn normalization_maps_corners_to_unit_cube_and_back() {
        let b = SceneBounds::RLBENCH;
        assert_eq!(b.normalize(b.min), [-1.0, -1.0, -1.0]);
        assert_eq!(b.normalize(b.max), [1.0, 1.0, 1.0]);
        assert_eq!(b.normalize(b.centre()), [0.0, 0.0, 0.0]);
        let p = [0.123, -0.321, 0.9];
        let back = b.denormalize(b.normalize(p));
        for i in 0..3 {
            assert!((back[i] - p[i]).abs() < 1e-7);
        }
        // One normalized unit is half a metre.
        let q = b.denormalize([0.5, 0.0, 0.0]);
        assert!((q[0] - b.centre()[0] - 0.25).abs() < 1e-12);
    }
}

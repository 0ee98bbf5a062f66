//! The network's input for a batch: positions (normalized), colours, proprioception, optional
//! semantic features, and the index plan computed from the positions.

use super::config::SgrV2Config;
use super::error::ModelError;
use super::plan::{BatchPlan, CloudPlan};
use crate::geometry::Point;
use burn::prelude::*;

/// Everything one forward pass reads.
#[derive(Clone, Debug)]
pub struct NetworkInput {
    /// `[B, N, 3]` positions, normalized units.
    pub xyz: Tensor<3>,
    /// `[B, N, 3]` colours in `[-1, 1]`.
    pub rgb: Tensor<3>,
    /// `[B, 4]` `[gripper_open, finger_left, finger_right, time]`.
    pub proprio: Tensor<2>,
    /// `[B, S, N]` per-point semantic features, channel-first.
    pub semantic: Option<Tensor<3>>,
    /// FPS, ball query and 3-NN of every stage, from `xyz`.
    pub plan: BatchPlan,
}

fn expect_len(field: &str, got: usize, expected: usize, shape: &str) -> Result<(), ModelError> {
    if got == expected {
        Ok(())
    } else {
        Err(ModelError::InputShape { field: field.into(), got, expected, shape: shape.into() })
    }
}

/// A batch's flat row-major arrays.
///
/// # Shapes
/// `xyz`, `rgb`: `[B, N, 3]`; `proprio`: `[B, 4]`; `semantic`: `[B, S, N]`.
#[derive(Clone, Copy, Debug)]
pub struct BatchArrays<'a> {
    /// Clouds in the batch (`B`).
    pub batch: usize,
    /// Positions, normalized units.
    pub xyz: &'a [f32],
    /// Colours in `[-1, 1]`.
    pub rgb: &'a [f32],
    /// Proprioception.
    pub proprio: &'a [f32],
    /// Semantic features, for a network with the semantic branch.
    pub semantic: Option<&'a [f32]>,
}

impl NetworkInput {
    /// Builds the input from flat row-major arrays, and plans FPS / ball query / 3-NN from `xyz`.
    /// A network with a semantic slot needs `semantic`; one without refuses it.
    ///
    /// # Shapes
    /// `xyz`, `rgb`: `[B, N, 3]`; `proprio`: `[B, 4]`; `semantic`: `[B, S, N]`.
    pub fn from_arrays(
        config: &SgrV2Config,
        batch: usize,
        xyz: &[f32],
        rgb: &[f32],
        proprio: &[f32],
        semantic: Option<&[f32]>,
        device: &Device,
    ) -> Result<Self, ModelError> {
        let n = points_per_cloud(config, batch, xyz)?;
        let plans = plan_clouds(config, xyz, n);
        let arrays = BatchArrays { batch, xyz, rgb, proprio, semantic };
        Self::from_planned(config, &arrays, n, &plans, device)
    }

    /// The index plans of a batch's clouds: plain CPU work, no device, so training builds the next
    /// batch's on another thread.
    ///
    /// # Shapes
    /// `xyz: [B, N, 3]` -> `[B]` plans.
    pub fn plans(
        config: &SgrV2Config,
        batch: usize,
        xyz: &[f32],
    ) -> Result<Vec<CloudPlan>, ModelError> {
        let n = points_per_cloud(config, batch, xyz)?;
        Ok(plan_clouds(config, xyz, n))
    }

    /// [`Self::from_arrays`] with the plans already made by [`Self::plans`] from the same `xyz`.
    ///
    /// # Shapes
    /// As [`BatchArrays`]; `plans: [B]`.
    pub fn with_plans(
        config: &SgrV2Config,
        arrays: &BatchArrays<'_>,
        plans: &[CloudPlan],
        device: &Device,
    ) -> Result<Self, ModelError> {
        let n = points_per_cloud(config, arrays.batch, arrays.xyz)?;
        expect_len("plans", plans.len(), arrays.batch, "[B]")?;
        Self::from_planned(config, arrays, n, plans, device)
    }

    /// The tensors, once `xyz` (`n` points per cloud) and the plans are known to be right.
    fn from_planned(
        config: &SgrV2Config,
        arrays: &BatchArrays<'_>,
        n: usize,
        plans: &[CloudPlan],
        device: &Device,
    ) -> Result<Self, ModelError> {
        let BatchArrays { batch, xyz, rgb, proprio, semantic } = *arrays;
        expect_len("rgb", rgb.len(), batch * n * 3, "[B, N, 3]")?;
        expect_len("proprio", proprio.len(), batch * 4, "[B, 4]")?;
        for (field, values) in [("rgb", rgb), ("proprio", proprio)] {
            if let Some(index) = values.iter().position(|v| !v.is_finite()) {
                let value = values[index];
                return Err(ModelError::NonFinite { field: field.into(), index, value });
            }
        }
        let semantic = match (semantic, config.semantic_channels) {
            (None, None) => None,
            (None, Some(channels)) => return Err(ModelError::SemanticMissing { channels }),
            (Some(_), None) => return Err(ModelError::SemanticWithoutBranch),
            (Some(s), Some(c)) => {
                expect_len("semantic", s.len(), batch * c * n, "[B, S, N]")?;
                Some(Tensor::from_data(TensorData::new(s.to_vec(), [batch, c, n]), device))
            }
        };
        Ok(Self {
            xyz: Tensor::from_data(TensorData::new(xyz.to_vec(), [batch, n, 3]), device),
            rgb: Tensor::from_data(TensorData::new(rgb.to_vec(), [batch, n, 3]), device),
            proprio: Tensor::from_data(TensorData::new(proprio.to_vec(), [batch, 4]), device),
            semantic,
            plan: BatchPlan::new(plans, config.backbone.nsample, device),
        })
    }
}

/// The plan of every cloud of a batch's flat `xyz` (`n` points each).
fn plan_clouds(config: &SgrV2Config, xyz: &[f32], n: usize) -> Vec<CloudPlan> {
    xyz.chunks_exact(3 * n)
        .map(|c| {
            let cloud: Vec<Point> = c.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
            CloudPlan::new(&config.backbone, &cloud, !config.ablation.no_decoder)
        })
        .collect()
}

/// Points per cloud of a batch's flat `xyz`, refusing a shape, a count or a value the network cannot
/// take.
fn points_per_cloud(config: &SgrV2Config, batch: usize, xyz: &[f32]) -> Result<usize, ModelError> {
    if batch == 0 || xyz.is_empty() || !xyz.len().is_multiple_of(3 * batch) {
        return Err(ModelError::InputShape {
            field: "xyz".into(),
            got: xyz.len(),
            expected: 3 * batch.max(1),
            shape: "a non-zero multiple of it: [B, N, 3]".into(),
        });
    }
    let n = xyz.len() / (3 * batch);
    let stride = config.backbone.strides.iter().product::<usize>();
    if n < stride {
        return Err(ModelError::TooFewPoints { points: n, minimum: stride });
    }
    if let Some(index) = xyz.iter().position(|v| !v.is_finite()) {
        return Err(ModelError::NonFinite { field: "xyz".into(), index, value: xyz[index] });
    }
    Ok(n)
}

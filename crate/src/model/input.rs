//! The network's input for a batch: positions (normalized), colours, proprioception, the semantic
//! branch's input (per-point features, or the frozen trunk's maps with where each point's pixel
//! lies in them), and the index plan computed from the positions.

use super::config::SgrV2Config;
use super::error::ModelError;
use super::plan::{BatchPlan, CloudPlan};
use super::semantic::taps::{PixelTaps, TapTensors};
use super::yaw_frames::{frame_shifts, frame_yaws, offset_turns, world_index};
use crate::geometry::Point;
use burn::prelude::*;

/// Everything one forward pass reads.
#[derive(Clone, Debug)]
pub struct NetworkInput {
    /// `[B, N, 3]` positions, normalized units.
    pub xyz: Tensor<3>,
    /// `[B, N, 3]` colours in `[-1, 1]`.
    pub rgb: Tensor<3>,
    /// `[B, N, 3]` unit surface normals, for a network with `point_normals`.
    pub normal: Option<Tensor<3>>,
    /// `[B, N, bins]` the gather index that turns each point's z-axis rotation bins from its own
    /// yaw frame into the world's, for a network with `point_yaw_frame_degrees`.
    pub yaw_frames: Option<Tensor<3, Int>>,
    /// `[B, N, 1]` each point's yaw frame in degrees (0 without one), the frame of dense control's
    /// continuous turn, for a network with `point_yaw_frame_degrees`.
    pub frame_yaws: Option<Tensor<3>>,
    /// `[B, N, 2]` the cosine and sine of each point's offset frame, for a network with
    /// `point_offset_frame`.
    pub offset_frames: Option<Tensor<3>>,
    /// `[B, 4]` `[gripper_open, finger_left, finger_right, time]`.
    pub proprio: Tensor<2>,
    /// The semantic branch's input, for a network with the semantic slot.
    pub semantic: Option<SemanticInput>,
    /// `[B, 1, 1]` 0 for a sample whose semantic features feature drop zeroes, 1 for the others
    /// (training only; `None` keeps every sample's).
    pub semantic_keep: Option<Tensor<3>>,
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

/// The semantic slot's input on the device.
#[derive(Clone, Debug)]
#[expect(clippy::large_enum_variant, reason = "one per forward pass")]
pub enum SemanticInput {
    /// Per-point features, ready-made: `[B, S, N]`, channel-first.
    Features(Tensor<3>),
    /// The frozen trunk's maps `[B * cameras, C, h, w]`, which the network projects and reads at
    /// each point's pixel (`taps`).
    Maps {
        /// The maps.
        maps: Tensor<4>,
        /// Where each point's pixel lies in them.
        taps: TapTensors,
    },
}

/// Where the semantic slot's input comes from.
#[derive(Clone, Debug)]
#[expect(clippy::large_enum_variant, reason = "one per forward pass")]
pub enum SemanticSource<'a> {
    /// Per-point features, flat row-major `[B, S, N]`.
    Features(&'a [f32]),
    /// The trunk's maps (`SemanticNetwork::semantic_maps`), `[B * cameras, C, h, w]` on the device, and the
    /// points' taps in them.
    Maps(Tensor<4>, &'a PixelTaps),
}

/// A batch's flat row-major arrays.
///
/// # Shapes
/// `xyz`, `rgb`, `normal`: `[B, N, 3]`; `proprio`: `[B, 4]`; `semantic`: as [`SemanticSource`].
#[derive(Clone, Debug)]
pub struct BatchArrays<'a> {
    /// Clouds in the batch (`B`).
    pub batch: usize,
    /// Positions, normalized units.
    pub xyz: &'a [f32],
    /// Colours in `[-1, 1]`.
    pub rgb: &'a [f32],
    /// Unit surface normals (read by a network with `point_normals` only, which needs them).
    pub normal: Option<&'a [f32]>,
    /// Proprioception.
    pub proprio: &'a [f32],
    /// The semantic slot's input, for a network with the semantic branch.
    pub semantic: Option<SemanticSource<'a>>,
}

impl<'a> BatchArrays<'a> {
    /// One cloud's arrays, without semantic input.
    ///
    /// # Shapes
    /// `xyz`, `rgb`, `normal`: `[N * 3]`; `proprio`: `[4]`.
    pub fn cloud(
        xyz: &'a [f32],
        rgb: &'a [f32],
        normal: Option<&'a [f32]>,
        proprio: &'a [f32],
    ) -> Self {
        Self { batch: 1, xyz, rgb, normal, proprio, semantic: None }
    }
}

impl NetworkInput {
    /// Builds the input from flat row-major arrays, and plans FPS / ball query / 3-NN from `xyz`.
    /// A network with a semantic slot needs `semantic` (maps when it has the projection, features
    /// when it has not); one without refuses it. A network with `point_normals` needs `normal`.
    ///
    /// # Shapes
    /// As [`BatchArrays`].
    pub fn from_arrays(
        config: &SgrV2Config,
        arrays: &BatchArrays<'_>,
        device: &Device,
    ) -> Result<Self, ModelError> {
        let n = points_per_cloud(config, arrays.batch, arrays.xyz)?;
        let plans = plan_clouds(config, arrays.xyz, n);
        Self::from_planned(config, arrays, n, &plans, device)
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
        let BatchArrays { batch, xyz, rgb, normal, proprio, ref semantic } = *arrays;
        expect_len("rgb", rgb.len(), batch * n * 3, "[B, N, 3]")?;
        expect_len("proprio", proprio.len(), batch * 4, "[B, 4]")?;
        let normal = match (config.point_normals, normal) {
            (None, _) => None,
            (Some(_), None) => return Err(ModelError::NormalsMissing),
            (Some(_), Some(normal)) => {
                expect_len("normal", normal.len(), batch * n * 3, "[B, N, 3]")?;
                Some(normal)
            }
        };
        for (field, values) in
            [("rgb", rgb), ("proprio", proprio), ("normal", normal.unwrap_or_default())]
        {
            if let Some(index) = values.iter().position(|v| !v.is_finite()) {
                let value = values[index];
                return Err(ModelError::NonFinite { field: field.into(), index, value });
            }
        }
        let semantic = semantic_input(config, semantic.as_ref(), batch, n, device)?;
        let yaw_frames = config.point_yaw_frame_degrees.zip(normal).map(|(period, normal)| {
            let bins = config.rotation_bins;
            let index = world_index(&frame_shifts(normal, period, bins), bins);
            Tensor::from_data(TensorData::new(index, [batch, n, bins]), device)
        });
        // NOTE: both frames' forms are built for either network (the keyframe heads read the
        // index, the dense heads the yaws); the unread one costs about a millisecond a batch.
        let frame_yaws = config.point_yaw_frame_degrees.zip(normal).map(|(period, normal)| {
            Tensor::from_data(TensorData::new(frame_yaws(normal, period), [batch, n, 1]), device)
        });
        let offset_frames = normal.filter(|_| config.offset_frame()).map(|normal| {
            Tensor::from_data(TensorData::new(offset_turns(normal), [batch, n, 2]), device)
        });
        Ok(Self {
            xyz: Tensor::from_data(TensorData::new(xyz.to_vec(), [batch, n, 3]), device),
            rgb: Tensor::from_data(TensorData::new(rgb.to_vec(), [batch, n, 3]), device),
            normal: normal
                .map(|v| Tensor::from_data(TensorData::new(v.to_vec(), [batch, n, 3]), device)),
            yaw_frames,
            frame_yaws,
            offset_frames,
            proprio: Tensor::from_data(TensorData::new(proprio.to_vec(), [batch, 4]), device),
            semantic,
            semantic_keep: None,
            plan: BatchPlan::new(plans, config.backbone.nsample, device),
        })
    }
}

/// The semantic slot's input from `source`, checked against the network: features for a slot fed
/// from outside, maps (of the projection's channels, with taps of the batch's points) for one with
/// the projection.
fn semantic_input(
    config: &SgrV2Config,
    source: Option<&SemanticSource<'_>>,
    batch: usize,
    n: usize,
    device: &Device,
) -> Result<Option<SemanticInput>, ModelError> {
    let Some(channels) = config.semantic_channels else {
        return match source {
            None => Ok(None),
            Some(_) => Err(ModelError::SemanticWithoutBranch),
        };
    };
    match (source, config.semantic_projection) {
        (None, _) => Err(ModelError::SemanticMissing { channels }),
        (Some(SemanticSource::Features(s)), None) => {
            expect_len("semantic", s.len(), batch * channels * n, "[B, S, N]")?;
            let data = TensorData::new(s.to_vec(), [batch, channels, n]);
            Ok(Some(SemanticInput::Features(Tensor::from_data(data, device))))
        }
        (Some(SemanticSource::Maps(maps, taps)), Some(input)) => {
            let [count, c, h, w] = maps.dims();
            expect_len("semantic maps' channels", c, input, "[B * cameras, C, h, w]")?;
            expect_len("semantic maps", count, batch * taps.cameras, "[B * cameras, C, h, w]")?;
            expect_len("semantic taps' clouds", taps.batch, batch, "[B]")?;
            expect_len("semantic taps' points", taps.points, n, "[N]")?;
            if taps.map != [h, w] {
                return Err(ModelError::Config {
                    field: "semantic taps".into(),
                    value: format!("{:?}", taps.map),
                    reason: format!("the maps are {h} x {w}"),
                });
            }
            let taps = taps.to_device(device);
            Ok(Some(SemanticInput::Maps { maps: maps.clone(), taps }))
        }
        (Some(SemanticSource::Features(_)), Some(input)) => Err(ModelError::Config {
            field: "semantic".into(),
            value: "per-point features".into(),
            reason: format!("this network projects a {input}-channel map; give it the maps"),
        }),
        (Some(SemanticSource::Maps(..)), None) => Err(ModelError::Config {
            field: "semantic".into(),
            value: "maps".into(),
            reason: "this network has no semantic projection; give it per-point features".into(),
        }),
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

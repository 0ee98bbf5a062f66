//! What a model folder's `config.json` holds: the network and the preprocessing it was trained with
//! (the workspace bounds and the down-sampling), checked field by field.

use crate::data::{DenseTurn, PointSampling};
use crate::geometry::SceneBounds;
use crate::model::{ModelError, SgrV2Config};
use serde::{Deserialize, Serialize};

/// Which of the paper's two control modes a policy is for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Control {
    /// The next keyframe, executed by a planner (RLBench's mode; model folders written before
    /// dense control read as this).
    #[default]
    Keyframe,
    /// One delta action per step, in the end-effector frame (ManiSkill2's and MimicGen's mode).
    Dense,
}

/// What a model folder's `config.json` holds: the network and the preprocessing it was trained with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyConfig {
    /// The control mode.
    #[serde(default)]
    pub control: Control,
    /// The network.
    pub network: SgrV2Config,
    /// The workspace the points are cropped to and normalized by.
    #[serde(default)]
    pub bounds: SceneBounds,
    /// How the cropped cloud is down-sampled.
    #[serde(default)]
    pub sampling: PointSampling,
    /// What a dense policy's turn is (model folders written before it read as the paper's step).
    #[serde(default)]
    pub dense_turn: DenseTurn,
}

impl PolicyConfig {
    /// Checks the network configuration, the sampling sizes and the bounds.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.network.validate()?;
        let bad = |field: &str, value: String, reason: &str| {
            Err(ModelError::Config { field: field.into(), value, reason: reason.into() })
        };
        if self.sampling.points != self.network.num_points {
            return bad(
                "sampling.points",
                self.sampling.points.to_string(),
                &format!("must equal network.num_points = {}", self.network.num_points),
            );
        }
        if self.sampling.fps_points < self.sampling.points {
            return bad(
                "sampling.fps_points",
                self.sampling.fps_points.to_string(),
                "below sampling.points",
            );
        }
        let b = &self.bounds;
        if (0..3).any(|i| !(b.min[i].is_finite() && b.max[i].is_finite() && b.max[i] > b.min[i])) {
            return bad(
                "bounds",
                format!("{:?} .. {:?}", b.min, b.max),
                "every axis needs finite min < max",
            );
        }
        if self.network.semantic_channels.is_some() && self.network.semantic_encoder.is_none() {
            // The policy runs the semantic branch from the cameras, so it needs the trunk.
            return bad(
                "network.semantic_encoder",
                "null".into(),
                "a policy's semantic slot is fed by its 2-D encoder (`clip` or `mobilenet_v2`)",
            );
        }
        Ok(())
    }

    /// A model folder's `config.json` text; an error names `<origin>/config.json`.
    pub fn from_folder_json(config_json: &str, origin: &str) -> Result<Self, ModelError> {
        serde_json::from_str(config_json).map_err(|e| ModelError::Weights {
            file: format!("{origin}/config.json"),
            reason: e.to_string(),
        })
    }

    /// A policy of `network` with the authors' bounds and sampling (`network.num_points` points).
    pub fn new(network: SgrV2Config) -> Self {
        // The authors keep 4800 by FPS for 4096 points; other sizes keep the same ratio.
        let points = network.num_points;
        let sampling = PointSampling { points, fps_points: points * 4800 / 4096, seed: Some(0) };
        let (control, bounds) = (Control::Keyframe, SceneBounds::RLBENCH);
        Self { control, network, bounds, sampling, dense_turn: DenseTurn::Step }
    }

    /// A dense-control policy of `network` (its points set to the paper's 1,200), with the
    /// authors' bounds above the table ([`super::dense_input::dense_bounds`]) and the keyframe
    /// policy's sampling ratio.
    pub fn dense(mut network: SgrV2Config) -> Self {
        network.num_points = super::dense_input::DENSE_POINTS;
        let bounds = super::dense_input::dense_bounds();
        Self { control: Control::Dense, bounds, ..Self::new(network) }
    }

    /// Refuses a configuration of the other control mode than `expected`, naming the field.
    pub fn require_control(&self, expected: Control) -> Result<(), ModelError> {
        if self.control == expected {
            return Ok(());
        }
        Err(ModelError::Config {
            field: "control".into(),
            value: format!("{:?}", self.control).to_lowercase(),
            reason: format!("this needs a {} policy", format!("{expected:?}").to_lowercase()),
        })
    }
}

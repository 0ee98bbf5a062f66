//! The PointNeXt decoder (openpoints `PointNextDecoder`): feature propagation from the coarsest stage
//! back to the input points, each stage concatenating the encoder's skip features first.

use super::config::PointNextConfig;
use super::feature_propagation::FeaturePropagation;
use super::plan::BatchPlan;
use super::trace::Trace;
use burn::prelude::*;

/// The decoder: `decoder[j][0]` interpolates stage `j + 1` onto stage `j`, as the authors'
/// `decoder.decoder.{j}.0`.
#[derive(Module, Debug)]
pub struct Decoder {
    /// One feature propagation per stage below the coarsest.
    pub decoder: Vec<Vec<FeaturePropagation>>,
}

impl Decoder {
    /// The decoder of `config`: stage `j` reads `C_j` skip channels and the decoded `C_{j+1}`.
    pub fn new(config: &PointNextConfig, device: &Device) -> Self {
        let channels = config.stage_channels();
        let decoder = (0..channels.len() - 1)
            .map(|j| {
                vec![FeaturePropagation::new(channels[j], channels[j + 1], channels[j], device)]
            })
            .collect();
        Self { decoder }
    }

    /// # Shapes
    /// `stages[i]: [B, C_i, N_i]` -> `[B, C_0, N_0]`.
    pub fn forward(&self, stages: &[Tensor<3>], plan: &BatchPlan, trace: &mut Trace) -> Tensor<3> {
        let mut x = stages[stages.len() - 1].clone();
        for j in (0..self.decoder.len()).rev() {
            x = self.decoder[j][0].forward(
                stages[j].clone(),
                x,
                plan.interpolation_indices[j].clone(),
                plan.interpolation_weights[j].clone(),
            ); // [B, C_j, N_j]
            trace.record(format!("dec.fp{j}"), &x);
        }
        x
    }
}

//! Everything a training run is ([`TrainConfig`]): the policy, the optimizer's schedule, checkpoints,
//! the seed, and the authors' recipe as the default, checked field by field.

use super::augment::Augmentation;
use super::error::TrainError;
use super::loss::{DENSE_TEMPERATURE_OTHERS, Dense};
use super::replica::MAX_REPLICAS;
use crate::policy::{Control, PolicyConfig};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Everything a training run is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// The policy (network, bounds, sampling).
    pub policy: PolicyConfig,
    /// Optimizer steps.
    pub steps: usize,
    /// Examples per step.
    pub batch: usize,
    /// Threads the batch is split over, each with its own copy of the network (`train::replica`;
    /// 1 or 2). With 2, the halves' BatchNorm layers share the whole batch's statistics
    /// (`model::batch_norm`).
    #[serde(default = "one_replica")]
    pub replicas: usize,
    /// Peak learning rate.
    pub lr: f64,
    /// AdamW weight decay.
    pub weight_decay: f64,
    /// Linear warm-up steps.
    pub warmup: usize,
    /// Steps between checkpoints.
    pub checkpoint_every: usize,
    /// Seed of the weights and of the data order.
    pub seed: u64,
    /// Dense supervision.
    pub dense: bool,
    /// Temperature of the dense rotation / gripper / collision weights `softmax(-d_i / t)`, in the
    /// network's normalized units (authors: 0.3).
    #[serde(default = "authors_dense_temperature_others")]
    pub dense_temperature_others: f64,
    /// Demo augmentation (every 10th frame a start).
    pub demo_augmentation: bool,
    /// SE(3) perturbation and colour drop.
    pub augmentation: Augmentation,
    /// The frozen semantic trunk's pretrained weights, for a network with a semantic encoder:
    /// torchvision's `.pth` (MobileNetV2), or safetensors holding `semantic_model.*`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub semantic_weights: Option<PathBuf>,
}

/// One replica, for run folders written before the setting existed.
fn one_replica() -> usize {
    1
}

/// The authors' [`DENSE_TEMPERATURE_OTHERS`], for run folders written before the setting existed.
fn authors_dense_temperature_others() -> f64 {
    DENSE_TEMPERATURE_OTHERS
}

impl TrainConfig {
    /// The authors' recipe for `policy`: 20,000 steps of batch 16, lr 0.003, weight decay 1e-6, 200
    /// warm-up steps, a checkpoint every 800, dense supervision, demo augmentation, the SE(3)
    /// perturbation and colour drop.
    pub fn authors(policy: PolicyConfig) -> Self {
        Self {
            policy,
            steps: 20_000,
            batch: 16,
            replicas: 1,
            lr: 0.003,
            weight_decay: 1e-6,
            warmup: 200,
            checkpoint_every: 800,
            seed: 0,
            dense: true,
            dense_temperature_others: DENSE_TEMPERATURE_OTHERS,
            demo_augmentation: true,
            augmentation: Augmentation::default(),
            semantic_weights: None,
        }
    }

    /// The paper's dense-control recipe for `policy` (its table of hyper-parameters): 100,000 steps
    /// of batch 16, lr 0.0003, weight decay 1e-6, no warm-up, a cosine schedule, dense supervision,
    /// no colour drop, no SE(3) perturbation and no demo augmentation (every frame is a sample),
    /// feature drop 0.4 with the semantic branch (0 without: nothing to drop);
    /// a checkpoint every 4,000 steps, so that the last 5 span the last fifth as in keyframe control.
    pub fn dense_paper(policy: PolicyConfig) -> Self {
        let feature_drop = if policy.network.semantic_encoder.is_some() { 0.4 } else { 0.0 };
        Self {
            steps: 100_000,
            lr: 0.0003,
            warmup: 0,
            checkpoint_every: 4000,
            demo_augmentation: false,
            augmentation: Augmentation { feature_drop, ..Augmentation::none() },
            ..Self::authors(policy)
        }
    }

    /// Refuses settings that cannot train, naming the field and value.
    pub fn validate(&self) -> Result<(), TrainError> {
        let bad = |field, value: String, reason| Err(TrainError::Config { field, value, reason });
        let a = &self.augmentation;
        if self.steps == 0 {
            return bad("steps", "0".into(), "must be at least 1");
        }
        if self.batch == 0 {
            return bad("batch", "0".into(), "must be at least 1");
        }
        if !(1..=MAX_REPLICAS).contains(&self.replicas) {
            let reason = "must be 1 or 2 (see train::replica)";
            return bad("replicas", self.replicas.to_string(), reason);
        }
        if self.replicas != 1 && self.policy.control == Control::Dense {
            let reason =
                "dense control trains on one replica (the batch split is keyframe control's)";
            return bad("replicas", self.replicas.to_string(), reason);
        }
        if self.checkpoint_every == 0 {
            return bad("checkpoint_every", "0".into(), "must be at least 1");
        }
        if self.policy.network.semantic_encoder.is_some() && self.semantic_weights.is_none() {
            return bad(
                "semantic_weights",
                "none".into(),
                "a semantic encoder trains on its pretrained trunk; name its weights file",
            );
        }
        if !(self.lr.is_finite() && self.lr > 0.0) {
            return bad("lr", self.lr.to_string(), "must be a positive number");
        }
        if !(self.weight_decay.is_finite() && self.weight_decay >= 0.0) {
            return bad("weight_decay", self.weight_decay.to_string(), "must be >= 0");
        }
        let t = self.dense_temperature_others;
        if !(t.is_finite() && t > 0.0) {
            return bad("dense_temperature_others", t.to_string(), "must be a positive number");
        }
        if !(0.0..=1.0).contains(&a.colour_drop) {
            return bad("augmentation.colour_drop", a.colour_drop.to_string(), "must be in [0, 1]");
        }
        if !(0.0..=1.0).contains(&a.feature_drop) {
            let value = a.feature_drop.to_string();
            return bad("augmentation.feature_drop", value, "must be in [0, 1]");
        }
        if !(0.0..=1.0).contains(&a.mirror) {
            return bad("augmentation.mirror", a.mirror.to_string(), "must be in [0, 1]");
        }
        if !(a.translation.is_finite() && a.translation >= 0.0) {
            return bad("augmentation.translation", a.translation.to_string(), "must be >= 0");
        }
        if !(a.yaw_degrees.is_finite() && a.yaw_degrees >= 0.0) {
            return bad("augmentation.yaw_degrees", a.yaw_degrees.to_string(), "must be >= 0");
        }
        if !(a.yaw_step_degrees.is_finite() && a.yaw_step_degrees > 0.0) {
            return bad(
                "augmentation.yaw_step_degrees",
                a.yaw_step_degrees.to_string(),
                "must be > 0",
            );
        }
        Ok(())
    }

    /// The per-point terms of the loss these settings ask for.
    pub fn dense_loss(&self) -> Dense {
        match self.dense {
            true => Dense::On { temperature_others: self.dense_temperature_others },
            false => Dense::Off,
        }
    }

    /// The learning rate at `step`: linear warm-up to `lr`, then a cosine down to 0.
    pub fn learning_rate(&self, step: usize) -> f64 {
        if step < self.warmup {
            return self.lr * (step + 1) as f64 / self.warmup as f64;
        }
        let span = (self.steps.saturating_sub(self.warmup)).max(1) as f64;
        let progress = ((step - self.warmup) as f64 / span).min(1.0);
        self.lr * 0.5 * (1.0 + (std::f64::consts::PI * progress).cos())
    }
}

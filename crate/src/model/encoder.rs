//! The PointNeXt encoder (openpoints `PointNextEncoder`, with SGRv2's hierarchical semantic fusion):
//! stage 0 is a stride-1 `Conv1d` head; every later stage is a set abstraction followed by InvResMLP
//! blocks. Semantic point features, when given, follow the stages' FPS indices and are concatenated to
//! the geometric features after stage 2, the way the authors fuse CLIP features.

use super::config::PointNextConfig;
use super::conv_bn::Conv1dBias;
use super::inv_res_mlp::InvResMlp;
use super::plan::{BatchPlan, gather_points};
use super::set_abstraction::{SetAbstraction, SetAbstractionConfig};
use super::trace::Trace;
use burn::prelude::*;

/// Stage 0: one `Conv1d` with bias, no norm, no activation (openpoints' SA with `is_head`).
#[derive(Module, Debug)]
pub struct StemConv {
    /// The convolution (authors' `convs.0`).
    pub convs: Vec<Conv1dBias>,
}

/// One block of a stage.
#[derive(Module, Debug)]
pub enum EncoderBlock {
    /// Stage 0's convolution.
    Stem(StemConv),
    /// The first block of a strided stage.
    SetAbstraction(SetAbstraction),
    /// The following blocks.
    InvResMlp(InvResMlp),
}

/// The encoder: `encoder[stage][block]`, as the authors' `encoder.encoder.{i}.{j}`.
#[derive(Module, Debug)]
pub struct Encoder {
    /// Stages of blocks.
    pub encoder: Vec<Vec<EncoderBlock>>,
}

/// The stage after which semantic features are fused.
pub const SEMANTIC_FUSION_STAGE: usize = 2;

impl Encoder {
    /// The encoder of `config` reading `input` channels per point, with `semantic` channels fused
    /// after stage 2 when given.
    pub fn new(
        config: &PointNextConfig,
        input: usize,
        semantic: Option<usize>,
        device: &Device,
    ) -> Self {
        let channels = config.stage_channels();
        let mut stages = Vec::with_capacity(channels.len());
        stages.push(vec![EncoderBlock::Stem(StemConv {
            convs: vec![Conv1dBias::new(input, channels[0], device)],
        })]);
        for stage in 1..channels.len() {
            let mut incoming = channels[stage - 1];
            if stage == SEMANTIC_FUSION_STAGE + 1 {
                incoming += semantic.unwrap_or(0);
            }
            let sa = SetAbstractionConfig {
                input: incoming,
                output: channels[stage],
                layers: config.sa_layers,
                residual: config.sa_use_res,
            };
            let mut blocks = vec![EncoderBlock::SetAbstraction(sa.init(device))];
            for _ in 1..config.blocks[stage] {
                blocks.push(EncoderBlock::InvResMlp(InvResMlp::new(
                    channels[stage],
                    config.expansion,
                    device,
                )));
            }
            stages.push(blocks);
        }
        Self { encoder: stages }
    }

    /// The features after every stage (stage 0 first). The stage-2 features are returned before the
    /// semantic fusion, as the decoder's skip connection takes them.
    ///
    /// # Shapes
    /// `features: [B, C_in, N]`, `semantic: [B, S, N]` -> per stage `i`: `[B, C_i, N_i]`.
    pub fn forward(
        &self,
        features: Tensor<3>,
        semantic: Option<Tensor<3>>,
        plan: &BatchPlan,
        trace: &mut Trace,
    ) -> Vec<Tensor<3>> {
        let mut outputs: Vec<Tensor<3>> = Vec::with_capacity(self.encoder.len());
        let mut semantic = semantic;
        let mut x = features;
        for (stage, blocks) in self.encoder.iter().enumerate() {
            if stage == SEMANTIC_FUSION_STAGE + 1 {
                if let Some(s) = semantic.take() {
                    x = Tensor::cat(vec![x, s], 1); // [B, C + S, N_2]
                    trace.record(format!("enc.stage{stage}.in"), &x);
                }
            } else if stage > 0 {
                let fps = plan.strided[stage - 1].fps.clone();
                semantic = semantic.map(|s| gather_points(s, fps)); // [B, S, N_i]
                if let Some(s) = &semantic {
                    trace.record(format!("sem.stage{stage}"), s);
                }
            }
            for (b, block) in blocks.iter().enumerate() {
                x = match block {
                    EncoderBlock::Stem(stem) => stem.convs[0].forward(x),
                    EncoderBlock::SetAbstraction(sa) => {
                        let t = &plan.strided[stage - 1];
                        sa.forward(x, t.fps.clone(), t.neighbours[b].clone(), t.offsets[b].clone())
                    }
                    EncoderBlock::InvResMlp(block) => {
                        let t = &plan.strided[stage - 1];
                        block.forward(x, t.neighbours[b].clone(), t.offsets[b].clone())
                    }
                };
            }
            trace.record(format!("enc.stage{stage}.f"), &x);
            outputs.push(x.clone());
        }
        outputs
    }
}

//! Network presets and switches: the PointNeXt encoder-decoder sizes of the authors' configs
//! (`pointnext-{s,b,l,xl}`), the semantic slot, and the paper's ablations (Table 3).

use super::error::ModelError;
use super::point_features::NormalEncoding;
use super::semantic::SemanticEncoder;
use crate::geometry::ROTATION_BINS;
use burn::prelude::*;

/// The PointNeXt backbone: stages, widths, radii.
#[derive(Config, Debug, PartialEq)]
pub struct PointNextConfig {
    /// Blocks per stage (the first block of a strided stage is a set abstraction, the rest InvResMLPs).
    pub blocks: Vec<usize>,
    /// Down-sampling stride per stage (stage 0 is the stride-1 head).
    pub strides: Vec<usize>,
    /// Channels of stage 0; doubled at every stride > 1.
    pub width: usize,
    /// Ball-query radius of stage 1 (normalized units).
    #[config(default = 0.1)]
    pub radius: f64,
    /// Radius factor per stage.
    #[config(default = 2.0)]
    pub radius_scaling: f64,
    /// Neighbours per ball query.
    #[config(default = 32)]
    pub nsample: usize,
    /// InvResMLP expansion of the point-wise MLP.
    #[config(default = 4)]
    pub expansion: usize,
    /// Convolution layers per set abstraction.
    #[config(default = 1)]
    pub sa_layers: usize,
    /// Whether set abstractions have a residual branch.
    #[config(default = false)]
    pub sa_use_res: bool,
}

impl PointNextConfig {
    /// Channels after each stage: `width`, doubled at every stride > 1.
    pub fn stage_channels(&self) -> Vec<usize> {
        let mut c = self.width;
        self.strides
            .iter()
            .enumerate()
            .map(|(i, &s)| {
                if i > 0 && s > 1 {
                    c *= 2;
                }
                c
            })
            .collect()
    }

    /// The radius of block `block` of stage `stage` (stage >= 1): the set abstraction (block 0) keeps the
    /// stage's incoming radius, the InvResMLPs after it use it times `radius_scaling`.
    pub fn block_radius(&self, stage: usize, block: usize) -> f32 {
        let incoming = self.radius * self.radius_scaling.powi(stage as i32 - 1);
        let r = if block == 0 { incoming } else { incoming * self.radius_scaling };
        r as f32
    }
}

/// The paper's ablation switches (Table 3); all `false` is the full SGRv2.
#[derive(Config, Debug, PartialEq)]
pub struct AblationConfig {
    /// No decoder: one prediction from the encoder's global feature.
    #[config(default = false)]
    pub no_decoder: bool,
    /// Absolute position: each point predicts the position itself, not an offset from the point.
    #[config(default = false)]
    pub absolute_position: bool,
    /// Uniform point weights instead of the learned ones.
    #[config(default = false)]
    pub uniform_weights: bool,
}

/// The whole network.
#[derive(Config, Debug, PartialEq)]
pub struct SgrV2Config {
    /// The preset's name (`xl`, `l`, `b`, `s`, `tiny`, or a custom name).
    pub name: String,
    /// The PointNeXt backbone.
    pub backbone: PointNextConfig,
    /// Points the network sees.
    #[config(default = 4096)]
    pub num_points: usize,
    /// Channels of the semantic features fused after stage 2 (`4 x width`), or `None` without the
    /// semantic branch.
    #[config(default = "None")]
    pub semantic_channels: Option<usize>,
    /// Channels of the 2-D encoder's feature map that the semantic projection reads (2048 for
    /// ResNet-50), or `None` when the per-point semantic features are given ready-made (no projection
    /// in the network, as in the parity fixtures and `sgrv2 forward`).
    #[config(default = "Some(2048)")]
    pub semantic_projection: Option<usize>,
    /// The frozen 2-D encoder whose map the projection reads, or `None` when the map (or the
    /// per-point features) comes from outside the network.
    #[config(default = "None")]
    pub semantic_encoder: Option<SemanticEncoder>,
    /// Width of the segmentation head and the per-point heads.
    #[config(default = 256)]
    pub head_channels: usize,
    /// Bins per rotation axis.
    #[config(default = 72)]
    pub rotation_bins: usize,
    /// Ablations.
    #[config(default = "AblationConfig::new()")]
    pub ablation: AblationConfig,
    /// Each point's surface normal as an input beside its colour, in this encoding
    /// (`normal_preprocess`), or `None` as the authors' (see the NOTE on
    /// `point_features::NORMAL_CHANNELS`).
    #[config(default = "None")]
    pub point_normals: Option<NormalEncoding>,
    /// With `point_normals`: each point predicts the rotation's z-axis bins in its own yaw frame,
    /// the azimuth of its normal folded into this period in degrees (`model::yaw_frames`; 90 for
    /// cubes), or `None` as the authors' (every point in the world frame). In dense control each
    /// point's turn about the gripper's axis gains that frame yaw times a gain it predicts.
    #[config(default = "None")]
    pub point_yaw_frame_degrees: Option<f64>,
    /// With `point_normals`: each point predicts the horizontal part of its translation offset in
    /// its own frame, the azimuth of its normal (`model::yaw_frames`), when `Some(true)`; `None`
    /// as the authors' (an option so that configurations written before it read).
    #[config(default = "None")]
    pub point_offset_frame: Option<bool>,
    /// The symmetry of the yaw label in degrees (90 for a cube the expert folds the grasp into
    /// +-45 of): the loss sums the z-axis bins a period apart before its cross-entropies, and the
    /// decoding reads the folded distribution and turns the yaw to within half a period of a gripper
    /// pointing down at yaw 0 (`model::yaw_period`); `None` as the authors' (every bin its own class).
    #[config(default = "None")]
    pub yaw_label_period_degrees: Option<f64>,
}

impl SgrV2Config {
    /// The yaw label's period in z-axis bins (`yaw_label_period_degrees`), `None` without one.
    pub fn yaw_period_bins(&self) -> Option<usize> {
        self.yaw_label_period_degrees
            .map(|degrees| (degrees * self.rotation_bins as f64 / 360.0).round() as usize)
    }

    /// Whether each point predicts its offset in its own frame (`point_offset_frame`).
    pub fn offset_frame(&self) -> bool {
        self.point_offset_frame == Some(true)
    }

    fn preset(
        name: &str,
        blocks: Vec<usize>,
        width: usize,
        sa_layers: usize,
        sa_use_res: bool,
    ) -> Self {
        let backbone = PointNextConfig::new(blocks, vec![1, 4, 4, 4, 4], width)
            .with_sa_layers(sa_layers)
            .with_sa_use_res(sa_use_res);
        Self::new(name.into(), backbone)
    }

    /// The authors' SGRv2: PointNeXt-XL, blocks `[1, 4, 7, 4, 4]`, width 64.
    pub fn xl() -> Self {
        Self::preset("xl", vec![1, 4, 7, 4, 4], 64, 1, false)
    }

    /// PointNeXt-L: blocks `[1, 3, 5, 3, 3]`, width 32.
    pub fn l() -> Self {
        Self::preset("l", vec![1, 3, 5, 3, 3], 32, 1, false)
    }

    /// PointNeXt-B: blocks `[1, 2, 3, 2, 2]`, width 32.
    pub fn b() -> Self {
        Self::preset("b", vec![1, 2, 3, 2, 2], 32, 1, false)
    }

    /// PointNeXt-S: blocks `[1, 1, 1, 1, 1]`, width 32, two-layer set abstractions with a residual.
    pub fn s() -> Self {
        Self::preset("s", vec![1, 1, 1, 1, 1], 32, 2, true)
    }

    /// A small network that trains on a 2-core CPU: PointNeXt-S's layout at width 16 and 1024 points.
    pub fn tiny() -> Self {
        let mut c = Self::preset("tiny", vec![1, 1, 1, 1, 1], 16, 2, true);
        c.num_points = 1024;
        c.head_channels = 64;
        c
    }

    /// A preset by name: `xl`, `l`, `b`, `s` or `tiny`.
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "xl" => Some(Self::xl()),
            "l" => Some(Self::l()),
            "b" => Some(Self::b()),
            "s" => Some(Self::s()),
            "tiny" => Some(Self::tiny()),
            _ => None,
        }
    }

    /// Checks that the network can be built and run: one block count per stage, every stride, block
    /// count, layer count and size at least 1 (stage 0 a stride-1 head), finite positive radii, and
    /// the 72 rotation bins the action decoding uses.
    pub fn validate(&self) -> Result<(), ModelError> {
        let bad = |field: &str, value: String, reason: &str| {
            Err(ModelError::Config { field: field.into(), value, reason: reason.into() })
        };
        let b = &self.backbone;
        if b.strides.is_empty() || b.strides.len() != b.blocks.len() {
            return bad(
                "backbone.blocks",
                format!("{:?}", b.blocks),
                &format!("needs one entry per stage of backbone.strides {:?}", b.strides),
            );
        }
        if b.strides[0] != 1 || b.strides.contains(&0) {
            return bad(
                "backbone.strides",
                format!("{:?}", b.strides),
                "stage 0 must be 1, the rest >= 1",
            );
        }
        if b.blocks.contains(&0) {
            return bad("backbone.blocks", format!("{:?}", b.blocks), "every stage needs a block");
        }
        for (field, value) in [
            ("backbone.width", b.width),
            ("backbone.nsample", b.nsample),
            ("backbone.expansion", b.expansion),
            ("backbone.sa_layers", b.sa_layers),
            ("head_channels", self.head_channels),
        ] {
            if value == 0 {
                return bad(field, "0".into(), "must be at least 1");
            }
        }
        if !(b.radius.is_finite()
            && b.radius > 0.0
            && b.radius_scaling.is_finite()
            && b.radius_scaling > 0.0)
        {
            return bad(
                "backbone.radius",
                format!("{} (scaling {})", b.radius, b.radius_scaling),
                "radius and scaling must be finite and positive",
            );
        }
        let stride: usize = b.strides.iter().product();
        if self.num_points < stride {
            return bad(
                "num_points",
                self.num_points.to_string(),
                &format!("fewer than the total stride {stride}"),
            );
        }
        if self.rotation_bins != ROTATION_BINS {
            return bad(
                "rotation_bins",
                self.rotation_bins.to_string(),
                "the action decoding uses 72 bins of 5 degrees",
            );
        }
        if self.semantic_channels == Some(0) {
            return bad("semantic_channels", "0".into(), "use null for no semantic branch");
        }
        if let Some(period) = self.point_yaw_frame_degrees {
            if self.point_normals.is_none() {
                return bad(
                    "point_yaw_frame_degrees",
                    period.to_string(),
                    "a point's yaw frame is its normal's: needs point_normals",
                );
            }
            if !(period.is_finite() && period > 0.0 && period <= 360.0) {
                return bad(
                    "point_yaw_frame_degrees",
                    period.to_string(),
                    "give 0 < period <= 360",
                );
            }
        }
        if let Some(period) = self.yaw_label_period_degrees {
            let bins = period * self.rotation_bins as f64 / 360.0;
            let whole = bins.round();
            // In this order, so that `whole` is a count of bins before it divides.
            let whole_bins = period.is_finite()
                && (bins - whole).abs() < 1e-9
                && whole >= 1.0
                && self.rotation_bins.is_multiple_of(whole as usize);
            if !whole_bins {
                return bad(
                    "yaw_label_period_degrees",
                    period.to_string(),
                    "give a whole number of 5-degree bins that divides 360 (90 for a cube)",
                );
            }
        }
        if self.offset_frame() && self.point_normals.is_none() {
            return bad(
                "point_offset_frame",
                "true".into(),
                "a point's offset frame is its normal's: needs point_normals",
            );
        }
        if self.offset_frame() && self.ablation.absolute_position {
            return bad(
                "point_offset_frame",
                "true".into(),
                "an offset frame turns offsets from the points: not with absolute_position",
            );
        }
        if let Some(encoder) = self.semantic_encoder {
            let Some(channels) = encoder.channels() else {
                return bad(
                    "semantic_encoder",
                    format!("{encoder:?}"),
                    "MobileNetV2's `features` has blocks 0 ..= 18",
                );
            };
            if self.semantic_channels.is_none() {
                return bad(
                    "semantic_channels",
                    "null".into(),
                    &format!("the {} encoder needs the semantic slot", encoder.name()),
                );
            }
            if self.semantic_projection != Some(channels) {
                return bad(
                    "semantic_projection",
                    format!("{:?}", self.semantic_projection),
                    &format!("the {} encoder's map has {channels} channels", encoder.name()),
                );
            }
        }
        Ok(())
    }

    /// The same network with the semantic branch of `encoder`: the frozen trunk, the
    /// `C -> 4 x width` projection of its map and the slot after stage 2, as the authors fuse CLIP.
    pub fn with_semantic(mut self, encoder: SemanticEncoder) -> Self {
        self.semantic_channels = Some(4 * self.backbone.width);
        self.semantic_projection = encoder.channels();
        self.semantic_encoder = Some(encoder);
        self
    }

    /// The same network with the slot after stage 2 fed ready-made per-point semantic features
    /// (`4 x width` channels), without the projection.
    pub fn with_semantic_features(mut self) -> Self {
        self.semantic_channels = Some(4 * self.backbone.width);
        self.semantic_projection = None;
        self.semantic_encoder = None;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channel_plan_and_radii_follow_the_spec() {
        let xl = SgrV2Config::xl();
        assert_eq!(xl.backbone.stage_channels(), vec![64, 128, 256, 512, 1024]);
        let radii: Vec<f32> = (0..4).map(|b| xl.backbone.block_radius(1, b)).collect();
        assert_eq!(radii, vec![0.1, 0.2, 0.2, 0.2]);
        assert_eq!(xl.backbone.block_radius(4, 0), 0.8);
        assert_eq!(xl.backbone.block_radius(4, 1), 1.6);
        assert_eq!(SgrV2Config::s().backbone.stage_channels(), vec![32, 64, 128, 256, 512]);
        let xl = SgrV2Config::xl().with_semantic(SemanticEncoder::Clip);
        assert_eq!(xl.semantic_channels, Some(256));
        assert!(xl.validate().is_ok());
        let mut wrong =
            SgrV2Config::tiny().with_semantic(SemanticEncoder::MobileNetV2 { layer: 13 });
        assert_eq!(wrong.semantic_projection, Some(96));
        wrong.semantic_projection = Some(2048);
        let error = wrong.validate().unwrap_err().to_string();
        assert!(error.contains("96 channels"), "{error}");
    }

    #[test]
    fn point_frames_need_normals_and_a_yaw_period_within_a_turn() {
        let mut config = SgrV2Config::tiny();
        config.point_yaw_frame_degrees = Some(90.0);
        let error = config.validate().unwrap_err().to_string();
        assert!(
            error.contains("point_yaw_frame_degrees") && error.contains("point_normals"),
            "{error}"
        );
        config.point_normals = Some(NormalEncoding::Harmonics);
        assert!(config.validate().is_ok());
        config.point_yaw_frame_degrees = Some(400.0);
        assert!(config.validate().unwrap_err().to_string().contains("400"));
        config.point_yaw_frame_degrees = None;
        config.point_offset_frame = Some(true);
        assert!(config.validate().is_ok());
        config.ablation.absolute_position = true;
        assert!(config.validate().unwrap_err().to_string().contains("absolute_position"));
        config.point_normals = None;
        assert!(config.validate().unwrap_err().to_string().contains("point_offset_frame"));
        // A yaw label period is a whole number of bins that divides the turn.
        let mut config = SgrV2Config::tiny();
        for (period, bins) in [(90.0, Some(18)), (180.0, Some(36)), (360.0, Some(72))] {
            config.yaw_label_period_degrees = Some(period);
            assert!(config.validate().is_ok());
            assert_eq!(config.yaw_period_bins(), bins);
        }
        for bad in [7.0, 35.0, 0.0, -90.0, f64::NAN] {
            config.yaw_label_period_degrees = Some(bad);
            let error = config.validate().unwrap_err().to_string();
            assert!(error.contains("yaw_label_period_degrees"), "{bad}: {error}");
        }
        // A configuration written before the options reads as the authors' network.
        let mut json: serde_json::Value = serde_json::to_value(SgrV2Config::tiny()).unwrap();
        let fields = json.as_object_mut().unwrap();
        fields.remove("point_normals");
        fields.remove("point_yaw_frame_degrees");
        fields.remove("point_offset_frame");
        fields.remove("yaw_label_period_degrees");
        let old: SgrV2Config = serde_json::from_value(json).unwrap();
        assert_eq!(old, SgrV2Config::tiny());
    }
}

//! The frozen 2-D encoder of the semantic branch: the network setting that names it
//! ([`SemanticEncoder`]) and the module that holds its weights ([`SemanticTrunk`]), the authors'
//! CLIP ResNet-50 up to `layer4` or torchvision's ImageNet MobileNetV2 up to one `features` block.
//! It runs in eval mode and is never trained; its weights sit in an SGRv2 weights file under
//! `semantic_model.` with the trunk's own names (the authors' for CLIP, torchvision's for
//! MobileNetV2).

use super::clip_resnet::{self, ClipResNet};
use super::mobilenet_v2::{MobileNetV2, block_channels};
use super::torchvision_weights::{OURS_TO_TORCHVISION, TORCHVISION_TO_OURS, to_torchvision_name};
use crate::model::ModelError;
use crate::model::weights::{LoadReport, load_safetensors, save_safetensors};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

/// The MobileNetV2 block read by default: `features[6]`, 32 channels at 1/8 of the image (16 x 16
/// for the suite's 128-pixel cameras). Chosen by `sgrv2 study semantic-layers`: of blocks 3, 6, 10,
/// 13 (8 x 8, like CLIP's `layer4` at the authors' 256) and 16, it tells the scene's objects apart at
/// the points best on each task probed (README, "The semantic branch").
pub const MOBILENET_V2_LAYER: usize = 6;

/// Which 2-D encoder feeds the semantic slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "encoder")]
pub enum SemanticEncoder {
    /// The authors' CLIP ResNet-50 trunk, `layer4` (2048 channels at 1/32 of its 256-pixel input).
    #[serde(rename = "clip")]
    Clip,
    /// torchvision's ImageNet MobileNetV2, the output of `features[layer]`.
    #[serde(rename = "mobilenet_v2")]
    MobileNetV2 {
        /// The `features` block read (torchvision's index, `0 ..= 18`).
        layer: usize,
    },
}

impl SemanticEncoder {
    /// The encoder of a command-line name: `clip`, or `mobilenet_v2` (at [`MOBILENET_V2_LAYER`]).
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "clip" => Some(Self::Clip),
            "mobilenet_v2" => Some(Self::MobileNetV2 { layer: MOBILENET_V2_LAYER }),
            _ => None,
        }
    }

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Clip => "clip",
            Self::MobileNetV2 { .. } => "mobilenet_v2",
        }
    }

    /// Channels of the map the projection reads; `None` for a MobileNetV2 block that does not
    /// exist.
    pub fn channels(self) -> Option<usize> {
        match self {
            Self::Clip => Some(clip_resnet::OUTPUT_CHANNELS),
            Self::MobileNetV2 { layer } => block_channels(layer),
        }
    }

    /// The trunk, freshly initialized (its real weights load with the network's).
    pub fn trunk(self, device: &Device) -> SemanticTrunk {
        match self {
            Self::Clip => SemanticTrunk::Clip(ClipResNet::new(device)),
            Self::MobileNetV2 { layer } => {
                SemanticTrunk::MobileNetV2(MobileNetV2::trunk(layer, device))
            }
        }
    }
}

/// The frozen trunk's module.
#[derive(Module, Debug)]
#[expect(
    clippy::large_enum_variant,
    reason = "one trunk per network; burn has no `Module` for `Box`, so it sits inline"
)]
pub enum SemanticTrunk {
    /// CLIP's ResNet-50 through `layer4`.
    Clip(ClipResNet),
    /// MobileNetV2's `features` through the block read.
    MobileNetV2(MobileNetV2),
}

impl SemanticTrunk {
    /// The map the semantic projection reads: CLIP's `layer4`, or the last block of the
    /// MobileNetV2 trunk.
    ///
    /// # Shapes
    /// `images: [B, 3, H, W]`, each encoder's own input (`policy::clip_input`,
    /// `policy::imagenet`) -> `[B, C, H / 32, W / 32]` (CLIP), `[B, C, H / s, W / s]` (MobileNetV2,
    /// `s` the block's stride).
    pub fn feature_map(&self, images: Tensor<4>) -> Result<Tensor<4>, ModelError> {
        match self {
            Self::Clip(trunk) => {
                let [_, _, _, layer4] = trunk.forward(images).layers;
                Ok(layer4)
            }
            Self::MobileNetV2(trunk) => {
                let last = trunk.features.len() - 1;
                let mut maps = trunk.features(images, &[last])?;
                Ok(maps.remove(0))
            }
        }
    }

    /// The file's name of one of the trunk's tensor paths.
    pub fn file_name(&self, path: &str) -> String {
        match self {
            Self::Clip(_) => clip_resnet::weights::to_authors_name(path),
            Self::MobileNetV2(_) => mobilenet_file_name(path),
        }
    }

    /// Loads the trunk from safetensors `bytes` holding it under `semantic_model.` (float16 or
    /// float32); errors name `file` and every tensor at fault.
    pub fn load(&mut self, bytes: Vec<u8>, file: &str) -> Result<LoadReport, ModelError> {
        match self {
            Self::Clip(trunk) => clip_resnet::weights::load_clip_weights(trunk, bytes, file),
            Self::MobileNetV2(trunk) => {
                load_safetensors(trunk, bytes, file, TORCHVISION_TO_OURS, mobilenet_file_name)
            }
        }
    }

    /// Loads the trunk's pretrained weights from a file: torchvision's own `.pth` (`torch.save`'s
    /// format, MobileNetV2) or safetensors holding the trunk under `semantic_model.` (the authors'
    /// CLIP, or our own); errors name the file and every tensor at fault.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn load_file(&mut self, path: &std::path::Path) -> Result<LoadReport, ModelError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path)
            .map_err(|e| ModelError::Weights { file: file.clone(), reason: e.to_string() })?;
        // Anything but safetensors is taken for torch.save's format (zip or legacy pickle).
        match (self, crate::model::weights::is_safetensors(&bytes)) {
            (trunk, true) => trunk.load(bytes, &file),
            (Self::MobileNetV2(trunk), false) => {
                super::torchvision_weights::load_pth_file(trunk, path)
            }
            (Self::Clip(_), false) => Err(ModelError::Weights {
                file,
                reason: "CLIP's trunk loads from safetensors (`semantic_model.*`), not a .pth"
                    .into(),
            }),
        }
    }

    /// The trunk's tensors as safetensors bytes, under `semantic_model.` and the trunk's names.
    pub fn save(&self) -> Result<Vec<u8>, ModelError> {
        match self {
            Self::Clip(trunk) => save_safetensors(trunk, clip_resnet::weights::OURS_TO_AUTHORS),
            Self::MobileNetV2(trunk) => save_safetensors(trunk, MOBILENET_TO_FILE),
        }
    }
}

/// An SGRv2 file's name of one of the MobileNetV2 trunk's tensor paths: torchvision's, under
/// `semantic_model.`.
fn mobilenet_file_name(path: &str) -> String {
    format!("semantic_model.{}", to_torchvision_name(path))
}

/// Ours -> an SGRv2 file's names for the MobileNetV2 trunk: torchvision's, under `semantic_model.`.
const MOBILENET_TO_FILE: &[(&str, &str)] = &{
    let mut table = [("", ""); OURS_TO_TORCHVISION.len() + 1];
    let mut i = 0;
    while i < OURS_TO_TORCHVISION.len() {
        table[i] = OURS_TO_TORCHVISION[i];
        i += 1;
    }
    table[i] = (r"^", "semantic_model.");
    table
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoders_have_names_channels_and_a_json_form() {
        let mobilenet = SemanticEncoder::by_name("mobilenet_v2").unwrap();
        assert_eq!(mobilenet, SemanticEncoder::MobileNetV2 { layer: 6 });
        assert_eq!(mobilenet.channels(), Some(32));
        assert_eq!(SemanticEncoder::Clip.channels(), Some(2048));
        assert_eq!(SemanticEncoder::MobileNetV2 { layer: 19 }.channels(), None);
        assert_eq!(SemanticEncoder::by_name("resnet"), None);
        let json = serde_json::to_string(&mobilenet).unwrap();
        assert_eq!(json, r#"{"encoder":"mobilenet_v2","layer":6}"#);
        assert_eq!(
            serde_json::from_str::<SemanticEncoder>(r#"{"encoder":"clip"}"#).unwrap(),
            SemanticEncoder::Clip
        );
    }

    #[test]
    fn a_mobilenet_trunk_saves_under_torchvisions_names_and_loads_back() {
        let device = Device::flex();
        let encoder = SemanticEncoder::MobileNetV2 { layer: 3 };
        let trunk = encoder.trunk(&device);
        let bytes = trunk.save().unwrap();
        let file = safetensors::SafeTensors::deserialize(&bytes).unwrap();
        let names = file.names();
        for name in [
            "semantic_model.features.2.conv.0.0.weight",
            "semantic_model.features.3.conv.3.running_var",
        ] {
            assert!(names.contains(&name), "{name} not in {names:?}");
        }
        let mut other = encoder.trunk(&device);
        let report = other.load(bytes, "trunk.safetensors").unwrap();
        assert!(report.unexpected.is_empty(), "{:?}", report.unexpected);
        let images = Tensor::<4>::ones([1, 3, 32, 32], &device);
        let [a, b] = [trunk, other].map(|t| t.feature_map(images.clone()).unwrap().into_data());
        assert_eq!(a, b);
    }
}

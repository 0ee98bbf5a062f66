//! torchvision's MobileNetV2 weights, read from torchvision's own `.pth` (a `torch.save`d state
//! dict, 314 entries; [`crate::model::torch_checkpoint`]), under torchvision's names.
//!
//! Our names differ from torchvision's only inside a block: its `nn.Sequential` indices
//! (`conv.0` ... `conv.3`, which shift when a block has no expansion, as `features.1` has not) are
//! our `expand`, `depthwise`, `project` and `project_bn`, and a `Conv2dNormActivation`'s `.0` / `.1`
//! our `conv` / `bn`; `classifier.1` (after the dropout) is our `classifier`. [`TORCHVISION_TO_OURS`]
//! and [`OURS_TO_TORCHVISION`] are the whole table. burn-store's PyTorch adapter transposes the
//! `Linear` weight and renames BatchNorm's `weight` / `bias`; the 52 `num_batches_tracked` are not
//! needed.

use crate::model::weights::Renames;

#[cfg(not(target_arch = "wasm32"))]
use {
    super::MobileNetV2,
    crate::model::{
        ModelError,
        torch_checkpoint::torch_to_safetensors,
        weights::{LoadReport, load_safetensors},
    },
};

/// torchvision's names -> ours, applied in order (regex, replacement).
pub const TORCHVISION_TO_OURS: &[(&str, &str)] = &[
    // The trunk inside an SGRv2 weights file sits under `semantic_model.` (after any wrapper).
    (r"^(?:[A-Za-z0-9_]+\.)*?semantic_model\.", ""),
    // `features[1]` has no expansion: its Sequential starts with the depthwise block.
    (r"^features\.1\.conv\.0\.", "features.1.depthwise."),
    (r"^features\.1\.conv\.1\.", "features.1.project."),
    (r"^features\.1\.conv\.2\.", "features.1.project_bn."),
    (r"^(features\.\d+)\.conv\.0\.", "$1.expand."),
    (r"^(features\.\d+)\.conv\.1\.", "$1.depthwise."),
    (r"^(features\.\d+)\.conv\.2\.", "$1.project."),
    (r"^(features\.\d+)\.conv\.3\.", "$1.project_bn."),
    (r"^classifier\.1\.", "classifier."),
    // `Conv2dNormActivation(conv, bn, ReLU6)`.
    (r"\.0\.weight$", ".conv.weight"),
    (r"\.1\.(weight|bias|running_mean|running_var|num_batches_tracked)$", ".bn.$1"),
];

/// Ours (as burn names them, BatchNorm's `gamma` / `beta` included) -> torchvision's, in order.
pub const OURS_TO_TORCHVISION: &[(&str, &str)] = &[
    (r"\.gamma$", ".weight"),
    (r"\.beta$", ".bias"),
    (r"\.conv\.weight$", ".0.weight"),
    (r"\.bn\.", ".1."),
    (r"^features\.1\.depthwise\.", "features.1.conv.0."),
    (r"^features\.1\.project\.", "features.1.conv.1."),
    (r"^features\.1\.project_bn\.", "features.1.conv.2."),
    (r"\.expand\.", ".conv.0."),
    (r"\.depthwise\.", ".conv.1."),
    (r"\.project\.", ".conv.2."),
    (r"\.project_bn\.", ".conv.3."),
    (r"^classifier\.", "classifier.1."),
];

static TO_TORCHVISION: Renames = Renames::new(OURS_TO_TORCHVISION);

/// torchvision's state-dict name of one of our tensor paths.
pub fn to_torchvision_name(path: &str) -> String {
    TO_TORCHVISION.apply(path)
}

/// Loads torchvision's `.pth` at `path` into `model`. Fails, naming the file and every tensor at
/// fault by torchvision's name, when the file cannot be read as a PyTorch checkpoint, lacks one of
/// the network's tensors or holds one of the wrong shape; tensors the network does not use
/// (`num_batches_tracked`) are listed in the report.
#[cfg(not(target_arch = "wasm32"))]
pub fn load_pth_file(
    model: &mut MobileNetV2,
    path: &std::path::Path,
) -> Result<LoadReport, ModelError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path)
        .map_err(|e| ModelError::Weights { file: file.clone(), reason: e.to_string() })?;
    let tensors = torch_to_safetensors(&bytes, &file)?;
    load_safetensors(model, tensors, &file, TORCHVISION_TO_OURS, to_torchvision_name)
}

#[cfg(test)]
mod tests {
    use super::super::MobileNetV2;
    use super::*;
    use burn::prelude::*;
    use burn::store::ModuleSnapshot;

    fn torchvision_to_ours(name: &str) -> String {
        Renames::new(TORCHVISION_TO_OURS).apply(name)
    }

    #[test]
    fn the_name_tables_compile_and_invert_each_other_over_the_whole_network() {
        assert_eq!(Renames::new(TORCHVISION_TO_OURS).compiled_len(), TORCHVISION_TO_OURS.len());
        assert_eq!(TO_TORCHVISION.compiled_len(), OURS_TO_TORCHVISION.len());
        let model = MobileNetV2::new(&Device::flex());
        let paths: Vec<String> =
            model.collect(None, None, true).into_iter().map(|t| t.name).collect();
        // 314 state-dict entries less the 52 `num_batches_tracked`.
        assert_eq!(paths.len(), 262);
        for ours in &paths {
            let theirs = to_torchvision_name(ours);
            let back = torchvision_to_ours(&theirs)
                .replace(".bn.weight", ".bn.gamma")
                .replace(".bn.bias", ".bn.beta")
                .replace("project_bn.weight", "project_bn.gamma")
                .replace("project_bn.bias", "project_bn.beta");
            assert_eq!(&back, ours, "via {theirs}");
        }
        for (ours, theirs) in [
            ("features.0.conv.weight", "features.0.0.weight"),
            ("features.0.bn.running_var", "features.0.1.running_var"),
            ("features.1.depthwise.conv.weight", "features.1.conv.0.0.weight"),
            ("features.1.project.weight", "features.1.conv.1.weight"),
            ("features.1.project_bn.gamma", "features.1.conv.2.weight"),
            ("features.2.expand.bn.beta", "features.2.conv.0.1.bias"),
            ("features.17.depthwise.conv.weight", "features.17.conv.1.0.weight"),
            ("features.17.project_bn.running_mean", "features.17.conv.3.running_mean"),
            ("features.18.conv.weight", "features.18.0.weight"),
            ("classifier.weight", "classifier.1.weight"),
        ] {
            assert_eq!(to_torchvision_name(ours), theirs);
        }
    }
}

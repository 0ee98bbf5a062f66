//! The CLIP trunk's weights from safetensors bytes, under the authors' names: their `SGRNetwork`
//! keeps `clip_model.visual` as `semantic_model`, so a state dict of theirs holds the trunk as
//! `semantic_model.conv1.weight`, `semantic_model.layer3.0.downsample.1.running_var`, ... (after any
//! wrapper prefix such as `_sgr_net.module.`).
//!
//! CLIP's `convert_weights` makes the convolution weights float16 (OpenAI ships RN50 so), and other
//! files hold every trunk tensor as float16, or as float32: each float tensor is cast to float32 as
//! it loads. Our names differ from theirs only in the shortcut (`downsample.0` / `.1` are our
//! `downsample.conv` / `.bn`); [`AUTHORS_TO_OURS`] and [`OURS_TO_AUTHORS`] are the whole table. The
//! `num_batches_tracked` counters, CLIP's unused attention pool (`semantic_model.attnpool.*`) and the
//! rest of an SGRv2 state dict are not the trunk's, and are listed in the report.

use super::ClipResNet;
use crate::model::ModelError;
use crate::model::weights::{LoadReport, Renames, load_safetensors};

/// The authors' names -> ours, applied in order (regex, replacement).
pub const AUTHORS_TO_OURS: &[(&str, &str)] = &[
    // Any wrapper prefix, and the trunk's own.
    (r"^(?:[A-Za-z0-9_]+\.)*?semantic_model\.", ""),
    // The shortcut's `nn.Sequential(AvgPool2d, Conv2d, BatchNorm2d)` indices `-1`, `0`, `1`.
    (r"\.downsample\.0\.weight$", ".downsample.conv.weight"),
    (r"\.downsample\.1\.(weight|bias|running_mean|running_var)$", ".downsample.bn.$1"),
];

/// Ours (as burn names them, BatchNorm's `gamma` / `beta` included) -> the authors', in order.
pub const OURS_TO_AUTHORS: &[(&str, &str)] = &[
    (r"\.gamma$", ".weight"),
    (r"\.beta$", ".bias"),
    (r"\.downsample\.conv\.", ".downsample.0."),
    (r"\.downsample\.bn\.", ".downsample.1."),
    (r"^", "semantic_model."),
];

static TO_AUTHORS: Renames = Renames::new(OURS_TO_AUTHORS);

/// The authors' state-dict name of one of the trunk's tensor paths.
pub fn to_authors_name(path: &str) -> String {
    TO_AUTHORS.apply(path)
}

/// Loads the trunk from safetensors `bytes` (a whole SGRv2 state dict of the authors', or the trunk
/// alone) into `model`, float16 and float32 tensors alike. Fails, naming `file` and every tensor at
/// fault by the authors' name, when the bytes are not safetensors, lack one of the trunk's tensors
/// or hold one of the wrong shape; the file's other tensors are listed in the report.
pub fn load_clip_weights(
    model: &mut ClipResNet,
    bytes: Vec<u8>,
    file: &str,
) -> Result<LoadReport, ModelError> {
    load_safetensors(model, bytes, file, AUTHORS_TO_OURS, to_authors_name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::prelude::*;
    use burn::store::ModuleSnapshot;
    use regex::Regex;

    fn authors_to_ours(name: &str) -> String {
        Renames::new(AUTHORS_TO_OURS).apply(name)
    }

    #[test]
    fn the_name_tables_compile_and_invert_each_other_over_the_whole_trunk() {
        assert_eq!(Renames::new(AUTHORS_TO_OURS).compiled_len(), AUTHORS_TO_OURS.len());
        assert_eq!(TO_AUTHORS.compiled_len(), OURS_TO_AUTHORS.len());
        let model = ClipResNet::new(&Device::flex());
        let paths: Vec<String> =
            model.collect(None, None, true).into_iter().map(|t| t.name).collect();
        // The authors' 330 stored trunk entries less the 55 BatchNorms' `num_batches_tracked`.
        assert_eq!(paths.len(), 275);
        let norm_weight = Regex::new(r"(bn\d?)\.weight$").unwrap();
        let norm_bias = Regex::new(r"(bn\d?)\.bias$").unwrap();
        for ours in &paths {
            let theirs = to_authors_name(ours);
            // burn-store's adapter renames BatchNorm's weight / bias; the tables leave them alone.
            let back = authors_to_ours(&format!("_sgr_net.module.{theirs}"));
            let back = norm_weight.replace(&back, "$1.gamma");
            let back = norm_bias.replace(&back, "$1.beta");
            assert_eq!(&back, ours, "via {theirs}");
        }
        for (ours, theirs) in [
            ("conv1.weight", "semantic_model.conv1.weight"),
            ("bn3.running_var", "semantic_model.bn3.running_var"),
            ("layer1.0.bn2.gamma", "semantic_model.layer1.0.bn2.weight"),
            ("layer1.0.downsample.conv.weight", "semantic_model.layer1.0.downsample.0.weight"),
            ("layer4.0.downsample.bn.beta", "semantic_model.layer4.0.downsample.1.bias"),
            ("layer3.5.conv3.weight", "semantic_model.layer3.5.conv3.weight"),
        ] {
            assert_eq!(to_authors_name(ours), theirs);
        }
    }
}

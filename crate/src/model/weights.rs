//! Weights in safetensors, under the authors' PyTorch state-dict names, so a state dict saved from
//! their code loads without a conversion script (and ours loads into theirs).
//!
//! Our module paths differ from theirs only where Rust needs names for `nn.Sequential` indices and
//! where the heads are grouped; [`AUTHORS_TO_OURS`] and [`OURS_TO_AUTHORS`] are the whole table.
//! PyTorch's `Linear` weights `[out, in]` are transposed to burn's `[in, out]` and BatchNorm's
//! `weight` / `bias` renamed `gamma` / `beta` by burn-store's PyTorch adapters; `num_batches_tracked`
//! is not needed. A leading wrapper prefix (`_sgr_net.module.` in the authors' checkpoints,
//! `module.` from DataParallel) is dropped.

use super::torch_checkpoint::{is_torch_checkpoint, torch_to_safetensors};
use super::{ModelError, SgrV2};
use burn::store::{
    ApplyError, ApplyResult, BurnToPyTorchAdapter, FloatCastAdapter, ModuleAdapter, ModuleSnapshot,
    PyTorchToBurnAdapter, SafetensorsStore,
};
use burn::tensor::DType;
use regex::Regex;
use std::sync::OnceLock;

/// The authors' names -> ours, applied in order (regex, replacement).
pub const AUTHORS_TO_OURS: &[(&str, &str)] = &[
    // Any wrapper prefix before the network's own top-level names (the semantic trunk's entries,
    // `semantic_model.*`, load through the trunk's own table).
    (
        r"^(?:[A-Za-z0-9_]+\.)*?(point_network|rgb_preprocess|proprio_preprocess|downsample_layer_list|f_[a-z0-9_]+)\.",
        "$1.",
    ),
    // The action heads sit in one struct.
    (r"^f_", "heads.f_"),
    // `nn.Sequential(conv, bn, act)`: `.0` is the convolution, `.1` the norm.
    (r"\.(\d+)\.0\.(weight|bias)$", ".$1.conv.$2"),
    (r"\.(\d+)\.1\.(weight|bias|running_mean|running_var)$", ".$1.bn.$2"),
    (r"skipconv\.0\.(weight|bias)$", "skipconv.conv.$1"),
];

/// Ours -> the authors' names, applied in order.
pub const OURS_TO_AUTHORS: &[(&str, &str)] = &[
    (r"^heads\.", ""),
    // BatchNorm's burn names, as a load reports a missing one (saving renames them first).
    (r"\.gamma$", ".weight"),
    (r"\.beta$", ".bias"),
    (r"\.conv\.(weight|bias)$", ".0.$1"),
    (r"\.bn\.(weight|bias|running_mean|running_var)$", ".1.$1"),
];

/// An ordered table of regex renames, `(pattern, replacement)`, compiled on first use: how a
/// network's tensor paths become a file's names and back.
pub struct Renames {
    table: &'static [(&'static str, &'static str)],
    compiled: OnceLock<Vec<(Regex, &'static str)>>,
}

impl Renames {
    /// The renames of `table`, applied in its order.
    pub const fn new(table: &'static [(&'static str, &'static str)]) -> Self {
        Self { table, compiled: OnceLock::new() }
    }

    fn compiled(&self) -> &[(Regex, &'static str)] {
        self.compiled.get_or_init(|| {
            self.table
                .iter()
                .filter_map(|(from, to)| Regex::new(from).ok().map(|r| (r, *to)))
                .collect()
        })
    }

    /// How many of the table's patterns compile (all of them, unless one is malformed).
    pub fn compiled_len(&self) -> usize {
        self.compiled().len()
    }

    /// `name` with every rename applied in order.
    pub fn apply(&self, name: &str) -> String {
        self.compiled()
            .iter()
            .fold(name.to_string(), |name, (re, to)| re.replace_all(&name, *to).into_owned())
    }
}

static TO_AUTHORS: Renames = Renames::new(OURS_TO_AUTHORS);

/// The authors' state-dict name of one of our tensor paths (after burn-store's PyTorch adapter has
/// renamed `gamma` / `beta`).
pub fn to_authors_name(path: &str) -> String {
    TO_AUTHORS.apply(path)
}

/// What loading did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadReport {
    /// Tensors loaded.
    pub applied: usize,
    /// Tensors in the file that the network has no use for (e.g. `num_batches_tracked`, or a CLIP
    /// trunk's weights), by name.
    pub unexpected: Vec<String>,
}

/// Loads weights from safetensors bytes, or a PyTorch checkpoint's (the authors' `torch.save`d
/// state dict or training checkpoint, [`super::torch_checkpoint`]), into `model`. Fails, naming
/// every tensor, when the file lacks one of the network's tensors or holds one of the wrong shape;
/// tensors the network does not use are listed in the report. A network with a semantic trunk
/// loads it from the file's `semantic_model.*` entries, under the trunk's own names. `file` names
/// the source in messages.
pub fn load_weights(
    model: &mut SgrV2,
    bytes: Vec<u8>,
    file: &str,
) -> Result<LoadReport, ModelError> {
    let bytes = match (is_safetensors(&bytes), is_torch_checkpoint(&bytes)) {
        (true, _) => bytes,
        (false, true) => torch_to_safetensors(&bytes, file)?,
        (false, false) => {
            return Err(ModelError::Weights {
                file: file.into(),
                reason: "not a PyTorch checkpoint (the zip torch.save writes), nor safetensors"
                    .into(),
            });
        }
    };
    let Some(mut trunk) = model.semantic_model.take() else {
        return load_safetensors(model, bytes, file, AUTHORS_TO_OURS, to_authors_name);
    };
    let trunk_bytes = trunk_entries(&bytes, file);
    let network = load_safetensors(model, bytes, file, AUTHORS_TO_OURS, to_authors_name);
    let trunk_report = trunk_bytes.and_then(|b| trunk.load(b, file));
    model.semantic_model = Some(trunk);
    // Both parts' faults in one message.
    let (network, loaded) = match (network, trunk_report) {
        (Ok(network), Ok(loaded)) => (network, loaded),
        (
            Err(ModelError::Weights { reason: a, .. }),
            Err(ModelError::Weights { reason: b, .. }),
        ) if a != b => {
            return Err(ModelError::Weights { file: file.into(), reason: format!("{a}; {b}") });
        }
        (Err(e), _) | (Ok(_), Err(e)) => return Err(e),
    };
    let mut unexpected: Vec<String> =
        network.unexpected.into_iter().filter(|name| !is_trunk_entry(name)).collect();
    // The trunk's leftovers by the file's names (burn-store reports them renamed to ours).
    if let Some(trunk) = &model.semantic_model {
        unexpected.extend(loaded.unexpected.iter().map(|name| trunk.file_name(name)));
    }
    Ok(LoadReport { applied: network.applied + loaded.applied, unexpected })
}

/// Whether `name` is one of the semantic trunk's state-dict entries (`semantic_model.*`, after any
/// wrapper prefix).
fn is_trunk_entry(name: &str) -> bool {
    name.starts_with("semantic_model.") || name.contains(".semantic_model.")
}

/// The `semantic_model.*` entries of safetensors `bytes`, re-serialized on their own.
fn trunk_entries(bytes: &[u8], file: &str) -> Result<Vec<u8>, ModelError> {
    let error = |e: safetensors::SafeTensorError| ModelError::Weights {
        file: file.into(),
        reason: format!("not a safetensors file: {e}"),
    };
    let parsed = safetensors::SafeTensors::deserialize(bytes).map_err(error)?;
    let trunk = parsed.tensors().into_iter().filter(|(name, _)| is_trunk_entry(name));
    safetensors::serialize(trunk, None).map_err(error)
}

/// Loads safetensors `bytes` saved from PyTorch (float16 or float32) into `model`, its names
/// renamed by `file_to_ours`; errors name `file` and every tensor at fault by `to_file_name`, with
/// shapes in the file's (PyTorch's) layout.
pub(crate) fn load_safetensors(
    model: &mut impl ModuleSnapshot,
    bytes: Vec<u8>,
    file: &str,
    file_to_ours: &[(&str, &str)],
    to_file_name: impl Fn(&str) -> String,
) -> Result<LoadReport, ModelError> {
    let adapter = PyTorchToBurnAdapter.chain(FloatCastAdapter::to(DType::F32));
    let mut store = file_to_ours
        .iter()
        .fold(SafetensorsStore::from_bytes(Some(bytes)), |s, (from, to)| {
            s.with_key_remapping(*from, *to)
        })
        .with_from_adapter(adapter)
        .skip_enum_variants(true)
        .allow_partial(true)
        .validate(false);
    let result = model
        .load_from(&mut store)
        .map_err(|e| ModelError::Weights { file: file.into(), reason: e.to_string() })?;
    load_report(&result, file, to_file_name)
}

/// A tensor's shape in PyTorch's layout from burn's: burn-store's PyTorch adapter transposes the
/// `Linear` weights, the only 2-D tensors of these networks.
fn pytorch_layout(shape: &[usize]) -> Vec<usize> {
    if shape.len() == 2 { shape.iter().rev().copied().collect() } else { shape.to_vec() }
}

/// The report of a load whose `result` burn-store gave, or the error that names `file` and every
/// tensor at fault: missing, or of the wrong shape (in the file's layout). `name` turns our tensor
/// paths into the file's names.
fn load_report(
    result: &ApplyResult,
    file: &str,
    name: impl Fn(&str) -> String,
) -> Result<LoadReport, ModelError> {
    let mut problems = Vec::new();
    if !result.missing.is_empty() {
        let names: Vec<String> = result.missing.iter().map(|(p, _)| name(p)).collect();
        problems.push(format!("missing {} tensor(s): {}", names.len(), names.join(", ")));
    }
    for error in &result.errors {
        problems.push(match error {
            ApplyError::ShapeMismatch { path, expected, found } => format!(
                "tensor `{}` has shape {:?}, the network needs {:?}",
                name(path),
                pytorch_layout(found),
                pytorch_layout(expected)
            ),
            other => other.to_string(),
        });
    }
    if !problems.is_empty() {
        return Err(ModelError::Weights { file: file.into(), reason: problems.join("; ") });
    }
    Ok(LoadReport { applied: result.applied.len(), unexpected: result.unused.clone() })
}

/// Saves `model`'s weights as safetensors bytes under the authors' names (a semantic trunk under
/// `semantic_model.` and its own names).
pub fn save_weights(model: &SgrV2) -> Result<Vec<u8>, ModelError> {
    let (network, trunk) = model.without_trunk();
    let network = save_safetensors(&network, OURS_TO_AUTHORS)?;
    let Some(trunk) = trunk else { return Ok(network) };
    let trunk = trunk.save()?;
    let error = |e: safetensors::SafeTensorError| ModelError::Weights {
        file: "(saving)".into(),
        reason: e.to_string(),
    };
    let [network, trunk] = [&network, &trunk].map(|b| safetensors::SafeTensors::deserialize(b));
    let (network, trunk) = (network.map_err(error)?, trunk.map_err(error)?);
    let mut tensors = network.tensors();
    tensors.extend(trunk.tensors());
    tensors.sort_by(|a, b| a.0.cmp(&b.0));
    safetensors::serialize(tensors, None).map_err(error)
}

/// A dense-control network's weights as safetensors bytes, under our own tensor names (the authors
/// released no dense network to match).
pub fn save_dense_weights(model: &super::SgrV2Dense) -> Result<Vec<u8>, ModelError> {
    save_safetensors(model, &[])
}

/// Loads [`save_dense_weights`]'s bytes into `model`; errors name `file` and the tensors at fault.
pub fn load_dense_weights(
    model: &mut super::SgrV2Dense,
    bytes: Vec<u8>,
    file: &str,
) -> Result<LoadReport, ModelError> {
    load_safetensors(model, bytes, file, &[], str::to_string)
}

/// `module`'s tensors as safetensors bytes, in PyTorch's layout, named by `ours_to_file` (regex
/// renames applied in order), in a canonical order.
pub(crate) fn save_safetensors(
    module: &impl ModuleSnapshot,
    ours_to_file: &[(&str, &str)],
) -> Result<Vec<u8>, ModelError> {
    let error = |e: String| ModelError::Weights { file: "(saving)".into(), reason: e };
    let mut store = ours_to_file
        .iter()
        .fold(SafetensorsStore::from_bytes(None), |s, (from, to)| s.with_key_remapping(*from, *to))
        .with_to_adapter(BurnToPyTorchAdapter)
        .skip_enum_variants(true);
    module.save_into(&mut store).map_err(|e| error(e.to_string()))?;
    let bytes = store.get_bytes().map_err(|e| error(e.to_string()))?;
    canonical(&bytes).map_err(|e| error(e.to_string()))
}

/// The same tensors re-serialized without burn's metadata, whose keys come out in a different
/// order on every save; so equal weights give equal files (and sha256 sums).
fn canonical(bytes: &[u8]) -> Result<Vec<u8>, safetensors::SafeTensorError> {
    let parsed = safetensors::SafeTensors::deserialize(bytes)?;
    safetensors::serialize(parsed.tensors(), None)
}

/// Whether `bytes` look like safetensors: the JSON header's length, then `{`.
pub fn is_safetensors(bytes: &[u8]) -> bool {
    bytes.get(8) == Some(&b'{')
}

/// Loads weights from a file: safetensors, or a PyTorch checkpoint of the authors' (a `torch.save`d
/// state dict, or their training's `SGR_Agent.pt`), as [`load_weights`] does.
#[cfg(not(target_arch = "wasm32"))]
pub fn load_weights_file(
    model: &mut SgrV2,
    path: &std::path::Path,
) -> Result<LoadReport, ModelError> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path)
        .map_err(|e| ModelError::Weights { file: shown.clone(), reason: e.to_string() })?;
    load_weights(model, bytes, &shown)
}

/// Saves weights to a safetensors file.
#[cfg(not(target_arch = "wasm32"))]
pub fn save_weights_file(model: &SgrV2, path: &std::path::Path) -> Result<(), ModelError> {
    let error = |reason: String| ModelError::Weights { file: path.display().to_string(), reason };
    let bytes = save_weights(model).map_err(|e| match e {
        ModelError::Weights { reason, .. } => error(reason),
        other => other,
    })?;
    std::fs::write(path, bytes).map_err(|e| error(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::SgrV2Config;
    use crate::model::semantic::SemanticEncoder;
    use burn::prelude::*;

    #[test]
    fn a_network_with_a_semantic_trunk_saves_and_loads_back_whole() {
        let device = Device::flex();
        let config = SgrV2Config::tiny().with_semantic(SemanticEncoder::MobileNetV2 { layer: 6 });
        let bytes = save_weights(&config.init(&device)).unwrap();
        let file = safetensors::SafeTensors::deserialize(&bytes).unwrap();
        for name in [
            "semantic_model.features.4.conv.0.0.weight",
            "semantic_model.features.6.conv.3.running_var",
            "downsample_layer_list.0.conv2d.weight",
            "point_network.encoder.encoder.0.0.convs.0.0.weight",
        ] {
            assert!(file.names().contains(&name), "{name}");
        }
        let mut other = config.init(&device);
        let report = load_weights(&mut other, bytes.clone(), "m.safetensors").unwrap();
        assert!(report.unexpected.is_empty(), "{:?}", report.unexpected);
        assert_eq!(save_weights(&other).unwrap(), bytes);
        // A file without the trunk names the trunk's tensors it lacks.
        let error = load_weights(
            &mut other,
            save_weights(&SgrV2Config::tiny().with_semantic_features().init(&device)).unwrap(),
            "plain.safetensors",
        );
        let error = error.unwrap_err().to_string();
        assert!(error.contains("semantic_model.features.0.0.weight"), "{error}");
    }

    #[test]
    fn the_name_tables_compile_and_invert_each_other() {
        let theirs = Renames::new(AUTHORS_TO_OURS);
        assert_eq!(theirs.compiled_len(), AUTHORS_TO_OURS.len());
        assert_eq!(TO_AUTHORS.compiled_len(), OURS_TO_AUTHORS.len());
        for name in [
            "point_network.encoder.encoder.0.0.convs.0.0.bias",
            "point_network.encoder.encoder.1.0.skipconv.0.weight",
            "point_network.encoder.encoder.2.3.convs.convs.0.1.running_var",
            "point_network.decoder.decoder.1.0.convs.1.1.weight",
            "point_network.head.head.0.0.weight",
            "f_rot_attention2.linear.bias",
            "downsample_layer_list.0.conv2d.weight",
        ] {
            let ours = theirs.apply(&format!("_sgr_net.module.{name}"));
            // burn-store's adapters rename BatchNorm's weight / bias; the tables leave them alone.
            assert_eq!(to_authors_name(&ours), name, "via {ours}");
        }
    }
}

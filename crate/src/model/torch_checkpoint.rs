//! The authors' PyTorch checkpoints, read natively by burn-store's PyTorch reader: a state dict saved
//! with `torch.save` (`.pth`), or the checkpoint their training writes (`weights/<step>/SGR_Agent.pt`:
//! the network under `model_state`, its names prefixed `_sgr_net.module.`, beside the optimizer's and
//! the scheduler's states; tensors saved from `cuda:0`, a location the reader ignores). Names map to
//! ours through the same table as safetensors files (`weights::AUTHORS_TO_OURS`).

use super::weights::{AUTHORS_TO_OURS, LoadReport, load_report, pytorch_layout, to_authors_name};
use super::{ModelError, SgrV2};
use burn::store::{ModuleSnapshot, PytorchStore};
use std::path::Path;

/// Where the authors' training checkpoint keeps the network's state dict.
pub const MODEL_STATE: &str = "model_state";

/// Loads a PyTorch checkpoint at `path` into `model`: the authors' training checkpoint (its
/// `model_state`) or a plain state dict. Fails, naming the file and every tensor at fault, when the
/// file is not a PyTorch checkpoint, lacks one of the network's tensors or holds one of the wrong
/// shape.
pub fn load_torch_file(model: &mut SgrV2, path: &Path) -> Result<LoadReport, ModelError> {
    let file = path.display().to_string();
    if model.semantic_model.is_some() {
        // NOTE: the trunk's float16 tensors (CLIP's, as the authors' module holds them) need a cast
        // that burn-store's PyTorch reader does not offer, and no fixture here holds a semantic
        // checkpoint in PyTorch's format; such weights load from safetensors.
        return Err(ModelError::Weights {
            file,
            reason: "a network with a semantic trunk loads from safetensors (`semantic_model.*` \
                     under the authors' names), not yet from a PyTorch checkpoint"
                .into(),
        });
    }
    // A plain state dict has no `model_state`; the training checkpoint has nothing else usable.
    let result = match apply(model, path, Some(MODEL_STATE)) {
        Ok(result) => result,
        Err(nested) => apply(model, path, None).map_err(|plain| ModelError::Weights {
            file: file.clone(),
            reason: format!(
                "not a PyTorch checkpoint of the network: as a state dict, {plain}; as a \
                 training checkpoint (`{MODEL_STATE}`), {nested}"
            ),
        })?,
    };
    load_report(&result, &file, to_authors_name, pytorch_layout)
}

/// One attempt at reading `path` (below `key`, when given) into `model`.
fn apply(
    model: &mut SgrV2,
    path: &Path,
    key: Option<&str>,
) -> Result<burn::store::ApplyResult, String> {
    let store = AUTHORS_TO_OURS
        .iter()
        .fold(PytorchStore::from_file(path), |s, (from, to)| s.with_key_remapping(*from, *to));
    let mut store = match key {
        Some(key) => store.with_top_level_key(key),
        None => store,
    }
    .skip_enum_variants(true)
    .map_indices_contiguous(false)
    .allow_partial(true)
    .validate(false);
    let result = model.load_from(&mut store).map_err(|e| e.to_string())?;
    if result.applied.is_empty() {
        return Err(format!(
            "none of the network's tensors is in it ({} missing)",
            result.missing.len()
        ));
    }
    Ok(result)
}

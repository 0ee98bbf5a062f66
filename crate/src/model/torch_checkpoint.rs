//! PyTorch checkpoints, read from bytes (natively and in the page alike): the authors' state dict
//! saved with `torch.save` (`.pth`, the zip format of PyTorch 1.6 on; torchvision's older weights
//! are in the legacy format, which is read too), or the checkpoint their training writes
//! (`weights/<step>/SGR_Agent.pt`: the network under `model_state`, its names prefixed
//! `_sgr_net.module.`, beside the optimizer's and the scheduler's states; tensors saved from
//! `cuda:0`, a location that does not matter here). The zip's `data.pkl` is read as data
//! ([`super::torch_pickle`]), every tensor of the state dict is cut from its storage and the lot
//! re-serialized as safetensors, which then loads through the one weights loader
//! ([`super::weights::load_weights`]: the same names, float16 or float32, the semantic trunk's
//! `semantic_model.*` entries, the same messages).
//!
//! NOTE: burn-store has a PyTorch reader, but it reads from a path only (pytorch-reader 0.22's
//! `from_reader` takes plain pickles, "a checkpoint with tensors must be loaded from a file"), and a
//! page has the dropped file's bytes, not a path; one reader from bytes serves both.

use super::ModelError;
use super::torch_pickle::{StorageType, TensorRef, Value, read_pickle, read_pickle_at};
use safetensors::Dtype;
use safetensors::tensor::TensorView;
use std::collections::BTreeMap;
use std::io::{Cursor, Read};

/// Where the authors' training checkpoint keeps the network's state dict.
pub const MODEL_STATE: &str = "model_state";

/// The most one zip entry may expand to (a storage of XL's largest tensor is a few MB; a damaged
/// or hostile file must not take the page's memory).
const MAX_ENTRY_BYTES: u64 = 512 << 20;

/// The magic number that opens PyTorch's legacy format (`torch.save` before PyTorch 1.6), as the
/// first pickle holds it: `LONG1` of 10 bytes.
const LEGACY_MAGIC: [u8; 14] =
    [0x80, 0x02, 0x8a, 0x0a, 0x6c, 0xfc, 0x9c, 0x46, 0xf9, 0x20, 0x6a, 0xa8, 0x50, 0x19];

/// Whether `bytes` look like a PyTorch checkpoint: the zip `torch.save` writes since PyTorch 1.6,
/// or its legacy format (torchvision's older weights, MobileNetV2's among them).
pub fn is_torch_checkpoint(bytes: &[u8]) -> bool {
    bytes.starts_with(b"PK\x03\x04") || bytes.starts_with(&LEGACY_MAGIC)
}

fn error(file: &str, reason: impl Into<String>) -> ModelError {
    ModelError::Weights { file: file.into(), reason: reason.into() }
}

/// Where a checkpoint keeps its storages: the zip's `<archive>/data/<key>` entries, or, in the
/// legacy format, back to back after the pickles.
enum Storages<'a> {
    Zip { zip: zip::ZipArchive<Cursor<&'a [u8]>>, archive: String },
    Legacy(BTreeMap<String, &'a [u8]>),
}

impl Storages<'_> {
    fn get(&mut self, key: &str, file: &str) -> Result<Vec<u8>, ModelError> {
        match self {
            Self::Zip { zip, archive } => read_entry(zip, &format!("{archive}data/{key}"), file),
            Self::Legacy(map) => map
                .get(key)
                .map(|b| b.to_vec())
                .ok_or_else(|| error(file, format!("storage `{key}` is not in the file"))),
        }
    }
}

fn read_entry(
    zip: &mut zip::ZipArchive<Cursor<&[u8]>>,
    name: &str,
    file: &str,
) -> Result<Vec<u8>, ModelError> {
    let entry = zip.by_name(name).map_err(|e| error(file, format!("`{name}`: {e}")))?;
    let mut out = Vec::new();
    entry
        .take(MAX_ENTRY_BYTES + 1)
        .read_to_end(&mut out)
        .map_err(|e| error(file, format!("`{name}`: {e}")))?;
    if out.len() as u64 > MAX_ENTRY_BYTES {
        return Err(error(file, format!("`{name}` expands past {MAX_ENTRY_BYTES} bytes")));
    }
    Ok(out)
}

/// The zip checkpoint `bytes`: its pickle's value and its storages.
fn open_zip<'a>(bytes: &'a [u8], file: &str) -> Result<(Value, Storages<'a>), ModelError> {
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes)).map_err(|e| {
        error(file, format!("not a PyTorch checkpoint (the zip torch.save writes): {e}"))
    })?;
    let names: Vec<String> = (0..zip.len())
        .filter_map(|i| Some(zip.by_index(i).ok()?.name().ok()?.into_owned()))
        .collect();
    let pickle_name = names
        .into_iter()
        .find(|n| n.ends_with("data.pkl") && n.matches('/').count() <= 1)
        .ok_or_else(|| error(file, "a zip without `data.pkl`: not a PyTorch checkpoint"))?;
    let archive = pickle_name.trim_end_matches("data.pkl").to_string();
    let root = read_pickle(&read_entry(&mut zip, &pickle_name, file)?)
        .map_err(|e| error(file, format!("`{pickle_name}`: {e}")))?;
    Ok((root, Storages::Zip { zip, archive }))
}

/// The legacy checkpoint `bytes`: the magic number, the protocol version and the system's
/// information (three pickles), the main pickle, the list of storage keys (a pickle), then for
/// each key its element count (`i64`) and its bytes.
fn open_legacy<'a>(bytes: &'a [u8], file: &str) -> Result<(Value, Storages<'a>), ModelError> {
    let pickle = |at: usize, what: &str| {
        read_pickle_at(bytes, at).map_err(|e| error(file, format!("{what} (legacy format): {e}")))
    };
    let (_, at) = pickle(0, "its magic number")?;
    let (_, at) = pickle(at, "its protocol version")?;
    let (_, at) = pickle(at, "its system information")?;
    let (root, at) = pickle(at, "its state")?;
    let (keys, mut at) = pickle(at, "its storage keys")?;
    let Value::List(keys) = keys else {
        return Err(error(file, "its storage keys are not a list (legacy format)"));
    };
    let mut dtypes = BTreeMap::new();
    collect_storages(&root, &mut dtypes);
    let mut map = BTreeMap::new();
    for key in keys {
        let Value::Str(key) = key else {
            return Err(error(file, "a storage key that is not a string (legacy format)"));
        };
        let size = dtypes.get(&key).map_or(1, |t: &StorageType| t.size());
        let count = bytes
            .get(at..at + 8)
            .and_then(|b| <[u8; 8]>::try_from(b).ok())
            .map(u64::from_le_bytes)
            .ok_or_else(|| error(file, format!("storage `{key}`: truncated")))?;
        let start = at + 8;
        let end = usize::try_from(count)
            .ok()
            .and_then(|n| n.checked_mul(size))
            .and_then(|n| n.checked_add(start))
            .filter(|&end| end <= bytes.len())
            .ok_or_else(|| error(file, format!("storage `{key}`: truncated")))?;
        map.insert(key, &bytes[start..end]);
        at = end;
    }
    Ok((root, Storages::Legacy(map)))
}

/// The element type of every storage the tensors below `value` view.
fn collect_storages(value: &Value, into: &mut BTreeMap<String, StorageType>) {
    match value {
        Value::Tensor(t) => {
            into.insert(t.key.clone(), t.dtype);
        }
        Value::Tuple(items) | Value::List(items) => {
            items.iter().for_each(|v| collect_storages(v, into));
        }
        Value::Dict(items) => items.iter().for_each(|(_, v)| collect_storages(v, into)),
        Value::Object(_, args) => collect_storages(args, into),
        _ => {}
    }
}

/// The state dict of a PyTorch checkpoint's `bytes` as safetensors bytes, under the checkpoint's own
/// names (the authors' training checkpoint: its `model_state`). Fails, naming `file`, when the bytes
/// are not a checkpoint `torch.save` writes, when its pickle or a storage is damaged, or when it
/// holds no tensors.
pub fn torch_to_safetensors(bytes: &[u8], file: &str) -> Result<Vec<u8>, ModelError> {
    let (root, mut storages) = if bytes.starts_with(&LEGACY_MAGIC) {
        open_legacy(bytes, file)?
    } else {
        open_zip(bytes, file)?
    };
    let dict = [MODEL_STATE, "state_dict"]
        .iter()
        .filter_map(|k| root.get(k))
        .find(|v| matches!(v, Value::Dict(_)))
        .unwrap_or(&root);
    let Value::Dict(items) = dict else {
        return Err(error(file, "its pickle holds no state dict (a dict of tensors)"));
    };
    let mut loaded: BTreeMap<String, Vec<u8>> = BTreeMap::new();
    let mut tensors: Vec<(String, StorageType, Vec<usize>, Vec<u8>)> = Vec::new();
    for (key, value) in items {
        let (Value::Str(name), Value::Tensor(t)) = (key, value) else { continue };
        if !loaded.contains_key(&t.key) {
            let data = storages.get(&t.key, file)?;
            loaded.insert(t.key.clone(), data);
        }
        let data = view_bytes(t, &loaded[&t.key])
            .map_err(|reason| error(file, format!("tensor `{name}`: {reason}")))?;
        tensors.push((name.clone(), t.dtype, t.shape.clone(), data));
    }
    if tensors.is_empty() {
        return Err(error(file, "its state dict holds no tensors"));
    }
    let views = tensors
        .iter()
        .map(|(name, dtype, shape, data)| {
            TensorView::new(safetensors_dtype(*dtype), shape.clone(), data)
                .map(|view| (name.clone(), view))
                .map_err(|e| error(file, format!("tensor `{name}`: {e}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    safetensors::serialize(views, None).map_err(|e| error(file, e.to_string()))
}

fn safetensors_dtype(t: StorageType) -> Dtype {
    match t {
        StorageType::F32 => Dtype::F32,
        StorageType::F16 => Dtype::F16,
        StorageType::BF16 => Dtype::BF16,
        StorageType::F64 => Dtype::F64,
        StorageType::I64 => Dtype::I64,
        StorageType::I32 => Dtype::I32,
        StorageType::I16 => Dtype::I16,
        StorageType::I8 => Dtype::I8,
        StorageType::U8 => Dtype::U8,
        StorageType::Bool => Dtype::BOOL,
    }
}

/// The bytes of the view `t` of `storage`, in row-major order (a strided view gathered).
fn view_bytes(t: &TensorRef, storage: &[u8]) -> Result<Vec<u8>, String> {
    let size = t.dtype.size();
    let count: usize = t.shape.iter().product();
    if count == 0 {
        return Ok(Vec::new());
    }
    // The last element the view reaches must lie in the storage.
    let last = t
        .shape
        .iter()
        .zip(&t.stride)
        .try_fold(t.offset, |acc, (&n, &s)| acc.checked_add((n - 1).checked_mul(s)?))
        .ok_or("its size and stride overflow")?;
    let elements = storage.len() / size;
    if last >= elements {
        return Err(format!(
            "its view reaches element {last} of a storage of {elements} (truncated or damaged)"
        ));
    }
    let mut out = Vec::with_capacity(count * size);
    let mut index = vec![0usize; t.shape.len()];
    for _ in 0..count {
        let element = t.offset + index.iter().zip(&t.stride).map(|(i, s)| i * s).sum::<usize>();
        out.extend_from_slice(&storage[element * size..(element + 1) * size]);
        for axis in (0..index.len()).rev() {
            index[axis] += 1;
            if index[axis] < t.shape[axis] {
                break;
            }
            index[axis] = 0;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(offset: usize, shape: &[usize], stride: &[usize]) -> TensorRef {
        TensorRef {
            dtype: StorageType::U8,
            key: "0".into(),
            offset,
            shape: shape.to_vec(),
            stride: stride.to_vec(),
        }
    }

    #[test]
    fn a_strided_view_is_gathered_in_row_major_order() {
        let storage: Vec<u8> = (0..12).collect();
        // A transposed 3 x 2 view of the 2 x 3 block at offset 1.
        assert_eq!(view_bytes(&view(1, &[3, 2], &[1, 3]), &storage).unwrap(), [1, 4, 2, 5, 3, 6]);
        assert_eq!(view_bytes(&view(2, &[2, 2], &[2, 1]), &storage).unwrap(), [2, 3, 4, 5]);
        assert!(view_bytes(&view(11, &[2], &[1]), &storage).unwrap_err().contains("element 12"));
    }

    #[test]
    fn bytes_that_are_not_a_torch_zip_are_named_as_such() {
        let e = torch_to_safetensors(b"not a checkpoint", "x.pth").unwrap_err().to_string();
        assert!(e.contains("x.pth") && e.contains("not a PyTorch checkpoint"), "{e}");
    }
}

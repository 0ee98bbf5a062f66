//! Named arrays in safetensors files, for the parity tool (`sgrv2 forward`) and its tests: read f32 /
//! int arrays by name (an optional prefix such as `input.` is tolerated), write f32 arrays.

use super::ModelError;
use safetensors::{Dtype, SafeTensors, tensor::TensorView};

/// An array read from a file: its shape and values.
#[derive(Clone, Debug, PartialEq)]
pub struct Array<T> {
    /// Dimensions.
    pub shape: Vec<usize>,
    /// Row-major values.
    pub values: Vec<T>,
}

/// A parsed safetensors file.
pub struct TensorFile<'a> {
    file: String,
    tensors: SafeTensors<'a>,
}

fn error(file: &str, reason: String) -> ModelError {
    ModelError::Weights { file: file.into(), reason }
}

impl<'a> TensorFile<'a> {
    /// Parses `bytes`; `file` names it in errors.
    pub fn parse(bytes: &'a [u8], file: &str) -> Result<Self, ModelError> {
        let tensors = SafeTensors::deserialize(bytes)
            .map_err(|e| error(file, format!("not a safetensors file: {e}")))?;
        Ok(Self { file: file.into(), tensors })
    }

    /// The tensor names in the file.
    pub fn names(&self) -> Vec<String> {
        self.tensors.names().into_iter().map(str::to_string).collect()
    }

    fn view(&self, name: &str, prefixes: &[&str]) -> Option<TensorView<'_>> {
        std::iter::once(String::new())
            .chain(prefixes.iter().map(|p| p.to_string()))
            .find_map(|p| self.tensors.tensor(&format!("{p}{name}")).ok())
    }

    /// The float array `name` (or `<prefix>name`), as f32 (f64 is converted).
    pub fn floats(&self, name: &str, prefixes: &[&str]) -> Result<Option<Array<f32>>, ModelError> {
        let Some(view) = self.view(name, prefixes) else {
            return Ok(None);
        };
        let bytes = view.data();
        let values: Vec<f32> = match view.dtype() {
            Dtype::F32 => bytes
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect(),
            Dtype::F64 => bytes
                .chunks_exact(8)
                .map(|b| {
                    f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]) as f32
                })
                .collect(),
            other => {
                return Err(error(
                    &self.file,
                    format!("tensor `{name}` is {other:?}, expected F32"),
                ));
            }
        };
        Ok(Some(Array { shape: view.shape().to_vec(), values }))
    }

    /// The integer array `name`, as i64 (i32 and i64 are read).
    pub fn ints(&self, name: &str) -> Result<Option<Array<i64>>, ModelError> {
        let Some(view) = self.view(name, &[]) else {
            return Ok(None);
        };
        let bytes = view.data();
        let values: Vec<i64> = match view.dtype() {
            Dtype::I32 => bytes
                .chunks_exact(4)
                .map(|b| i64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])))
                .collect(),
            Dtype::I64 => bytes
                .chunks_exact(8)
                .map(|b| i64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]))
                .collect(),
            other => {
                return Err(error(
                    &self.file,
                    format!("tensor `{name}` is {other:?}, expected I32"),
                ));
            }
        };
        Ok(Some(Array { shape: view.shape().to_vec(), values }))
    }
}

/// Writes named f32 arrays as a safetensors file.
pub fn write_floats(arrays: &[(String, Array<f32>)]) -> Result<Vec<u8>, ModelError> {
    let bytes: Vec<(String, Vec<u8>, Vec<usize>)> = arrays
        .iter()
        .map(|(name, a)| {
            (name.clone(), a.values.iter().flat_map(|v| v.to_le_bytes()).collect(), a.shape.clone())
        })
        .collect();
    let views = bytes
        .iter()
        .map(|(name, data, shape)| {
            TensorView::new(Dtype::F32, shape.clone(), data).map(|v| (name.clone(), v))
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| error("(writing tensors)", e.to_string()))?;
    safetensors::serialize(views, None).map_err(|e| error("(writing tensors)", e.to_string()))
}

/// Reads a tensor back as an array (a synchronous read: native backends only).
///
/// # Shapes
/// `tensor: [d_0, ..]` -> `shape = [d_0, ..]`, values row-major.
pub fn to_array<const D: usize>(
    tensor: burn::prelude::Tensor<D>,
) -> Result<Array<f32>, ModelError> {
    let shape = tensor.dims().to_vec();
    let values = tensor
        .into_data()
        .try_into_vec_as::<f32>()
        .map_err(|e| error("(reading a tensor)", format!("{e:?}")))?;
    Ok(Array { shape, values })
}

/// The network's outputs under the parity tool's names (`translation`, `rotation_probs`, ...).
///
/// # Shapes
/// As [`super::SgrV2Output`]'s fields (`translation [B, 3]`, ..., `point_weights_* [B, N]`).
pub fn output_arrays(out: &super::SgrV2Output) -> Result<Vec<(String, Array<f32>)>, ModelError> {
    Ok(vec![
        ("translation".into(), to_array(out.translation.clone())?),
        ("rotation_probs".into(), to_array(out.rotation_probs.clone())?),
        ("gripper_probs".into(), to_array(out.gripper_probs.clone())?),
        ("collision_probs".into(), to_array(out.collision_probs.clone())?),
        ("point_targets".into(), to_array(out.point_targets.clone())?),
        ("point_weights_translation".into(), to_array(out.point_weights_translation.clone())?),
        ("point_weights_rotation".into(), to_array(out.point_weights_rotation.clone())?),
        ("point_weights_gripper".into(), to_array(out.point_weights_gripper.clone())?),
        ("point_weights_collision".into(), to_array(out.point_weights_collision.clone())?),
    ])
}

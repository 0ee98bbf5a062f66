//! `low_dim_obs.pkl`, read as data only: a pickle is never executed.
//!
//! RLBench pickles an `rlbench.demo.Demo` whose `_observations` is a list of
//! `rlbench.backend.observation.Observation` objects holding numpy arrays. serde-pickle, told to keep
//! restore state and to replace unresolvable globals, turns each object into the dict of its attributes
//! and each numpy array into its reconstruct state `(version, shape, dtype, fortran, raw bytes)`; the
//! dtype is sometimes only its state (byte order, no name), so the item size is inferred from the byte
//! count. Numpy scalars arrive as `(dtype, raw bytes)`.

use crate::data::DataError;
use serde_pickle::{DeOptions, HashableValue, Value};
use std::collections::BTreeMap;

/// One camera's calibration in one frame, from `misc`.
#[derive(Clone, Debug, PartialEq)]
pub struct LowDimCamera {
    /// Camera-to-world, row-major.
    pub extrinsics: [[f64; 4]; 4],
    /// Pinhole matrix, row-major (RLBench: negative focal lengths).
    pub intrinsics: [[f64; 3]; 3],
    /// Near distance of the depth encoding.
    pub near: f64,
    /// Far distance of the depth encoding.
    pub far: f64,
}

/// The low-dimensional part of one RLBench observation.
#[derive(Clone, Debug, PartialEq)]
pub struct LowDimObservation {
    /// `[x, y, z, qx, qy, qz, qw]`.
    pub gripper_pose: [f64; 7],
    /// 1.0 open, 0.0 closed.
    pub gripper_open: f64,
    /// Finger joints.
    pub gripper_joint_positions: [f64; 2],
    /// Arm joints.
    pub joint_positions: Vec<f64>,
    /// Arm joint velocities.
    pub joint_velocities: Vec<f64>,
    /// The planner flag; `None` in old pickles that lack it.
    pub ignore_collisions: Option<bool>,
    /// Task-specific state.
    pub task_low_dim_state: Vec<f64>,
    /// Calibration by camera name (`front`, `wrist`, ...), for every camera `misc` describes.
    pub cameras: BTreeMap<String, LowDimCamera>,
}

/// Parses a `low_dim_obs.pkl`; `file` names it in errors.
pub fn parse_low_dim(bytes: &[u8], file: &str) -> Result<Vec<LowDimObservation>, DataError> {
    let options = DeOptions::new().keep_restore_state().replace_unresolved_globals();
    let value = serde_pickle::value_from_slice(bytes, options)
        .map_err(|e| DataError::Pickle { file: file.into(), reason: e.to_string() })?;
    let observations = match &value {
        Value::Dict(_) => match get(&value, "_observations") {
            Some(Value::List(list)) => list,
            Some(other) => {
                return Err(field_error(file, "_observations", "a list", other));
            }
            None => {
                return Err(DataError::Field {
                    file: file.into(),
                    field: "_observations".into(),
                    reason: "missing: this is not a pickled rlbench.demo.Demo".into(),
                });
            }
        },
        Value::List(list) => list,
        other => return Err(field_error(file, "(top level)", "an RLBench Demo", other)),
    };
    if observations.is_empty() {
        return Err(DataError::Field {
            file: file.into(),
            field: "_observations".into(),
            reason: "the demo has no observations".into(),
        });
    }
    observations
        .iter()
        .enumerate()
        .map(|(i, obs)| {
            parse_observation(obs, &Context { file, prefix: format!("_observations[{i}]") })
        })
        .collect()
}

/// Parses `variation_number.pkl` (a pickled integer).
pub fn parse_variation_number(bytes: &[u8], file: &str) -> Result<u32, DataError> {
    let options = DeOptions::new().replace_unresolved_globals();
    let value = serde_pickle::value_from_slice(bytes, options)
        .map_err(|e| DataError::Pickle { file: file.into(), reason: e.to_string() })?;
    match value {
        Value::I64(v) if (0..=i64::from(u32::MAX)).contains(&v) => Ok(v as u32),
        other => Err(field_error(file, "variation_number", "a non-negative integer", &other)),
    }
}

struct Context<'a> {
    file: &'a str,
    prefix: String,
}

impl Context<'_> {
    fn error(&self, field: &str, reason: impl Into<String>) -> DataError {
        DataError::Field {
            file: self.file.into(),
            field: if field.is_empty() {
                self.prefix.clone()
            } else {
                format!("{}.{field}", self.prefix)
            },
            reason: reason.into(),
        }
    }

    fn required<'v>(&self, obj: &'v Value, field: &str) -> Result<&'v Value, DataError> {
        get(obj, field).ok_or_else(|| self.error(field, "missing"))
    }

    fn array<const N: usize>(&self, obj: &Value, field: &str) -> Result<[f64; N], DataError> {
        let v = self.vector(obj, field)?;
        v.as_slice()
            .try_into()
            .map_err(|_| self.error(field, format!("has {} values, expected {N}", v.len())))
    }

    fn vector(&self, obj: &Value, field: &str) -> Result<Vec<f64>, DataError> {
        let value = self.required(obj, field)?;
        numbers(value).map_err(|reason| self.error(field, reason))
    }

    fn matrix<const R: usize, const C: usize>(
        &self,
        obj: &Value,
        field: &str,
    ) -> Result<[[f64; C]; R], DataError> {
        let v = self.vector(obj, field)?;
        if v.len() != R * C {
            return Err(self.error(field, format!("has {} values, expected {R} x {C}", v.len())));
        }
        Ok(std::array::from_fn(|r| std::array::from_fn(|c| v[r * C + c])))
    }

    fn scalar(&self, obj: &Value, field: &str) -> Result<f64, DataError> {
        match self.vector(obj, field)?.as_slice() {
            [x] => Ok(*x),
            other => Err(self.error(field, format!("has {} values, expected 1", other.len()))),
        }
    }

    fn finite(&self, field: &str, value: f64) -> Result<f64, DataError> {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(self.error(field, format!("is {value}, not a finite number")))
        }
    }
}

fn parse_observation(obs: &Value, cx: &Context) -> Result<LowDimObservation, DataError> {
    if !matches!(obs, Value::Dict(_)) {
        return Err(cx.error("", format!("expected an Observation, found {}", describe(obs))));
    }
    let misc = cx.required(obs, "misc")?;
    let Value::Dict(entries) = misc else {
        return Err(cx.error("misc", format!("expected a dict, found {}", describe(misc))));
    };
    let mut cameras = BTreeMap::new();
    for key in entries.keys() {
        let HashableValue::String(key) = key else {
            continue;
        };
        let Some(name) = key.strip_suffix("_camera_extrinsics") else {
            continue;
        };
        let field = |suffix: &str| format!("{name}_camera_{suffix}");
        let mcx = Context { file: cx.file, prefix: format!("{}.misc", cx.prefix) };
        let near = mcx.finite(&field("near"), mcx.scalar(misc, &field("near"))?)?;
        let far = mcx.finite(&field("far"), mcx.scalar(misc, &field("far"))?)?;
        if far <= near {
            return Err(mcx.error(&field("far"), format!("is {far}, not beyond near = {near}")));
        }
        let camera = LowDimCamera {
            extrinsics: mcx.matrix::<4, 4>(misc, &field("extrinsics"))?,
            intrinsics: mcx.matrix::<3, 3>(misc, &field("intrinsics"))?,
            near,
            far,
        };
        for (what, values) in [
            ("extrinsics", camera.extrinsics.iter().flatten().copied().collect::<Vec<_>>()),
            ("intrinsics", camera.intrinsics.iter().flatten().copied().collect()),
        ] {
            if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
                return Err(mcx.error(&field(what), format!("holds {bad}, not a finite number")));
            }
        }
        cameras.insert(name.to_string(), camera);
    }
    let ignore_collisions = match get(obs, "ignore_collisions") {
        None | Some(Value::None) => None,
        Some(_) => Some(cx.scalar(obs, "ignore_collisions")? > 0.5),
    };
    let task_low_dim_state = match get(obs, "task_low_dim_state") {
        None | Some(Value::None) => Vec::new(),
        Some(_) => cx.vector(obs, "task_low_dim_state")?,
    };
    let gripper_pose: [f64; 7] = cx.array(obs, "gripper_pose")?;
    if let Some(bad) = gripper_pose.iter().find(|v| !v.is_finite()) {
        return Err(cx.error("gripper_pose", format!("holds {bad}, not a finite number")));
    }
    Ok(LowDimObservation {
        gripper_pose,
        gripper_open: cx.finite("gripper_open", cx.scalar(obs, "gripper_open")?)?,
        gripper_joint_positions: cx.array(obs, "gripper_joint_positions")?,
        joint_positions: cx.vector(obs, "joint_positions")?,
        joint_velocities: cx.vector(obs, "joint_velocities")?,
        ignore_collisions,
        task_low_dim_state,
        cameras,
    })
}

fn get<'v>(obj: &'v Value, key: &str) -> Option<&'v Value> {
    match obj {
        Value::Dict(map) => map.get(&HashableValue::String(key.to_string())),
        _ => None,
    }
}

fn field_error(file: &str, field: &str, expected: &str, found: &Value) -> DataError {
    DataError::Field {
        file: file.into(),
        field: field.into(),
        reason: format!("expected {expected}, found {}", describe(found)),
    }
}

/// A short description of a value's type for messages.
fn describe(v: &Value) -> String {
    match v {
        Value::None => "None".into(),
        Value::Bool(b) => format!("bool {b}"),
        Value::I64(i) => format!("int {i}"),
        Value::Int(_) => "a big int".into(),
        Value::F64(f) => format!("float {f}"),
        Value::Bytes(b) => format!("{} bytes", b.len()),
        Value::String(s) => format!("string {:?}", s.chars().take(40).collect::<String>()),
        Value::List(l) => format!("a list of {}", l.len()),
        Value::Tuple(t) => format!("a tuple of {}", t.len()),
        Value::Set(_) | Value::FrozenSet(_) => "a set".into(),
        Value::Dict(d) => format!("a dict of {}", d.len()),
    }
}

/// The numbers in a Python number, bool, list / tuple of numbers, numpy array or numpy scalar.
fn numbers(v: &Value) -> Result<Vec<f64>, String> {
    match v {
        Value::F64(x) => Ok(vec![*x]),
        Value::I64(x) => Ok(vec![*x as f64]),
        Value::Bool(b) => Ok(vec![f64::from(u8::from(*b))]),
        Value::List(items) => items.iter().map(scalar_number).collect(),
        // numpy array reconstruct state: (version, shape, dtype, is_fortran, raw data).
        Value::Tuple(t) if t.len() == 5 && matches!(t[1], Value::Tuple(_) | Value::List(_)) => {
            let shape = numbers(&t[1])?;
            let count = shape.iter().try_fold(1usize, |n, &d| {
                if d >= 0.0 && d.fract() == 0.0 { n.checked_mul(d as usize) } else { None }
            });
            let count = count.ok_or_else(|| format!("has an invalid numpy shape {shape:?}"))?;
            if matches!(t[3], Value::Bool(true)) && shape.len() > 1 {
                return Err("is a Fortran-ordered numpy array (not written by RLBench)".into());
            }
            match &t[4] {
                Value::Bytes(raw) => decode_raw(raw, count, &t[2]),
                Value::List(items) if items.len() == count => {
                    items.iter().map(scalar_number).collect()
                }
                other => Err(format!("has numpy data {}, expected raw bytes", describe(other))),
            }
        }
        // numpy scalar: (dtype, raw bytes).
        Value::Tuple(t) if t.len() == 2 && matches!(t[1], Value::Bytes(_)) => match &t[1] {
            Value::Bytes(raw) => decode_raw(raw, 1, &t[0]),
            _ => Err("is not a numpy scalar".into()),
        },
        Value::Tuple(items) => items.iter().map(scalar_number).collect(),
        other => Err(format!("expected numbers, found {}", describe(other))),
    }
}

fn scalar_number(v: &Value) -> Result<f64, String> {
    match v {
        Value::F64(x) => Ok(*x),
        Value::I64(x) => Ok(*x as f64),
        Value::Bool(b) => Ok(f64::from(u8::from(*b))),
        other => Err(format!("expected a number, found {}", describe(other))),
    }
}

/// The element type of a numpy dtype as far as the pickle tells it.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Float,
    Int,
    Unsigned,
    Bool,
    Unknown,
}

/// Reads the dtype: `(name, align, copy)` before its BUILD, or its state `(version, endian, ...)` after.
fn dtype(v: &Value) -> (Kind, bool) {
    let Value::Tuple(t) = v else {
        return (Kind::Unknown, false);
    };
    match t.first() {
        Some(Value::String(name)) => {
            let big = name.starts_with('>');
            let kind = match name.trim_start_matches(['<', '>', '=', '|']).chars().next() {
                Some('f') => Kind::Float,
                Some('i') => Kind::Int,
                Some('u') => Kind::Unsigned,
                Some('b' | '?') => Kind::Bool,
                _ => Kind::Unknown,
            };
            (kind, big)
        }
        Some(Value::I64(_)) => {
            let big = matches!(t.get(1), Some(Value::String(e)) if e == ">");
            (Kind::Unknown, big)
        }
        _ => (Kind::Unknown, false),
    }
}

fn decode_raw(raw: &[u8], count: usize, dtype_value: &Value) -> Result<Vec<f64>, String> {
    if count == 0 {
        return Ok(Vec::new());
    }
    if raw.len() < count || !raw.len().is_multiple_of(count) {
        return Err(format!("has {} data bytes for {count} elements", raw.len()));
    }
    let size = raw.len() / count;
    let (kind, big) = dtype(dtype_value);
    // NOTE: when only the dtype's state survives, the kind is unknown; RLBench's arrays are floats
    // (8 or 4 bytes) or bools (1 byte), so the size decides.
    let kind = match (kind, size) {
        (Kind::Unknown, 8 | 4) => Kind::Float,
        (Kind::Unknown, 1) => Kind::Bool,
        (k, _) => k,
    };
    let mut out = Vec::with_capacity(count);
    for chunk in raw.chunks_exact(size) {
        let mut b = [0u8; 8];
        b[..size.min(8)].copy_from_slice(&chunk[..size.min(8)]);
        if big {
            b[..size.min(8)].reverse();
        }
        let x = match (kind, size) {
            (Kind::Float, 8) => f64::from_le_bytes(b),
            (Kind::Float, 4) => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            (Kind::Int, 8) => i64::from_le_bytes(b) as f64,
            (Kind::Int, 4) => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            (Kind::Unsigned, 8) => u64::from_le_bytes(b) as f64,
            (Kind::Unsigned, 4) => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            (Kind::Int | Kind::Unsigned | Kind::Bool, 1) => f64::from(b[0]),
            _ => return Err(format!("has an unsupported numpy element of {size} bytes")),
        };
        out.push(x);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truncated_and_non_pickles_are_errors() {
        let err = parse_low_dim(b"\x80\x03}q\x00(X", "low_dim_obs.pkl").unwrap_err();
        assert!(matches!(err, DataError::Pickle { .. }), "{err}");
        let err = parse_low_dim(b"hello", "x.pkl").unwrap_err();
        assert!(matches!(err, DataError::Pickle { .. }), "{err}");
    }

    #[test]
    fn unexpected_types_name_the_field() {
        // A pickled dict {'_observations': 3}.
        let bytes = serde_pickle::value_to_vec(
            &serde_pickle::Value::Dict(BTreeMap::from([(
                HashableValue::String("_observations".into()),
                Value::I64(3),
            )])),
            Default::default(),
        )
        .unwrap();
        let err = parse_low_dim(&bytes, "e/low_dim_obs.pkl").unwrap_err();
        assert_eq!(
            err.to_string(),
            "e/low_dim_obs.pkl: field `_observations`: expected a list, found int 3"
        );
        // A pickled list of one observation without a gripper pose.
        let obs = Value::Dict(BTreeMap::from([
            (HashableValue::String("misc".into()), Value::Dict(BTreeMap::new())),
            (HashableValue::String("gripper_open".into()), Value::String("yes".into())),
        ]));
        let bytes =
            serde_pickle::value_to_vec(&Value::List(vec![obs]), Default::default()).unwrap();
        let err = parse_low_dim(&bytes, "f.pkl").unwrap_err();
        assert_eq!(err.to_string(), "f.pkl: field `_observations[0].gripper_pose`: missing");
    }

    #[test]
    fn numpy_raw_data_by_dtype() {
        let raw: Vec<u8> = [1.5f64, -2.0].iter().flat_map(|x| x.to_le_bytes()).collect();
        let state = Value::Tuple(vec![Value::I64(3), Value::String("<".into())]);
        assert_eq!(decode_raw(&raw, 2, &state).unwrap(), vec![1.5, -2.0]);
        let named = Value::Tuple(vec![Value::String("f4".into())]);
        let raw: Vec<u8> = [0.25f32].iter().flat_map(|x| x.to_le_bytes()).collect();
        assert_eq!(decode_raw(&raw, 1, &named).unwrap(), vec![0.25]);
        assert!(decode_raw(&[0; 7], 2, &state).is_err());
        // An empty payload for a non-empty shape, and a numpy scalar without bytes.
        assert!(decode_raw(&[], 3, &state).is_err());
        let scalar = Value::Tuple(vec![named.clone(), Value::Bytes(Vec::new())]);
        assert!(numbers(&scalar).is_err());
    }
}

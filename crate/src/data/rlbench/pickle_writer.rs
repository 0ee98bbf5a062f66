//! A small pickle writer (protocol 3) for the files RLBench stores: `low_dim_obs.pkl` as a pickled
//! `rlbench.demo.Demo` of `rlbench.backend.observation.Observation` objects holding numpy arrays, in
//! the same object layout numpy and RLBench write, so both this crate's reader and RLBench's own code
//! load it; and plain values (`variation_descriptions.pkl`, `variation_number.pkl`).

/// Builds a pickle stream.
#[derive(Default)]
pub struct PickleWriter {
    out: Vec<u8>,
}

/// A value to pickle.
#[derive(Clone, Debug, PartialEq)]
pub enum PickleValue {
    /// `None`.
    None,
    /// A Python float.
    Float(f64),
    /// A Python int.
    Int(i64),
    /// A Python str.
    Str(String),
    /// A Python list.
    List(Vec<PickleValue>),
    /// A Python dict with string keys, in this order.
    Dict(Vec<(String, PickleValue)>),
    /// A float64 numpy array of this shape.
    Array {
        /// Dimensions.
        shape: Vec<usize>,
        /// Row-major values.
        values: Vec<f64>,
    },
    /// An instance of `module.class` whose `__dict__` is this dict (restored by NEWOBJ + BUILD).
    Object {
        /// The module.
        module: String,
        /// The class.
        class: String,
        /// The attributes.
        state: Vec<(String, PickleValue)>,
    },
}

const MARK: u8 = b'(';
const STOP: u8 = b'.';
const NONE: u8 = b'N';
const NEWTRUE: u8 = 0x88;
const NEWFALSE: u8 = 0x89;
const TUPLE: u8 = b't';
const TUPLE1: u8 = 0x85;
const TUPLE3: u8 = 0x87;
const EMPTY_TUPLE: u8 = b')';
const EMPTY_LIST: u8 = b']';
const EMPTY_DICT: u8 = b'}';
const APPENDS: u8 = b'e';
const SETITEMS: u8 = b'u';
const REDUCE: u8 = b'R';
const BUILD: u8 = b'b';
const NEWOBJ: u8 = 0x81;

impl PickleWriter {
    /// A pickle of `value`, protocol 3.
    pub fn dump(value: &PickleValue) -> Vec<u8> {
        let mut w = Self::default();
        w.out.extend([0x80, 3]);
        w.value(value);
        w.out.push(STOP);
        w.out
    }

    fn global(&mut self, module: &str, name: &str) {
        self.out.push(b'c');
        self.out.extend(module.as_bytes());
        self.out.push(b'\n');
        self.out.extend(name.as_bytes());
        self.out.push(b'\n');
    }

    fn string(&mut self, s: &str) {
        self.out.push(b'X');
        self.out.extend((s.len() as u32).to_le_bytes());
        self.out.extend(s.as_bytes());
    }

    fn int(&mut self, i: i64) {
        match i {
            0..=255 => self.out.extend([b'K', i as u8]),
            _ if i32::try_from(i).is_ok() => {
                self.out.push(b'J');
                self.out.extend((i as i32).to_le_bytes());
            }
            _ => {
                // LONG1: little-endian two's complement of 8 bytes.
                self.out.extend([0x8a, 8]);
                self.out.extend(i.to_le_bytes());
            }
        }
    }

    fn bytes(&mut self, b: &[u8]) {
        if b.len() < 256 {
            self.out.extend([b'C', b.len() as u8]);
        } else {
            self.out.push(b'B');
            self.out.extend((b.len() as u32).to_le_bytes());
        }
        self.out.extend(b);
    }

    fn dict_items(&mut self, items: &[(String, PickleValue)]) {
        self.out.push(EMPTY_DICT);
        if items.is_empty() {
            return;
        }
        self.out.push(MARK);
        for (k, v) in items {
            self.string(k);
            self.value(v);
        }
        self.out.push(SETITEMS);
    }

    /// numpy's own pickling of an ndarray: `_reconstruct(ndarray, (0,), b'b')`, then the state
    /// `(1, shape, dtype('f8'), False, raw bytes)`.
    fn array(&mut self, shape: &[usize], values: &[f64]) {
        self.global("numpy.core.multiarray", "_reconstruct");
        self.global("numpy", "ndarray");
        self.int(0);
        self.out.push(TUPLE1);
        self.bytes(b"b");
        self.out.push(TUPLE3);
        self.out.push(REDUCE);
        self.out.push(MARK);
        self.int(1);
        self.out.push(MARK);
        for &d in shape {
            self.int(d as i64);
        }
        self.out.push(TUPLE);
        self.global("numpy", "dtype");
        self.string("f8");
        self.out.extend([NEWFALSE, NEWTRUE, TUPLE3, REDUCE]);
        self.out.push(MARK);
        self.int(3);
        self.string("<");
        self.out.extend([NONE, NONE, NONE]);
        self.int(-1);
        self.int(-1);
        self.int(0);
        self.out.extend([TUPLE, BUILD]);
        self.out.push(NEWFALSE);
        let raw: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.bytes(&raw);
        self.out.extend([TUPLE, BUILD]);
    }

    fn value(&mut self, v: &PickleValue) {
        match v {
            PickleValue::None => self.out.push(NONE),
            PickleValue::Float(f) => {
                self.out.push(b'G');
                self.out.extend(f.to_be_bytes());
            }
            PickleValue::Int(i) => self.int(*i),
            PickleValue::Str(s) => self.string(s),
            PickleValue::List(items) => {
                self.out.push(EMPTY_LIST);
                if !items.is_empty() {
                    self.out.push(MARK);
                    for item in items {
                        self.value(item);
                    }
                    self.out.push(APPENDS);
                }
            }
            PickleValue::Dict(items) => self.dict_items(items),
            PickleValue::Array { shape, values } => self.array(shape, values),
            PickleValue::Object { module, class, state } => {
                self.global(module, class);
                self.out.extend([EMPTY_TUPLE, NEWOBJ]);
                self.dict_items(state);
                self.out.push(BUILD);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_pickle::{DeOptions, HashableValue, Value};

    #[test]
    fn plain_values_read_back() {
        let v = PickleValue::List(vec![
            PickleValue::Str("reach the red target".into()),
            PickleValue::Int(70_000),
            PickleValue::Int(-3),
            PickleValue::Float(0.25),
            PickleValue::None,
        ]);
        let back =
            serde_pickle::value_from_slice(&PickleWriter::dump(&v), DeOptions::new()).unwrap();
        assert_eq!(
            back,
            Value::List(vec![
                Value::String("reach the red target".into()),
                Value::I64(70_000),
                Value::I64(-3),
                Value::F64(0.25),
                Value::None,
            ])
        );
    }

    #[test]
    fn objects_and_arrays_read_back_as_the_importer_sees_them() {
        let v = PickleValue::Object {
            module: "rlbench.demo".into(),
            class: "Demo".into(),
            state: vec![(
                "x".into(),
                PickleValue::Array { shape: vec![2], values: vec![1.5, -2.0] },
            )],
        };
        let options = DeOptions::new().keep_restore_state().replace_unresolved_globals();
        let back = serde_pickle::value_from_slice(&PickleWriter::dump(&v), options).unwrap();
        let Value::Dict(d) = back else { panic!("{back:?}") };
        let Some(Value::Tuple(state)) = d.get(&HashableValue::String("x".into())) else { panic!() };
        assert_eq!(state.len(), 5);
        assert_eq!(
            state[4],
            Value::Bytes([1.5f64, -2.0].iter().flat_map(|x| x.to_le_bytes()).collect())
        );
    }
}

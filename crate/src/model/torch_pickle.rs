//! The pickle inside a PyTorch checkpoint (`<archive>/data.pkl` of the zip `torch.save` writes),
//! read as data only: a pickle is never executed. The opcodes of protocols 2-4 that state dicts and
//! the authors' training checkpoints use are interpreted by a small stack machine; of the callables
//! a pickle may name, only tensor and storage rebuilding (`torch._utils._rebuild_tensor_v2`,
//! `_rebuild_parameter`) and `collections.OrderedDict` are understood, anything else stays an inert
//! [`Value::Object`]. Storages arrive as persistent ids `('storage', torch.<Type>Storage, key,
//! location, numel)` and are kept as references to the zip's `data/<key>` entries.

/// The element type of a storage, by its `torch.<Type>Storage` class.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StorageType {
    /// `FloatStorage`.
    F32,
    /// `HalfStorage`.
    F16,
    /// `BFloat16Storage`.
    BF16,
    /// `DoubleStorage`.
    F64,
    /// `LongStorage`.
    I64,
    /// `IntStorage`.
    I32,
    /// `ShortStorage`.
    I16,
    /// `CharStorage`.
    I8,
    /// `ByteStorage`.
    U8,
    /// `BoolStorage`.
    Bool,
}

impl StorageType {
    fn from_class(name: &str) -> Option<Self> {
        Some(match name {
            "FloatStorage" => Self::F32,
            "HalfStorage" => Self::F16,
            "BFloat16Storage" => Self::BF16,
            "DoubleStorage" => Self::F64,
            "LongStorage" => Self::I64,
            "IntStorage" => Self::I32,
            "ShortStorage" => Self::I16,
            "CharStorage" => Self::I8,
            "ByteStorage" => Self::U8,
            "BoolStorage" => Self::Bool,
            _ => return None,
        })
    }

    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            Self::F64 | Self::I64 => 8,
            Self::F32 | Self::I32 => 4,
            Self::F16 | Self::BF16 | Self::I16 => 2,
            Self::I8 | Self::U8 | Self::Bool => 1,
        }
    }
}

/// A tensor as the pickle describes it: a view into a storage (elements, not bytes).
#[derive(Clone, Debug, PartialEq)]
pub struct TensorRef {
    /// The storage's element type.
    pub dtype: StorageType,
    /// The storage's key: its data is the zip entry `<archive>/data/<key>`.
    pub key: String,
    /// First element of the view.
    pub offset: usize,
    /// The view's shape.
    pub shape: Vec<usize>,
    /// Its strides, in elements.
    pub stride: Vec<usize>,
}

/// A value of the pickle.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// `None`.
    None,
    /// A bool.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// An integer wider than 64 bits, as its little-endian two's complement bytes (the magic
    /// number of PyTorch's legacy format).
    Long(Vec<u8>),
    /// A float.
    Float(f64),
    /// A string.
    Str(String),
    /// Bytes.
    Bytes(Vec<u8>),
    /// A tuple.
    Tuple(Vec<Value>),
    /// A list.
    List(Vec<Value>),
    /// A dict (an `OrderedDict` too), in insertion order.
    Dict(Vec<(Value, Value)>),
    /// A global (`module.name`), before it is called.
    Global(String, String),
    /// A storage from a persistent id.
    Storage {
        /// Its element type.
        dtype: StorageType,
        /// Its key.
        key: String,
    },
    /// A tensor.
    Tensor(TensorRef),
    /// A call this reader does not interpret: the callable's name and its arguments.
    Object(String, Box<Value>),
}

impl Value {
    /// The entry `key` of a dict with string keys.
    pub fn get(&self, key: &str) -> Option<&Value> {
        match self {
            Value::Dict(items) => {
                items.iter().find(|(k, _)| matches!(k, Value::Str(s) if s == key)).map(|(_, v)| v)
            }
            _ => None,
        }
    }
}

/// Why a pickle could not be read.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("pickle byte {at}: {reason}")]
pub struct PickleError {
    /// Where.
    pub at: usize,
    /// What.
    pub reason: String,
}

/// Reads `bytes` as a pickle to its `STOP`.
pub fn read_pickle(bytes: &[u8]) -> Result<Value, PickleError> {
    read_pickle_at(bytes, 0).map(|(value, _)| value)
}

/// Reads the pickle that starts at byte `at` of `bytes`: its value and the byte after its `STOP`
/// (PyTorch's legacy format is several pickles back to back, then the storages).
pub fn read_pickle_at(bytes: &[u8], at: usize) -> Result<(Value, usize), PickleError> {
    let mut machine = Machine { bytes, at, stack: Vec::new(), marks: Vec::new(), memo: Vec::new() };
    let value = machine.run()?;
    Ok((value, machine.at))
}

/// The largest memo index taken as given (a corrupt index must not allocate gigabytes).
const MAX_MEMO: usize = 1 << 24;

struct Machine<'a> {
    bytes: &'a [u8],
    at: usize,
    stack: Vec<Value>,
    marks: Vec<usize>,
    memo: Vec<Option<Value>>,
}

impl Machine<'_> {
    fn fail<T>(&self, reason: impl Into<String>) -> Result<T, PickleError> {
        Err(PickleError { at: self.at, reason: reason.into() })
    }

    fn take(&mut self, n: usize) -> Result<&[u8], PickleError> {
        let Some(end) = self.at.checked_add(n).filter(|&e| e <= self.bytes.len()) else {
            return self.fail(format!("truncated: {n} more bytes wanted"));
        };
        let slice = &self.bytes[self.at..end];
        self.at = end;
        Ok(slice)
    }

    fn le<const N: usize>(&mut self) -> Result<[u8; N], PickleError> {
        let mut out = [0; N];
        out.copy_from_slice(self.take(N)?);
        Ok(out)
    }

    fn line(&mut self) -> Result<String, PickleError> {
        let rest = &self.bytes[self.at..];
        let Some(n) = rest.iter().position(|&b| b == b'\n') else {
            return self.fail("truncated: a line without its end");
        };
        let text = String::from_utf8_lossy(&rest[..n]).into_owned();
        self.at += n + 1;
        Ok(text)
    }

    fn text(&mut self, n: usize) -> Result<String, PickleError> {
        let bytes = self.take(n)?.to_vec();
        String::from_utf8(bytes).or_else(|_| self.fail("a string that is not UTF-8"))
    }

    fn pop(&mut self) -> Result<Value, PickleError> {
        match self.stack.pop() {
            Some(v) => Ok(v),
            None => self.fail("the stack is empty"),
        }
    }

    fn pop_mark(&mut self) -> Result<Vec<Value>, PickleError> {
        let Some(mark) = self.marks.pop().filter(|&m| m <= self.stack.len()) else {
            return self.fail("no mark to pop to");
        };
        Ok(self.stack.split_off(mark))
    }

    /// A memo index argument: 4 bytes for the `LONG_` opcodes, else 1.
    fn memo_index(&mut self, long: bool) -> Result<usize, PickleError> {
        Ok(if long { u32::from_le_bytes(self.le()?) as usize } else { self.le::<1>()?[0].into() })
    }

    fn put(&mut self, index: usize) -> Result<(), PickleError> {
        if index > MAX_MEMO {
            return self.fail(format!("memo index {index} is out of range"));
        }
        let top = match self.stack.last() {
            Some(v) => v.clone(),
            None => return self.fail("the stack is empty"),
        };
        if self.memo.len() <= index {
            self.memo.resize(index + 1, None);
        }
        self.memo[index] = Some(top);
        Ok(())
    }

    fn get(&mut self, index: usize) -> Result<(), PickleError> {
        match self.memo.get(index).cloned().flatten() {
            Some(v) => {
                self.stack.push(v);
                Ok(())
            }
            None => self.fail(format!("memo {index} was never stored")),
        }
    }

    fn top_mut(&mut self) -> Result<&mut Value, PickleError> {
        let at = self.at;
        self.stack.last_mut().ok_or(PickleError { at, reason: "the stack is empty".into() })
    }

    fn set_items(&mut self, items: Vec<Value>) -> Result<(), PickleError> {
        if !items.len().is_multiple_of(2) {
            return self.fail("an odd number of dict items");
        }
        let at = self.at;
        let Value::Dict(dict) = self.top_mut()? else {
            return Err(PickleError { at, reason: "dict items set on a non-dict".into() });
        };
        let mut items = items.into_iter();
        while let (Some(k), Some(v)) = (items.next(), items.next()) {
            dict.push((k, v));
        }
        Ok(())
    }

    fn append(&mut self, items: Vec<Value>) -> Result<(), PickleError> {
        let at = self.at;
        match self.top_mut()? {
            Value::List(list) => {
                list.extend(items);
                Ok(())
            }
            _ => Err(PickleError { at, reason: "list items appended to a non-list".into() }),
        }
    }

    fn persistent(&self, pid: Value) -> Result<Value, PickleError> {
        let Value::Tuple(parts) = &pid else {
            return self.fail(format!("a persistent id that is not a tuple: {pid:?}"));
        };
        match parts.as_slice() {
            // The legacy format's sixth element is a view into another storage: not read.
            [_, _, _, _, _, view, ..] if *view != Value::None => {
                self.fail("a storage view of the legacy format, which this reader does not read")
            }
            [Value::Str(kind), Value::Global(_, class), Value::Str(key), ..]
                if kind == "storage" =>
            {
                match StorageType::from_class(class) {
                    Some(dtype) => Ok(Value::Storage { dtype, key: key.clone() }),
                    None => {
                        self.fail(format!("storage type `{class}` is not one this reader knows"))
                    }
                }
            }
            _ => self.fail(format!("a persistent id that is not a storage: {pid:?}")),
        }
    }

    fn reduce(&self, callable: Value, args: Value) -> Result<Value, PickleError> {
        let Value::Global(module, name) = &callable else {
            return Ok(Value::Object(format!("{callable:?}"), Box::new(args)));
        };
        let Value::Tuple(a) = &args else {
            return self.fail(format!("`{module}.{name}` called with {args:?}, not a tuple"));
        };
        match (module.as_str(), name.as_str()) {
            ("torch._utils", "_rebuild_tensor_v2" | "_rebuild_tensor") => self.tensor(a),
            ("torch._utils", "_rebuild_parameter" | "_rebuild_parameter_with_state") => {
                match a.first() {
                    Some(t @ Value::Tensor(_)) => Ok(t.clone()),
                    _ => self.fail("a parameter that is not a tensor"),
                }
            }
            ("collections", "OrderedDict") if a.is_empty() => Ok(Value::Dict(Vec::new())),
            _ => Ok(Value::Object(format!("{module}.{name}"), Box::new(args))),
        }
    }

    /// `_rebuild_tensor_v2(storage, storage_offset, size, stride, ...)`.
    fn tensor(&self, a: &[Value]) -> Result<Value, PickleError> {
        let ints = |v: &Value| -> Option<Vec<usize>> {
            match v {
                Value::Tuple(items) => items
                    .iter()
                    .map(|i| match i {
                        Value::Int(n) => usize::try_from(*n).ok(),
                        _ => None,
                    })
                    .collect(),
                _ => None,
            }
        };
        match a {
            [Value::Storage { dtype, key }, Value::Int(offset), size, stride, ..] => {
                let (Some(shape), Some(stride), Ok(offset)) =
                    (ints(size), ints(stride), usize::try_from(*offset))
                else {
                    return self.fail("a tensor whose offset, size or stride is not integers");
                };
                if shape.len() != stride.len() {
                    return self.fail("a tensor whose size and stride differ in length");
                }
                Ok(Value::Tensor(TensorRef {
                    dtype: *dtype,
                    key: key.clone(),
                    offset,
                    shape,
                    stride,
                }))
            }
            _ => self.fail("a tensor rebuilt from something other than a storage"),
        }
    }

    fn run(&mut self) -> Result<Value, PickleError> {
        loop {
            let Some(&op) = self.bytes.get(self.at) else {
                return self.fail("truncated: no STOP");
            };
            self.at += 1;
            match op {
                0x80 => {
                    self.take(1)?; // PROTO
                }
                0x95 => {
                    self.take(8)?; // FRAME
                }
                b'.' => return self.pop(), // STOP
                b'(' => self.marks.push(self.stack.len()),
                b'N' => self.stack.push(Value::None),
                0x88 => self.stack.push(Value::Bool(true)),
                0x89 => self.stack.push(Value::Bool(false)),
                b'J' => {
                    let v = i32::from_le_bytes(self.le()?);
                    self.stack.push(Value::Int(v.into()));
                }
                b'K' => {
                    let [v] = self.le::<1>()?;
                    self.stack.push(Value::Int(v.into()));
                }
                b'M' => {
                    let v = u16::from_le_bytes(self.le()?);
                    self.stack.push(Value::Int(v.into()));
                }
                0x8a => {
                    // LONG1: n bytes of little-endian two's complement.
                    let [n] = self.le::<1>()?;
                    let bytes = self.take(n.into())?.to_vec();
                    if bytes.len() > 8 {
                        self.stack.push(Value::Long(bytes));
                    } else {
                        let negative = bytes.last().is_some_and(|b| b & 0x80 != 0);
                        let mut full = [if negative { 0xff } else { 0 }; 8];
                        full[..bytes.len()].copy_from_slice(&bytes);
                        self.stack.push(Value::Int(i64::from_le_bytes(full)));
                    }
                }
                b'G' => {
                    let v = f64::from_be_bytes(self.le()?);
                    self.stack.push(Value::Float(v));
                }
                b'X' => {
                    let n = u32::from_le_bytes(self.le()?) as usize;
                    let s = self.text(n)?;
                    self.stack.push(Value::Str(s));
                }
                0x8c => {
                    let [n] = self.le::<1>()?;
                    let s = self.text(n.into())?;
                    self.stack.push(Value::Str(s));
                }
                b'C' => {
                    let [n] = self.le::<1>()?;
                    let b = self.take(n.into())?.to_vec();
                    self.stack.push(Value::Bytes(b));
                }
                b'B' => {
                    let n = u32::from_le_bytes(self.le()?) as usize;
                    let b = self.take(n)?.to_vec();
                    self.stack.push(Value::Bytes(b));
                }
                b'c' => {
                    let module = self.line()?;
                    let name = self.line()?;
                    self.stack.push(Value::Global(module, name));
                }
                0x93 => {
                    let (name, module) = (self.pop()?, self.pop()?);
                    match (module, name) {
                        (Value::Str(m), Value::Str(n)) => self.stack.push(Value::Global(m, n)),
                        _ => return self.fail("STACK_GLOBAL of something other than two strings"),
                    }
                }
                b')' => self.stack.push(Value::Tuple(Vec::new())),
                b't' => {
                    let items = self.pop_mark()?;
                    self.stack.push(Value::Tuple(items));
                }
                0x85..=0x87 => {
                    let n = usize::from(op - 0x84);
                    if self.stack.len() < n {
                        return self.fail("a tuple of more items than the stack holds");
                    }
                    let items = self.stack.split_off(self.stack.len() - n);
                    self.stack.push(Value::Tuple(items));
                }
                b']' => self.stack.push(Value::List(Vec::new())),
                b'l' => {
                    let items = self.pop_mark()?;
                    self.stack.push(Value::List(items));
                }
                b'}' => self.stack.push(Value::Dict(Vec::new())),
                b'd' => {
                    let items = self.pop_mark()?;
                    self.stack.push(Value::Dict(Vec::new()));
                    self.set_items(items)?;
                }
                b's' => {
                    let (v, k) = (self.pop()?, self.pop()?);
                    self.set_items(vec![k, v])?;
                }
                b'u' => {
                    let items = self.pop_mark()?;
                    self.set_items(items)?;
                }
                b'a' => {
                    let v = self.pop()?;
                    self.append(vec![v])?;
                }
                b'e' => {
                    let items = self.pop_mark()?;
                    self.append(items)?;
                }
                // BINPUT / LONG_BINPUT, BINGET / LONG_BINGET: a 1- or 4-byte memo index.
                b'q' | b'r' => {
                    let i = self.memo_index(op == b'r')?;
                    self.put(i)?;
                }
                0x94 => {
                    let i = self.memo.len();
                    self.put(i)?; // MEMOIZE
                }
                b'h' | b'j' => {
                    let i = self.memo_index(op == b'j')?;
                    self.get(i)?;
                }
                b'0' => {
                    self.pop()?;
                }
                b'Q' => {
                    let pid = self.pop()?;
                    let storage = self.persistent(pid)?;
                    self.stack.push(storage);
                }
                b'R' => {
                    let (args, callable) = (self.pop()?, self.pop()?);
                    let value = self.reduce(callable, args)?;
                    self.stack.push(value);
                }
                b'b' => {
                    // BUILD: an object's state (an OrderedDict's `_metadata`); kept out.
                    self.pop()?;
                    self.top_mut()?;
                }
                other => {
                    self.at -= 1;
                    return self.fail(format!("opcode 0x{other:02x} is not one a checkpoint uses"));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `{'w': _rebuild_tensor_v2(storage('0', FloatStorage), 2, (2, 3), (3, 1), False, OrderedDict())}`
    /// as torch.save's protocol 2 writes it.
    fn state_dict() -> Vec<u8> {
        let mut p = vec![0x80, 2, b'}', b'q', 0, b'X', 1, 0, 0, 0, b'w'];
        p.extend(b"ctorch._utils\n_rebuild_tensor_v2\nq\x01(");
        p.extend(b"(X\x07\x00\x00\x00storagectorch\nFloatStorage\nq\x02X\x01\x00\x00\x000X\x03\x00\x00\x00cpuK\x08tQ");
        p.extend(b"K\x02K\x02K\x03\x86K\x03K\x01\x86\x89ccollections\nOrderedDict\n)Rtq\x03R");
        p.extend(b"s.");
        p
    }

    #[test]
    fn a_state_dict_gives_its_tensor_view() {
        let value = read_pickle(&state_dict()).unwrap();
        let Some(Value::Tensor(t)) = value.get("w") else { panic!("{value:?}") };
        assert_eq!(t.dtype, StorageType::F32);
        assert_eq!(t.key, "0");
        assert_eq!(
            (t.offset, t.shape.as_slice(), t.stride.as_slice()),
            (2, &[2, 3][..], &[3, 1][..])
        );
    }

    #[test]
    fn every_cut_of_the_pickle_is_an_error_not_a_panic() {
        let full = state_dict();
        for n in 0..full.len() {
            assert!(read_pickle(&full[..n]).is_err(), "cut at {n}");
        }
    }

    #[test]
    fn an_unknown_opcode_is_named() {
        let error = read_pickle(&[0x80, 2, 0xff]).unwrap_err();
        assert_eq!(error.at, 2);
        assert!(error.reason.contains("0xff"), "{}", error.reason);
    }
}

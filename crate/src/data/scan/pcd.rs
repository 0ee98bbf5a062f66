//! PCD point clouds (the Point Cloud Library's format, v0.7 and the older v0.5 / v0.6 headers) to a
//! [`PointCloud`](crate::data::PointCloud).
//!
//! The header is text, one keyword a line (`#` lines are comments), ending with `DATA`:
//! ```text
//! VERSION 0.7
//! FIELDS x y z rgb
//! SIZE 4 4 4 4
//! TYPE F F F U
//! COUNT 1 1 1 1
//! WIDTH 640
//! HEIGHT 480
//! VIEWPOINT 0 0 0 1 0 0 0
//! POINTS 307200
//! DATA binary
//! ```
//! Accepted:
//! - `DATA ascii` (one point a line), `DATA binary` (little-endian records, one point after another,
//!   as PCL writes them) and `DATA binary_compressed` (PCL's LZF-compressed layout: two little-endian
//!   `u32`, the compressed and the uncompressed size, then the LZF data, which holds every point's
//!   first field, then every point's second field, and so on);
//! - `TYPE` `F` (size 4 or 8), `I` and `U` (size 1, 2, 4 or 8); `COUNT` defaults to 1 per field;
//!   `POINTS` defaults to `WIDTH * HEIGHT` (when both are given they must agree);
//! - fields `x`, `y`, `z` (count 1), in metres, in the world frame the policy works in (see
//!   [`super::fit`] for scans that are not); `VIEWPOINT` is not applied, as PCL does not apply it when
//!   loading;
//! - colour from a field `rgb` or `rgba` of 4 bytes (PCL's packed `0x00RRGGBB`, stored as `F` with those
//!   bits, or as `U`/`I`; the alpha byte of `rgba` is ignored), or from fields `r`, `g`, `b` (also `red`,
//!   `green`, `blue`: integers as they are, floats taken as `0..1`); without colour every point is grey
//!   ([`GREY`]);
//! - any other field (normals, intensity, `_` padding, descriptors with `COUNT` > 1), which is skipped.
//!
//! Points with a coordinate that is NaN or infinite (how organized clouds mark pixels without a
//! reading) are dropped; every kept point's `pixel` is `(0, its index in the file)`, which for an
//! organized cloud (`HEIGHT` > 1) is its row-major pixel index.

use super::cloud_file::{CloudBuilder, CloudFile, GREY, channel_from_float, channel_from_int};
use super::lzf::lzf_decompress;
use super::zip_archive::MAX_ZIP_EXPANDED_BYTES;
use crate::data::DataError;

/// The longest header accepted, in lines: a real one has about ten.
const MAX_HEADER_LINES: usize = 64;

/// How the point data is stored.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Storage {
    Ascii,
    Binary,
    BinaryCompressed,
}

/// One field of the header: `FIELDS`, `SIZE`, `TYPE` and `COUNT` at one position.
#[derive(Clone, Debug)]
struct Field {
    name: String,
    size: usize,
    kind: u8,
    count: usize,
}

impl Field {
    /// Bytes per point.
    fn bytes(&self) -> usize {
        self.size * self.count
    }
}

/// Where the colour comes from.
#[derive(Clone, Copy)]
enum Colour {
    Grey,
    Packed(usize),
    Channels([usize; 3]),
}

struct Header {
    fields: Vec<Field>,
    points: usize,
    storage: Storage,
    /// Byte offset of the data, right after the `DATA` line.
    body: usize,
    /// Lines up to and including `DATA`.
    lines: usize,
}

/// Reads a PCD file; `file` names it in errors.
pub fn read_pcd(bytes: &[u8], file: &str) -> Result<CloudFile, DataError> {
    let error = |reason: String| DataError::Pcd { file: file.into(), reason };
    let header = parse_header(bytes, file)?;
    let find = |names: &[&str]| header.fields.iter().position(|f| names.contains(&f.name.as_str()));
    let mut xyz = [0; 3];
    for (a, axis) in ["x", "y", "z"].into_iter().enumerate() {
        let names: Vec<&str> = header.fields.iter().map(|f| f.name.as_str()).collect();
        let field = || format!("FIELDS {axis}");
        xyz[a] = find(&[axis]).ok_or_else(|| DataError::Field {
            file: file.into(),
            field: field(),
            reason: format!("missing (the fields: {})", names.join(" ")),
        })?;
        if header.fields[xyz[a]].count != 1 {
            return Err(DataError::Field {
                file: file.into(),
                field: format!("COUNT {axis}"),
                reason: format!("is {}, expected 1", header.fields[xyz[a]].count),
            });
        }
    }
    let packed = find(&["rgb", "rgba"]).filter(|&i| {
        let f = &header.fields[i];
        f.size == 4 && f.count == 1
    });
    let channels = [find(&["r", "red"]), find(&["g", "green"]), find(&["b", "blue"])];
    let colour = match (packed, channels) {
        (Some(i), _) => Colour::Packed(i),
        (None, [Some(r), Some(g), Some(b)]) => Colour::Channels([r, g, b]),
        _ => Colour::Grey,
    };
    let body = bytes.get(header.body..).unwrap_or_default();
    let record: usize = header.fields.iter().map(Field::bytes).sum();
    match header.storage {
        Storage::Ascii => read_ascii(body, &header, xyz, colour, file),
        Storage::Binary => {
            let needed = header.points.checked_mul(record).filter(|&n| n <= body.len());
            if needed.is_none() {
                return Err(error(format!(
                    "DATA binary: {} points of {record} bytes need more than the {} bytes after \
                     the header",
                    header.points,
                    body.len()
                )));
            }
            let offsets = prefix_sums(header.fields.iter().map(Field::bytes));
            let at = |i: usize, f: usize| i * record + offsets[f];
            read_binary(body, &header, xyz, colour, at).finish(file)
        }
        Storage::BinaryCompressed => {
            let word = |k: usize| {
                body.get(4 * k..4 * k + 4)
                    .and_then(|b| <[u8; 4]>::try_from(b).ok())
                    .map(|b| u32::from_le_bytes(b) as usize)
            };
            let (Some(compressed), Some(expanded)) = (word(0), word(1)) else {
                return Err(error("DATA binary_compressed: the two sizes are missing".into()));
            };
            if header.points.checked_mul(record) != Some(expanded) {
                return Err(error(format!(
                    "DATA binary_compressed: {} points of {record} bytes are not the declared \
                     {expanded} uncompressed bytes",
                    header.points
                )));
            }
            if expanded as u64 > MAX_ZIP_EXPANDED_BYTES {
                return Err(error(format!(
                    "DATA binary_compressed: {expanded} uncompressed bytes is more than the \
                     {MAX_ZIP_EXPANDED_BYTES} accepted"
                )));
            }
            let Some(data) = body.get(8..8 + compressed) else {
                return Err(error(format!(
                    "DATA binary_compressed: {compressed} compressed bytes declared, {} after the \
                     sizes",
                    body.len().saturating_sub(8)
                )));
            };
            let data = lzf_decompress(data, expanded)
                .map_err(|e| error(format!("DATA binary_compressed: {e}")))?;
            // Field by field: field f of point i sits at points * (bytes of fields before f) + i * bytes.
            let starts = prefix_sums(header.fields.iter().map(|f| f.bytes() * header.points));
            let fields = &header.fields;
            let at = |i: usize, f: usize| starts[f] + i * fields[f].bytes();
            read_binary(&data, &header, xyz, colour, at).finish(file)
        }
    }
}

fn prefix_sums(sizes: impl Iterator<Item = usize>) -> Vec<usize> {
    let mut sum = 0;
    sizes
        .map(|s| {
            let start = sum;
            sum += s;
            start
        })
        .collect()
}

fn parse_header(bytes: &[u8], file: &str) -> Result<Header, DataError> {
    let error = |line: usize, reason: String| DataError::Pcd {
        file: file.into(),
        reason: format!("header line {line}: {reason}"),
    };
    let (mut names, mut sizes, mut kinds, mut counts) = (None, None, None, None);
    let (mut width, mut height, mut points) = (None, None, None);
    let mut pos = 0;
    for line_number in 1..=MAX_HEADER_LINES {
        if pos >= bytes.len() {
            break;
        }
        let end = bytes[pos..].iter().position(|&b| b == b'\n').map_or(bytes.len(), |n| pos + n);
        let raw = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        let Ok(line) = std::str::from_utf8(raw) else {
            return Err(error(line_number, "not text".into()));
        };
        let mut words = line.split_ascii_whitespace();
        let Some(keyword) = words.next().filter(|w| !w.starts_with('#')) else {
            continue;
        };
        let values: Vec<&str> = words.collect();
        let one = || match values.as_slice() {
            [v] => Ok(*v),
            _ => Err(error(line_number, format!("{keyword} needs one value, found {values:?}"))),
        };
        let count = |what: &str| {
            let v = one()?;
            v.parse::<usize>()
                .map_err(|_| error(line_number, format!("{what} `{v}` is not a count")))
        };
        let counts_of = |what: &str| {
            values
                .iter()
                .map(|v| {
                    v.parse::<usize>().ok().filter(|&n| n > 0).ok_or_else(|| {
                        error(line_number, format!("{what} `{v}` is not a positive count"))
                    })
                })
                .collect::<Result<Vec<_>, _>>()
        };
        match keyword.to_ascii_uppercase().as_str() {
            "VERSION" | "VIEWPOINT" => {}
            "FIELDS" | "COLUMNS" => names = Some(values.iter().map(|s| s.to_string()).collect()),
            "SIZE" => sizes = Some(counts_of("SIZE")?),
            "COUNT" => counts = Some(counts_of("COUNT")?),
            "TYPE" => {
                let parsed = values
                    .iter()
                    .map(|v| match v.as_bytes() {
                        [k @ (b'F' | b'I' | b'U')] => Ok(*k),
                        _ => Err(error(line_number, format!("TYPE `{v}` is not F, I or U"))),
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                kinds = Some(parsed);
            }
            "WIDTH" => width = Some(count("WIDTH")?),
            "HEIGHT" => height = Some(count("HEIGHT")?),
            "POINTS" => points = Some(count("POINTS")?),
            "DATA" => {
                let storage = match one()?.to_ascii_lowercase().as_str() {
                    "ascii" => Storage::Ascii,
                    "binary" => Storage::Binary,
                    "binary_compressed" => Storage::BinaryCompressed,
                    other => {
                        return Err(error(
                            line_number,
                            format!("DATA `{other}` is not ascii, binary or binary_compressed"),
                        ));
                    }
                };
                let fields = assemble(names, sizes, kinds, counts)
                    .map_err(|reason| error(line_number, reason))?;
                let points = match (points, width.zip(height)) {
                    (Some(p), Some((w, h))) if w.checked_mul(h) != Some(p) => {
                        return Err(error(
                            line_number,
                            format!("POINTS {p} is not WIDTH x HEIGHT = {w} x {h}"),
                        ));
                    }
                    (Some(p), _) => p,
                    (None, Some((w, h))) => w.checked_mul(h).ok_or_else(|| {
                        error(line_number, format!("WIDTH x HEIGHT = {w} x {h} is too large"))
                    })?,
                    (None, None) => {
                        return Err(error(
                            line_number,
                            "neither POINTS nor WIDTH and HEIGHT".into(),
                        ));
                    }
                };
                return Ok(Header { fields, points, storage, body: pos, lines: line_number });
            }
            _ => {
                return Err(error(
                    line_number,
                    format!(
                        "`{}` is not a PCD header keyword (expected VERSION, FIELDS, SIZE, TYPE, \
                         COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS or DATA)",
                        keyword.chars().take(40).collect::<String>()
                    ),
                ));
            }
        }
    }
    Err(DataError::Pcd {
        file: file.into(),
        reason: format!("no DATA line in the first {MAX_HEADER_LINES} lines of the header"),
    })
}

/// The fields from the header's columns, checked against each other.
fn assemble(
    names: Option<Vec<String>>,
    sizes: Option<Vec<usize>>,
    kinds: Option<Vec<u8>>,
    counts: Option<Vec<usize>>,
) -> Result<Vec<Field>, String> {
    let names = names.ok_or("no FIELDS line")?;
    let sizes = sizes.ok_or("no SIZE line")?;
    let kinds = kinds.ok_or("no TYPE line")?;
    let counts = counts.unwrap_or_else(|| vec![1; names.len()]);
    if names.is_empty() {
        return Err("FIELDS names no field".into());
    }
    for (what, n) in [("SIZE", sizes.len()), ("TYPE", kinds.len()), ("COUNT", counts.len())] {
        if n != names.len() {
            return Err(format!("{what} has {n} values for {} FIELDS", names.len()));
        }
    }
    let mut fields = Vec::with_capacity(names.len());
    for (((name, size), kind), count) in names.into_iter().zip(sizes).zip(kinds).zip(counts) {
        let valid = match kind {
            b'F' => matches!(size, 4 | 8),
            _ => matches!(size, 1 | 2 | 4 | 8),
        };
        if !valid {
            return Err(format!(
                "field `{name}`: TYPE {} of SIZE {size} is not a number type",
                kind as char
            ));
        }
        if size.checked_mul(count).is_none_or(|b| b > 1 << 20) {
            return Err(format!("field `{name}`: COUNT {count} is too large"));
        }
        fields.push(Field { name, size, kind, count });
    }
    Ok(fields)
}

/// A little-endian number of the field's type.
fn number(raw: &[u8], field: &Field) -> f64 {
    let mut b = [0u8; 8];
    b[..raw.len().min(8)].copy_from_slice(&raw[..raw.len().min(8)]);
    match (field.kind, field.size) {
        (b'F', 4) => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        (b'F', _) => f64::from_le_bytes(b),
        (b'I', 1) => f64::from(b[0] as i8),
        (b'I', 2) => f64::from(i16::from_le_bytes([b[0], b[1]])),
        (b'I', 4) => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        (b'I', _) => i64::from_le_bytes(b) as f64,
        (_, 1) => f64::from(b[0]),
        (_, 2) => f64::from(u16::from_le_bytes([b[0], b[1]])),
        (_, 4) => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        _ => u64::from_le_bytes(b) as f64,
    }
}

/// A colour channel from a number of the field's type.
fn channel(v: f64, field: &Field) -> u8 {
    match field.kind {
        b'F' => channel_from_float(v),
        _ => channel_from_int(v as i64, 8 * field.size as u32),
    }
}

/// `[r, g, b]` of PCL's packed `0x00RRGGBB` (or `0xAARRGGBB`).
fn unpack(v: u32) -> [u8; 3] {
    [(v >> 16) as u8, (v >> 8) as u8, v as u8]
}

/// Reads every point of binary `data`, whose field `f` of point `i` starts at byte `at(i, f)` (the
/// caller has checked that every field of every point lies inside `data`).
fn read_binary(
    data: &[u8],
    header: &Header,
    xyz: [usize; 3],
    colour: Colour,
    at: impl Fn(usize, usize) -> usize,
) -> CloudBuilder {
    let fields = &header.fields;
    let raw =
        |i: usize, f: usize| data.get(at(i, f)..at(i, f) + fields[f].size).unwrap_or_default();
    let mut cloud = CloudBuilder::with_capacity(header.points);
    for i in 0..header.points {
        let p = xyz.map(|f| number(raw(i, f), &fields[f]));
        let rgb = match colour {
            Colour::Grey => [GREY; 3],
            Colour::Packed(f) => {
                unpack(<[u8; 4]>::try_from(raw(i, f)).map_or(0, u32::from_le_bytes))
            }
            Colour::Channels(c) => c.map(|f| channel(number(raw(i, f), &fields[f]), &fields[f])),
        };
        cloud.push(p, rgb);
    }
    cloud
}

fn read_ascii(
    body: &[u8],
    header: &Header,
    xyz: [usize; 3],
    colour: Colour,
    file: &str,
) -> Result<CloudFile, DataError> {
    let fields = &header.fields;
    let columns = prefix_sums(fields.iter().map(|f| f.count));
    let width: usize = fields.iter().map(|f| f.count).sum();
    let mut cloud = CloudBuilder::with_capacity(header.points.min(body.len() / 2 + 1));
    let mut lines = body
        .split(|&b| b == b'\n')
        .enumerate()
        .map(|(k, l)| (header.lines + 1 + k, l))
        .filter(|(_, l)| l.iter().any(|b| !b.is_ascii_whitespace()));
    for i in 0..header.points {
        let Some((line_number, raw)) = lines.next() else {
            return Err(DataError::Pcd {
                file: file.into(),
                reason: format!("DATA ascii: {} points declared, {i} found", header.points),
            });
        };
        let error = |reason: String| DataError::Pcd {
            file: file.into(),
            reason: format!("line {line_number}: {reason}"),
        };
        let text = std::str::from_utf8(raw).map_err(|_| error("not text".into()))?;
        let values: Vec<&str> = text.split_ascii_whitespace().collect();
        if values.len() < width {
            return Err(error(format!("{} values, expected {width}", values.len())));
        }
        let value = |f: usize| -> Result<f64, DataError> {
            let v = values[columns[f]];
            v.parse::<f64>()
                .map_err(|_| error(format!("field `{}`: `{v}` is not a number", fields[f].name)))
        };
        let p = [value(xyz[0])?, value(xyz[1])?, value(xyz[2])?];
        let rgb = match colour {
            Colour::Grey => [GREY; 3],
            Colour::Packed(f) => {
                let v = values[columns[f]];
                // A packed colour written as a float keeps its bits; as an integer, its value.
                let bits = match fields[f].kind {
                    b'F' => v.parse::<f32>().ok().map(f32::to_bits),
                    _ => v.parse::<i64>().ok().map(|n| n as u32),
                };
                unpack(bits.ok_or_else(|| {
                    error(format!("field `{}`: `{v}` is not a packed colour", fields[f].name))
                })?)
            }
            Colour::Channels(c) => [
                channel(value(c[0])?, &fields[c[0]]),
                channel(value(c[1])?, &fields[c[1]]),
                channel(value(c[2])?, &fields[c[2]]),
            ],
        };
        cloud.push(p, rgb);
    }
    cloud.finish(file)
}

#[cfg(test)]
mod tests {
    use super::super::lzf::lzf_literals;
    use super::*;
    use crate::data::PointCloud;

    fn header(fields: &str, size: &str, ty: &str, points: usize, data: &str) -> String {
        format!(
            "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {fields}\nSIZE {size}\n\
             TYPE {ty}\nCOUNT {}\nWIDTH {points}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n\
             POINTS {points}\nDATA {data}\n",
            vec!["1"; fields.split(' ').count()].join(" ")
        )
    }

    /// PCL's packed colour as the float whose bits it is.
    fn packed(r: u8, g: u8, b: u8) -> f32 {
        f32::from_bits(u32::from(r) << 16 | u32::from(g) << 8 | u32::from(b))
    }

    const POINTS: [([f32; 3], [u8; 3]); 3] = [
        ([0.0, 0.5, 1.0], [255, 0, 0]),
        ([f32::NAN, 0.0, 0.0], [1, 2, 3]),
        ([-2.0, 3.25, 0.125], [10, 20, 30]),
    ];

    fn check(cloud: &PointCloud) {
        assert_eq!(cloud.xyz, vec![[0.0, 0.5, 1.0], [-2.0, 3.25, 0.125]]);
        assert_eq!(cloud.rgb, vec![[255, 0, 0], [10, 20, 30]]);
        assert_eq!(cloud.pixel, vec![(0, 0), (0, 2)]);
    }

    #[test]
    fn ascii_with_packed_float_rgb() {
        let mut text = header("x y z rgb", "4 4 4 4", "F F F F", 3, "ascii");
        for (p, c) in POINTS {
            text += &format!("{} {} {} {:e}\n", p[0], p[1], p[2], packed(c[0], c[1], c[2]));
        }
        check(&read_pcd(text.as_bytes(), "a.pcd").unwrap().cloud);
    }

    #[test]
    fn ascii_with_separate_channels_and_an_integer_rgba() {
        let mut text = header("x y z r g b", "4 4 4 1 1 1", "F F F U U U", 3, "ascii");
        for (p, c) in POINTS {
            text += &format!("{} {} {} {} {} {}\n", p[0], p[1], p[2], c[0], c[1], c[2]);
        }
        check(&read_pcd(text.as_bytes(), "a.pcd").unwrap().cloud);
        let mut text = header("x y z rgba", "4 4 4 4", "F F F U", 3, "ascii");
        for (p, c) in POINTS {
            let v = 0xff00_0000u32 | u32::from(c[0]) << 16 | u32::from(c[1]) << 8 | u32::from(c[2]);
            text += &format!("{} {} {} {v}\n", p[0], p[1], p[2]);
        }
        check(&read_pcd(text.as_bytes(), "a.pcd").unwrap().cloud);
    }

    /// Binary records: x y z as f32, a 2-byte padding field, normals (count 3) and packed rgb.
    fn binary_records() -> (String, Vec<Vec<u8>>) {
        let text = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z _ normal rgb\nSIZE 4 4 4 2 4 4\n\
                    TYPE F F F U F F\nCOUNT 1 1 1 1 3 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\n";
        let fields = POINTS
            .iter()
            .map(|(p, c)| {
                let mut per_field: Vec<Vec<u8>> =
                    p.iter().map(|v| v.to_le_bytes().to_vec()).collect();
                per_field.push(vec![0xAB, 0xCD]);
                per_field.push([1.0f32, 0.0, 0.0].iter().flat_map(|v| v.to_le_bytes()).collect());
                per_field.push(packed(c[0], c[1], c[2]).to_le_bytes().to_vec());
                per_field.concat()
            })
            .collect();
        (text.to_string(), fields)
    }

    #[test]
    fn binary_records_with_padding_and_normals() {
        let (text, records) = binary_records();
        let mut bytes = format!("{text}DATA binary\n").into_bytes();
        bytes.extend(records.concat());
        check(&read_pcd(&bytes, "b.pcd").unwrap().cloud);
        let err = read_pcd(&bytes[..bytes.len() - 1], "b.pcd").unwrap_err();
        assert!(
            err.to_string().contains("3 points of 30 bytes need more than the 89 bytes"),
            "{err}"
        );
    }

    #[test]
    fn binary_compressed_field_by_field() {
        let (text, records) = binary_records();
        // Transpose the records to PCL's field-by-field layout.
        let widths = [4, 4, 4, 2, 12, 4];
        let mut columns = Vec::new();
        let mut start = 0;
        for w in widths {
            for r in &records {
                columns.extend_from_slice(&r[start..start + w]);
            }
            start += w;
        }
        let lzf = lzf_literals(&columns);
        let mut bytes = format!("{text}DATA binary_compressed\n").into_bytes();
        bytes.extend((lzf.len() as u32).to_le_bytes());
        bytes.extend((columns.len() as u32).to_le_bytes());
        bytes.extend(&lzf);
        check(&read_pcd(&bytes, "c.pcd").unwrap().cloud);
        // A wrong uncompressed size is an error, not a misread.
        let at = text.len() + "DATA binary_compressed\n".len() + 4;
        bytes[at] += 1;
        let err = read_pcd(&bytes, "c.pcd").unwrap_err();
        assert!(err.to_string().contains("are not the declared 91 uncompressed bytes"), "{err}");
    }

    #[test]
    fn no_colour_is_grey_and_doubles_and_integers_are_read() {
        let mut bytes = header("x y z", "8 2 1", "F I U", 1, "binary").into_bytes();
        bytes.extend(1.5f64.to_le_bytes());
        bytes.extend((-3i16).to_le_bytes());
        bytes.push(7);
        let cloud = read_pcd(&bytes, "d.pcd").unwrap().cloud;
        assert_eq!(cloud.xyz, vec![[1.5, -3.0, 7.0]]);
        assert_eq!(cloud.rgb, vec![[GREY; 3]]);
    }

    #[test]
    fn errors_name_the_file_line_and_field() {
        let err =
            read_pcd(header("x y", "4 4", "F F", 1, "ascii").as_bytes(), "e.pcd").unwrap_err();
        assert_eq!(err.to_string(), "e.pcd: field `FIELDS z`: missing (the fields: x y)");
        let err =
            read_pcd(header("x y z", "4 4", "F F F", 1, "ascii").as_bytes(), "e.pcd").unwrap_err();
        assert_eq!(
            err.to_string(),
            "e.pcd: not a readable PCD file: header line 11: SIZE has 2 values for 3 FIELDS"
        );
        let err = read_pcd(header("x y z", "4 4 4", "F F D", 1, "ascii").as_bytes(), "e.pcd")
            .unwrap_err();
        assert!(err.to_string().contains("header line 5: TYPE `D` is not F, I or U"), "{err}");
        let text = header("x y z", "4 4 4", "F F F", 2, "ascii") + "1 2 3\n4 five 6\n";
        let err = read_pcd(text.as_bytes(), "e.pcd").unwrap_err();
        assert_eq!(
            err.to_string(),
            "e.pcd: not a readable PCD file: line 13: field `y`: `five` is not a number"
        );
        let text = header("x y z", "4 4 4", "F F F", 3, "ascii") + "1 2 3\n\n4 5 6\n";
        let err = read_pcd(text.as_bytes(), "e.pcd").unwrap_err();
        assert!(err.to_string().ends_with("DATA ascii: 3 points declared, 2 found"), "{err}");
        let text = header("x y z", "4 4 4", "F F F", 1, "ascii").replace("POINTS 1", "POINTS 2");
        let err = read_pcd(text.as_bytes(), "e.pcd").unwrap_err();
        assert!(err.to_string().contains("POINTS 2 is not WIDTH x HEIGHT = 1 x 1"), "{err}");
        let err = read_pcd(b"ply\nformat ascii 1.0\n", "e.pcd").unwrap_err();
        assert!(
            err.to_string().contains("header line 1: `ply` is not a PCD header keyword"),
            "{err}"
        );
        let err = read_pcd(b"", "e.pcd").unwrap_err();
        assert!(err.to_string().contains("no DATA line"), "{err}");
    }
}

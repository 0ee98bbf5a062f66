//! PLY point clouds (Stanford polygon files, as Open3D, MeshLab, CloudCompare and most scanners write
//! them) to a [`PointCloud`](crate::data::PointCloud), with the `ply-rs-bw` parser.
//!
//! Accepted:
//! - `format ascii 1.0`, `format binary_little_endian 1.0` and `format binary_big_endian 1.0`;
//! - an element `vertex` with scalar properties `x`, `y`, `z` of any numeric type (`char` .. `double`,
//!   or the `int8` .. `float64` names), in metres, in the world frame the policy works in (see
//!   [`super::fit`] for scans that are not);
//! - optional colour `red`, `green`, `blue` (also `r`, `g`, `b` or `diffuse_red` ...): 8-bit integers as
//!   they are, 16-bit integers scaled to 8 bits, floats taken as `0..1`; without colour every point is
//!   grey ([`GREY`]);
//! - any other vertex property (normals, alpha, intensity, lists), and any other element (faces,
//!   edges, before or after the vertices), which is read past and ignored.
//!
//! Vertices with a coordinate that is NaN or infinite are dropped, as in every cloud reader; every kept
//! point's `pixel` is `(0, its vertex index in the file)`. Binary files carry NaN as usual; in an
//! ascii file the words `nan` and `inf` (any case, signed, `infinity` too) are read as an overflowing
//! number, because the parser's grammar has no words, so those vertices are dropped the same way.

use super::cloud_file::{CloudBuilder, CloudFile, GREY, channel_from_float, channel_from_int};
use crate::data::DataError;
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{PropertyAccess, PropertyAccessResult, PropertyType};
use std::borrow::Cow;
use std::io::Cursor;

/// The longest parser message kept in an error (a garbled ascii line can be megabytes long).
const MAX_REASON_CHARS: usize = 300;

/// What a vertex property is to the reader.
#[derive(Clone, Copy)]
enum Role {
    Coordinate(usize),
    Colour(usize),
}

fn role(name: &str) -> Option<Role> {
    Some(match name {
        "x" => Role::Coordinate(0),
        "y" => Role::Coordinate(1),
        "z" => Role::Coordinate(2),
        "red" | "r" | "diffuse_red" => Role::Colour(0),
        "green" | "g" | "diffuse_green" => Role::Colour(1),
        "blue" | "b" | "diffuse_blue" => Role::Colour(2),
        _ => return None,
    })
}

/// One vertex as the parser fills it.
#[derive(Clone, Copy)]
struct Vertex {
    xyz: [f64; 3],
    rgb: [u8; 3],
}

impl Vertex {
    fn set(
        &mut self,
        name: &str,
        value: f64,
        channel: impl FnOnce() -> u8,
    ) -> PropertyAccessResult {
        match role(name) {
            Some(Role::Coordinate(a)) => self.xyz[a] = value,
            Some(Role::Colour(c)) => self.rgb[c] = channel(),
            None => return PropertyAccessResult::Ignored,
        }
        PropertyAccessResult::Set
    }
}

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Self { xyz: [f64::NAN; 3], rgb: [GREY; 3] }
    }
    fn set_char(&mut self, name: &str, v: i8) -> PropertyAccessResult {
        self.set(name, v.into(), || channel_from_int(v.into(), 8))
    }
    fn set_uchar(&mut self, name: &str, v: u8) -> PropertyAccessResult {
        self.set(name, v.into(), || v)
    }
    fn set_short(&mut self, name: &str, v: i16) -> PropertyAccessResult {
        self.set(name, v.into(), || channel_from_int(v.into(), 16))
    }
    fn set_ushort(&mut self, name: &str, v: u16) -> PropertyAccessResult {
        self.set(name, v.into(), || channel_from_int(v.into(), 16))
    }
    fn set_int(&mut self, name: &str, v: i32) -> PropertyAccessResult {
        self.set(name, v.into(), || channel_from_int(v.into(), 32))
    }
    fn set_uint(&mut self, name: &str, v: u32) -> PropertyAccessResult {
        self.set(name, v.into(), || channel_from_int(v.into(), 32))
    }
    fn set_float(&mut self, name: &str, v: f32) -> PropertyAccessResult {
        self.set(name, v.into(), || channel_from_float(v.into()))
    }
    fn set_double(&mut self, name: &str, v: f64) -> PropertyAccessResult {
        self.set(name, v, || channel_from_float(v))
    }
}

/// An element the reader reads past: every property is ignored.
struct Skipped;

impl PropertyAccess for Skipped {
    fn new() -> Self {
        Self
    }
}

fn reason(e: &ply_rs_bw::parser::ParseError) -> String {
    let text = e.to_string().split_whitespace().collect::<Vec<_>>().join(" ");
    match text.char_indices().nth(MAX_REASON_CHARS) {
        Some((cut, _)) => format!("{} ...", &text[..cut]),
        None => text,
    }
}

/// An ascii file's payload with its `nan` / `inf` words as `1e999` (which parses as infinity, a
/// coordinate the reader drops); any other file as it is.
fn non_numbers_as_overflow(bytes: &[u8]) -> Cow<'_, [u8]> {
    const END: &[u8] = b"end_header";
    let Some(end) = bytes.windows(END.len()).position(|w| w == END) else {
        return Cow::Borrowed(bytes);
    };
    let (header, payload) = bytes.split_at(end + END.len());
    let ascii = header.windows(12).any(|w| w == b"format ascii");
    if !ascii || !payload.iter().any(u8::is_ascii_alphabetic) {
        return Cow::Borrowed(bytes);
    }
    let mut out = Vec::with_capacity(bytes.len());
    out.extend_from_slice(header);
    // Each piece is a token and the one whitespace byte after it (or a lone whitespace byte).
    for piece in payload.split_inclusive(u8::is_ascii_whitespace) {
        let token = piece.trim_ascii_end();
        let (sign, name) = match token.split_first() {
            Some((b'-', name)) => (&b"-"[..], name),
            Some((b'+', name)) => (&b""[..], name),
            _ => (&b""[..], token),
        };
        if ["nan", "inf", "infinity"].iter().any(|w| name.eq_ignore_ascii_case(w.as_bytes())) {
            out.extend_from_slice(sign);
            out.extend_from_slice(b"1e999");
            out.extend_from_slice(&piece[token.len()..]);
        } else {
            out.extend_from_slice(piece);
        }
    }
    Cow::Owned(out)
}

/// Reads a PLY file's vertices; `file` names it in errors.
pub fn read_ply(bytes: &[u8], file: &str) -> Result<CloudFile, DataError> {
    let bytes = non_numbers_as_overflow(bytes);
    let bytes: &[u8] = &bytes;
    let ply_error =
        |e: ply_rs_bw::parser::ParseError| DataError::Ply { file: file.into(), reason: reason(&e) };
    let mut reader = Reader::new(Cursor::new(bytes));
    let parser = Parser::<Vertex>::new();
    let header = parser.read_header(&mut reader).map_err(ply_error)?;
    let Some(vertex) = header.elements.get("vertex") else {
        let found: Vec<&str> = header.elements.keys().map(String::as_str).collect();
        return Err(DataError::Field {
            file: file.into(),
            field: "element vertex".into(),
            reason: format!("missing (the file's elements: {})", list_or_none(&found)),
        });
    };
    for axis in ["x", "y", "z"] {
        let field = || format!("vertex.{axis}");
        match vertex.properties.get(axis).map(|p| &p.data_type) {
            Some(PropertyType::Scalar(_)) => {}
            Some(PropertyType::List(..)) => {
                return Err(DataError::Field {
                    file: file.into(),
                    field: field(),
                    reason: "is a list, expected a number".into(),
                });
            }
            None => {
                let found: Vec<&str> = vertex.properties.keys().map(String::as_str).collect();
                return Err(DataError::Field {
                    file: file.into(),
                    field: field(),
                    reason: format!("missing (the vertex properties: {})", list_or_none(&found)),
                });
            }
        }
    }
    // Elements come in header order: read past those before the vertices.
    for (_, element) in header.elements.iter().take_while(|(name, _)| *name != "vertex") {
        Parser::<Skipped>::new()
            .read_payload_for_element(&mut reader, element, &header)
            .map_err(ply_error)?;
    }
    let vertices =
        parser.read_payload_for_element(&mut reader, vertex, &header).map_err(ply_error)?;
    let mut cloud = CloudBuilder::with_capacity(vertices.len());
    for v in &vertices {
        cloud.push(v.xyz, v.rgb);
    }
    cloud.finish(file)
}

fn list_or_none(names: &[&str]) -> String {
    if names.is_empty() { "none".into() } else { names.join(", ") }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ASCII: &str = "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 2\n\
        property float x\nproperty float y\nproperty float z\nproperty float nx\n\
        property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n\
        element face 1\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0 1 255 0 0 255\n0.5 -1.25 2 1 0 255 0 255\n3 0 1 1\n";

    #[test]
    fn ascii_nan_and_inf_vertices_are_dropped() {
        let head = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
            property double z\nend_header\n";
        let body = "1 2 3\nnan 0 0\n0 -INF 0\n4 5 +Infinity\n";
        let CloudFile { cloud, dropped } =
            read_ply(format!("{head}{body}").as_bytes(), "holes.ply").unwrap();
        assert_eq!(dropped, 3);
        assert_eq!(cloud.xyz, vec![[1.0, 2.0, 3.0]]);
        assert_eq!(cloud.pixel, vec![(0, 0)]);
        let err =
            read_ply(format!("{}nan nan nan\n", head.replace('4', "1")).as_bytes(), "all.ply");
        assert_eq!(err.unwrap_err().to_string(), "all.ply: no finite point (of 1 in the file)");
        // Other words are still refused with the line at fault.
        let err = read_ply(format!("{}1 2 three\n", head.replace('4', "1")).as_bytes(), "w.ply");
        assert!(err.unwrap_err().to_string().contains("three"));
    }

    #[test]
    fn ascii_with_colours_normals_and_faces() {
        let cloud = read_ply(ASCII.as_bytes(), "scan.ply").unwrap().cloud;
        assert_eq!(cloud.xyz, vec![[0.0, 0.0, 0.0], [0.5, -1.25, 2.0]]);
        assert_eq!(cloud.rgb, vec![[255, 0, 0], [0, 255, 0]]);
        assert_eq!(cloud.pixel, vec![(0, 0), (0, 1)]);
        // Windows line ends read the same.
        let crlf = ASCII.replace('\n', "\r\n");
        assert_eq!(read_ply(crlf.as_bytes(), "scan.ply").unwrap().cloud, cloud);
    }

    /// A binary PLY: faces first, then vertices of double `x y z` (the middle one NaN) and float
    /// colours.
    fn binary(big_endian: bool) -> Vec<u8> {
        let format = if big_endian { "binary_big_endian" } else { "binary_little_endian" };
        let mut out = format!(
            "ply\nformat {format} 1.0\nelement face 2\nproperty list uchar uint vertex_indices\n\
             element vertex 3\nproperty double x\nproperty double y\nproperty double z\n\
             property float red\nproperty float green\nproperty float blue\nend_header\n"
        )
        .into_bytes();
        let u32b = |v: u32| if big_endian { v.to_be_bytes() } else { v.to_le_bytes() };
        let f64b = |v: f64| if big_endian { v.to_be_bytes() } else { v.to_le_bytes() };
        let f32b = |v: f32| if big_endian { v.to_be_bytes() } else { v.to_le_bytes() };
        for face in [[0u32, 1, 0], [1, 0, 1]] {
            out.push(3);
            face.iter().for_each(|&i| out.extend(u32b(i)));
        }
        let vertices = [
            ([1.5, 2.0, -3.0], [1.0f32, 0.5, 0.0]),
            ([f64::NAN, 0.0, 0.0], [1.0, 1.0, 1.0]),
            ([0.1, 0.2, 0.3], [0.0, 0.0, 1.0]),
        ];
        for (p, c) in vertices {
            p.iter().for_each(|&x| out.extend(f64b(x)));
            c.iter().for_each(|&x| out.extend(f32b(x)));
        }
        out
    }

    #[test]
    fn binary_both_endians_with_faces_first() {
        for big_endian in [false, true] {
            let cloud = read_ply(&binary(big_endian), "b.ply").unwrap().cloud;
            assert_eq!(cloud.xyz, vec![[1.5, 2.0, -3.0], [0.1, 0.2, 0.3]], "{big_endian}");
            assert_eq!(cloud.rgb, vec![[255, 128, 0], [0, 0, 255]]);
            // The NaN vertex is dropped; indices are the file's.
            assert_eq!(cloud.pixel, vec![(0, 0), (0, 2)]);
        }
    }

    #[test]
    fn no_colour_is_grey_and_integer_coordinates_are_read() {
        let ply = "ply\nformat ascii 1.0\nelement vertex 2\nproperty int x\nproperty short y\n\
                   property uchar z\nend_header\n1 -2 3\n4 5 6\n";
        let cloud = read_ply(ply.as_bytes(), "i.ply").unwrap().cloud;
        assert_eq!(cloud.xyz, vec![[1.0, -2.0, 3.0], [4.0, 5.0, 6.0]]);
        assert_eq!(cloud.rgb, vec![[GREY; 3]; 2]);
    }

    #[test]
    fn errors_name_the_file_and_the_field() {
        let no_z = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
                    end_header\n0 0\n";
        let err = read_ply(no_z.as_bytes(), "d/no_z.ply").unwrap_err();
        assert_eq!(
            err.to_string(),
            "d/no_z.ply: field `vertex.z`: missing (the vertex properties: x, y)"
        );
        let mesh_only = "ply\nformat ascii 1.0\nelement face 0\n\
                         property list uchar int vertex_indices\nend_header\n";
        let err = read_ply(mesh_only.as_bytes(), "m.ply").unwrap_err();
        assert_eq!(
            err.to_string(),
            "m.ply: field `element vertex`: missing (the file's elements: face)"
        );

        let truncated = &binary(false)[..binary(false).len() - 5];
        let err = read_ply(truncated, "t.ply").unwrap_err();
        assert!(matches!(&err, DataError::Ply { file, .. } if file == "t.ply"), "{err}");
        let err = read_ply(b"\x89PNG\r\n\x1a\n", "p.ply").unwrap_err();
        assert!(err.to_string().starts_with("p.ply: not a readable PLY file: "), "{err}");
        let short = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n\
                     property float z\nend_header\n0 0 0\n";
        let err = read_ply(short.as_bytes(), "s.ply").unwrap_err();
        assert!(matches!(err, DataError::Ply { .. }), "{err}");
        let mut all_nan = b"ply\nformat binary_little_endian 1.0\nelement vertex 1\n\
                            property float x\nproperty float y\nproperty float z\nend_header\n"
            .to_vec();
        all_nan.extend([f32::NAN.to_le_bytes(); 3].concat());
        let err = read_ply(&all_nan, "n.ply").unwrap_err();
        assert_eq!(err, DataError::NoPoints { file: "n.ply".into(), total: 1 });
        // An ascii file whose only vertex is `nan` is refused the same way (no longer as unreadable).
        let ascii_nan = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
                         property float z\nend_header\nnan 0 0\n";
        let err = read_ply(ascii_nan.as_bytes(), "a.ply").unwrap_err();
        assert_eq!(err, DataError::NoPoints { file: "a.ply".into(), total: 1 });
    }

    #[test]
    fn a_huge_declared_count_on_a_small_file_is_an_error_not_an_allocation() {
        let ply = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n\
                   property float x\nproperty float y\nproperty float z\nend_header\n";
        let mut bytes = ply.as_bytes().to_vec();
        bytes.extend([0u8; 24]);
        assert!(matches!(read_ply(&bytes, "h.ply"), Err(DataError::Ply { .. })));
    }
}

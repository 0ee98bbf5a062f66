//! The camera JSON of an RGB-D scan: image size, pinhole intrinsics, the camera's pose in the world, and
//! how the depth PNG encodes distance. Two layouts are read.
//!
//! **sgrv2's own** (every key but `width`, `height` and `intrinsics` optional):
//! ```json
//! {
//!   "width": 640, "height": 480,
//!   "intrinsics": [[fx, 0, cx], [0, fy, cy], [0, 0, 1]],
//!   "extrinsics": [[r00, r01, r02, tx], [r10, r11, r12, ty], [r20, r21, r22, tz], [0, 0, 0, 1]],
//!   "depth_encoding": "millimetres",
//!   "depth_scale": 1000,
//!   "near": 0.01, "far": 4.5
//! }
//! ```
//! - `intrinsics`: pixels, row-major. Focal lengths may be positive (OpenCV, Open3D: camera x right, y
//!   down, z forward) or negative (RLBench / PyRep); see [`crate::geometry::camera`].
//! - `extrinsics`: the **camera-to-world** transform, row-major (RLBench's convention); identity when
//!   absent, so the points stay in the camera's frame.
//! - `depth_encoding`: `"millimetres"` (the default) for a 16-bit grey PNG holding `depth_scale` units
//!   per metre (default 1000, i.e. millimetres; 0 means "no reading"), or `"rlbench"` for RLBench's
//!   24-bit RGB encoding between `near` and `far` (metres; both required then).
//!
//! **Open3D's** `PinholeCameraIntrinsic` as `o3d.io.write_pinhole_camera_intrinsic` writes it,
//! `{"width": W, "height": H, "intrinsic_matrix": [fx, 0, 0, 0, fy, 0, cx, cy, 1]}` (column-major), with
//! the optional keys above (`extrinsics`, `depth_scale`, ...) beside it; or `PinholeCameraParameters`
//! (`o3d.io.write_pinhole_camera_parameters`): `{"intrinsic": {...as above...}, "extrinsic": [16
//! numbers]}`, where `extrinsic` is Open3D's **world-to-camera** matrix, column-major (it is inverted
//! here).

use crate::data::DataError;
use crate::data::rlbench::images::{DepthEncoding, MAX_IMAGE_SIDE};
use crate::geometry::{Camera, PinholeIntrinsics};
use nalgebra::Matrix4;
use serde_json::{Map, Value};

/// A scan camera: the calibration and how its depth image encodes distance.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanCamera {
    /// Size, intrinsics and camera-to-world pose.
    pub camera: Camera,
    /// The depth PNG's encoding.
    pub depth: ScanDepth,
}

/// How a scan's depth PNG encodes distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ScanDepth {
    /// 16-bit grey, `units_per_metre` units per metre (1000: millimetres); 0 means "no reading".
    Scaled {
        /// Units per metre (`depth_scale`).
        units_per_metre: f64,
    },
    /// RLBench's 24-bit RGB encoding between `near` and `far`.
    Rlbench {
        /// Near distance (metres).
        near: f64,
        /// Far distance (metres).
        far: f64,
    },
}

impl ScanDepth {
    /// The decoder's encoding (16-bit values are decoded as millimetres, then rescaled).
    pub fn encoding(&self) -> DepthEncoding {
        match *self {
            Self::Scaled { .. } => DepthEncoding::Millimetres16,
            Self::Rlbench { near, far } => DepthEncoding::Rlbench24 { near, far },
        }
    }
}

/// Reads a camera JSON in either layout; `file` names it in errors.
pub fn parse_camera_json(bytes: &[u8], file: &str) -> Result<ScanCamera, DataError> {
    let value: Value = serde_json::from_slice(bytes)
        .map_err(|e| DataError::Json { file: file.into(), reason: e.to_string() })?;
    let json = Json { file };
    let Value::Object(top) = &value else {
        return Err(
            json.error("(top level)", format!("expected an object, found {}", shown(&value)))
        );
    };
    let (intrinsics, sizes, prefix) = if let Some(inner) = top.get("intrinsic") {
        let Value::Object(inner) = inner else {
            return Err(
                json.error("intrinsic", format!("expected an object, found {}", shown(inner)))
            );
        };
        (json.open3d_intrinsics(inner, "intrinsic.")?, inner, "intrinsic.")
    } else if top.contains_key("intrinsic_matrix") {
        (json.open3d_intrinsics(top, "")?, top, "")
    } else {
        let k = json.matrix::<3, 3>(json.require(top, "intrinsics", INTRINSICS)?, "intrinsics")?;
        (json.intrinsics(PinholeIntrinsics::from_matrix(&k), "intrinsics")?, top, "")
    };
    let width = json.side(sizes, "width", prefix)?;
    let height = json.side(sizes, "height", prefix)?;
    let extrinsics = match (top.get("extrinsics"), top.get("extrinsic")) {
        (Some(e), _) => json.transform(json.matrix::<4, 4>(e, "extrinsics")?, "extrinsics")?,
        (None, Some(e)) => json.open3d_extrinsic(e)?,
        (None, None) => std::array::from_fn(|r| std::array::from_fn(|c| f64::from(r == c))),
    };
    let depth = json.depth(top)?;
    Ok(ScanCamera { camera: Camera { width, height, intrinsics, extrinsics }, depth })
}

const INTRINSICS: &str = "[[fx, 0, cx], [0, fy, cy], [0, 0, 1]], or Open3D's `intrinsic_matrix`";

/// A JSON value as an error message shows it (cut short).
fn shown(v: &Value) -> String {
    let text = v.to_string();
    match text.char_indices().nth(60) {
        Some((cut, _)) => format!("{} ...", &text[..cut]),
        None => text,
    }
}

/// Field readers that name the file and the field in their errors.
struct Json<'a> {
    file: &'a str,
}

impl Json<'_> {
    fn error(&self, field: &str, reason: String) -> DataError {
        DataError::Field { file: self.file.into(), field: field.into(), reason }
    }

    fn require<'v>(
        &self,
        object: &'v Map<String, Value>,
        key: &str,
        expected: &str,
    ) -> Result<&'v Value, DataError> {
        object.get(key).ok_or_else(|| self.error(key, format!("missing (expected {expected})")))
    }

    fn number(&self, v: &Value, field: &str) -> Result<f64, DataError> {
        v.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
            self.error(field, format!("expected a finite number, found {}", shown(v)))
        })
    }

    fn numbers(&self, v: &Value, n: usize, field: &str) -> Result<Vec<f64>, DataError> {
        match v.as_array() {
            Some(items) if items.len() == n => items
                .iter()
                .enumerate()
                .map(|(i, x)| self.number(x, &format!("{field}[{i}]")))
                .collect(),
            _ => Err(self.error(field, format!("expected {n} numbers, found {}", shown(v)))),
        }
    }

    /// A row-major `R x C` matrix written as `R` arrays of `C` numbers.
    fn matrix<const R: usize, const C: usize>(
        &self,
        v: &Value,
        field: &str,
    ) -> Result<[[f64; C]; R], DataError> {
        let rows = match v.as_array() {
            Some(rows) if rows.len() == R => rows,
            _ => {
                return Err(self.error(
                    field,
                    format!("expected {R} rows of {C} numbers, found {}", shown(v)),
                ));
            }
        };
        let mut m = [[0.0; C]; R];
        for (r, row) in rows.iter().enumerate() {
            let row = self.numbers(row, C, &format!("{field}[{r}]"))?;
            m[r].copy_from_slice(&row);
        }
        Ok(m)
    }

    fn side(&self, object: &Map<String, Value>, key: &str, prefix: &str) -> Result<u32, DataError> {
        let field = format!("{prefix}{key}");
        let v = object.get(key).ok_or_else(|| self.error(&field, "missing".into()))?;
        v.as_u64()
            .filter(|&n| (1..=u64::from(MAX_IMAGE_SIDE)).contains(&n))
            .map(|n| n as u32)
            .ok_or_else(|| {
                self.error(
                    &field,
                    format!("expected a pixel count 1 to {MAX_IMAGE_SIDE}, found {}", shown(v)),
                )
            })
    }

    fn intrinsics(
        &self,
        k: PinholeIntrinsics,
        field: &str,
    ) -> Result<PinholeIntrinsics, DataError> {
        if k.fx == 0.0 || k.fy == 0.0 {
            return Err(self.error(
                field,
                format!("focal lengths fx = {}, fy = {} must not be 0", k.fx, k.fy),
            ));
        }
        Ok(k)
    }

    /// Open3D's `intrinsic_matrix`: 9 numbers, column-major.
    fn open3d_intrinsics(
        &self,
        object: &Map<String, Value>,
        prefix: &str,
    ) -> Result<PinholeIntrinsics, DataError> {
        let field = format!("{prefix}intrinsic_matrix");
        let v = object.get("intrinsic_matrix").ok_or_else(|| {
            self.error(&field, "missing (expected 9 numbers, column-major)".into())
        })?;
        let m = self.numbers(v, 9, &field)?;
        self.intrinsics(PinholeIntrinsics { fx: m[0], fy: m[4], cx: m[6], cy: m[7] }, &field)
    }

    /// A rigid transform's last row must be `[0, 0, 0, 1]`.
    fn transform(&self, m: [[f64; 4]; 4], field: &str) -> Result<[[f64; 4]; 4], DataError> {
        if m[3] != [0.0, 0.0, 0.0, 1.0] {
            return Err(
                self.error(field, format!("the last row is {:?}, expected [0, 0, 0, 1]", m[3]))
            );
        }
        Ok(m)
    }

    /// Open3D's `extrinsic`: world-to-camera, 16 numbers column-major; returned camera-to-world.
    fn open3d_extrinsic(&self, v: &Value) -> Result<[[f64; 4]; 4], DataError> {
        let m = self.numbers(v, 16, "extrinsic")?;
        let world_to_camera = self.transform(
            std::array::from_fn(|r| std::array::from_fn(|c| m[4 * c + r])),
            "extrinsic",
        )?;
        let inverse = Matrix4::from_fn(|r, c| world_to_camera[r][c])
            .try_inverse()
            .ok_or_else(|| self.error("extrinsic", "is not invertible".into()))?;
        Ok(std::array::from_fn(|r| std::array::from_fn(|c| inverse[(r, c)])))
    }

    fn depth(&self, top: &Map<String, Value>) -> Result<ScanDepth, DataError> {
        let encoding = match top.get("depth_encoding") {
            None => "millimetres",
            Some(v) => v.as_str().ok_or_else(|| {
                self.error(
                    "depth_encoding",
                    format!("expected \"millimetres\" or \"rlbench\", found {}", shown(v)),
                )
            })?,
        };
        match encoding {
            "millimetres" => {
                let units_per_metre = match top.get("depth_scale") {
                    None => 1000.0,
                    Some(v) => self.number(v, "depth_scale")?,
                };
                if units_per_metre <= 0.0 {
                    return Err(self.error(
                        "depth_scale",
                        format!("is {units_per_metre}, expected units per metre > 0"),
                    ));
                }
                Ok(ScanDepth::Scaled { units_per_metre })
            }
            "rlbench" => {
                let near = self
                    .number(self.require(top, "near", "metres, for \"rlbench\" depth")?, "near")?;
                let far =
                    self.number(self.require(top, "far", "metres, for \"rlbench\" depth")?, "far")?;
                if !(0.0 <= near && near < far) {
                    return Err(self.error(
                        "far",
                        format!("near = {near}, far = {far}: expected 0 <= near < far"),
                    ));
                }
                Ok(ScanDepth::Rlbench { near, far })
            }
            other => Err(self.error(
                "depth_encoding",
                format!("\"{other}\" is not \"millimetres\" or \"rlbench\""),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ScanCamera, DataError> {
        parse_camera_json(text.as_bytes(), "scan/camera.json")
    }

    #[test]
    fn our_layout_with_defaults() {
        let cam = parse(
            r#"{"width": 4, "height": 3, "intrinsics": [[2, 0, 1.5], [0, 2.5, 1], [0, 0, 1]]}"#,
        )
        .unwrap();
        assert_eq!((cam.camera.width, cam.camera.height), (4, 3));
        assert_eq!(cam.camera.intrinsics, PinholeIntrinsics { fx: 2.0, fy: 2.5, cx: 1.5, cy: 1.0 });
        assert_eq!(cam.camera.extrinsics[0], [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(cam.camera.extrinsics[3], [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(cam.depth, ScanDepth::Scaled { units_per_metre: 1000.0 });
        let cam = parse(
            r#"{"width": 4, "height": 3, "intrinsics": [[-2, 0, 2], [0, -2, 1.5], [0, 0, 1]],
                "extrinsics": [[1, 0, 0, 0.5], [0, 1, 0, 0], [0, 0, 1, 1], [0, 0, 0, 1]],
                "depth_encoding": "rlbench", "near": 0.01, "far": 4.5}"#,
        )
        .unwrap();
        assert_eq!(cam.camera.extrinsics[0][3], 0.5);
        assert_eq!(cam.depth, ScanDepth::Rlbench { near: 0.01, far: 4.5 });
        assert_eq!(cam.depth.encoding(), DepthEncoding::Rlbench24 { near: 0.01, far: 4.5 });
    }

    #[test]
    fn open3d_intrinsic_and_parameters() {
        let cam = parse(
            r#"{"width": 640, "height": 480, "depth_scale": 5000,
                "intrinsic_matrix": [525.0, 0.0, 0.0, 0.0, 526.0, 0.0, 319.5, 239.5, 1.0]}"#,
        )
        .unwrap();
        assert_eq!(
            cam.camera.intrinsics,
            PinholeIntrinsics { fx: 525.0, fy: 526.0, cx: 319.5, cy: 239.5 }
        );
        assert_eq!(cam.depth, ScanDepth::Scaled { units_per_metre: 5000.0 });
        // World-to-camera: the camera sits at x = 2 (a translation by -2), column-major.
        let cam = parse(
            r#"{"class_name": "PinholeCameraParameters",
                "extrinsic": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -2, 0, 0, 1],
                "intrinsic": {"width": 8, "height": 6, "intrinsic_matrix": [4, 0, 0, 0, 4, 0, 4, 3, 1]},
                "version_major": 1, "version_minor": 0}"#,
        )
        .unwrap();
        assert_eq!((cam.camera.width, cam.camera.height), (8, 6));
        assert_eq!(cam.camera.extrinsics[0], [1.0, 0.0, 0.0, 2.0]);
        assert_eq!(cam.camera.pixel_to_world(4.0, 3.0, 1.0), [2.0, 0.0, 1.0]);
    }

    #[test]
    fn errors_name_the_file_and_the_field() {
        let err = parse(r#"{"width": 4, "height": 3}"#).unwrap_err();
        assert!(
            err.to_string().starts_with("scan/camera.json: field `intrinsics`: missing"),
            "{err}"
        );
        let err = parse(
            r#"{"width": 4, "height": 3, "intrinsics": [[2, 0, 1], [0, "f", 1], [0, 0, 1]]}"#,
        )
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "scan/camera.json: field `intrinsics[1][1]`: expected a finite number, found \"f\""
        );
        let err =
            parse(r#"{"width": 0, "height": 3, "intrinsics": [[2, 0, 1], [0, 2, 1], [0, 0, 1]]}"#)
                .unwrap_err();
        assert!(
            err.to_string().contains("field `width`: expected a pixel count 1 to 4096, found 0"),
            "{err}"
        );
        let err = parse(
            r#"{"intrinsic": {"width": 8, "intrinsic_matrix": [4, 0, 0, 0, 4, 0, 4, 3, 1]}}"#,
        )
        .unwrap_err();
        assert!(err.to_string().contains("field `intrinsic.height`: missing"), "{err}");
        let base = r#""width": 4, "height": 3, "intrinsics": [[2, 0, 1], [0, 2, 1], [0, 0, 1]]"#;
        let err =
            parse(&format!(r#"{{{base}, "depth_encoding": "rlbench", "near": 1}}"#)).unwrap_err();
        assert!(err.to_string().contains("field `far`: missing"), "{err}");
        let err = parse(&format!(r#"{{{base}, "depth_encoding": "inches"}}"#)).unwrap_err();
        assert!(
            err.to_string().contains("\"inches\" is not \"millimetres\" or \"rlbench\""),
            "{err}"
        );
        let err = parse(&format!(r#"{{{base}, "depth_scale": -1}}"#)).unwrap_err();
        assert!(err.to_string().contains("field `depth_scale`: is -1"), "{err}");
        let err = parse(&format!(
            r#"{{{base}, "extrinsics": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]}}"#
        ))
        .unwrap_err();
        assert!(err.to_string().contains("field `extrinsics`: the last row is"), "{err}");
        let err = parse(&format!(
            r#"{{{base}, "extrinsic": [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1]}}"#
        ))
        .unwrap_err();
        assert!(err.to_string().contains("field `extrinsic`: is not invertible"), "{err}");
        let err = parse("{not json").unwrap_err();
        assert!(err.to_string().starts_with("scan/camera.json: not readable JSON: "), "{err}");
        let err = parse("[1, 2]").unwrap_err();
        assert!(err.to_string().contains("expected an object"), "{err}");
    }
}

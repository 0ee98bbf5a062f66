//! "Your own data": whatever a user drops on the page (or names on the command line), recognized and
//! read. The files come as a [`FileMap`]; what is in it decides, in this order:
//!
//! 1. Every `.zip` is expanded first, its files under a folder named as the archive (`scan.zip/...`), so
//!    messages name the archive; the zip's own bytes are not kept. Zips inside zips are not expanded.
//! 2. RLBench episodes (folders holding `low_dim_obs.pkl`, [`crate::data::rlbench`]) anywhere in the files:
//!    all of them are read, [`Scan::Episodes`]. Other files beside them are ignored.
//! 3. Else exactly one `.ply` ([`super::ply`]) or `.pcd` ([`super::pcd`]) file and no image or JSON:
//!    [`Scan::Cloud`].
//! 4. Else exactly two `.png` and one `.json`, or one `.jpg` / `.jpeg` (the colour, [`super::jpeg`]),
//!    one `.png` (the depth) and one `.json`: an RGB-D scan ([`super::rgbd`],
//!    [`super::camera_json`]), [`Scan::Observation`]. Of two PNGs the depth is the one with `depth` in
//!    its file name; when the names do not tell, the one that is 16-bit grey.
//! 5. Anything else is a [`DataError::UnsupportedScan`] listing the files and what is accepted.
//!
//! Extensions are compared without regard to case. Files that operating systems leave behind
//! (`__MACOSX/`, `.DS_Store`, `._*` and other hidden files, `Thumbs.db`, `desktop.ini`) are ignored,
//! and so are other files beside a recognized cloud or RGB-D scan (a README, say).

use super::cloud_file::CloudFile;
use super::jpeg::JPEG_EXTENSIONS;
use super::pcd::read_pcd;
use super::ply::read_ply;
use super::rgbd::{import_rgbd, rgbd_points};
use super::zip_archive::expand_zip_into;
use crate::data::rlbench::{EpisodeImages, find_episodes, import_episode_with};
use crate::data::{DataError, Episode, FileMap, Observation, PointCloud};
use std::borrow::Cow;
use std::collections::BTreeSet;
use std::io::Cursor;

/// What the importer reads, as error messages list it.
pub const ACCEPTED_SCANS: &str = "an RLBench episode folder or .zip, a .ply or .pcd point cloud, or \
                                  an RGB PNG or JPEG + depth PNG + camera .json";

/// An imported scan.
#[derive(Clone, Debug, PartialEq)]
pub enum Scan {
    /// RLBench episodes, sorted by task, variation and episode number.
    Episodes(Vec<Episode>),
    /// One RGB-D scan as an observation with one camera view and neutral proprioception. Take its
    /// points with [`Scan::cloud`] (or [`rgbd_points`]): pixels without a depth reading are dropped
    /// there, while [`Observation::point_cloud`] would put them at the camera's centre.
    Observation(Observation),
    /// A point cloud file, in its own coordinates (see [`super::fit`]).
    Cloud {
        /// The file, as messages show it.
        file: String,
        /// Its points; `pixel` is `(0, index in the file)`.
        cloud: PointCloud,
        /// Points of the file dropped because a coordinate is NaN or infinite.
        dropped: usize,
    },
}

impl Scan {
    /// One line for people, e.g. `PLY cloud drop/scan.ply, 12,345 points` (and `, 67 without a
    /// finite position dropped` when the file had such points).
    pub fn summary(&self) -> String {
        match self {
            Self::Episodes(episodes) => {
                let frames: usize = episodes.iter().map(|e| e.frames.len()).sum();
                let tasks: BTreeSet<&str> = episodes
                    .iter()
                    .map(|e| e.task.as_deref().unwrap_or("task not named"))
                    .collect();
                let plural = if episodes.len() == 1 { "" } else { "s" };
                format!(
                    "{} RLBench episode{plural} ({}), {} frames",
                    episodes.len(),
                    tasks.into_iter().collect::<Vec<_>>().join(", "),
                    grouped(frames)
                )
            }
            Self::Observation(obs) => {
                let size = obs
                    .cameras
                    .first()
                    .map(|v| format!("{} x {}", v.camera.width, v.camera.height))
                    .unwrap_or_default();
                let readings: usize = obs
                    .cameras
                    .iter()
                    .map(|v| v.depth.metres.iter().filter(|&&z| z > 0.0 && z.is_finite()).count())
                    .sum();
                format!("{}, {size}, {} points with depth", obs.label, grouped(readings))
            }
            Self::Cloud { file, cloud, dropped } => {
                let format = file.rsplit('.').next().unwrap_or_default().to_ascii_uppercase();
                let dropped = match dropped {
                    0 => String::new(),
                    n => format!(", {} without a finite position dropped", grouped(*n)),
                };
                format!("{format} cloud {file}, {} points{dropped}", grouped(cloud.len()))
            }
        }
    }

    /// The points of a single scan in its own world frame, uncropped: the cloud file's points, or the
    /// RGB-D scan's pixels that have a depth reading. `None` for episodes (take a frame's
    /// [`Observation::point_cloud`]).
    pub fn cloud(&self) -> Option<PointCloud> {
        match self {
            Self::Episodes(_) => None,
            Self::Observation(obs) => Some(rgbd_points(obs)),
            Self::Cloud { cloud, .. } => Some(cloud.clone()),
        }
    }
}

/// `12345` as `12,345`.
pub(super) fn grouped(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, d) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(d);
    }
    out
}

/// Recognizes and reads the scan in `files` (see the module's rules); episodes with every frame's
/// images.
pub fn import_scan(files: &FileMap) -> Result<Scan, DataError> {
    import_scan_with(files, EpisodeImages::All)
}

/// [`import_scan`], episodes with the images `images` says (the page: their timelines' only).
pub fn import_scan_with(files: &FileMap, images: EpisodeImages) -> Result<Scan, DataError> {
    let files = expand_zips(files)?;
    let files = files.as_ref();
    let episodes = find_episodes(files);
    if !episodes.is_empty() {
        let read: Result<Vec<Episode>, DataError> =
            episodes.iter().map(|at| import_episode_with(files, at, images)).collect();
        return read.map(Scan::Episodes);
    }
    let given: Vec<&str> = files.paths().filter(|p| !left_by_the_system(p)).collect();
    let with = |extensions: &[&str]| -> Vec<&str> {
        given.iter().copied().filter(|p| extensions.iter().any(|e| has_extension(p, e))).collect()
    };
    let (clouds, pngs, jsons) = (with(&["ply", "pcd"]), with(&["png"]), with(&["json"]));
    let jpegs = with(&JPEG_EXTENSIONS);
    match (clouds.as_slice(), pngs.as_slice(), jpegs.as_slice(), jsons.as_slice()) {
        ([path], [], [], []) => {
            let file = files.display(path);
            let bytes = files.require(path)?;
            let CloudFile { cloud, dropped } = if has_extension(path, "ply") {
                read_ply(bytes, &file)?
            } else {
                read_pcd(bytes, &file)?
            };
            Ok(Scan::Cloud { file, cloud, dropped })
        }
        ([], [a, b], [], [camera]) => {
            let (rgb, depth) = colour_and_depth(files, a, b)?;
            import_rgbd(files, rgb, depth, camera).map(Scan::Observation)
        }
        ([], [depth], [rgb], [camera]) => {
            import_rgbd(files, rgb, depth, camera).map(Scan::Observation)
        }
        _ => Err(unsupported(files, &given, &clouds, &[pngs, jpegs].concat(), &jsons)),
    }
}

fn expand_zips(files: &FileMap) -> Result<Cow<'_, FileMap>, DataError> {
    if !files.paths().any(|p| has_extension(p, "zip")) {
        return Ok(Cow::Borrowed(files));
    }
    let mut expanded = FileMap::new(files.origin.clone());
    for path in files.paths() {
        let Some(bytes) = files.get(path) else {
            continue;
        };
        if has_extension(path, "zip") {
            expand_zip_into(bytes, &files.display(path), &mut expanded, path)?;
        } else {
            expanded.insert(path, bytes.to_vec());
        }
    }
    Ok(Cow::Owned(expanded))
}

fn file_name(path: &str) -> &str {
    path.rsplit('/').next().unwrap_or(path)
}

/// Whether the file name of `path` ends in `.extension` (any case).
pub(super) fn has_extension(path: &str, extension: &str) -> bool {
    file_name(path)
        .rsplit_once('.')
        .is_some_and(|(stem, ext)| !stem.is_empty() && ext.eq_ignore_ascii_case(extension))
}

/// Files an operating system leaves in folders and archives.
fn left_by_the_system(path: &str) -> bool {
    let name = file_name(path);
    path.split('/').any(|part| part == "__MACOSX")
        || name.starts_with('.')
        || name.eq_ignore_ascii_case("Thumbs.db")
        || name.eq_ignore_ascii_case("desktop.ini")
}

/// Which of two PNGs is colour and which depth: `(colour, depth)`.
fn colour_and_depth<'a>(
    files: &FileMap,
    a: &'a str,
    b: &'a str,
) -> Result<(&'a str, &'a str), DataError> {
    let named = |p: &str| file_name(p).to_ascii_lowercase().contains("depth");
    let grey16 = |p: &str| {
        let Some(bytes) = files.get(p) else {
            return false;
        };
        let mut decoder = png::Decoder::new(Cursor::new(bytes));
        decoder.read_header_info().is_ok_and(|info| {
            (info.color_type, info.bit_depth) == (png::ColorType::Grayscale, png::BitDepth::Sixteen)
        })
    };
    match (named(a), named(b)) {
        (false, true) => return Ok((a, b)),
        (true, false) => return Ok((b, a)),
        _ => {}
    }
    match (grey16(a), grey16(b)) {
        (false, true) => Ok((a, b)),
        (true, false) => Ok((b, a)),
        _ => Err(DataError::UnsupportedScan {
            files: format!("{}, {}", files.display(a), files.display(b)),
            reason: "cannot tell which PNG is the depth image (put `depth` in its name, or store \
                     depth as 16-bit grey)"
                .into(),
        }),
    }
}

fn unsupported(
    files: &FileMap,
    given: &[&str],
    clouds: &[&str],
    images: &[&str],
    jsons: &[&str],
) -> DataError {
    const SHOWN: usize = 4;
    let list = |paths: &[&str]| {
        let mut names: Vec<String> = paths.iter().take(SHOWN).map(|p| files.display(p)).collect();
        if paths.len() > SHOWN {
            names.push(format!("and {} more", paths.len() - SHOWN));
        }
        names.join(", ")
    };
    let reason = if given.is_empty() {
        "no file given".to_string()
    } else if clouds.len() > 1 {
        format!("{} point clouds; give one", clouds.len())
    } else if !clouds.is_empty() {
        "a point cloud together with images or JSON; give one scan".to_string()
    } else if !images.is_empty() || !jsons.is_empty() {
        format!(
            "{} PNG or JPEG and {} JSON files; an RGB-D scan is one colour PNG or JPEG, one depth PNG \
             and one camera .json",
            images.len(),
            jsons.len()
        )
    } else if given.len() == 1 {
        "not a file the importer reads".to_string()
    } else {
        "not files the importer reads".to_string()
    };
    let files = if given.is_empty() { files.display("") } else { list(given) };
    DataError::UnsupportedScan { files, reason }
}

#[cfg(test)]
mod tests {
    use super::super::zip_archive::zip_file_map;
    use super::*;
    use crate::data::rlbench::images::tests::encode_rgb;

    const PLY: &str = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n\
                       property float z\nend_header\n0 0 1\n0.5 0.5 1\n";
    const CAMERA: &str =
        r#"{"width": 2, "height": 1, "intrinsics": [[1, 0, 1], [0, 1, 0], [0, 0, 1]]}"#;

    fn grey16(values: &[u16]) -> Vec<u8> {
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, values.len() as u32, 1);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&values.iter().flat_map(|v| v.to_be_bytes()).collect::<Vec<_>>())
            .unwrap();
        w.finish().unwrap();
        out
    }

    fn map(entries: &[(&str, &[u8])]) -> FileMap {
        let mut files = FileMap::new("drop");
        for (path, bytes) in entries {
            files.insert(path, bytes.to_vec());
        }
        files
    }

    #[test]
    fn a_cloud_file_alone_or_with_system_litter() {
        let files = map(&[("scan.PLY", PLY.as_bytes()), (".DS_Store", b"x"), ("notes.txt", b"hi")]);
        let scan = import_scan(&files).unwrap();
        let Scan::Cloud { file, cloud, .. } = &scan else { panic!("{scan:?}") };
        assert_eq!((file.as_str(), cloud.len()), ("drop/scan.PLY", 2));
        assert_eq!(scan.summary(), "PLY cloud drop/scan.PLY, 2 points");
        assert_eq!(scan.cloud().as_ref(), Some(cloud));
    }

    #[test]
    fn the_summary_counts_the_points_dropped_for_a_non_finite_position() {
        let holes = PLY.replace("element vertex 2", "element vertex 3") + "nan 0 0\n";
        let scan = import_scan(&map(&[("holes.ply", holes.as_bytes())])).unwrap();
        assert_eq!(
            scan.summary(),
            "PLY cloud drop/holes.ply, 2 points, 1 without a finite position dropped"
        );
    }

    #[test]
    fn a_zipped_cloud_is_named_inside_its_archive() {
        let inner = zip_file_map(&map(&[("folder/scan.ply", PLY.as_bytes())])).unwrap();
        let scan = import_scan(&map(&[("mine.zip", &inner)])).unwrap();
        assert_eq!(scan.summary(), "PLY cloud drop/mine.zip/folder/scan.ply, 2 points");
        let broken = zip_file_map(&map(&[("scan.pcd", b"VERSION 0.7\nbad line\n")])).unwrap();
        let err = import_scan(&map(&[("b.zip", &broken)])).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("drop/b.zip/scan.pcd: not a readable PCD file: header line 2"),
            "{err}"
        );
    }

    #[test]
    fn an_rgbd_scan_by_name_or_by_bit_depth() {
        let colour = encode_rgb(2, 1, &[10, 20, 30, 40, 50, 60]);
        let depth = grey16(&[0, 2000]);
        for (c, d) in [("a.png", "a_depth.png"), ("rgb.png", "b.png")] {
            let files = map(&[(c, &colour), (d, &depth), ("cam.json", CAMERA.as_bytes())]);
            let scan = import_scan(&files).unwrap();
            let Scan::Observation(obs) = &scan else { panic!("{scan:?}") };
            assert_eq!(obs.cameras[0].rgb.data[..3], [10, 20, 30], "{c} {d}");
            assert_eq!(scan.summary(), format!("RGB-D scan drop/{c}, 2 x 1, 1 points with depth"));
            let cloud = scan.cloud().unwrap();
            assert_eq!((cloud.xyz, cloud.rgb), (vec![[0.0, 0.0, 2.0]], vec![[40, 50, 60]]));
        }
        // Two 8-bit PNGs without `depth` in a name cannot be told apart.
        let files = map(&[("a.png", &colour), ("b.png", &colour), ("cam.json", CAMERA.as_bytes())]);
        let err = import_scan(&files).unwrap_err();
        assert!(
            err.to_string().starts_with("drop/a.png, drop/b.png: cannot tell which PNG"),
            "{err}"
        );
    }

    #[test]
    fn a_jpeg_colour_with_a_png_depth_is_an_rgbd_scan() {
        let jpeg = include_bytes!("testdata/colour_4x4.jpg").as_slice();
        let mut depth = Vec::new();
        let mut enc = png::Encoder::new(&mut depth, 4, 4);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        enc.write_header().unwrap().write_image_data(&[0x03, 0xe8].repeat(16)).unwrap();
        let camera =
            r#"{"width": 4, "height": 4, "intrinsics": [[2, 0, 2], [0, 2, 2], [0, 0, 1]]}"#;
        let files =
            map(&[("color.jpg", jpeg), ("depth.png", &depth), ("camera.json", camera.as_bytes())]);
        match import_scan(&files) {
            Ok(Scan::Observation(obs)) => assert_eq!(obs.label, "RGB-D scan drop/color.jpg"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn anything_else_says_what_was_given_and_what_is_accepted() {
        let err = import_scan(&map(&[("garbage.bin", b"\0\0")])).unwrap_err();
        assert_eq!(
            err.to_string(),
            "drop/garbage.bin: not a file the importer reads (accepted: an RLBench episode folder or \
             .zip, a .ply or .pcd point cloud, or an RGB PNG or JPEG + depth PNG + camera .json)"
        );
        let err = import_scan(&map(&[("a.ply", PLY.as_bytes()), ("b.pcd", b"")])).unwrap_err();
        assert!(
            err.to_string().starts_with("drop/a.ply, drop/b.pcd: 2 point clouds; give one"),
            "{err}"
        );
        let err = import_scan(&map(&[("a.png", b""), ("c.json", b"{}")])).unwrap_err();
        assert!(
            err.to_string().contains(": 1 PNG or JPEG and 1 JSON files; an RGB-D scan is"),
            "{err}"
        );
        let err = import_scan(&map(&[("a.ply", PLY.as_bytes()), ("c.json", b"{}")])).unwrap_err();
        assert!(err.to_string().contains("a point cloud together with images or JSON"), "{err}");
        let err = import_scan(&FileMap::new("drop")).unwrap_err();
        assert!(err.to_string().starts_with("drop: no file given (accepted: "), "{err}");
        let many: Vec<(String, Vec<u8>)> = (0..6).map(|i| (format!("f{i}.txt"), vec![])).collect();
        let refs: Vec<(&str, &[u8])> =
            many.iter().map(|(p, b)| (p.as_str(), b.as_slice())).collect();
        let err = import_scan(&map(&refs)).unwrap_err();
        assert!(
            err.to_string().starts_with(
                "drop/f0.txt, drop/f1.txt, drop/f2.txt, drop/f3.txt, and 2 more: not files"
            ),
            "{err}"
        );
    }

    #[test]
    fn numbers_are_grouped() {
        assert_eq!(grouped(0), "0");
        assert_eq!(grouped(999), "999");
        assert_eq!(grouped(1000), "1,000");
        assert_eq!(grouped(1_234_567), "1,234,567");
    }
}

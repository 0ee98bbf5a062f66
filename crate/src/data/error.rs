//! The errors of reading outside data. Every variant names the file (or episode) at fault, and the field
//! and value where there is one, so a user can find and fix the input.

use thiserror::Error;

/// An error reading episodes, images, pickles or point clouds.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DataError {
    /// The operating system could not read a file or folder.
    #[error("{file}: cannot read: {reason}")]
    Io {
        /// The path.
        file: String,
        /// The OS error.
        reason: String,
    },
    /// A file the episode needs is not there.
    #[error("{file}: missing")]
    MissingFile {
        /// The path that was looked for.
        file: String,
    },
    /// A camera folder the policy needs is not there.
    #[error("{episode}: camera folder `{folder}` is missing (needed: {needed})")]
    MissingCamera {
        /// The episode folder.
        episode: String,
        /// The folder looked for, e.g. `front_rgb`.
        folder: String,
        /// The camera folders that the importer needs.
        needed: String,
    },
    /// A frame's image is missing from a camera folder.
    #[error("{file}: missing (the pickle has {frames} frames, so frames 0 to {last} are needed)")]
    MissingFrame {
        /// The image path that was looked for.
        file: String,
        /// Frames in the episode.
        frames: usize,
        /// The last frame index needed.
        last: usize,
    },
    /// Bytes that are not a readable PNG.
    #[error("{file}: not a readable PNG image: {reason}")]
    Png {
        /// The image path.
        file: String,
        /// What the decoder said.
        reason: String,
    },
    /// Bytes that are not a readable JPEG.
    #[error("{file}: not a readable JPEG image: {reason}")]
    Jpeg {
        /// The image path.
        file: String,
        /// What the decoder said.
        reason: String,
    },
    /// A PNG of a colour type or bit depth this reader does not take for this role.
    #[error("{file}: {found} is not supported here (expected {expected})")]
    PngFormat {
        /// The image path.
        file: String,
        /// Colour type and bit depth found.
        found: String,
        /// What is accepted.
        expected: String,
    },
    /// An image of the wrong size.
    #[error("{file}: image is {width} x {height}, expected {expected_width} x {expected_height}")]
    ImageSize {
        /// The image path.
        file: String,
        /// Width found.
        width: u32,
        /// Height found.
        height: u32,
        /// Width expected.
        expected_width: u32,
        /// Height expected.
        expected_height: u32,
    },
    /// A depth value that is NaN or infinite.
    #[error(
        "{file}: depth at pixel (column {column}, row {row}) is {value}, not a finite distance"
    )]
    NonFiniteDepth {
        /// The depth image path.
        file: String,
        /// Pixel column.
        column: u32,
        /// Pixel row.
        row: u32,
        /// The value found.
        value: f32,
    },
    /// A pickle that cannot be parsed at all (truncated, not a pickle, unsupported opcode).
    #[error("{file}: not a readable pickle: {reason}")]
    Pickle {
        /// The pickle path.
        file: String,
        /// What the parser said.
        reason: String,
    },
    /// A pickle that parses but holds something other than what RLBench writes.
    #[error("{file}: field `{field}`: {reason}")]
    Field {
        /// The file path.
        file: String,
        /// The field (dotted, with frame index where relevant, e.g. `_observations[3].gripper_pose`).
        field: String,
        /// What is wrong, with the value found.
        reason: String,
    },
    /// A frame read without its camera images (see `rlbench::EpisodeImages::Timeline`).
    #[error(
        "{source_name}: its camera images were not decoded (only the keyframe timeline's were)"
    )]
    NoImages {
        /// The observation (episode and frame).
        source_name: String,
    },
    /// Nothing of the observation lies inside the scene bounds.
    #[error(
        "{source_name}: no points inside the scene bounds {min:?} .. {max:?} (of {total} points)"
    )]
    EmptyCloud {
        /// The observation (episode and frame, or the scan's file name).
        source_name: String,
        /// Lower corner of the bounds.
        min: [f64; 3],
        /// Upper corner of the bounds.
        max: [f64; 3],
        /// Points before cropping.
        total: usize,
    },
    /// No RLBench episode in the given files.
    #[error("{root}: no RLBench episode found (looked for `low_dim_obs.pkl` in {searched})")]
    NoEpisode {
        /// The folder or archive searched.
        root: String,
        /// Where the importer looked.
        searched: String,
    },
    /// Bytes that are not a readable zip archive (or an entry that cannot be inflated).
    #[error("{file}: not a readable zip archive: {reason}")]
    Zip {
        /// The archive (and entry, where one is at fault).
        file: String,
        /// What the zip reader said.
        reason: String,
    },
    /// A zip archive that expands to more than the importer takes.
    #[error("{file}: expands to more than {limit} bytes ({size} bytes or more); refused")]
    ArchiveTooLarge {
        /// The archive.
        file: String,
        /// The uncompressed size found so far (from the archive's directory, or while inflating).
        size: u64,
        /// The largest total accepted.
        limit: u64,
    },
    /// Bytes that are not a readable PLY file.
    #[error("{file}: not a readable PLY file: {reason}")]
    Ply {
        /// The PLY path.
        file: String,
        /// What the parser said.
        reason: String,
    },
    /// Bytes that are not a readable PCD file.
    #[error("{file}: not a readable PCD file: {reason}")]
    Pcd {
        /// The PCD path.
        file: String,
        /// What is wrong, with the line or field at fault.
        reason: String,
    },
    /// Bytes that are not readable JSON.
    #[error("{file}: not readable JSON: {reason}")]
    Json {
        /// The JSON path.
        file: String,
        /// What the parser said (with line and column).
        reason: String,
    },
    /// A point cloud file without a single finite point.
    #[error("{file}: no finite point (of {total} in the file)")]
    NoPoints {
        /// The point cloud path.
        file: String,
        /// Points the file declares.
        total: usize,
    },
    /// Two files of one scan whose sizes disagree.
    #[error("{file} is {width} x {height}, but {other} is {other_width} x {other_height}")]
    SizeMismatch {
        /// The file whose size is at fault.
        file: String,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
        /// The file it is compared with (an image, or the camera JSON's `width` / `height`).
        other: String,
        /// That file's width.
        other_width: u32,
        /// That file's height.
        other_height: u32,
    },
    /// Dropped files that are not a scan the importer reads.
    #[error("{files}: {reason} (accepted: {accepted})", accepted = crate::data::scan::ACCEPTED_SCANS)]
    UnsupportedScan {
        /// The files given (the first few, by path).
        files: String,
        /// Why they are not a scan.
        reason: String,
    },
}

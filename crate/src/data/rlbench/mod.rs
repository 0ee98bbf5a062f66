//! RLBench's on-disk episodes, in and out: the importer for both dataset layouts ([`import`]), the
//! pickled low-dimensional observations ([`low_dim`]), the RGB and depth PNGs ([`images`]), and the
//! writer of the same layout ([`writer`], with its [`pickle_writer`]) that the suite's episodes and the
//! page's sample episodes are written with.

pub mod images;
pub mod import;
pub mod low_dim;
pub mod pickle_writer;
pub mod writer;

#[cfg(not(target_arch = "wasm32"))]
pub use import::import_episode_dir;
pub use import::{
    EpisodeImages, EpisodeLocation, RLBENCH_CAMERAS, find_episodes, import_episode,
    import_episode_with,
};
#[cfg(not(target_arch = "wasm32"))]
pub use writer::write_files;
pub use writer::{VariationFolder, episode_files};

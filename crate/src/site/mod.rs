//! The demo page's static site data: `manifest.json` (typed here, so the command line that writes it
//! and the page that reads it agree on every field and on the constants they share: the evaluation
//! and held-out seed offsets, the suite's tasks), and its builder ([`build`], native), which copies
//! every shipped model and writes one sample episode per task as a zip of RLBench's layout.

#[cfg(not(target_arch = "wasm32"))]
pub mod build;
pub mod manifest;

#[cfg(not(target_arch = "wasm32"))]
pub use build::{SiteError, build_site};
pub use manifest::{SiteManifest, SiteModel, SiteTask};

//! `sgrv2 site --out DIR`: the data of the demo page's static site — every shipped model
//! (`models/<task>/config.json` + `model.safetensors`), one sample episode per task (the suite's
//! expert at a held-out seed, as a zip of RLBench's episode layout, which the page reads with the same
//! importer as a dropped zip), and `manifest.json` listing them with their sizes (the page's download
//! progress) and the shipped closed-loop success.

use sgrv2::eval::HELDOUT_SEED_OFFSET;
use sgrv2::site::build_site;
use std::path::PathBuf;

/// Arguments of `sgrv2 site`.
#[derive(clap::Args)]
pub struct Args {
    /// The folder to write (`manifest.json`, `models/`, `episodes/`).
    #[arg(long)]
    out: PathBuf,
    /// Where the shipped models are.
    #[arg(long, default_value = "models")]
    models: PathBuf,
    /// Seed of the sample episodes (held out from training, as `sgrv2 eval --heldout` uses).
    #[arg(long, default_value_t = HELDOUT_SEED_OFFSET)]
    seed: u64,
    /// The task the page opens with.
    #[arg(long, default_value = "push_button")]
    default_task: String,
}

/// Runs `sgrv2 site`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let manifest = build_site(&args.models, &args.out, args.seed, &args.default_task, |line| {
        eprintln!("{line}")
    })?;
    eprintln!(
        "wrote {} ({} tasks)",
        args.out.join("manifest.json").display(),
        manifest.tasks.len()
    );
    Ok(())
}

//! `sgrv2 generate --task T --episodes N --seed S --out DIR`: demonstrations of the task suite in
//! RLBench's on-disk layout (`DIR/<task>/variation0/episodes/episode<k>/`, episode k from seed S + k);
//! `sgrv2 generate --list` prints the tasks.

use sgrv2::data::rlbench::writer::encode_rgb_png;
use sgrv2::data::rlbench::{VariationFolder, write_files};
use sgrv2::sim::sheet::contact_sheet;
use sgrv2::sim::{all_tasks, demonstrate};
use std::path::PathBuf;
use web_time::Instant;

/// Arguments of `sgrv2 generate`.
#[derive(clap::Args)]
pub struct Args {
    /// Print the tasks, one per line, and stop.
    #[arg(long)]
    list: bool,
    /// A task name (see `--list`), or `all`.
    #[arg(long, required_unless_present = "list")]
    task: Option<String>,
    /// Episodes per task.
    #[arg(long, default_value_t = 1)]
    episodes: u64,
    /// Seed of the first episode (episode k uses seed + k).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The dataset folder to write.
    #[arg(long, required_unless_present = "list")]
    out: Option<PathBuf>,
    /// Also write a contact sheet (4 cameras x frame 0 and every keyframe) of each task's first
    /// episode as `<out>/<task>_contact_sheet.png`.
    #[arg(long)]
    contact_sheet: bool,
}

/// Runs `sgrv2 generate`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    if args.list {
        for task in all_tasks() {
            outln!("{:<30} {}", task.name(), task.description());
        }
        return Ok(());
    }
    let name = args.task.as_deref().unwrap_or_default();
    let tasks = match name {
        "all" => all_tasks().to_vec(),
        _ => vec![crate::options::task(name)?],
    };
    let out = args.out.clone().unwrap_or_default();
    for task in tasks {
        let root = format!("{}/variation0", task.name());
        let variation = out.join(&root);
        let mut folder = VariationFolder::new(&root, &[task.instruction()]);
        write_files(&out, &folder.take_files())?;
        let started = Instant::now();
        let mut frames = 0;
        for k in 0..args.episodes {
            let demo = demonstrate(task, args.seed + k)?;
            frames += demo.episode.frames.len();
            folder.add_episode(k as usize, &demo.episode)?;
            write_files(&out, &folder.take_files())?;
            if k == 0 && args.contact_sheet {
                let mut rows = vec![0];
                rows.extend(&demo.keyframes);
                let sheet = contact_sheet(&demo.episode, &rows, 2);
                let path = out.join(format!("{}_contact_sheet.png", task.name()));
                std::fs::write(
                    &path,
                    encode_rgb_png(sheet.width, sheet.height, &sheet.data, "sheet")?,
                )?;
            }
            eprintln!(
                "{} episode {}/{}: seed {}, {} frames, keyframes {:?}",
                task.name(),
                k + 1,
                args.episodes,
                args.seed + k,
                demo.episode.frames.len(),
                demo.keyframes
            );
        }
        outln!(
            "{}: {} episodes, {frames} frames in {:.1} s -> {}",
            task.name(),
            args.episodes,
            started.elapsed().as_secs_f64(),
            variation.display()
        );
    }
    Ok(())
}

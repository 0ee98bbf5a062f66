//! `sgrv2 bench suite`: the task suite's cost per task — rendering one observation (4 cameras) and one
//! closed-loop keyframe step.

use super::summary;
use std::time::Instant;

/// Arguments of `sgrv2 bench suite`.
#[derive(clap::Args)]
pub struct Args {
    /// Timed repetitions (each on a fresh seed).
    #[arg(long, default_value_t = 10)]
    repeats: usize,
}

/// Runs `sgrv2 bench suite`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    use sgrv2::data::KeyframeAction;
    use sgrv2::sim::{Env, Palette, all_tasks};
    outln!("task suite, {} repeats, medians (single thread)", args.repeats);
    outln!("{:<30} {:>16} {:>20}", "task", "observe ms", "first expert step ms");
    for task in all_tasks() {
        let mut render = Vec::new();
        let mut step = Vec::new();
        for seed in 0..args.repeats.max(1) as u64 {
            let mut env = Env::new(task, seed, Palette::Training);
            let t = Instant::now();
            let obs = env.observe();
            render.push(t.elapsed().as_secs_f64());
            let w = task.expert(env.scene())[0];
            let action = KeyframeAction {
                position: w.pose.position,
                rotation: w.pose.rotation,
                gripper_open: w.gripper_open,
                ignore_collisions: w.ignore_collisions,
            };
            let t = Instant::now();
            let result = env.step(&action);
            step.push(t.elapsed().as_secs_f64());
            if obs.cameras.len() != 4 || result.blocked.is_some() {
                anyhow::bail!("{}: the expert's first step failed: {result:?}", task.name());
            }
        }
        let (r, _) = summary(&render);
        let (s, _) = summary(&step);
        outln!("{:<30} {r:>16.2} {s:>20.2}", task.name());
    }
    Ok(())
}

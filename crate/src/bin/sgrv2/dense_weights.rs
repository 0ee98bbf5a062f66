//! `sgrv2 study dense-weights`: where a dense policy's direction weight lies, phase by phase. The
//! policy drives closed-loop episodes of a suite task; at every step each of its points is named
//! by what the renderer says it measures (a scene object, or the robot), and the step's direction
//! weight is summed per name. The shares are averaged over the steps before the grasp and those
//! with an object held, apart for the episodes that succeed and those that fail: a failure whose
//! weight sits on the robot while it carries, where the successes' sits on the place, says which
//! points steer it wrong.

use crate::options::{BackendArg, task as suite_task};
use sgrv2::eval::DenseEpisode;
use sgrv2::policy::DensePolicy;
use sgrv2::sim::Palette;
use sgrv2::sim::render::hit_objects;
use sgrv2::sim::rig::rig;
use sgrv2::sim::scene::Scene;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `sgrv2 study dense-weights`.
#[derive(clap::Args)]
pub struct DenseWeightsArgs {
    /// A dense model folder (`config.json`, `model.safetensors`).
    #[arg(long)]
    model: PathBuf,
    /// The suite task.
    #[arg(long, default_value = "stack_blocks")]
    task: String,
    /// Closed-loop episodes.
    #[arg(long, default_value_t = 20)]
    episodes: u64,
    /// Seed of the first episode (the cards' seeds by default).
    #[arg(long, default_value_t = 100_000)]
    seed: u64,
    #[command(flatten)]
    backend: BackendArg,
}

/// Name of the points no scene object accounts for.
const ROBOT: &str = "the robot";

/// A step's phase and its episode's outcome: the table's columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Group {
    holding: bool,
    success: bool,
}

impl Group {
    const ALL: [Group; 4] = [
        Group { holding: false, success: true },
        Group { holding: false, success: false },
        Group { holding: true, success: true },
        Group { holding: true, success: false },
    ];

    fn title(self) -> &'static str {
        match (self.holding, self.success) {
            (false, true) => "before the grasp, successes",
            (false, false) => "before the grasp, failures",
            (true, true) => "holding, successes",
            (true, false) => "holding, failures",
        }
    }
}

/// Direction weight summed per part and group, with each group's step count.
#[derive(Default)]
struct WeightShares {
    weight: BTreeMap<(String, Group), f64>,
    steps: BTreeMap<Group, usize>,
}

impl WeightShares {
    /// One step's weights, `(part, weight)` per point, in `group`.
    fn add_step(&mut self, group: Group, points: impl IntoIterator<Item = (String, f64)>) {
        *self.steps.entry(group).or_default() += 1;
        for (part, w) in points {
            *self.weight.entry((part, group)).or_default() += w;
        }
    }

    /// Mean share of a step's weight on `part` in `group` (`None` for a group with no step).
    fn share(&self, part: &str, group: Group) -> Option<f64> {
        let steps = *self.steps.get(&group)?;
        Some(self.weight.get(&(part.to_string(), group)).copied().unwrap_or(0.0) / steps as f64)
    }

    /// The parts, heaviest over all steps first.
    fn parts(&self) -> Vec<String> {
        let mut total: BTreeMap<&str, f64> = BTreeMap::new();
        for ((part, _), w) in &self.weight {
            *total.entry(part).or_default() += w;
        }
        let mut parts: Vec<(&str, f64)> = total.into_iter().collect();
        parts.sort_by(|a, b| b.1.total_cmp(&a.1));
        parts.into_iter().map(|(p, _)| p.to_string()).collect()
    }

    /// The markdown table: a row per part, a column per group.
    fn table(&self) -> String {
        let mut out = String::from("| part |");
        let mut rule = String::from("|---|");
        for g in Group::ALL {
            let steps = self.steps.get(&g).copied().unwrap_or(0);
            let _ = write!(out, " {} ({steps} steps) |", g.title());
            rule.push_str("---:|");
        }
        out.push('\n');
        out.push_str(&rule);
        for part in self.parts() {
            let _ = write!(out, "\n| `{part}` |");
            for g in Group::ALL {
                let cell = self.share(&part, g).map_or("-".into(), |s| format!("{s:.3}"));
                let _ = write!(out, " {cell} |");
            }
        }
        out
    }
}

/// For every camera of the observation (by name) and pixel, the scene object it measures (`None`:
/// the robot).
fn pixel_hits(scene: &Scene, cameras: &[String]) -> Vec<Vec<Option<usize>>> {
    let rigs = rig(&scene.gripper.pose);
    cameras
        .iter()
        .map(|name| {
            rigs.iter()
                .find(|r| r.name == name.as_str())
                .map_or_else(Vec::new, |camera| hit_objects(scene, camera))
        })
        .collect()
}

/// Runs `sgrv2 study dense-weights`.
pub fn dense_weights(args: &DenseWeightsArgs) -> anyhow::Result<()> {
    let task = suite_task(&args.task)?;
    let device = args.backend.device()?;
    let policy = DensePolicy::load_dir(&args.model, &device)?;
    let mut shares = WeightShares::default();
    for seed in args.seed..args.seed + args.episodes {
        let mut episode = DenseEpisode::new(task, seed, Palette::Training);
        let mut steps = Vec::new();
        while episode.outcome().is_none() {
            let cameras: Vec<String> =
                episode.observation().cameras.iter().map(|c| c.name.clone()).collect();
            let scene = episode.env().scene();
            let holding = scene.held_object().is_some();
            let hits = pixel_hits(scene, &cameras);
            let step = episode.step(&policy)?;
            let objects = &episode.env().scene().objects;
            let points: Vec<(String, f64)> = step
                .prediction
                .cloud
                .pixel
                .iter()
                .zip(&step.prediction.weights)
                .map(|(&(c, p), &w)| {
                    let hit = hits[usize::from(c)].get(p as usize).copied().flatten();
                    let name = hit.map_or(ROBOT, |k| objects[k].name.as_str());
                    (name.to_string(), f64::from(w))
                })
                .collect();
            steps.push((holding, points));
        }
        let success = episode.outcome().is_some_and(|o| o.success);
        eprintln!("{} seed {seed}: {} steps, success {success}", args.task, steps.len());
        for (holding, points) in steps {
            shares.add_step(Group { holding, success }, points);
        }
    }
    crate::stdout::write(format_args!(
        "{} on {} closed-loop episodes of {} (seeds {}-{}): mean share of a step's direction weight \
         per part\n\n{}\n",
        args.model.display(),
        args.episodes,
        args.task,
        args.seed,
        args.seed + args.episodes - 1,
        shares.table()
    ));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_are_means_over_a_groups_steps_and_parts_come_heaviest_first() {
        let mut shares = WeightShares::default();
        let carry = Group { holding: true, success: false };
        shares.add_step(carry, [("the robot".into(), 0.8), ("blue_block".into(), 0.2)]);
        shares.add_step(carry, [("the robot".into(), 0.4), ("blue_block".into(), 0.6)]);
        assert!((shares.share("the robot", carry).unwrap() - 0.6).abs() < 1e-12);
        assert!((shares.share("blue_block", carry).unwrap() - 0.4).abs() < 1e-12);
        assert_eq!(shares.share("red_block", carry), Some(0.0));
        assert_eq!(shares.share("the robot", Group { holding: true, success: true }), None);
        assert_eq!(shares.parts(), ["the robot", "blue_block"]);
        let table = shares.table();
        assert!(table.contains("holding, failures (2 steps)"), "{table}");
        assert!(table.contains("| `the robot` | - | - | - | 0.600 |"), "{table}");
    }
}

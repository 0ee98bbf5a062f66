//! `sgrv2 study twin-scenes`: the data of the two-scene over-fitting test (docs/studies/rotation.md,
//! section 15). It writes two demonstrations in RLBench's layout: the scene of one seed, and a copy in
//! which only one object is turned about the vertical, by `--turn` degrees in the direction that keeps
//! its folded grasp yaw within the fold (so the two keyframe labels differ by exactly `--turn`).
//! Trained on with the yaw perturbation (`sgrv2 train --data`), the robot, the table and every other
//! object are the same in both scenes, so only the turned object's own points can tell the two
//! labels apart.

use sgrv2::data::rlbench::{VariationFolder, write_files};
use sgrv2::geometry::Quaternion;
use sgrv2::sim::demo::record_in_scene;
use sgrv2::sim::tasks::reset;
use sgrv2::sim::{ExpertYaw, Palette};
use std::path::PathBuf;

/// Arguments of `sgrv2 study twin-scenes`.
#[derive(clap::Args)]
pub struct TwinScenesArgs {
    /// The suite task.
    #[arg(long, default_value = "pick_and_lift")]
    task: String,
    /// The scene's seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The object turned in the second scene.
    #[arg(long, default_value = "block")]
    object: String,
    /// How far it is turned (degrees).
    #[arg(long, default_value_t = 30.0)]
    turn: f64,
    /// The dataset folder to write (`<out>/<task>/variation0/episodes/episode0` and `episode1`).
    #[arg(long)]
    out: PathBuf,
}

/// The turn (radians) of `degrees` or `-degrees` that keeps a yaw of `yaw` (radians) within half a
/// `period` (degrees) of 0 once turned, so a folded label moves by the whole turn.
fn signed_turn(yaw: f64, degrees: f64, period: Option<f64>) -> f64 {
    let turn = degrees.to_radians();
    match period {
        Some(p) if yaw + turn > (p / 2.0).to_radians() => -turn,
        _ => turn,
    }
}

/// Runs `sgrv2 study twin-scenes`.
pub fn twin_scenes(args: &TwinScenesArgs) -> anyhow::Result<()> {
    let task = crate::options::task(&args.task)?;
    let period = match task.expert_yaw() {
        ExpertYaw::TurnsModulo { period_degrees } => Some(period_degrees),
        ExpertYaw::Turns => None,
        ExpertYaw::Fixed => anyhow::bail!(
            "--task {}: its expert's yaw does not follow the scene, so a turned object does not \
             change the label",
            args.task
        ),
    };
    if !(args.turn > 0.0 && period.is_none_or(|p| args.turn < p)) {
        anyhow::bail!(
            "--turn {}: give a turn in degrees above 0 and below the object's symmetry",
            args.turn
        );
    }
    let scene = reset(task, args.seed, Palette::Training);
    let i = scene.find(&args.object).ok_or_else(|| {
        let names: Vec<&str> = scene.objects.iter().map(|o| o.name.as_str()).collect();
        anyhow::anyhow!("--object {}: not in the scene (it has {})", args.object, names.join(", "))
    })?;
    let yaw = scene.objects[i].pose.rotation.to_euler_xyz()[2];
    let folded = period.map_or(yaw, |p| {
        let p = p.to_radians();
        yaw - (yaw / p).round() * p
    });
    let turn = signed_turn(folded, args.turn, period);
    let mut twin = scene.clone();
    let r = &mut twin.objects[i].pose.rotation;
    *r = Quaternion::from_euler_xyz([0.0, 0.0, turn]).compose(r);
    let root = format!("{}/variation0", task.name());
    let mut folder = VariationFolder::new(&root, &[task.instruction()]);
    write_files(&args.out, &folder.take_files())?;
    for (k, s) in [scene, twin].into_iter().enumerate() {
        let demo = record_in_scene(task, args.seed, s, true)?;
        anyhow::ensure!(
            demo.success,
            "{} seed {}: scene {k}'s demonstration fails",
            task.name(),
            args.seed
        );
        folder.add_episode(k, &demo.episode)?;
        write_files(&args.out, &folder.take_files())?;
        let first = demo.waypoints[0].pose.rotation.to_euler_xyz()[2];
        eprintln!(
            "scene {k}: {} frames, first keyframe yaw {:.1} deg",
            demo.episode.frames.len(),
            first.to_degrees()
        );
    }
    outln!(
        "{} seed {}: `{}` at {:.1} deg, its twin turned by {:.1} deg -> {}",
        task.name(),
        args.seed,
        args.object,
        yaw.to_degrees(),
        turn.to_degrees(),
        args.out.join(root).display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::signed_turn;

    #[test]
    fn the_turn_stays_within_the_fold() {
        let p = Some(90.0);
        assert!((signed_turn(10f64.to_radians(), 30.0, p) - 30f64.to_radians()).abs() < 1e-12);
        assert!((signed_turn(20f64.to_radians(), 30.0, p) + 30f64.to_radians()).abs() < 1e-12);
        assert!((signed_turn(20f64.to_radians(), 30.0, None) - 30f64.to_radians()).abs() < 1e-12);
    }
}

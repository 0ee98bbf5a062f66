//! Corrective demonstrations for dense control: before the waypoint at which the gripper closes,
//! the expert first goes to a pose off its path a little above it (shifted sideways, turned about
//! the vertical), then to the aligned pose above it, then on. The recording then holds the
//! corrections a policy needs when it arrives misaligned, which a clean demonstration never shows
//! (the idea of DART, Laskey et al. 2017: noise in what is executed, the expert's labels).
// NOTE: not in the paper, whose dense demonstrations come from ManiSkill2's and MimicGen's
// generators. Measured first (`sgrv2 eval --trace`, README "Dense control"): pick_and_lift's shipped
// dense model reaches the cube within 1-2 cm but turned 2-42 degrees short of its yaw, closes, and
// then pushes against the cube's top for the rest of the episode (91-94 of 130 steps blocked): a
// state no demonstration visits. Measured with it: 0 of 50 fresh seeds against 3 of 50 without (50
// demonstrations, 4,000 steps); the policy does not read the cube's yaw at all (docs/studies/
// rotation.md, section 17), so the corrections have nothing to key on. An option for studies.

use super::tasks::Waypoint;
use crate::geometry::Quaternion;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// How far a detour leaves the expert's path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detour {
    /// Height of the detour above the grasp (metres).
    pub lift_metres: f64,
    /// Largest sideways shift (metres, uniform in a square).
    pub shift_metres: f64,
    /// Largest turn about the vertical (degrees, uniform).
    pub turn_degrees: f64,
}

impl Detour {
    /// The detour `sgrv2 train --detours` records: 3 cm above the grasp (the fingertips clear the
    /// top of a 5 cm cube grasped at its middle), up to 1.5 cm aside and 25 degrees turned (the
    /// shipped pick_and_lift model's misses: 1-3 cm, 2-42 degrees).
    pub const GRASP: Detour = Detour { lift_metres: 0.03, shift_metres: 0.015, turn_degrees: 25.0 };
}

/// `waypoints` with a detour before each one at which the gripper closes (the gripper starting
/// open), drawn from `rng`.
pub fn with_detours(
    waypoints: &[Waypoint],
    detour: &Detour,
    rng: &mut ChaCha8Rng,
) -> Vec<Waypoint> {
    let mut out = Vec::with_capacity(waypoints.len() + 2);
    let mut open = true;
    for w in waypoints {
        if open && !w.gripper_open {
            let mut aligned = *w;
            aligned.gripper_open = true;
            aligned.ignore_collisions = false;
            aligned.pose.position[2] += detour.lift_metres;
            let mut off = aligned;
            for c in &mut off.pose.position[..2] {
                *c += rng.random_range(-detour.shift_metres..=detour.shift_metres);
            }
            let turn = rng.random_range(-detour.turn_degrees..=detour.turn_degrees).to_radians();
            off.pose.rotation =
                Quaternion::from_euler_xyz([0.0, 0.0, turn]).compose(&aligned.pose.rotation);
            out.extend([off, aligned]);
        }
        open = w.gripper_open;
        out.push(*w);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::demo::demonstrate_with_detours;
    use crate::sim::{all_tasks, task_by_name};
    use rand::SeedableRng;

    #[test]
    fn a_detour_comes_before_each_closing_and_returns_above_it() {
        let task = task_by_name("pick_and_lift").unwrap();
        let scene = crate::sim::tasks::reset(task, 3, crate::sim::Palette::Training);
        let clean = task.expert(&scene);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let detoured = with_detours(&clean, &Detour::GRASP, &mut rng);
        assert_eq!(detoured.len(), clean.len() + 2);
        let grasp = clean.iter().position(|w| !w.gripper_open).unwrap();
        let (off, aligned) = (&detoured[grasp], &detoured[grasp + 1]);
        assert_eq!(detoured[grasp + 2], clean[grasp]);
        assert!(off.gripper_open && aligned.gripper_open);
        let z = clean[grasp].pose.position[2] + Detour::GRASP.lift_metres;
        assert!(
            (aligned.pose.position[2] - z).abs() < 1e-12
                && (off.pose.position[2] - z).abs() < 1e-12
        );
        assert_eq!(aligned.pose.rotation, clean[grasp].pose.rotation);
        let turned = off.pose.rotation.angle_to(&aligned.pose.rotation).to_degrees();
        assert!(turned <= Detour::GRASP.turn_degrees + 1e-9, "{turned}");
        let shifted = (0..2).map(|i| (off.pose.position[i] - aligned.pose.position[i]).abs());
        assert!(shifted.fold(0.0, f64::max) <= Detour::GRASP.shift_metres);
    }

    #[test]
    fn detoured_demonstrations_still_do_their_tasks() {
        for task in all_tasks() {
            let mut done = 0;
            for seed in 0..10 {
                done += usize::from(
                    demonstrate_with_detours(task, seed, &Detour::GRASP, false)
                        .is_ok_and(|d| d.success),
                );
            }
            assert!(done >= 9, "{}: {done} of 10", task.name());
        }
    }
}

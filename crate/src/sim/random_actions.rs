//! The random-action baseline of dense control: at every step a delta drawn uniformly within the step
//! limits (a direction uniform on the sphere, a length uniform up to [`MAX_STEP_METRES`], a turn about
//! a uniform axis by up to [`MAX_STEP_RADIANS`], the open state a coin flip), until the episode ends.
//! A dense policy's closed-loop success is read against this rate.

use super::dense_env::DenseEnv;
use super::env::StepResult;
use super::tasks::{Palette, Task};
use crate::data::{DeltaAction, MAX_STEP_METRES, MAX_STEP_RADIANS};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A unit vector uniform on the sphere.
fn unit(rng: &mut ChaCha8Rng) -> [f64; 3] {
    let z: f64 = rng.random_range(-1.0..=1.0);
    let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let r = (1.0 - z * z).sqrt();
    [r * phi.cos(), r * phi.sin(), z]
}

/// One random delta action.
pub fn random_action(rng: &mut ChaCha8Rng) -> DeltaAction {
    let (direction, axis) = (unit(rng), unit(rng));
    let metres = rng.random_range(0.0..=MAX_STEP_METRES);
    let radians = rng.random_range(0.0..=MAX_STEP_RADIANS);
    DeltaAction {
        translation: direction.map(|c| c * metres),
        rotation: axis.map(|c| c * radians),
        gripper_open: rng.random_bool(0.5),
    }
}

/// The episode of `task` at `seed` driven by random actions (drawn from a stream of that seed) to
/// its end: its last step's result.
pub fn random_rollout(task: &'static dyn Task, seed: u64) -> StepResult {
    let mut env = DenseEnv::new(task, seed, Palette::Training);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    loop {
        let result = env.step(&random_action(&mut rng));
        if result.done {
            return result;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::all_tasks;

    #[test]
    fn random_actions_stay_within_the_limits_and_cover_them() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let actions: Vec<DeltaAction> = (0..2000).map(|_| random_action(&mut rng)).collect();
        let longest = actions.iter().map(DeltaAction::magnitude).fold(0.0, f64::max);
        let widest = actions.iter().map(DeltaAction::angle).fold(0.0, f64::max);
        assert!(longest <= MAX_STEP_METRES + 1e-12 && longest > 0.99 * MAX_STEP_METRES);
        assert!(widest <= MAX_STEP_RADIANS + 1e-12 && widest > 0.99 * MAX_STEP_RADIANS);
        let open = actions.iter().filter(|a| a.gripper_open).count();
        assert!((900..1100).contains(&open), "{open} of 2000 open");
        let mean_z = actions.iter().map(|a| a.translation[2]).sum::<f64>() / 2000.0;
        assert!(mean_z.abs() < 1e-3, "mean vertical motion {mean_z}");
    }

    #[test]
    fn random_actions_run_every_task_to_its_step_limit_and_rarely_succeed() {
        for task in all_tasks() {
            let results: Vec<StepResult> = (0..10).map(|seed| random_rollout(task, seed)).collect();
            let successes = results.iter().filter(|r| r.success).count();
            assert!(successes <= 1, "{}: {successes} of 10 random rollouts succeed", task.name());
            for r in results.iter().filter(|r| !r.success) {
                assert_eq!(r.steps, super::super::dense_env::step_limit(task), "{}", task.name());
            }
        }
    }
}

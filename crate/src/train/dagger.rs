//! DAgger for dense control (Ross et al., 2011; not in the SGRv2 paper): a trained policy drives
//! the suite's dense closed loop from fresh seeds, the dense expert ([`DenseExpert`]) says at every
//! state what it would do there, and those (observation, expert action) pairs join the
//! demonstrations (the turn labelled as the policy learns it, `DenseTurn`). A policy trained on
//! demonstrations alone never sees the states its own errors lead to (a cube closed on from beside
//! it, a descent off its line); these pairs show the way back.
//! Each step executes the expert's action with probability `beta` and the policy's otherwise, so
//! that a rollout also reaches the later phases the policy alone seldom does.

use crate::data::{DeltaAction, DenseTurn, Episode, Observation};
use crate::policy::{DensePolicy, PolicyError};
use crate::sim::{DenseEnv, DenseExpert, Palette, Task};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The first seed of DAgger rollouts: apart from the training (0, 1, ...), closed-loop (100000)
/// and held-out (200000) seeds.
pub const DAGGER_SEED_OFFSET: u64 = 300_000;

/// One rollout: the observations it passed through, each with the expert's action there.
#[derive(Clone, Debug)]
pub struct LabelledRollout {
    /// The visited states as frames (front and wrist cameras).
    pub episode: Episode,
    /// The expert's action at each frame.
    pub actions: Vec<DeltaAction>,
    /// Whether the rollout ended in success.
    pub success: bool,
}

/// How rollouts are collected.
#[derive(Clone, Debug, PartialEq)]
pub struct DaggerSettings {
    /// The episodes' seeds.
    pub seeds: Vec<u64>,
    /// The chance that a step executes the expert's action instead of the policy's.
    pub beta: f64,
    /// Seeds the draws between the two.
    pub seed: u64,
}

/// Rolls `policy` out on `task` for every seed of `settings`, labelling each state with the dense
/// expert's action; `progress(done, total)` after each rollout.
pub fn collect_rollouts(
    policy: &DensePolicy,
    task: &'static dyn Task,
    settings: &DaggerSettings,
    mut progress: impl FnMut(usize, usize),
) -> Result<Vec<LabelledRollout>, PolicyError> {
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let mut rollouts = Vec::with_capacity(settings.seeds.len());
    for (i, &seed) in settings.seeds.iter().enumerate() {
        let mut env = DenseEnv::new(task, seed, Palette::Training);
        let mut expert = DenseExpert::new(task, env.scene());
        let (mut frames, mut actions): (Vec<Observation>, Vec<DeltaAction>) = (vec![], vec![]);
        let success = loop {
            let observation = env.observe();
            let mut label = expert.act(env.scene());
            if let (DenseTurn::ToKeyframe, Some(to)) =
                (policy.config.dense_turn, expert.heading(env.scene()))
            {
                label.rotation =
                    DeltaAction::between(&env.scene().gripper.pose, &to, true).rotation;
            }
            let action = if rng.random::<f64>() < settings.beta {
                label
            } else {
                policy.act(&observation)?.action
            };
            frames.push(observation);
            actions.push(label);
            let result = env.step(&action);
            if result.done {
                break result.success;
            }
        };
        let episode = Episode {
            name: format!("{} DAgger rollout seed {seed}", task.name()),
            task: Some(task.name().into()),
            variation: Some(0),
            frames,
            warnings: Vec::new(),
        };
        rollouts.push(LabelledRollout { episode, actions, success });
        progress(i + 1, settings.seeds.len());
    }
    Ok(rollouts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{MAX_STEP_METRES, PointSampling};
    use crate::geometry::SceneBounds;
    use crate::model::SgrV2Config;
    use crate::policy::PolicyConfig;
    use crate::policy::dense_input::rotation_unit_radians;
    use crate::sim::task_by_name;
    use crate::train::DenseTrainingSet;
    use crate::train::dense_loss::DenseTarget;
    use burn::prelude::Device;

    #[test]
    fn a_rollout_is_labelled_by_the_expert_whoever_acts() {
        let config = PolicyConfig::dense(SgrV2Config::tiny());
        let policy = DensePolicy::new(config, &Device::flex()).unwrap();
        let task = task_by_name("reach_target").unwrap();
        let settings = |beta| DaggerSettings { seeds: vec![5], beta, seed: 0 };
        // The expert alone: its own rollout succeeds, and every label is the action taken.
        let expert = collect_rollouts(&policy, task, &settings(1.0), |_, _| {}).unwrap();
        assert!(expert[0].success);
        let mut env = DenseEnv::new(task, 5, Palette::Training);
        let mut reference = DenseExpert::new(task, env.scene());
        for (t, label) in expert[0].actions.iter().enumerate() {
            assert_eq!(*label, reference.act(env.scene()), "step {t}");
            assert_eq!(expert[0].episode.frames[t].gripper_pose, env.scene().gripper.pose);
            env.step(label);
        }
        // An untrained policy alone: it wanders, and the labels still point at the target.
        let wandering = collect_rollouts(&policy, task, &settings(0.0), |_, _| {}).unwrap();
        let rollout = &wandering[0];
        assert!(!rollout.success);
        assert_eq!(rollout.actions.len(), rollout.episode.frames.len());
        let last = rollout.episode.frames.last().unwrap();
        let target = task.expert(&crate::sim::tasks::reset(task, 5, Palette::Training))[0].pose;
        let heading = rollout.actions.last().unwrap().apply(&last.gripper_pose).position;
        let d = |p: [f64; 3]| (0..3).map(|i| (p[i] - target.position[i]).powi(2)).sum::<f64>();
        assert!(d(heading) < d(last.gripper_pose.position), "the label heads for the target");
        // The labelled frames join a training set as samples of their own.
        let turn = policy.config.dense_turn;
        let mut set = DenseTrainingSet::new(Vec::new(), SceneBounds::RLBENCH, turn);
        set.add_labelled(rollout.episode.clone(), &rollout.actions, turn);
        assert_eq!(set.len(), rollout.actions.len());
        let sampling = PointSampling { fps_points: 300, points: 256, seed: None };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let example = set.example(3, &sampling, &mut rng).unwrap();
        let radians = rotation_unit_radians(turn);
        assert_eq!(example.target, DenseTarget::new(&rollout.actions[3], MAX_STEP_METRES, radians));
    }
}

//! Training examples from demonstrations: every (observation, proprioception) -> keyframe sample of
//! the episodes (with demo augmentation, every 10th frame is also a start), turned into the network's
//! input — the fused cloud perturbed about the keyframe, then the policy's own preprocessing (crop,
//! down-sampling by FPS and a random subset, normalization) — and its targets.

use super::augment::{Augmentation, Perturbation};
use crate::data::{
    DEMO_AUGMENTATION_EVERY, DataError, Episode, PointSampling, TrainingSample, discover_keyframes,
    training_samples,
};
use crate::geometry::{RotationBins, SceneBounds};
use crate::policy::{Perturb, PointSource, preprocess};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// One example: the network's input arrays and the targets.
#[derive(Clone, Debug, PartialEq)]
pub struct Example {
    /// `[N, 3]` positions, normalized.
    pub xyz: Vec<f32>,
    /// `[N, 3]` colours in `[-1, 1]` (0 when dropped).
    pub rgb: Vec<f32>,
    /// `[N, 3]` surface normals, turned with the points.
    pub normal: Vec<f32>,
    /// `[4]` proprioception.
    pub proprio: [f32; 4],
    /// Target position, normalized.
    pub translation: [f32; 3],
    /// Target rotation bins.
    pub bins: [u8; 3],
    /// 1 = open.
    pub gripper: u8,
    /// 1 = ignore collisions.
    pub collision: u8,
    /// The sample it was built from (its index in the set).
    pub sample: usize,
    /// `[N]` each point's camera and pixel (for the semantic branch).
    pub pixels: Vec<(u8, u32)>,
    /// Whether colour drop blanked it (the semantic trunk then sees blank images too).
    pub colour_dropped: bool,
}

/// The demonstrations and the samples they imply.
pub struct TrainingSet {
    episodes: Vec<Episode>,
    samples: Vec<(usize, TrainingSample)>,
    /// Per episode, the positions of its samples' keyframes.
    keyframe_positions: Vec<Vec<[f64; 3]>>,
    /// The workspace.
    pub bounds: SceneBounds,
}

impl TrainingSet {
    /// The samples of `episodes` (keyframes by RLBench's heuristic), with demo augmentation when asked.
    pub fn new(episodes: Vec<Episode>, demo_augmentation: bool, bounds: SceneBounds) -> Self {
        let every = demo_augmentation.then_some(DEMO_AUGMENTATION_EVERY);
        let samples = episodes
            .iter()
            .enumerate()
            .flat_map(|(e, episode)| {
                let keyframes = discover_keyframes(episode);
                training_samples(episode, &keyframes, every).into_iter().map(move |s| (e, s))
            })
            .collect::<Vec<_>>();
        let mut keyframe_positions = vec![Vec::new(); episodes.len()];
        for (e, sample) in &samples {
            if !keyframe_positions[*e].contains(&sample.action.position) {
                keyframe_positions[*e].push(sample.action.position);
            }
        }
        Self { episodes, samples, keyframe_positions, bounds }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether there is no sample.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The samples, with the index of their episode.
    pub fn samples(&self) -> &[(usize, TrainingSample)] {
        &self.samples
    }

    /// The episodes.
    pub fn episodes(&self) -> &[Episode] {
        &self.episodes
    }

    /// Builds sample `i` with `augmentation` and `sampling` (its seed is ignored: `rng` draws).
    pub fn example(
        &self,
        i: usize,
        augmentation: &Augmentation,
        sampling: &PointSampling,
        rng: &mut ChaCha8Rng,
    ) -> Result<Example, DataError> {
        let (e, sample) = &self.samples[i];
        let obs = &self.episodes[*e].frames[sample.frame];
        let perturbation = Perturbation::draw(
            augmentation,
            &sample.action,
            &self.keyframe_positions[*e],
            &self.bounds,
            rng,
        );
        let action = perturbation.apply_action(&sample.action, augmentation.label_yaw);
        let seeded = PointSampling { seed: Some(rng.random()), ..*sampling };
        let drop_colour =
            augmentation.colour_drop > 0.0 && rng.random_bool(augmentation.colour_drop);
        let move_point = perturbation.point_motion();
        let perturb = Perturb { move_point: Some(&move_point), drop_colour };
        let points = preprocess(PointSource::Observation(obs), &self.bounds, &seeded, perturb)?;
        Ok(Example {
            xyz: points.xyz,
            rgb: points.rgb,
            normal: points.normal,
            proprio: sample.proprio,
            translation: self.bounds.normalize(action.position),
            bins: RotationBins::from_quaternion(&action.rotation).0,
            gripper: u8::from(action.gripper_open),
            collision: u8::from(action.ignore_collisions),
            sample: i,
            pixels: points.cloud.pixel,
            colour_dropped: drop_colour,
        })
    }
}

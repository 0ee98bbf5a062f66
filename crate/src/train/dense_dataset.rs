//! Dense control's training examples: every frame of a demonstration but the last, its front and
//! wrist cameras' cloud in the end-effector frame ([`crate::policy::dense_input`]), paired with the
//! motion to the next frame ([`crate::data::dense_actions`]). No SE(3) perturbation and no colour
//! drop (the paper's dense settings); the random subset of the down-sampling differs per draw, and
//! with the semantic branch feature drop may zero a sample's semantic features
//! ([`super::dense_trainer`] draws it).

use super::dense_loss::DenseTarget;
use crate::data::Observation;
use crate::data::{
    DENSE_CAMERAS, DataError, DeltaAction, DenseTurn, Episode, MAX_STEP_METRES, PointSampling,
    dense_labels,
};
use crate::geometry::SceneBounds;
use crate::model::semantic::taps::Pixel;
use crate::policy::dense_input::{dense_cameras, dense_points, rotation_unit_radians, seen_pixels};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// One example: the network's input arrays and the target.
#[derive(Clone, Debug, PartialEq)]
pub struct DenseExample {
    /// `[N, 3]` positions in the end-effector frame, normalized.
    pub xyz: Vec<f32>,
    /// `[N, 3]` colours in `[-1, 1]`.
    pub rgb: Vec<f32>,
    /// `[N, 3]` surface normals in the end-effector frame.
    pub normal: Vec<f32>,
    /// Its sample (an index into [`DenseTrainingSet::frames`]).
    pub sample: usize,
    /// `[N]` the points' pixels, the camera by its position among the dense cameras.
    pub pixels: Vec<Pixel>,
    /// Whether feature drop zeroes its semantic features.
    pub semantic_dropped: bool,
    /// The target.
    pub target: DenseTarget,
}

/// The demonstrations and their (episode, frame, target) samples.
pub struct DenseTrainingSet {
    episodes: Vec<Episode>,
    samples: Vec<(usize, usize, DenseTarget)>,
    /// The workspace the cloud is cropped to.
    pub bounds: SceneBounds,
}

impl DenseTrainingSet {
    /// Every frame pair of `episodes`, the turn labelled as `turn` says.
    pub fn new(episodes: Vec<Episode>, bounds: SceneBounds, turn: DenseTurn) -> Self {
        let radians = rotation_unit_radians(turn);
        let samples = episodes
            .iter()
            .enumerate()
            .flat_map(|(e, episode)| {
                dense_labels(episode, turn).into_iter().enumerate().map(move |(f, action)| {
                    (e, f, DenseTarget::new(&action, MAX_STEP_METRES, radians))
                })
            })
            .collect();
        Self { episodes, samples, bounds }
    }

    /// Adds the frames of `episode`, each with its action from `actions` (one per frame: a DAgger
    /// rollout's expert actions, [`super::dagger`]), rather than the motion to the next frame; the
    /// `k`-th action labels frame `k`, and a frame without one is no sample.
    pub fn add_labelled(&mut self, episode: Episode, actions: &[DeltaAction], turn: DenseTurn) {
        let (e, radians) = (self.episodes.len(), rotation_unit_radians(turn));
        self.samples.extend(
            actions
                .iter()
                .take(episode.frames.len())
                .enumerate()
                .map(|(f, action)| (e, f, DenseTarget::new(action, MAX_STEP_METRES, radians))),
        );
        self.episodes.push(episode);
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether there is no sample.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The episodes.
    pub fn episodes(&self) -> &[Episode] {
        &self.episodes
    }

    /// Every sample's frame and the cameras of it a dense policy reads, in sample order (what the
    /// semantic cache is made from).
    pub fn frames(&self) -> Result<Vec<(&Observation, Vec<usize>)>, DataError> {
        self.samples
            .iter()
            .map(|&(e, f, _)| {
                let obs = &self.episodes[e].frames[f];
                Ok((obs, dense_cameras(obs, &DENSE_CAMERAS)?))
            })
            .collect()
    }

    /// Builds sample `i` with `sampling` (its seed is ignored: `rng` draws one).
    pub fn example(
        &self,
        i: usize,
        sampling: &PointSampling,
        rng: &mut ChaCha8Rng,
    ) -> Result<DenseExample, DataError> {
        let (e, f, target) = self.samples[i];
        let obs = &self.episodes[e].frames[f];
        let seeded = PointSampling { seed: Some(rng.random()), ..*sampling };
        let points = dense_points(obs, &DENSE_CAMERAS, &self.bounds, &seeded)?;
        let pixels = seen_pixels(&points.cloud.pixel, &dense_cameras(obs, &DENSE_CAMERAS)?);
        Ok(DenseExample {
            xyz: points.xyz,
            rgb: points.rgb,
            normal: points.normal,
            sample: i,
            pixels,
            semantic_dropped: false,
            target,
        })
    }
}

//! The fit check: how well a policy predicts the keyframes of the demonstrations it was trained on.
//! A run that is centimetres off on its own data did not train, whatever it would do on fresh seeds:
//! `sgrv2 ship` re-trains such a run with the next seed instead of shipping it.

use super::evaluate::EvalError;
use super::offline::{OfflineReport, offline};
use crate::policy::Policy;
use crate::sim::{Task, demonstration_episodes};
use serde::{Deserialize, Serialize};

/// The largest mean position error (metres) a keyframe of the training demonstrations may have for
/// a run to fit them.
// NOTE: not the authors' (they train 20,000 steps and ship the last checkpoints). Measured on the
// training demonstrations (docs/studies/seeds.md, section 6), 20 final models: the 13 within 0.34-2.52
// cm on their worst keyframe got 52-92 % closed loop, the 7 at 3.73-11.63 cm 0-26 % (stack_blocks'
// on the L1 median of three keyframes, pick_and_lift's with its weights on a distractor instead of
// the marker).
pub const FIT_LIMIT_M: f64 = 0.03;

/// A policy's offline errors on its training demonstrations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainingFit {
    /// The suite seeds of the demonstrations.
    pub demo_seeds: Vec<u64>,
    /// The errors, per keyframe index.
    pub offline: OfflineReport,
}

impl TrainingFit {
    /// The keyframe index with the largest mean position error, and that error (metres).
    pub fn worst_keyframe(&self) -> Option<(usize, f64)> {
        self.offline
            .per_keyframe
            .iter()
            .map(|k| k.position_error_m)
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Whether every keyframe is within [`FIT_LIMIT_M`].
    pub fn fits(&self) -> bool {
        self.worst_keyframe().is_some_and(|(_, error)| error <= FIT_LIMIT_M)
    }
}

/// `policy`'s fit to `task`'s demonstrations of `demo_seeds` (the ones it was trained on).
pub fn training_fit(
    policy: &Policy,
    task: &'static dyn Task,
    demo_seeds: &[u64],
) -> Result<TrainingFit, EvalError> {
    let episodes = demonstration_episodes(task, demo_seeds.iter().copied())?;
    Ok(TrainingFit { demo_seeds: demo_seeds.to_vec(), offline: offline(policy, &episodes)? })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::SgrV2Config;
    use crate::policy::PolicyConfig;
    use crate::sim::task_by_name;
    use burn::prelude::Device;

    #[test]
    fn the_shipped_model_fits_its_demonstrations_and_an_untrained_one_does_not() {
        let task = task_by_name("push_button").unwrap();
        let device = Device::flex();
        let models = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
        let shipped = Policy::load_dir(&models.join("push_button"), &device).unwrap();
        let fit = training_fit(&shipped, task, &[0, 1, 2, 3, 4]).unwrap();
        assert!(fit.fits(), "{:?}", fit.worst_keyframe());
        let untrained = Policy::new(PolicyConfig::new(SgrV2Config::tiny()), &device).unwrap();
        let fit = training_fit(&untrained, task, &[0, 1, 2, 3, 4]).unwrap();
        let (worst, error) = fit.worst_keyframe().unwrap();
        assert!(!fit.fits(), "keyframe {worst}: {error} m");
        let largest =
            fit.offline.per_keyframe.iter().map(|k| k.position_error_m).fold(0.0, f64::max);
        assert_eq!(error, largest);
    }
}

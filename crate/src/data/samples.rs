//! The training samples a demonstration implies (the authors' replay filling): from a start frame, the
//! observation there is paired with the next keyframe's action, then that keyframe's observation with
//! the one after, and so on; the proprioception carries the keyframe step as a time feature. With demo
//! augmentation every 10th frame is also a start.

use super::{Episode, KeyframeAction, Observation};

/// The episode length of the time feature (RLBench's 25 keyframe steps).
pub const EPISODE_LENGTH: usize = 25;

/// Finger joint positions are clipped to `[0, FINGER_JOINT_MAX]` metres in the proprioception.
pub const FINGER_JOINT_MAX: f64 = 0.04;

/// The authors' demo augmentation: every 10th frame is an extra start.
pub const DEMO_AUGMENTATION_EVERY: usize = 10;

/// One (observation, proprioception) -> keyframe action pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrainingSample {
    /// The frame whose observation is the input.
    pub frame: usize,
    /// Keyframe steps since the start frame (0 at the start).
    pub step: usize,
    /// The frame of the target keyframe.
    pub keyframe: usize,
    /// `[gripper_open, finger_left, finger_right, time]` of the input frame.
    pub proprio: [f32; 4],
    /// The target.
    pub action: KeyframeAction,
}

/// The 4 proprioception values of an observation at keyframe step `step`:
/// `[gripper_open, finger_left, finger_right, time]`, fingers clipped to `[0, 0.04]`,
/// `time = (1 - step / (25 - 1)) * 2 - 1`.
pub fn proprioception(obs: &Observation, step: usize) -> [f32; 4] {
    let [l, r] = obs.gripper_joint_positions.map(|j| j.clamp(0.0, FINGER_JOINT_MAX));
    let time = (1.0 - step as f64 / (EPISODE_LENGTH - 1) as f64) * 2.0 - 1.0;
    [obs.gripper_open as f32, l as f32, r as f32, time as f32]
}

/// The proprioception of a scan, which has no robot state: the gripper open, the fingers apart, the
/// first keyframe step (time 1).
pub const SCAN_PROPRIOCEPTION: [f32; 4] =
    [1.0, FINGER_JOINT_MAX as f32, FINGER_JOINT_MAX as f32, 1.0];

/// The action of keyframe `keyframe`: its gripper pose (quaternion canonical, `w >= 0`) and open state,
/// with the collision flag of the frame before it (`max(0, keyframe - 1)`), as the authors take it.
///
/// `keyframe` must be a frame of the episode (as [`super::discover_keyframes`] gives them).
pub fn keyframe_action(episode: &Episode, keyframe: usize) -> KeyframeAction {
    let target = &episode.frames[keyframe];
    let before = &episode.frames[keyframe.saturating_sub(1)];
    KeyframeAction {
        position: target.gripper_pose.position,
        rotation: target.gripper_pose.rotation.canonical(),
        // NOTE: the authors take `int(gripper_open)`; RLBench stores exactly 0.0 or 1.0, and 0.5 is
        // the threshold that agrees with it there and stays sensible for anything in between.
        gripper_open: target.gripper_open > 0.5,
        ignore_collisions: before.ignore_collisions,
    }
}

/// The samples of an episode with its keyframes: from frame 0, and with `demo_augmentation_every =
/// Some(n)` (n >= 1) also from every `n`-th frame, each start chained through all its remaining
/// keyframes. Keyframes are taken sorted and without repeats; any past the episode's end are ignored.
pub fn training_samples(
    episode: &Episode,
    keyframes: &[usize],
    demo_augmentation_every: Option<usize>,
) -> Vec<TrainingSample> {
    let mut keyframes: Vec<usize> =
        keyframes.iter().copied().filter(|&k| k < episode.frames.len()).collect();
    keyframes.sort_unstable();
    keyframes.dedup();
    let demo_augmentation_every = demo_augmentation_every.filter(|&n| n > 0);
    let mut samples = Vec::new();
    let mut next = 0;
    let last_start = episode.frames.len().saturating_sub(1);
    for start in 0..last_start {
        match demo_augmentation_every {
            None if start > 0 => break,
            Some(n) if start % n != 0 => continue,
            _ => {}
        }
        while next < keyframes.len() && start >= keyframes[next] {
            next += 1;
        }
        if next == keyframes.len() {
            break;
        }
        let mut frame = start;
        for (step, &keyframe) in keyframes[next..].iter().enumerate() {
            samples.push(TrainingSample {
                frame,
                step,
                keyframe,
                proprio: proprioception(&episode.frames[frame], step),
                action: keyframe_action(episode, keyframe),
            });
            frame = keyframe;
        }
    }
    samples
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Pose, Quaternion};

    fn episode(frames: usize) -> Episode {
        let frame = |t: usize| Observation {
            label: format!("frame {t}"),
            cameras: Vec::new(),
            gripper_pose: Pose {
                position: [t as f64, 0.0, 1.0],
                rotation: Quaternion([0.0, 0.0, 0.6, -0.8]),
            },
            gripper_open: if t < 12 { 1.0 } else { 0.0 },
            gripper_joint_positions: [0.05, -0.01],
            joint_positions: vec![0.0; 7],
            joint_velocities: vec![0.5; 7],
            ignore_collisions: t == 11,
            task_low_dim_state: Vec::new(),
        };
        Episode {
            name: "synthetic".into(),
            task: None,
            variation: None,
            frames: (0..frames).map(frame).collect(),
            warnings: Vec::new(),
        }
    }

    #[test]
    fn proprioception_clips_fingers_and_counts_time_down() {
        let e = episode(3);
        assert_eq!(proprioception(&e.frames[0], 0), [1.0, 0.04, 0.0, 1.0]);
        assert_eq!(proprioception(&e.frames[0], 24)[3], -1.0);
        assert_eq!(proprioception(&e.frames[0], 12)[3], 0.0);
    }

    #[test]
    fn action_takes_collision_flag_from_the_frame_before() {
        let e = episode(20);
        let a = keyframe_action(&e, 12);
        assert_eq!(a.position, [12.0, 0.0, 1.0]);
        assert!(!a.gripper_open && a.ignore_collisions);
        assert_eq!(a.rotation, Quaternion([-0.0, -0.0, -0.6, 0.8]));
        assert!(!keyframe_action(&e, 0).ignore_collisions);
    }

    #[test]
    fn samples_chain_through_keyframes_from_each_start() {
        let e = episode(30);
        let keyframes = [12, 29];
        let plain = training_samples(&e, &keyframes, None);
        let pairs: Vec<_> = plain.iter().map(|s| (s.frame, s.step, s.keyframe)).collect();
        assert_eq!(pairs, vec![(0, 0, 12), (12, 1, 29)]);
        let augmented = training_samples(&e, &keyframes, Some(DEMO_AUGMENTATION_EVERY));
        let pairs: Vec<_> = augmented.iter().map(|s| (s.frame, s.step, s.keyframe)).collect();
        assert_eq!(pairs, vec![(0, 0, 12), (12, 1, 29), (10, 0, 12), (12, 1, 29), (20, 0, 29)]);
        assert_eq!(augmented[4].proprio[3], 1.0);
        // Unsorted, repeated and out-of-range keyframes; a zero augmentation period.
        assert_eq!(training_samples(&e, &[29, 12, 12, 99], Some(0)), plain);
    }
}

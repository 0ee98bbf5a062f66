//! Keyframe discovery: the stop / gripper-change heuristic of the authors' data pipeline (ARM's
//! `_keypoint_discovery`, which SGRv2 uses unchanged).
//!
//! A frame is a keyframe if the gripper open state changes there, it is the last frame, or the robot is
//! stopped: all joint velocities within 0.1 of 0, the gripper unchanged over the neighbouring frames, and
//! not the second-to-last frame; after a stop, the next 4 frames cannot be stops. Frame 0 never is. If
//! the last two keyframes are adjacent frames, the second-to-last is dropped.

use super::Episode;

/// Joint velocities within this of zero count as stopped.
pub const STOPPING_DELTA: f64 = 0.1;

/// Frames after a stop that cannot be stops.
const STOP_BUFFER: i32 = 4;

/// The keyframes of an episode.
pub fn discover_keyframes(episode: &Episode) -> Vec<usize> {
    let open: Vec<f64> = episode.frames.iter().map(|f| f.gripper_open).collect();
    let velocities: Vec<&[f64]> =
        episode.frames.iter().map(|f| f.joint_velocities.as_slice()).collect();
    keyframes_from_signals(&open, &velocities)
}

/// The keyframes from the per-frame gripper state and joint velocities.
///
/// NOTE: the authors index `demo[i - 1]` and `demo[i - 2]` with Python's negative indices, which wrap to
/// the end of the demo at frames 0 and 1; that wrap is kept.
pub fn keyframes_from_signals(gripper_open: &[f64], joint_velocities: &[&[f64]]) -> Vec<usize> {
    let n = gripper_open.len().min(joint_velocities.len());
    let back = |i: usize, k: usize| gripper_open[(i + n - k) % n];
    let mut keyframes = Vec::new();
    let mut stopped_buffer = 0;
    let mut previous_open = gripper_open.first().copied().unwrap_or(1.0);
    for i in 0..n {
        let next_is_not_final = i + 2 == n;
        let gripper_unchanged = i + 2 < n
            && gripper_open[i] == gripper_open[i + 1]
            && gripper_open[i] == back(i, 1)
            && back(i, 2) == back(i, 1);
        let small_delta = joint_velocities[i].iter().all(|v| v.abs() <= STOPPING_DELTA);
        let stopped = stopped_buffer <= 0 && small_delta && !next_is_not_final && gripper_unchanged;
        stopped_buffer = if stopped { STOP_BUFFER } else { stopped_buffer - 1 };
        let last = i + 1 == n;
        if i != 0 && (gripper_open[i] != previous_open || last || stopped) {
            keyframes.push(i);
        }
        previous_open = gripper_open[i];
    }
    if keyframes.len() > 1 && keyframes[keyframes.len() - 1] - 1 == keyframes[keyframes.len() - 2] {
        keyframes.remove(keyframes.len() - 2);
    }
    keyframes
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(open: &[f64], moving: &[bool]) -> Vec<usize> {
        let v: Vec<Vec<f64>> = moving.iter().map(|&m| vec![if m { 0.5 } else { 0.0 }; 7]).collect();
        let refs: Vec<&[f64]> = v.iter().map(Vec::as_slice).collect();
        keyframes_from_signals(open, &refs)
    }

    #[test]
    fn only_the_last_frame_when_always_moving() {
        assert_eq!(run(&[1.0; 10], &[true; 10]), vec![9]);
    }

    #[test]
    fn gripper_change_and_stops() {
        // Moving, a stop at 4, moving, gripper closes at 8, moving to the end.
        let mut open = vec![1.0; 14];
        open[8..].fill(0.0);
        let mut moving = vec![true; 14];
        moving[4] = false;
        assert_eq!(run(&open, &moving), vec![4, 8, 13]);
    }

    #[test]
    fn no_stop_right_after_a_stop() {
        // Stopped for frames 3..=9: a stop at 3, then the buffer of 4 frames, another at 8.
        let mut moving = vec![true; 14];
        moving[3..=9].fill(false);
        assert_eq!(run(&[1.0; 14], &moving), vec![3, 8, 13]);
    }

    #[test]
    fn adjacent_final_keyframes_keep_the_last() {
        // A gripper change at the second-to-last frame is dropped for the last one.
        let mut open = vec![1.0; 8];
        open[6..].fill(0.0);
        assert_eq!(run(&open, &[true; 8]), vec![7]);
    }

    #[test]
    fn gripper_state_uses_python_wraparound_at_the_start() {
        // At frame 1, demo[i - 2] is the last frame: it closed at the end, so no stop is possible at 1.
        let mut open = vec![1.0; 10];
        open[9] = 0.0;
        let mut moving = vec![true; 10];
        moving[1] = false;
        assert_eq!(run(&open, &moving), vec![9]);
        open[9] = 1.0;
        assert_eq!(run(&open, &moving), vec![1, 9]);
    }
}

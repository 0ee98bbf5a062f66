//! The authors' data augmentation for keyframe training: a random SE(3) perturbation about the
//! keyframe — a translation of up to +-0.125 m per axis and a yaw of up to +-45 degrees in 5-degree
//! steps about the keyframe position — applied to the points and the target together (re-drawn when
//! the moved target, or optionally any keyframe of its demonstration, would leave the bounds), and
//! colour drop (all colours of a sample zeroed with probability 0.4). The rotation label answers the
//! yaw as the task's expert would ([`ExpertYaw`]): the authors turn it with the scene. Optionally
//! (not the authors') a sample is first mirrored across the rig's plane of symmetry `y = 0`.

use crate::data::KeyframeAction;
use crate::geometry::{Point, Quaternion, SceneBounds, pose::axis_rotation};
use crate::sim::ExpertYaw;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The augmentation's ranges.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Augmentation {
    /// Largest translation per axis (metres).
    pub translation: f64,
    /// Largest yaw (degrees).
    pub yaw_degrees: f64,
    /// Yaw step (degrees).
    pub yaw_step_degrees: f64,
    /// Probability of dropping a sample's colours.
    pub colour_drop: f64,
    /// How the rotation label answers the yaw (older configurations: the authors' `turns`).
    // NOTE: the authors turn the label with the scene. For a cube the expert folds the grasp yaw
    // into +-45 degrees, so a turned label can leave that range and contradict an unturned scene
    // that looks the same (docs/studies/rotation.md, section 3); for a sphere nothing in the cloud
    // shows the turn. The suite's tasks say what their expert does.
    #[serde(default)]
    pub label_yaw: ExpertYaw,
    /// Re-draw until every keyframe of the sample's demonstration stays inside the bounds, not only
    /// its target (older configurations: the authors' target only).
    // NOTE: the authors check the target alone, which at +-45 degrees about it keeps the rest of a
    // suite scene in view (0.9 % of slide_block_to_color_target's samples put another keyframe
    // outside); a whole turn about the target puts one outside in 29 % of them, where the block or
    // the square it is pushed to is cropped away while the label still points at it.
    #[serde(default)]
    pub whole_demo_in_bounds: bool,
    /// Probability that a sample is mirrored across the plane `y = 0` before the perturbation
    /// (older configurations and the authors: 0).
    // NOTE: not the authors'. The rig is mirror-symmetric about `y = 0` (the front camera on it, the
    // shoulders at y = +-0.2 reflections of each other, the wrist camera 2 mm off its gripper's
    // plane), so a mirrored cloud is what the cameras would see of the mirrored scene, its visible
    // faces included, which a yaw perturbation's turned cloud is not. open_drawer's five
    // demonstrations stand at cabinet yaws 10, 5, 15, -10 and 20 degrees and the shipped model
    // failed 22 of 28 fresh scenes turned below -2 degrees against 3 of 22 above
    // (docs/studies/rotation.md, section 24). Only for tasks whose expert is mirror-symmetric.
    #[serde(default)]
    pub mirror: f64,
    /// Probability of zeroing a sample's semantic features, its colours kept (the paper's feature
    /// drop: 0 in keyframe control, 0.4 in dense control; older configurations: 0). Only with the
    /// semantic branch, and only dense training draws it.
    #[serde(default)]
    pub feature_drop: f64,
}

impl Default for Augmentation {
    fn default() -> Self {
        Self {
            translation: 0.125,
            yaw_degrees: 45.0,
            yaw_step_degrees: 5.0,
            colour_drop: 0.4,
            label_yaw: ExpertYaw::Turns,
            whole_demo_in_bounds: false,
            mirror: 0.0,
            feature_drop: 0.0,
        }
    }
}

impl Augmentation {
    /// No augmentation (evaluation, ablations of it).
    pub fn none() -> Self {
        Self {
            translation: 0.0,
            yaw_degrees: 0.0,
            yaw_step_degrees: 5.0,
            colour_drop: 0.0,
            label_yaw: ExpertYaw::Turns,
            whole_demo_in_bounds: false,
            mirror: 0.0,
            feature_drop: 0.0,
        }
    }
}

/// One drawn perturbation: `p -> R (S p - pivot) + pivot + t`, `S` the mirror across `y = 0` or
/// the identity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Perturbation {
    /// Translation (metres).
    pub translation: [f64; 3],
    /// Yaw about the vertical through `pivot` (radians).
    pub yaw: f64,
    /// The (mirrored) keyframe position it turns about.
    pub pivot: [f64; 3],
    /// Whether the sample is mirrored across `y = 0` first.
    pub mirror: bool,
}

/// A point mirrored across the plane `y = 0`.
fn mirrored(p: [f64; 3]) -> [f64; 3] {
    [p[0], -p[1], p[2]]
}

/// A gripper's rotation mirrored across `y = 0`, as the expert would hold it in the mirrored scene.
/// The mirror of a two-finger gripper is the gripper again in two ways: `S R S`, its closing axis
/// (local y) turned back (a gripper pointing down at yaw `a` at yaw `-a`), and that turned half
/// about its approach axis (at `180 - a`). Of the two, the one nearer `R`.
// NOTE: an expert that holds the gripper at a fixed offset from an object's yaw (open_drawer's at
// the cabinet's yaw - 90 degrees) gives the mirrored scene's grasp the second form; the first would
// put it half a turn from the expert's, a label 180 degrees from the unmirrored scenes' for the
// same view (a run with it: offline rotation error 107.7 degrees). The nearer one is the expert's
// for every expert whose yaws span less than half a turn about a multiple of 90 degrees.
fn mirrored_rotation(r: &Quaternion) -> Quaternion {
    let mut m = r.to_matrix();
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            if (i == 1) != (j == 1) {
                *v = -*v;
            }
        }
    }
    let flipped = Quaternion::from_matrix(&m);
    let turned = flipped.compose(&axis_rotation(2, std::f64::consts::PI));
    if turned.angle_to(r) < flipped.angle_to(r) { turned } else { flipped }
}

/// Tries before giving up on keeping the target inside the bounds (then: no perturbation).
const TRIES: usize = 10;

impl Perturbation {
    /// The identity.
    pub fn identity(pivot: [f64; 3]) -> Self {
        Self { translation: [0.0; 3], yaw: 0.0, pivot, mirror: false }
    }

    /// Draws a perturbation about `action`'s position that keeps it inside `bounds`, and with
    /// [`Augmentation::whole_demo_in_bounds`] the `demo_keyframes` positions too.
    pub fn draw(
        aug: &Augmentation,
        action: &KeyframeAction,
        demo_keyframes: &[[f64; 3]],
        bounds: &SceneBounds,
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let steps = (aug.yaw_degrees / aug.yaw_step_degrees).floor() as i64;
        // Drawn only when asked, so that runs without it draw what they drew before.
        let mirror = aug.mirror > 0.0 && rng.random_bool(aug.mirror.min(1.0));
        let pivot = if mirror { mirrored(action.position) } else { action.position };
        for _ in 0..TRIES {
            let translation = std::array::from_fn(|_| {
                if aug.translation > 0.0 {
                    rng.random_range(-aug.translation..=aug.translation)
                } else {
                    0.0
                }
            });
            let yaw = if steps > 0 {
                (rng.random_range(-steps..=steps) as f64 * aug.yaw_step_degrees).to_radians()
            } else {
                0.0
            };
            let p = Self { translation, yaw, pivot, mirror };
            let others_inside = !aug.whole_demo_in_bounds
                || demo_keyframes.iter().all(|&k| bounds.contains(p.apply(k)));
            if bounds.contains(p.apply(action.position)) && others_inside {
                return p;
            }
        }
        // NOTE: unmirrored, as the shipped open_drawer model was trained (so that `ship` re-trains
        // it bit for bit): the mirror's rate is a little under `mirror` where draws leave the bounds.
        Self::identity(action.position)
    }

    /// Moves a point.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        self.point_motion()(p)
    }

    /// [`Perturbation::apply`] for many points: the yaw's sine and cosine are computed once.
    pub fn point_motion(&self) -> impl Fn([f64; 3]) -> [f64; 3] + '_ {
        let (s, c) = self.yaw.sin_cos();
        move |p| self.turned(p, s, c)
    }

    /// Moves a point, the yaw given as its sine and cosine.
    #[inline]
    fn turned(&self, p: [f64; 3], s: f64, c: f64) -> [f64; 3] {
        let p = if self.mirror { mirrored(p) } else { p };
        let d = [p[0] - self.pivot[0], p[1] - self.pivot[1], p[2] - self.pivot[2]];
        [
            c * d[0] - s * d[1] + self.pivot[0] + self.translation[0],
            s * d[0] + c * d[1] + self.pivot[1] + self.translation[1],
            d[2] + self.pivot[2] + self.translation[2],
        ]
    }

    /// Moves a point in f32.
    pub fn apply_point(&self, p: &Point) -> Point {
        self.apply(p.map(f64::from)).map(|x| x as f32)
    }

    /// Moves the target: its position, and its rotation as `label_yaw` says (canonical form).
    pub fn apply_action(&self, a: &KeyframeAction, label_yaw: ExpertYaw) -> KeyframeAction {
        let seen = if self.mirror { mirrored_rotation(&a.rotation) } else { a.rotation };
        let turned = axis_rotation(2, self.yaw).compose(&seen);
        let rotation = match label_yaw {
            ExpertYaw::Turns => turned,
            ExpertYaw::Fixed => a.rotation,
            ExpertYaw::TurnsModulo { period_degrees } => {
                fold_yaw(&turned, period_degrees.to_radians())
            }
        };
        KeyframeAction { position: self.apply(a.position), rotation: rotation.canonical(), ..*a }
    }
}

/// `rotation` turned about the vertical by whole `period`s (radians) so that its yaw (the Euler z
/// angle the rotation bins read) is within half a period of a gripper pointing down at yaw 0
/// (Euler z = 180 degrees).
fn fold_yaw(rotation: &Quaternion, period: f64) -> Quaternion {
    use std::f64::consts::{PI, TAU};
    let from_down = (rotation.to_euler_xyz()[2] - PI).rem_euclid(TAU);
    let from_down = if from_down > PI { from_down - TAU } else { from_down };
    let periods = (from_down / period).round();
    axis_rotation(2, -periods * period).compose(rotation)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn action() -> KeyframeAction {
        KeyframeAction {
            position: [0.2, 0.1, 0.9],
            rotation: Quaternion([0.0, 1.0, 0.0, 0.0]),
            gripper_open: true,
            ignore_collisions: false,
        }
    }

    #[test]
    fn points_and_target_move_together() {
        let p = Perturbation {
            translation: [0.1, -0.05, 0.02],
            yaw: 0.5,
            pivot: [0.2, 0.1, 0.9],
            mirror: false,
        };
        let a = action();
        let moved = p.apply_action(&a, ExpertYaw::Turns);
        let expected = [0.3, 0.05, 0.92];
        assert!((0..3).all(|i| (moved.position[i] - expected[i]).abs() < 1e-12), "{moved:?}");
        // A point 10 cm from the pivot stays 10 cm from the moved target.
        let q = p.apply([0.3, 0.1, 0.9]);
        let d: f64 = (0..3).map(|i| (q[i] - moved.position[i]).powi(2)).sum::<f64>().sqrt();
        assert!((d - 0.1).abs() < 1e-12);
        assert!(moved.rotation.angle_to(&a.rotation) > 0.49);
    }

    /// A gripper pointing down at `yaw` degrees (the suite's experts' grasp).
    fn down(yaw: f64) -> Quaternion {
        crate::sim::tasks::top_down(yaw.to_radians())
    }

    #[test]
    fn the_label_answers_the_turn_as_the_expert_would() {
        let turn = |yaw: f64| Perturbation {
            translation: [0.0; 3],
            yaw: yaw.to_radians(),
            pivot: [0.2, 0.1, 0.9],
            mirror: false,
        };
        let grasp = |yaw| KeyframeAction { rotation: down(yaw), ..action() };
        let cube = ExpertYaw::TurnsModulo { period_degrees: 90.0 };
        let cases = [
            // (grasp yaw, turn, rule, expected label yaw)
            (40.0, 20.0, ExpertYaw::Turns, 60.0),
            (40.0, 20.0, cube, -30.0),
            (-30.0, 0.0, cube, -30.0),
            (-40.0, -45.0, cube, 5.0),
            (10.0, 30.0, cube, 40.0),
            (40.0, 20.0, ExpertYaw::Fixed, 40.0),
            (-60.0, 45.0, ExpertYaw::TurnsModulo { period_degrees: 180.0 }, -15.0),
            (80.0, 40.0, ExpertYaw::TurnsModulo { period_degrees: 180.0 }, -60.0),
        ];
        for (yaw, by, rule, expected) in cases {
            let label = turn(by).apply_action(&grasp(yaw), rule).rotation;
            let error = label.angle_to(&down(expected)).to_degrees();
            assert!(
                error < 1e-6,
                "{yaw} turned {by} under {rule:?}: {error} degrees from {expected}"
            );
        }
    }

    #[test]
    fn a_mirrored_sample_is_the_mirrored_scene_and_its_grasp() {
        let grasp = KeyframeAction { rotation: down(30.0), ..action() };
        let mirror =
            Perturbation { mirror: true, ..Perturbation::identity(mirrored(grasp.position)) };
        let label = mirror.apply_action(&grasp, ExpertYaw::Turns);
        assert_eq!(label.position, [0.2, -0.1, 0.9]);
        let error = label.rotation.angle_to(&down(-30.0)).to_degrees();
        assert!(error < 1e-6, "{error} degrees from a grasp at -30");
        // Then turned: the turn applies to the mirrored scene, and a cube's label folds after it.
        let turned = Perturbation { yaw: 25f64.to_radians(), ..mirror };
        let cube = ExpertYaw::TurnsModulo { period_degrees: 90.0 };
        let label = turned.apply_action(&KeyframeAction { rotation: down(40.0), ..action() }, cube);
        assert!(label.rotation.angle_to(&down(-15.0)).to_degrees() < 1e-6);
        // A grasp near +-90 degrees (open_drawer's, the cabinet at 10 degrees) mirrors to the
        // expert's grasp of the mirrored cabinet (at -10 degrees): -100, not 80.
        let drawer = mirror
            .apply_action(&KeyframeAction { rotation: down(-80.0), ..action() }, ExpertYaw::Turns);
        let error = drawer.rotation.angle_to(&down(-100.0)).to_degrees();
        assert!(error < 1e-6, "{error} degrees from a grasp at -100");
        // A point keeps its distance to the target, and a direction (a normal) mirrors.
        let q = mirror.apply([0.3, 0.1, 0.9]);
        assert!((q[0] - 0.3).abs() < 1e-12 && (q[1] + 0.1).abs() < 1e-12);
        let (o, n) = (mirror.apply([0.0; 3]), mirror.apply([0.6, 0.8, 0.0]));
        assert!((n[1] - o[1] + 0.8).abs() < 1e-12);
        // Drawn about half the time when asked.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let bounds = SceneBounds::RLBENCH;
        let half = Augmentation { mirror: 0.5, ..Augmentation::default() };
        let count = (0..400)
            .filter(|_| Perturbation::draw(&half, &action(), &[], &bounds, &mut rng).mirror)
            .count();
        assert!((160..240).contains(&count), "{count} of 400");
    }

    #[test]
    fn drawn_perturbations_stay_in_range_and_bounds() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let bounds = SceneBounds::RLBENCH;
        for _ in 0..200 {
            let p = Perturbation::draw(&Augmentation::default(), &action(), &[], &bounds, &mut rng);
            assert!(p.translation.iter().all(|t| t.abs() <= 0.125));
            let steps = p.yaw.to_degrees() / 5.0;
            assert!(
                (steps - steps.round()).abs() < 1e-9 && p.yaw.to_degrees().abs() <= 45.0 + 1e-9
            );
            assert!(bounds.contains(p.apply(action().position)));
        }
        let none = Perturbation::draw(&Augmentation::none(), &action(), &[], &bounds, &mut rng);
        assert_eq!(none, Perturbation::identity(action().position));
    }

    #[test]
    fn a_whole_turn_can_keep_every_keyframe_of_the_demonstration_inside() {
        let bounds = SceneBounds::RLBENCH;
        // A keyframe 42 cm from the target, near a corner of the workspace.
        let far = [0.5, 0.45, 0.9];
        let whole = |inside| Augmentation {
            yaw_degrees: 180.0,
            whole_demo_in_bounds: inside,
            ..Augmentation::default()
        };
        let outside = |aug: &Augmentation, seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            (0..200)
                .filter(|_| {
                    let p = Perturbation::draw(
                        aug,
                        &action(),
                        &[action().position, far],
                        &bounds,
                        &mut rng,
                    );
                    assert!(bounds.contains(p.apply(action().position)));
                    !bounds.contains(p.apply(far))
                })
                .count()
        };
        assert!(
            outside(&whole(false), 2) > 20,
            "the target-only check leaves the far keyframe out"
        );
        assert_eq!(outside(&whole(true), 2), 0);
    }
}

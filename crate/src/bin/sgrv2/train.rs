//! `sgrv2 train`: trains a policy on demonstrations of a suite task (generated from seeds) or on an
//! RLBench-layout dataset folder, with the authors' recipe; progress bar, JSON-lines log,
//! checkpoints, `--resume`, a loss-curve picture, and the policy folder `<out>/model/` at the end.

use crate::options::BackendArg;
use crate::progress;
use anyhow::Context;
use indicatif::ProgressBar;
use sgrv2::data::{Episode, FileMap, find_episodes, import_episode};
use sgrv2::model::point_features::NormalEncoding;
use sgrv2::model::semantic::SemanticEncoder;
use sgrv2::policy::PolicyConfig;
use sgrv2::sim::{Detour, ExpertYaw, demonstrate, demonstrate_with_detours, task_by_name};
use sgrv2::train::plot::{Series, YAxis, line_chart, smooth};
use sgrv2::train::{Augmentation, StepLog, TrainConfig, TrainingSet, train_on};
use std::path::{Path, PathBuf};

/// The ablations of the paper's Table 3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Ablation {
    /// Full SGRv2.
    None,
    /// One prediction from the encoder's global feature.
    NoDecoder,
    /// Points predict absolute positions.
    AbsolutePosition,
    /// Uniform point weights.
    UniformWeights,
    /// No dense supervision.
    NoDense,
}

/// Which rotation label a yaw-perturbed example carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum YawLabel {
    /// What the suite task's expert would do in the turned scene (for `--data`: the rule of the
    /// episodes' suite task when they all name one, else `turns`).
    Expert,
    /// Turned with the scene, as the authors do.
    Turns,
}

/// The paper's two control modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ControlArg {
    /// The next keyframe, executed by the planner (RLBench's mode).
    Keyframe,
    /// One delta action per step in the end-effector frame, the paper's dense recipe (lr 0.0003,
    /// no warm-up, no augmentation, 1,200 points from the front and wrist cameras).
    Dense,
}

/// `--dagger-rollouts`' default: rollouts per DAgger round.
pub const DAGGER_ROLLOUTS: u64 = 20;
/// `--dagger-beta`'s default: the first round's chance of the expert's action at a step.
pub const DAGGER_BETA: f64 = 0.5;

/// Arguments of `sgrv2 train`.
#[derive(clap::Args)]
pub struct Args {
    /// The control mode.
    #[arg(long, value_enum, default_value_t = ControlArg::Keyframe)]
    pub control: ControlArg,
    /// A suite task to generate demonstrations of (see `sgrv2 generate --list`).
    #[arg(long, conflicts_with = "data")]
    pub(crate) task: Option<String>,
    /// An RLBench-layout dataset folder (every episode under it is used) instead of `--task`.
    #[arg(long)]
    pub(crate) data: Option<PathBuf>,
    /// Demonstrations generated for `--task`.
    #[arg(long, default_value_t = 5)]
    pub demos: u64,
    /// Seed of the first generated demonstration (demonstration k uses demo-seed + k).
    #[arg(long, default_value_t = 0)]
    pub(crate) demo_seed: u64,
    /// Network preset: `tiny` (trains on 2 cores), `s`, `b`, `l`, `xl` (the authors').
    #[arg(long, default_value = "tiny")]
    preset: String,
    /// Ablation of the paper's Table 3.
    #[arg(long, value_enum, default_value_t = Ablation::None)]
    pub ablation: Ablation,
    /// Optimizer steps (authors: 20,000).
    #[arg(long)]
    pub(crate) steps: Option<usize>,
    /// Batch size (authors: 16).
    #[arg(long)]
    batch: Option<usize>,
    /// Keyframe control (dense refuses 2): threads the batch is split over, 1 or 2, each with its
    /// own copy of the network, sharing the whole batch's BatchNorm statistics (`train::replica`;
    /// the authors: one GPU).
    #[arg(long)]
    replicas: Option<usize>,
    /// Peak learning rate (authors: 0.003).
    #[arg(long)]
    lr: Option<f64>,
    /// Warm-up steps (authors: 200).
    #[arg(long)]
    warmup: Option<usize>,
    /// Steps between checkpoints (authors: 800).
    #[arg(long)]
    pub(crate) checkpoint_every: Option<usize>,
    /// Points the network sees (default: the preset's).
    #[arg(long)]
    points: Option<usize>,
    /// The encoder's stage-0 width (channels double at every stride; default: the preset's).
    #[arg(long)]
    width: Option<usize>,
    /// Width of the segmentation head and the per-point heads (default: the preset's).
    #[arg(long)]
    head_channels: Option<usize>,
    /// With the semantic branch of this frozen 2-D encoder: `mobilenet_v2` (torchvision's
    /// ImageNet weights) or `clip` (the authors'; needs their weights in `--semantic-weights`).
    #[arg(long, value_name = "ENCODER")]
    semantic: Option<String>,
    /// MobileNetV2's `features` block the branch reads (default 6: 32 channels at 1/8).
    #[arg(long)]
    semantic_layer: Option<usize>,
    /// Channels the projection maps the trunk's features to, per point (default: the authors'
    /// `4 x width`, 64 for `tiny`).
    #[arg(long)]
    semantic_width: Option<usize>,
    /// The trunk's pretrained weights (default for `mobilenet_v2`: the `.pth` that
    /// `scripts/fetch-assets.sh` fetches).
    #[arg(long)]
    semantic_weights: Option<PathBuf>,
    /// Seed of the weights and the data order.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Without the SE(3) perturbation and colour drop (keyframe control), or feature drop (dense
    /// control).
    #[arg(long)]
    no_augmentation: bool,
    /// Without demo augmentation (only frame 0 starts).
    #[arg(long)]
    no_demo_augmentation: bool,
    /// Dense control: keep the table in the cloud (by default it is cropped away, see
    /// `policy::dense_input::dense_bounds`).
    #[arg(long)]
    keep_table: bool,
    /// Dense control: demonstrations with a detour before each grasp, off the path and back
    /// (`sim::detours`), so that they show corrections.
    #[arg(long)]
    pub(crate) detours: bool,
    /// Dense control: DAgger, rollouts of this dense model (repeat for more rounds) labelled by the
    /// dense expert join the demonstrations (`train::dagger`; not the paper's). The k-th model
    /// rolls out on seeds 300000 + 1000 k onward.
    #[arg(long, value_name = "MODEL")]
    pub(crate) dagger: Vec<PathBuf>,
    /// With `--dagger`: rollouts per model.
    #[arg(long, default_value_t = DAGGER_ROLLOUTS)]
    pub(crate) dagger_rollouts: u64,
    /// With `--dagger`: p, the k-th model's rollouts (k from 1) execute the expert's action instead
    /// of the model's with probability p^k at each step (the DAgger paper's decay).
    #[arg(long, default_value_t = DAGGER_BETA)]
    pub(crate) dagger_beta: f64,
    /// Dense control: the turn each frame is labelled with is the one left to the next keyframe's
    /// orientation, of which a step takes at most 15 degrees (`data::DenseTurn`; not the paper's,
    /// whose label is the turn to the next frame).
    #[arg(long)]
    turn_to_keyframe: bool,
    /// Dense control: leave the robot's base out of the cloud (it starts at x =
    /// `policy::dense_input::DENSE_MIN_X_WITHOUT_BASE`).
    #[arg(long)]
    crop_robot_base: bool,
    /// Each point's surface normal as an input beside its colour, encoded `raw` or `harmonics`
    /// (the 2nd and 4th harmonics of its azimuth besides; `point_normals`, not the authors').
    #[arg(long, value_parser = parse_normals)]
    normals: Option<NormalEncoding>,
    /// With `--normals`: each point predicts the yaw in its own frame, its normal's azimuth folded
    /// into this period in degrees (90 for cubes; `point_yaw_frame_degrees`, not the authors').
    #[arg(long, requires = "normals")]
    yaw_frame: Option<f64>,
    /// With `--normals`: each point predicts the horizontal part of its translation offset in its
    /// own frame, its normal's azimuth (`point_offset_frame`, not the authors').
    #[arg(long, requires = "normals")]
    offset_frame: bool,
    /// The yaw label's period in degrees (90 for the cubes the experts fold into +-45): the loss
    /// and the decoding treat z bins a period apart as one class (`yaw_label_period_degrees`, not
    /// the authors').
    #[arg(long)]
    yaw_period: Option<f64>,
    /// Largest yaw of the SE(3) perturbation in degrees (authors: 45; 0 keeps the translation
    /// perturbation and turns nothing).
    #[arg(long)]
    perturb_yaw: Option<f64>,
    /// Re-draw the SE(3) perturbation until every keyframe of the sample's demonstration stays in
    /// the bounds, not only its target (authors: the target only; for large `--perturb-yaw`).
    #[arg(long)]
    whole_demo_in_bounds: bool,
    /// Probability that a sample is mirrored across the rig's plane of symmetry `y = 0` before the
    /// perturbation (`Augmentation::mirror`, not the authors'; for mirror-symmetric tasks).
    #[arg(long)]
    mirror: Option<f64>,
    /// Largest translation of the SE(3) perturbation per axis in metres (authors: 0.125).
    #[arg(long)]
    perturb_translation: Option<f64>,
    /// Probability that a sample's colours are all set to 0 (authors: 0.4 for keyframe control).
    #[arg(long)]
    colour_drop: Option<f64>,
    /// Probability that a sample's semantic features are all set to 0, its colours kept (dense
    /// control with `--semantic`; authors: 0.4).
    #[arg(long)]
    feature_drop: Option<f64>,
    /// Temperature of the dense rotation / gripper / collision weights `softmax(-d / t)`, in
    /// normalized units (authors: 0.3).
    #[arg(long)]
    dense_temperature: Option<f64>,
    /// The rotation label under the yaw perturbation.
    #[arg(long, value_enum, default_value_t = YawLabel::Expert)]
    yaw_label: YawLabel,
    /// The run folder.
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Continue the run in `--out` from its last checkpoint.
    #[arg(long)]
    pub(crate) resume: bool,
    #[command(flatten)]
    backend: BackendArg,
}

/// Optimizer steps of a suite task's shipped model (batch 8). A yaw that is the same in every scene
/// (reach_target, push_button: the `fixed` rule) is learned by step 100; one that must be read from
/// the scene is learned late (docs/studies/rotation.md, sections 6, 9 and 12), so those tasks get
/// longer; with its frames open_drawer's yaw is read by step 100 (section 19) and 6,000 do,
/// turn_tap's at twice the points (its handle's sides are 2 cm tall) by step 250, 3,000 of them,
/// and without demo augmentation ([`shipped_demo_augmentation`]) the cube tasks fit in 3,000, as
/// slide_block_to_color_target does with its frames and a whole turn (section 25).
// NOTE: the authors train 20,000 steps of batch 16 (about 4 hours per task at tiny's speed here);
// these budgets fit a session here (12,000 steps: about 1.5 hours alone, 2 side by side).
pub fn shipped_steps(task: &str) -> usize {
    match task {
        "reach_target" | "push_button" => 1500,
        "open_drawer" => 6000,
        _ => 3000,
    }
}

/// The arguments every shipped run starts from: `tiny` on 5 demonstrations (seeds 0-4), batch 8,
/// seed 0, and every other option as `sgrv2 train` leaves it without its flag.
fn shipped_base(task: &str, out: PathBuf, resume: bool, backend: BackendArg) -> Args {
    Args {
        control: ControlArg::Keyframe,
        task: Some(task.into()),
        data: None,
        demos: 5,
        demo_seed: 0,
        preset: "tiny".into(),
        ablation: Ablation::None,
        steps: None,
        batch: Some(8),
        replicas: None,
        lr: None,
        warmup: None,
        checkpoint_every: None,
        points: None,
        width: None,
        head_channels: None,
        semantic: None,
        semantic_layer: None,
        semantic_width: None,
        semantic_weights: None,
        seed: 0,
        no_augmentation: false,
        no_demo_augmentation: false,
        keep_table: false,
        detours: false,
        dagger: Vec::new(),
        dagger_rollouts: DAGGER_ROLLOUTS,
        dagger_beta: DAGGER_BETA,
        turn_to_keyframe: false,
        crop_robot_base: false,
        normals: None,
        yaw_frame: None,
        offset_frame: false,
        yaw_period: None,
        perturb_yaw: None,
        whole_demo_in_bounds: false,
        mirror: None,
        perturb_translation: None,
        colour_drop: None,
        feature_drop: None,
        dense_temperature: None,
        yaw_label: YawLabel::Expert,
        out,
        resume,
        backend,
    }
}

/// The settings of the shipped models (`models/<task>/`): [`shipped_base`] with [`shipped_steps`],
/// a checkpoint every 25th of the run, so that the last 5 span the last fifth of it as the
/// authors' do (every 800 of 20,000), the authors' 200 warm-up steps, and each task's frames and
/// augmentation.
pub fn shipped(task: &str, out: PathBuf, resume: bool, backend: BackendArg) -> Args {
    let steps = shipped_steps(task);
    let frames = shipped_frames(task);
    Args {
        steps: Some(steps),
        checkpoint_every: Some(steps / 25),
        points: frames.points,
        no_demo_augmentation: !shipped_demo_augmentation(task),
        normals: (frames.yaw.is_some() || frames.offset).then_some(NormalEncoding::Harmonics),
        yaw_frame: frames.yaw,
        offset_frame: frames.offset,
        yaw_period: shipped_yaw_period(task),
        perturb_yaw: shipped_whole_turn(task).then_some(180.0),
        whole_demo_in_bounds: shipped_whole_turn(task),
        mirror: shipped_mirror(task),
        ..shipped_base(task, out, resume, backend)
    }
}

/// The per-point frames of a shipped keyframe model (`model::yaw_frames`; with the normals'
/// harmonics when it has any).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShippedFrames {
    /// The yaw frame's period in degrees.
    pub yaw: Option<f64>,
    /// Whether the offsets have frames.
    pub offset: bool,
    /// The points, where the frames need more than the preset's 1,024 to see the faces.
    pub points: Option<usize>,
}

/// The frames of a shipped model: the expert's fold as the yaw frame's period for the tasks whose
/// expert folds the yaw (the cubes: 90 degrees); open_drawer's cabinet, whose front's normal is the
/// pull, a whole turn for the yaw and frames for the offsets; turn_tap's handle, a bar the same
/// every half turn as the gripper is, whose long sides' normals (folded into +-90 degrees) turn
/// with the grasp's yaw, at 2,048 points (1,024 put 2.0 points on its sides, 2,048 put 7.0:
/// `sgrv2 study yaw-cue --task turn_tap --object tap_handle --period 180`); put_item_in_drawer's
/// 4 cm item at 2,048 points too (2.1 points on a side face at 1,024, 4.7 at 2,048), and so the
/// other cubes' (stack_blocks' red block is 6 of 1,024 points, pick_and_lift's marker 5);
/// slide_block_to_color_target's block, whose faces turn with its layout, every 90 degrees for the
/// yaw and frames for the offsets.
// NOTE: pick_and_lift, 3,000 steps otherwise as shipped: offline yaw error 23.2 -> 2.9 degrees and
// closed loop 22 -> 54 % on seeds 100000-100049 (docs/studies/rotation.md, section 18);
// open_drawer, 3,000 steps: the pull's error 5.1 -> 1.7 cm and the closed loop 12 -> 26 % (the
// model of 12,000 steps without frames; section 19); turn_tap at 2,048 points: the rotation loss
// at 1.5 by step 250 (3.4 at 1,024 points, 3.1 with a whole turn's frame);
// slide_block_to_color_target, 3,000 steps: 26 -> 34 % (52 % with a whole turn of perturbation too;
// section 25). The other tasks are not yet measured with them. stack_blocks and pick_and_lift at
// 2,048 points, one run per training seed, on seeds 100000-100049 / 777000-777049: stack_blocks'
// seed 3 62 / 58 -> 76 / 80 %, seed 4 26 / 40 -> 78 / 60 %, seed 1 0 / 0 -> 0 / 0 % (rejected by the
// fit check); pick_and_lift's seed 0 84 / 76 -> 90 / 76 %, seed 2 8 / 12 -> 90 / 98 %
// (docs/studies/seeds.md, section 5).
pub fn shipped_frames(task: &str) -> ShippedFrames {
    let expert_fold = match task_by_name(task).map(|t| t.expert_yaw()) {
        Some(ExpertYaw::TurnsModulo { period_degrees }) => Some(period_degrees),
        _ => None,
    };
    match task {
        "open_drawer" => ShippedFrames { yaw: Some(360.0), offset: true, points: None },
        "turn_tap" => ShippedFrames { yaw: Some(180.0), offset: false, points: Some(2048) },
        "put_item_in_drawer" | "stack_blocks" | "pick_and_lift" => {
            ShippedFrames { yaw: expert_fold, offset: false, points: Some(2048) }
        }
        "slide_block_to_color_target" => {
            ShippedFrames { yaw: Some(90.0), offset: true, points: None }
        }
        _ => ShippedFrames { yaw: expert_fold, ..ShippedFrames::default() },
    }
}

/// Whether a shipped model's yaw perturbation is a whole turn (`--perturb-yaw 180
/// --whole-demo-in-bounds`) rather than the authors' +-45 degrees: slide_block_to_color_target's,
/// whose layout stands at any yaw and whose five demonstrations push at -105, 145, -45, -135 and
/// -100 degrees.
// NOTE: 3,000 steps, with the block's faces as its yaw frame and offset frame, on seeds
// 100000-100049: 34 % with +-45 degrees (the rotation loss at ln 4, the frame read and not which of
// its four sides the green square is on), 52 % with a whole turn (docs/studies/rotation.md,
// section 25).
pub fn shipped_whole_turn(task: &str) -> bool {
    task == "slide_block_to_color_target"
}

/// The yaw label's period of a shipped model (`--yaw-period`): put_item_in_drawer's cube, every 90
/// degrees.
// NOTE: 3,000 steps otherwise as shipped, on seeds 100000-100049: put_item_in_drawer 76 -> 82 %
// (grasps more than 10 degrees off in yaw 7 -> 8, the other failures 5 -> 1), pick_and_lift 84 ->
// 84 %, so pick_and_lift and stack_blocks keep the authors' one class per bin
// (docs/studies/rotation.md, section 23).
pub fn shipped_yaw_period(task: &str) -> Option<f64> {
    (task == "put_item_in_drawer").then_some(90.0)
}

/// The mirror augmentation's probability of a shipped model (`--mirror`): open_drawer's and
/// pick_and_lift's.
// NOTE: open_drawer's five demonstrations stand at cabinet yaws 10, 5, 15, -10 and 20 degrees; with
// half the samples mirrored across the rig's plane of symmetry the closed loop on seeds
// 100000-100049 goes from 50 to 74 % (docs/studies/rotation.md, section 24); pick_and_lift's from
// 84 to 92 %. stack_blocks falls from 86 to 0 % with it (its descent to the red block is 11.6 cm
// off: the model holds the approach's height and closes in the air; section 24), and turn_tap's
// task is not mirror-symmetric.
pub fn shipped_mirror(task: &str) -> Option<f64> {
    matches!(task, "open_drawer" | "pick_and_lift").then_some(0.5)
}

/// Whether a shipped keyframe model trains with the authors' demo augmentation (every 10th frame
/// also a start): all but the cube tasks, whose grasp follows an arrival above the cube.
// NOTE: the authors' demo augmentation pairs frames on the way to a keyframe with that keyframe,
// and the frame of the arrival with the next one: 12 cm above the red block, stack_blocks' gripper
// is told to stay open from the frames before and to descend and close from the one after, and the
// closed loop only ever sees the arrival. With it stack_blocks' gripper loss was still 0.6 at step
// 1,000 and the model predicted the arrival's keyframe again (0 % on seeds 100000-100049); without
// it, 3,000 steps otherwise as shipped, the gripper loss is 0.28 and the closed loop 86 %;
// put_item_in_drawer's goes from 2 to 32 % at 1,024 points and 76 % at 2,048 (6 % at 2,048 with it),
// pick_and_lift's from 78 % (6,000 steps) to 84 % (3,000). open_drawer, 3,000 steps without it:
// 48 % against 50 % at 6,000 with it, so it keeps it (docs/studies/rotation.md, section 20).
pub fn shipped_demo_augmentation(task: &str) -> bool {
    !matches!(task, "stack_blocks" | "put_item_in_drawer" | "pick_and_lift")
}

/// Demonstrations of a shipped dense model (seeds 0-19).
// NOTE: keyframe models learn from 5 demonstrations, as the paper's RLBench runs do; dense control
// learns one step from every frame and the paper trains it on hundreds of demonstrations
// (ManiSkill2, MimicGen). 20 suite demonstrations are 600-1,500 frame pairs: reach_target's closed
// loop went from 0 of 20 at 5 to 20 of 20 at 20 demonstrations (README, dense control).
pub const SHIPPED_DENSE_DEMOS: u64 = 20;

/// Optimizer steps of a suite task's shipped dense model (batch 8): 2,000 for reach_target, 3,000
/// for the others (slide_block_to_color_target's direction loss was flat from 3,500 to 6,000 steps
/// in a first run, on the scattered layout it had before 2026-12-24).
// NOTE: the paper trains dense control 100,000 steps; these budgets fit a session here (about 1.4
// steps/s with two runs side by side).
pub fn shipped_dense_steps(task: &str) -> usize {
    match task {
        "reach_target" => 2000,
        "pick_and_lift" => 4000,
        _ => 3000,
    }
}

/// Demonstrations of a suite task's shipped dense model: [`SHIPPED_DENSE_DEMOS`], 50 for
/// pick_and_lift.
// NOTE: pick_and_lift with the yaw frame and the robot's base cropped, on seeds 100000-100049: 8 %
// from 20 demonstrations at 3,000 steps (the yaw read, the tip 3.2 cm from the cube at the close),
// 48 % from 50 at 4,000 (1.2 cm; docs/studies/rotation.md, section 26).
pub fn shipped_dense_demos(task: &str) -> u64 {
    if task == "pick_and_lift" { 50 } else { SHIPPED_DENSE_DEMOS }
}

/// The settings of the shipped dense models (`models/<task>_dense/`): [`shipped_base`] (none of the
/// keyframe models' frames or augmentation) on [`SHIPPED_DENSE_DEMOS`] demonstrations,
/// [`shipped_dense_final_steps`], the paper's dense recipe otherwise, a checkpoint every 25th of the
/// run.
// NOTE: reach_target keeps the table. Its three spheres alone are too few pixels to fill 1,200
// points (the sampler repeats points), and its model trained without the table reached 5 of 50
// fresh seeds against 50 of 50 with it (offline direction error 10.5 against 3.1 degrees); on
// push_button, cropping the table took the model from 15 to 30 of 50 (README, dense control).
pub fn shipped_dense(
    task: &str,
    semantic: Option<&str>,
    out: PathBuf,
    resume: bool,
    backend: BackendArg,
) -> Args {
    let runs = out.parent().map(Path::to_path_buf).unwrap_or_default();
    let name = dense_model_name(task, semantic);
    let dagger = (0..shipped_dense_dagger_rounds(task))
        .map(|k| dense_round_run(&runs, &name, k).join("model"))
        .collect();
    let steps = shipped_dense_final_steps(task);
    Args { dagger, ..shipped_dense_recipe(task, semantic, steps, out, resume, backend) }
}

/// The name of a task's shipped dense model (its folder in `models/` and its run in `runs/`):
/// `<task>_dense`, or `<task>_dense_<encoder>` with the semantic branch.
pub fn dense_model_name(task: &str, semantic: Option<&str>) -> String {
    match semantic {
        Some(encoder) => format!("{task}_dense_{encoder}"),
        None => format!("{task}_dense"),
    }
}

/// Training steps of a suite task's shipped dense model, after its DAgger rounds: 6,000 for
/// stack_blocks, [`shipped_dense_steps`] for the others (and for every round before the last).
// NOTE: stack_blocks' round adds 3,719 frames to the demonstrations' 1,529, which 3,000 steps of
// 8 do not fit (its last 500 steps' direction loss 0.38, the demonstrations' alone 0.19). On seeds
// 100000-100049, 3,000 steps gave 54, 18 and 36 % (training seeds 0, 1, 2; 46, 26 and 48 % on
// 777000-777049), 6,000 steps 62 % (64 % on 777000-777049) with seed 0 and 10 % (8 %) with seed
// 1: the seed's draw still decides (docs/studies/rotation.md, section 29).
pub fn shipped_dense_final_steps(task: &str) -> usize {
    if task == "stack_blocks" { 6000 } else { shipped_dense_steps(task) }
}

/// DAgger rounds before a suite task's shipped dense model (`train::dagger`): round 0 is the
/// recipe on the demonstrations alone, round k adds the rollouts of the rounds before it, and the
/// shipped model those of all of them.
// NOTE: not the paper's. One round: pick_and_lift 48 -> 82 % on seeds 100000-100049 (64 -> 72 % on
// 777000-777049), stack_blocks 24 -> 62 % (10 -> 64 %; [`shipped_dense_final_steps`]). A second
// round on stack_blocks falls to 0 %, with half of each batch from the demonstrations too
// (docs/studies/rotation.md, sections 28-29).
pub fn shipped_dense_dagger_rounds(task: &str) -> usize {
    usize::from(matches!(task, "pick_and_lift" | "stack_blocks"))
}

/// Rollouts a DAgger round of a suite task's shipped dense model adds: 40 for stack_blocks,
/// [`DAGGER_ROLLOUTS`] for the others.
// NOTE: stack_blocks' one round on seeds 100000-100049, 3,000 steps: 28 % from 20 rollouts, 54 %
// from 40, 4 % from 80 (docs/studies/rotation.md, section 28).
pub fn shipped_dense_dagger_rollouts(task: &str) -> u64 {
    if task == "stack_blocks" { 40 } else { DAGGER_ROLLOUTS }
}

/// The run folder of DAgger round `k` of the shipped dense model `name` ([`dense_model_name`]),
/// in `runs`.
pub fn dense_round_run(runs: &Path, name: &str, k: usize) -> PathBuf {
    runs.join(format!("{name}_round{k}"))
}

/// The arguments of DAgger round `k` of a task's shipped dense model in `runs`: the shipped
/// recipe with the rollouts of rounds 0 to `k - 1`.
pub fn shipped_dense_dagger_round(
    task: &str,
    semantic: Option<&str>,
    runs: &Path,
    k: usize,
    resume: bool,
    backend: BackendArg,
) -> Args {
    let name = dense_model_name(task, semantic);
    let dagger = (0..k).map(|j| dense_round_run(runs, &name, j).join("model")).collect();
    let out = dense_round_run(runs, &name, k);
    let steps = shipped_dense_steps(task);
    Args { dagger, ..shipped_dense_recipe(task, semantic, steps, out, resume, backend) }
}

/// The shipped dense recipe for `steps` steps (with the semantic branch of `semantic`), without
/// DAgger's rollouts.
fn shipped_dense_recipe(
    task: &str,
    semantic: Option<&str>,
    steps: usize,
    out: PathBuf,
    resume: bool,
    backend: BackendArg,
) -> Args {
    let yaw_frame = shipped_dense_yaw_frame(task);
    Args {
        control: ControlArg::Dense,
        demos: shipped_dense_demos(task),
        steps: Some(steps),
        checkpoint_every: Some(steps / 25),
        keep_table: task == "reach_target",
        crop_robot_base: task == "pick_and_lift",
        dagger_rollouts: shipped_dense_dagger_rollouts(task),
        normals: yaw_frame.map(|_| NormalEncoding::Harmonics),
        yaw_frame,
        semantic: semantic.map(str::to_string),
        ..shipped_base(task, out, resume, backend)
    }
}

/// The yaw frame's period of a shipped dense model (with the normals' harmonics): the cubes' 90
/// degrees for stack_blocks and pick_and_lift (whose cloud also leaves the robot's base out).
// NOTE: 20 demonstrations, 3,000 steps, on seeds 100000-100049: stack_blocks' turn made at the
// close against the one needed correlates +0.73 with the frame (96 % of the rotation weight on the
// red cube), and the closed loop is 22 %; pick_and_lift's weight went to the robot's base until it
// was cropped (docs/studies/rotation.md, section 26).
pub fn shipped_dense_yaw_frame(task: &str) -> Option<f64> {
    matches!(task, "stack_blocks" | "pick_and_lift").then_some(90.0)
}

impl Args {
    /// These arguments with training seed `seed`.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The same arguments with the semantic branch of `encoder` (`mobilenet_v2`, `clip`), or
    /// without one.
    pub fn with_semantic(mut self, encoder: Option<String>) -> Self {
        self.semantic = encoder;
        self
    }
}

/// The arguments of `sgrv2 train` that [`shipped`] stands for.
pub fn shipped_argv(task: &str, out: &Path) -> Vec<String> {
    shipped(task, out.into(), false, BackendArg::default()).argv()
}

/// The name clap gives a value of `--ablation` or `--yaw-label`.
pub fn value_name(value: &impl clap::ValueEnum) -> String {
    value.to_possible_value().map_or_else(String::new, |v| v.get_name().to_string())
}

impl Args {
    /// These arguments as the command line of `sgrv2 train` that parses back to them (the flags
    /// whose values differ from the defaults, and always the data, preset and seeds).
    pub fn argv(&self) -> Vec<String> {
        let mut argv = vec!["train".to_string()];
        let mut flag = |name: &str, value: String| argv.extend([format!("--{name}"), value]);
        if self.control != ControlArg::Keyframe {
            flag("control", value_name(&self.control));
        }
        if let Some(task) = &self.task {
            flag("task", task.clone());
            flag("demos", self.demos.to_string());
            flag("demo-seed", self.demo_seed.to_string());
        }
        if let Some(data) = &self.data {
            flag("data", data.display().to_string());
        }
        flag("preset", self.preset.clone());
        if self.ablation != Ablation::None {
            flag("ablation", value_name(&self.ablation));
        }
        let numbers = [
            ("steps", self.steps.map(|v| v.to_string())),
            ("batch", self.batch.map(|v| v.to_string())),
            ("replicas", self.replicas.map(|v| v.to_string())),
            ("lr", self.lr.map(|v| v.to_string())),
            ("warmup", self.warmup.map(|v| v.to_string())),
            ("checkpoint-every", self.checkpoint_every.map(|v| v.to_string())),
            ("points", self.points.map(|v| v.to_string())),
            ("width", self.width.map(|v| v.to_string())),
            ("head-channels", self.head_channels.map(|v| v.to_string())),
            ("dense-temperature", self.dense_temperature.map(|v| v.to_string())),
            ("yaw-frame", self.yaw_frame.map(|v| v.to_string())),
            ("yaw-period", self.yaw_period.map(|v| v.to_string())),
            ("mirror", self.mirror.map(|v| v.to_string())),
        ];
        let semantic = [
            ("semantic", self.semantic.clone()),
            ("semantic-layer", self.semantic_layer.map(|v| v.to_string())),
            ("semantic-width", self.semantic_width.map(|v| v.to_string())),
            ("semantic-weights", self.semantic_weights.as_ref().map(|p| p.display().to_string())),
        ];
        for (name, value) in numbers.into_iter().chain(semantic) {
            if let Some(value) = value {
                flag(name, value);
            }
        }
        flag("seed", self.seed.to_string());
        for (name, value) in [
            ("perturb-yaw", self.perturb_yaw),
            ("perturb-translation", self.perturb_translation),
            ("colour-drop", self.colour_drop),
            ("feature-drop", self.feature_drop),
        ] {
            if let Some(value) = value {
                flag(name, value.to_string());
            }
        }
        if let Some(encoding) = self.normals {
            flag("normals", encoding.name().into());
        }
        for model in &self.dagger {
            flag("dagger", model.display().to_string());
        }
        if !self.dagger.is_empty() {
            flag("dagger-rollouts", self.dagger_rollouts.to_string());
            flag("dagger-beta", self.dagger_beta.to_string());
        }
        if self.yaw_label != YawLabel::Expert {
            flag("yaw-label", value_name(&self.yaw_label));
        }
        if self.backend.name != BackendArg::default().name {
            flag("backend", self.backend.name.clone());
        }
        flag("out", self.out.display().to_string());
        for (name, set) in [
            ("no-augmentation", self.no_augmentation),
            ("no-demo-augmentation", self.no_demo_augmentation),
            ("keep-table", self.keep_table),
            ("detours", self.detours),
            ("turn-to-keyframe", self.turn_to_keyframe),
            ("crop-robot-base", self.crop_robot_base),
            ("offset-frame", self.offset_frame),
            ("whole-demo-in-bounds", self.whole_demo_in_bounds),
            ("resume", self.resume),
        ] {
            if set {
                argv.push(format!("--{name}"));
            }
        }
        argv
    }
}

fn parse_normals(name: &str) -> Result<NormalEncoding, String> {
    NormalEncoding::from_name(name).ok_or_else(|| format!("`{name}`: give `raw` or `harmonics`"))
}

/// The training configuration these arguments describe: the authors' recipe with the overrides.
pub fn train_config(args: &Args) -> anyhow::Result<TrainConfig> {
    let mut network = crate::options::preset("--preset", &args.preset)?;
    if let Some(points) = args.points {
        network.num_points = points;
    }
    if let Some(width) = args.width {
        network.backbone.width = width;
    }
    if let Some(channels) = args.head_channels {
        network.head_channels = channels;
    }
    network.point_normals = args.normals;
    network.point_yaw_frame_degrees = args.yaw_frame;
    network.point_offset_frame = args.offset_frame.then_some(true);
    network.yaw_label_period_degrees = args.yaw_period;
    match args.ablation {
        Ablation::NoDecoder => network.ablation.no_decoder = true,
        Ablation::AbsolutePosition => network.ablation.absolute_position = true,
        Ablation::UniformWeights => network.ablation.uniform_weights = true,
        Ablation::None | Ablation::NoDense => {}
    }
    if let Some(name) = &args.semantic {
        network =
            network.with_semantic(crate::options::semantic_encoder(name, args.semantic_layer)?);
        match args.semantic_width {
            Some(0) => anyhow::bail!("--semantic-width 0: the projection needs 1 channel or more"),
            Some(width) => network.semantic_channels = Some(width),
            None => {}
        }
    } else if args.semantic_layer.is_some()
        || args.semantic_weights.is_some()
        || args.semantic_width.is_some()
    {
        anyhow::bail!("--semantic-layer, --semantic-width and --semantic-weights need --semantic");
    }
    if args.control == ControlArg::Dense {
        return dense_train_config(args, network);
    }
    if args.keep_table {
        anyhow::bail!(
            "--keep-table is a dense-control option (keyframe control always sees the table)"
        );
    }
    if args.detours || args.turn_to_keyframe || args.crop_robot_base || !args.dagger.is_empty() {
        anyhow::bail!(
            "--detours, --dagger, --turn-to-keyframe and --crop-robot-base are dense-control options \
             (keyframe samples skip the motions and see the whole workspace)"
        );
    }
    if args.feature_drop.is_some() {
        anyhow::bail!(
            "--feature-drop is a dense-control option (the paper's keyframe control has none)"
        );
    }
    let mut config = TrainConfig::authors(PolicyConfig::new(network));
    config.semantic_weights = semantic_weights(args, &config)?;
    config.dense = args.ablation != Ablation::NoDense;
    config.seed = args.seed;
    if let Some(t) = args.dense_temperature {
        config.dense_temperature_others = t;
    }
    config.demo_augmentation = !args.no_demo_augmentation;
    if args.no_augmentation {
        config.augmentation = Augmentation::none();
    }
    if let Some(yaw) = args.perturb_yaw {
        config.augmentation.yaw_degrees = yaw;
    }
    config.augmentation.whole_demo_in_bounds = args.whole_demo_in_bounds;
    if let Some(p) = args.mirror {
        config.augmentation.mirror = p;
    }
    if let Some(metres) = args.perturb_translation {
        config.augmentation.translation = metres;
    }
    if let Some(p) = args.colour_drop {
        config.augmentation.colour_drop = p;
    }
    if let (YawLabel::Expert, Some(task)) = (args.yaw_label, &args.task) {
        config.augmentation.label_yaw = crate::options::task(task)?.expert_yaw();
    }
    with_schedule(args, &mut config);
    config.policy.validate()?;
    // Refused here, before the run folder is made, as the library would refuse it.
    config.validate()?;
    Ok(config)
}

/// The semantic trunk's pretrained weights: `--semantic-weights`, or MobileNetV2's fetched file.
fn semantic_weights(args: &Args, config: &TrainConfig) -> anyhow::Result<Option<PathBuf>> {
    Ok(match (config.policy.network.semantic_encoder, &args.semantic_weights) {
        (_, Some(path)) => Some(path.clone()),
        (Some(SemanticEncoder::MobileNetV2 { .. }), None) => {
            Some(crate::options::fetched_asset(crate::options::MOBILENET_V2_WEIGHTS))
        }
        (Some(SemanticEncoder::Clip), None) => anyhow::bail!(
            "--semantic clip: CLIP's weights cannot be fetched here; give the authors' in \
             --semantic-weights (safetensors with `semantic_model.*`)"
        ),
        (None, None) => None,
    })
}

/// The dense recipe with the overrides that apply to it (the SE(3) and colour augmentation do
/// not: the paper's dense control has neither).
fn dense_train_config(
    args: &Args,
    network: sgrv2::model::SgrV2Config,
) -> anyhow::Result<TrainConfig> {
    if args.perturb_yaw.is_some()
        || args.whole_demo_in_bounds
        || args.mirror.is_some()
        || args.yaw_period.is_some()
        || args.perturb_translation.is_some()
        || args.colour_drop.is_some()
    {
        anyhow::bail!(
            "--control dense: --perturb-yaw, --whole-demo-in-bounds, --mirror, --yaw-period, \
             --perturb-translation and --colour-drop are keyframe options (dense control trains \
             without SE(3) perturbation or colour drop)"
        );
    }
    let mut policy = PolicyConfig::dense(network.clone());
    if args.points.is_some() {
        policy = PolicyConfig {
            control: policy.control,
            bounds: policy.bounds,
            ..PolicyConfig::new(network)
        };
    }
    if args.keep_table {
        policy.bounds = sgrv2::geometry::SceneBounds::RLBENCH;
    }
    if args.turn_to_keyframe {
        policy.dense_turn = sgrv2::data::DenseTurn::ToKeyframe;
    }
    if args.crop_robot_base {
        policy.bounds.min[0] = sgrv2::policy::dense_input::DENSE_MIN_X_WITHOUT_BASE;
    }
    let mut config = TrainConfig::dense_paper(policy);
    config.semantic_weights = semantic_weights(args, &config)?;
    if args.no_augmentation {
        config.augmentation = Augmentation::none();
    }
    if let Some(p) = args.feature_drop {
        if config.policy.network.semantic_channels.is_none() {
            anyhow::bail!(
                "--feature-drop {p}: feature drop zeroes the semantic branch's features; give --semantic"
            );
        }
        config.augmentation.feature_drop = p;
    }
    config.dense = args.ablation != Ablation::NoDense;
    config.seed = args.seed;
    with_schedule(args, &mut config);
    config.policy.validate()?;
    config.validate()?;
    Ok(config)
}

/// The step, batch, replica, learning-rate and checkpoint overrides both controls share.
fn with_schedule(args: &Args, config: &mut TrainConfig) {
    config.steps = args.steps.unwrap_or(config.steps);
    config.batch = args.batch.unwrap_or(config.batch);
    config.replicas = args.replicas.unwrap_or(config.replicas);
    config.lr = args.lr.unwrap_or(config.lr);
    config.warmup = args.warmup.unwrap_or(config.warmup).min(config.steps);
    config.checkpoint_every = args.checkpoint_every.unwrap_or(config.checkpoint_every);
}

/// The demonstrations these arguments name; with `detours`, the suite's with a detour before each
/// grasp (a clean one where the detour is blocked or the task fails).
pub fn demonstrations(
    task: Option<&str>,
    data: Option<&Path>,
    demos: u64,
    seed: u64,
    detours: bool,
) -> anyhow::Result<Vec<Episode>> {
    if detours && task.is_none() {
        anyhow::bail!("--detours records the suite's demonstrations: give --task");
    }
    match (task, data) {
        (Some(name), None) => {
            let task = crate::options::task(name)?;
            (0..demos)
                .map(|k| {
                    if detours {
                        match demonstrate_with_detours(task, seed + k, &Detour::GRASP, true) {
                            Ok(d) if d.success => return Ok(d.episode),
                            _ => eprintln!(
                                "{name} seed {}: the detour fails, recorded without",
                                seed + k
                            ),
                        }
                    }
                    Ok(demonstrate(task, seed + k)?.episode)
                })
                .collect()
        }
        (None, Some(dir)) => {
            let files = FileMap::from_dir(dir)?;
            let found = find_episodes(&files);
            if found.is_empty() {
                anyhow::bail!("{}: no RLBench episode below this folder", dir.display());
            }
            Ok(found.iter().map(|at| import_episode(&files, at)).collect::<Result<_, _>>()?)
        }
        _ => anyhow::bail!("give --task (a suite task) or --data (a dataset folder)"),
    }
}

/// The loss curves of a log as an SVG chart.
pub fn loss_curve(log: &[StepLog], title: &str) -> String {
    let window = (log.len() / 50).max(1);
    let term = |name: &str, f: fn(&StepLog) -> f64| Series {
        name: name.into(),
        points: smooth(&log.iter().map(|l| (l.step as f64, f(l))).collect::<Vec<_>>(), window),
    };
    let series = [
        term("total", |l| l.total),
        term("translation", |l| l.translation),
        term("rotation", |l| l.rotation),
        term("gripper", |l| l.gripper),
        term("collision", |l| l.collision),
        term("dense translation", |l| l.dense_translation),
        term("dense others", |l| l.dense_others),
    ];
    let shown: Vec<Series> =
        series.into_iter().filter(|s| s.points.iter().any(|p| p.1 > 0.0)).collect();
    line_chart(title, "step", "loss (moving average)", &shown, YAxis::Log)
}

/// Runs `sgrv2 train`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let mut config = train_config(args)?;
    if args.control == ControlArg::Dense {
        return super::train_dense::run(args, &config);
    }
    let device = args.backend.device()?;
    let episodes = demonstrations(
        args.task.as_deref(),
        args.data.as_deref(),
        args.demos,
        args.demo_seed,
        false,
    )?;
    if let (YawLabel::Expert, None) = (args.yaw_label, &args.task) {
        // --data: the label rule of the episodes' suite task, when they all name the same one.
        let mut tasks = episodes.iter().map(|e| e.task.as_deref().and_then(task_by_name));
        if let Some(Some(first)) = tasks.next()
            && tasks.all(|t| t.is_some_and(|t| t.name() == first.name()))
        {
            config.augmentation.label_yaw = first.expert_yaw();
        }
    }
    let set = TrainingSet::new(episodes, config.demo_augmentation, config.policy.bounds);
    eprintln!(
        "training {} ({} parameters) on {} samples from {} demonstrations: {} steps of batch {}",
        config.policy.network.name,
        config.policy.network.init(&device).trainable_params(),
        set.len(),
        set.episodes().len(),
        config.steps,
        config.batch
    );
    let bar = progress::styled(ProgressBar::new(config.steps as u64), progress::STEPS);
    std::fs::create_dir_all(&args.out).with_context(|| format!("{}", args.out.display()))?;
    let data = match (&args.task, &args.data) {
        (Some(task), _) => serde_json::json!({
            "task": task, "demos": args.demos, "demo_seeds": (args.demo_seed..args.demo_seed + args.demos).collect::<Vec<_>>()
        }),
        (None, Some(dir)) => {
            serde_json::json!({ "data": dir.display().to_string(), "episodes": set.episodes().len() })
        }
        (None, None) => serde_json::Value::Null,
    };
    let data_path = args.out.join("data.json");
    std::fs::write(&data_path, serde_json::to_string_pretty(&data)?)
        .with_context(|| format!("{}", data_path.display()))?;
    let trained = train_on(&device, &config, &set, &args.out, args.resume, |line| {
        bar.set_position(line.step as u64 + 1);
        bar.set_message(format!(
            "loss {:.3} (translation {:.3}, rotation {:.3}, gripper {:.3}, collision {:.3})",
            line.total, line.translation, line.rotation, line.gripper, line.collision
        ));
    })?;
    bar.finish();
    let title =
        format!("{} ({})", args.task.as_deref().unwrap_or("dataset"), config.policy.network.name);
    std::fs::write(args.out.join("loss_curve.svg"), loss_curve(&trained.log, &title))?;
    let steps = config.steps.saturating_sub(trained.start);
    outln!(
        "trained {steps} steps in {:.0} s ({:.2} steps/s); policy in {}",
        trained.seconds,
        steps as f64 / trained.seconds.max(1e-9),
        args.out.join("model").display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    /// `sgrv2 train`'s arguments alone.
    #[derive(Parser)]
    struct Train {
        #[command(flatten)]
        args: Args,
    }

    /// The arguments `argv` (a rendered `train ...` command line) parses to.
    fn parse(argv: &[String]) -> Args {
        Train::try_parse_from(["sgrv2"].into_iter().chain(argv[1..].iter().map(|a| a.as_str())))
            .expect("the rendered command line parses")
            .args
    }

    /// DAgger round 0 of `task`'s shipped dense model in `runs/`.
    fn round0(task: &str, semantic: Option<&str>) -> Args {
        shipped_dense_dagger_round(task, semantic, Path::new("runs"), 0, false, Default::default())
    }

    #[test]
    fn a_shipped_command_line_parses_back_to_the_same_arguments() {
        let mut args = shipped("pick_and_lift", "runs/x".into(), true, BackendArg::default())
            .with_semantic(Some("mobilenet_v2".into()));
        args.semantic_layer = Some(3);
        args.semantic_width = Some(32);
        args.ablation = Ablation::NoDecoder;
        args.demos = 10;
        args.perturb_yaw = Some(22.5);
        args.whole_demo_in_bounds = true;
        args.yaw_period = Some(90.0);
        args.mirror = Some(0.5);
        args.replicas = Some(2);
        let argv = args.argv();
        let parsed = parse(&argv);
        assert_eq!(parsed.argv(), argv);
        assert_eq!(parsed.demos, 10);
        assert!(parsed.whole_demo_in_bounds);
        assert_eq!((parsed.yaw_period, parsed.mirror), (Some(90.0), Some(0.5)));
        assert_eq!(parsed.ablation, Ablation::NoDecoder);
        assert_eq!(parsed.steps, Some(shipped_steps("pick_and_lift")));
        assert_eq!(parsed.checkpoint_every, Some(shipped_steps("pick_and_lift") / 25));
        assert!(parsed.resume);
        assert_eq!(parsed.semantic.as_deref(), Some("mobilenet_v2"));
        assert_eq!(parsed.semantic_layer, Some(3));
        let config = train_config(&parsed).expect("a semantic configuration");
        assert_eq!(config.policy.network.semantic_channels, Some(32));
        assert_eq!(config.replicas, 2);
        let mut geometric = parsed.with_semantic(None);
        let refused = train_config(&geometric).expect_err("--semantic-width without --semantic");
        assert!(refused.to_string().contains("--semantic-width"), "{refused}");
        geometric.semantic_layer = None;
        geometric.semantic_width = None;
        assert_eq!(train_config(&geometric).unwrap().policy.network.semantic_channels, None);
        assert_eq!(config.policy.network.yaw_label_period_degrees, Some(90.0));
        assert_eq!(config.augmentation.mirror, 0.5);
        let encoder = config.policy.network.semantic_encoder;
        assert_eq!(encoder, Some(SemanticEncoder::MobileNetV2 { layer: 3 }));
        let weights = config.semantic_weights.expect("the fetched weights by default");
        assert!(weights.ends_with("sgrv2/weights/mobilenet_v2-b0353104.pth"), "{weights:?}");
    }

    #[test]
    fn more_than_two_replicas_are_refused_by_name() {
        let mut args = shipped("reach_target", "runs/x".into(), false, BackendArg::default());
        args.replicas = Some(3);
        let refused = train_config(&args).expect_err("3 replicas").to_string();
        assert!(refused.contains("replicas") && refused.contains('3'), "{refused}");
    }

    #[test]
    fn the_shipped_dense_command_line_is_the_dense_recipe_on_twenty_demonstrations() {
        let args =
            shipped_dense("push_button", None, "runs/x".into(), false, BackendArg::default());
        let argv = args.argv();
        assert_eq!(
            argv.join(" "),
            "train --control dense --task push_button --demos 20 --demo-seed 0 --preset tiny \
             --steps 3000 --batch 8 --checkpoint-every 120 --seed 0 --out runs/x"
        );
        let parsed = parse(&argv);
        let config = train_config(&parsed).expect("a dense configuration");
        assert_eq!(config.policy.control, sgrv2::policy::Control::Dense);
        assert_eq!((config.steps, config.batch, config.warmup), (3000, 8, 0));
        assert_eq!(config.lr, TrainConfig::dense_paper(config.policy.clone()).lr);
        assert_eq!(config.policy.bounds, sgrv2::policy::dense_input::dense_bounds());
        let reach =
            shipped_dense("reach_target", None, "runs/r".into(), false, BackendArg::default());
        assert!(reach.argv().contains(&"--keep-table".to_string()), "{:?}", reach.argv());
        let config = train_config(&reach).expect("a dense configuration");
        assert_eq!(config.policy.bounds, sgrv2::geometry::SceneBounds::RLBENCH);
        let stack =
            shipped_dense("stack_blocks", None, "runs/s".into(), false, BackendArg::default());
        let config = train_config(&stack).expect("a dense configuration");
        assert_eq!(config.policy.network.point_yaw_frame_degrees, Some(90.0));
        assert_eq!(stack.dagger, vec![Path::new("runs/stack_blocks_dense_round0/model")]);
        let line = stack.argv().join(" ");
        assert!(line.contains("--dagger-rollouts 40"), "{line}");
        assert!(line.contains("--steps 6000 --batch 8 --checkpoint-every 240"), "{line}");
        let round = round0("stack_blocks", None);
        assert!(round.argv().join(" ").contains("--steps 3000 "), "{:?}", round.argv());
        assert!(reach.dagger.is_empty());
        // The cube tasks' models learn from a DAgger round's rollouts too: round 0's model, the
        // recipe on the demonstrations alone, in a run of its own.
        let pick =
            shipped_dense("pick_and_lift", None, "runs/p".into(), false, BackendArg::default());
        let round = Path::new("runs/pick_and_lift_dense_round0");
        assert_eq!(pick.dagger, vec![round.join("model")]);
        let first = round0("pick_and_lift", None);
        assert_eq!((first.out.as_path(), first.dagger.len()), (round, 0));
        // With the semantic branch the runs are the model's own, and the recipe has the paper's
        // feature drop and the fetched ImageNet trunk.
        let semantic = Some("mobilenet_v2");
        let pick =
            shipped_dense("pick_and_lift", semantic, "runs/q".into(), false, Default::default());
        let round = Path::new("runs/pick_and_lift_dense_mobilenet_v2_round0");
        assert_eq!(pick.dagger, vec![round.join("model")]);
        let first = round0("pick_and_lift", semantic);
        assert_eq!(first.out.as_path(), round);
        let parsed = parse(&pick.argv());
        let config = train_config(&parsed).expect("a dense semantic configuration");
        assert_eq!(config.augmentation.feature_drop, 0.4);
        assert!(config.semantic_weights.is_some());
        config.policy.network.init_dense(&burn::prelude::Device::flex()).expect("it builds");
        // No keyframe model's points or augmentation leak into a task's dense recipe: its command
        // line has the dense recipe's flags only, and it builds.
        let dense_flags = [
            "--control",
            "--task",
            "--demos",
            "--demo-seed",
            "--preset",
            "--steps",
            "--batch",
            "--checkpoint-every",
            "--seed",
            "--out",
            "--keep-table",
            "--normals",
            "--yaw-frame",
            "--crop-robot-base",
            "--dagger",
            "--dagger-rollouts",
            "--dagger-beta",
        ];
        for task in sgrv2::sim::all_tasks() {
            let args =
                shipped_dense(task.name(), None, "runs/d".into(), false, BackendArg::default());
            for flag in args.argv().iter().filter(|a| a.starts_with("--")) {
                let allowed = dense_flags.contains(&flag.as_str());
                assert!(allowed, "{}: {flag} in its dense command line", task.name());
            }
            let config = train_config(&args).unwrap_or_else(|e| panic!("{}: {e}", task.name()));
            let network = config.policy.network.init_dense(&burn::prelude::Device::flex());
            network.unwrap_or_else(|e| panic!("{}: {e}", task.name()));
        }
    }
}

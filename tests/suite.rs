//! The task suite: every expert succeeds, random keyframes almost never do, demonstrations are
//! deterministic and carry keyframes the importer's heuristic recovers, rendered depth lands on the
//! scene's surfaces, and generated episodes read back through the RLBench importer unchanged.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sgrv2::data::rlbench::writer::episode_files;
use sgrv2::data::{
    KeyframeAction, discover_keyframes, find_episodes, import_episode, keyframe_action,
};
use sgrv2::geometry::{RotationBins, SceneBounds};
use sgrv2::sim::demo::record_demonstration;
use sgrv2::sim::render::hit_objects;
use sgrv2::sim::rig::rig;
use sgrv2::sim::shapes::Shape;
use sgrv2::sim::{Env, Palette, all_tasks, demonstrate, task_by_name};

fn expert_action(w: &sgrv2::sim::Waypoint) -> KeyframeAction {
    KeyframeAction {
        position: w.pose.position,
        rotation: w.pose.rotation,
        gripper_open: w.gripper_open,
        ignore_collisions: w.ignore_collisions,
    }
}

#[test]
fn every_expert_succeeds_on_100_seeds_and_its_keyframes_are_recovered() {
    for task in all_tasks() {
        for seed in 0..100 {
            let mut env = Env::new(task, seed, Palette::Training);
            let expert = task.expert(env.scene());
            let mut result = None;
            for w in &expert {
                result = Some(env.step(&expert_action(w)));
            }
            let result = result.unwrap();
            assert!(result.success, "{} seed {seed}: {result:?}", task.name());
            let demo = record_demonstration(task, seed, false).unwrap();
            assert!(demo.success, "{} seed {seed}: the demonstration fails", task.name());
            assert_eq!(
                discover_keyframes(&demo.episode),
                demo.keyframes,
                "{} seed {seed}",
                task.name()
            );
        }
    }
}

#[test]
fn the_experts_keyframes_snapped_to_the_policys_rotation_bins_succeed() {
    // What a policy can at best do: its rotations are bin centres, up to 2.5 degrees off.
    for task in all_tasks() {
        for seed in 100_000..100_050 {
            let mut env = Env::new(task, seed, Palette::Training);
            let mut result = None;
            for w in &task.expert(env.scene()) {
                let mut action = expert_action(w);
                action.rotation = RotationBins::from_quaternion(&action.rotation).to_quaternion();
                result = Some(env.step(&action));
            }
            let result = result.unwrap();
            assert!(result.success, "{} seed {seed}: {result:?}", task.name());
        }
    }
}

#[test]
fn the_unseen_palette_keeps_every_layout_and_recolours_only_the_distractors() {
    use sgrv2::sim::palette::COLOURS;
    use sgrv2::sim::tasks::reset;
    let mut recoloured_tasks = 0;
    for task in all_tasks() {
        let mut recoloured = 0;
        for seed in 0..20 {
            let seen = reset(task, seed, Palette::Training);
            let unseen = reset(task, seed, Palette::Unseen);
            assert_eq!(seen.objects.len(), unseen.objects.len(), "{} seed {seed}", task.name());
            for (a, b) in seen.objects.iter().zip(&unseen.objects) {
                assert_eq!(a.pose, b.pose, "{} seed {seed}: {}", task.name(), a.name);
                if a.colour != b.colour {
                    recoloured += 1;
                    // A training colour became one no demonstration shows.
                    assert!(COLOURS.iter().any(|(_, c)| *c == a.colour), "{}", a.name);
                    assert!(COLOURS.iter().all(|(_, c)| *c != b.colour), "{}", b.name);
                }
            }
            // The expert does the same in both.
            assert_eq!(task.expert(&seen), task.expert(&unseen), "{} seed {seed}", task.name());
            let mut env = Env::new(task, seed, Palette::Unseen);
            let last = task.expert(env.scene()).iter().map(|w| env.step(&expert_action(w))).last();
            assert!(
                last.is_some_and(|r| r.success),
                "{} seed {seed} in unseen colours",
                task.name()
            );
        }
        if recoloured > 0 {
            recoloured_tasks += 1;
        }
    }
    // reach_target, pick_and_lift, slide_block_to_color_target and stack_blocks have distractors.
    assert_eq!(recoloured_tasks, 4);
}

#[test]
fn random_keyframe_actions_rarely_succeed() {
    let bounds = SceneBounds::RLBENCH;
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let (mut successes, mut episodes) = (0, 0);
    for task in all_tasks() {
        let mut task_successes = 0;
        for seed in 1000..1100 {
            let mut env = Env::new(task, seed, Palette::Training);
            loop {
                let action = KeyframeAction {
                    position: std::array::from_fn(|i| {
                        rng.random_range(bounds.min[i]..=bounds.max[i])
                    }),
                    rotation: RotationBins([
                        rng.random_range(0..72),
                        rng.random_range(0..72),
                        rng.random_range(0..72),
                    ])
                    .to_quaternion(),
                    gripper_open: rng.random_bool(0.5),
                    ignore_collisions: rng.random_bool(0.5),
                };
                let r = env.step(&action);
                if r.done {
                    task_successes += usize::from(r.success);
                    break;
                }
            }
        }
        println!("{}: {task_successes} of 100 random episodes succeed", task.name());
        assert!(
            task_successes < 5,
            "{}: {task_successes} of 100 random episodes succeed",
            task.name()
        );
        successes += task_successes;
        episodes += 100;
    }
    assert!(successes * 20 < episodes, "{successes} of {episodes}");
}

#[test]
fn the_same_seed_gives_byte_identical_episodes() {
    let task = task_by_name("pick_and_lift").unwrap();
    let a = episode_files(&demonstrate(task, 5).unwrap().episode).unwrap();
    let b = episode_files(&demonstrate(task, 5).unwrap().episode).unwrap();
    assert_eq!(a.len(), b.len());
    for path in a.paths() {
        assert!(a.get(path) == b.get(path), "{path} differs");
    }
    let c = episode_files(&demonstrate(task, 6).unwrap().episode).unwrap();
    assert!(a.get("low_dim_obs.pkl") != c.get("low_dim_obs.pkl"));
}

#[test]
fn generated_episodes_read_back_through_the_rlbench_importer() {
    for name in ["stack_blocks", "open_drawer", "slide_block_to_color_target"] {
        let task = task_by_name(name).unwrap();
        let demo = demonstrate(task, 2).unwrap();
        let mut files = episode_files(&demo.episode).unwrap();
        files.origin = format!("suite/{name}/variation0/episodes/episode0");
        let at = find_episodes(&files).into_iter().next().unwrap();
        let episode = import_episode(&files, &at).unwrap();
        assert_eq!(episode.frames.len(), demo.episode.frames.len());
        let keyframes = discover_keyframes(&episode);
        assert_eq!(keyframes, demo.keyframes, "{name}");
        for (k, w) in keyframes.iter().zip(&demo.waypoints) {
            let action = keyframe_action(&episode, *k);
            assert_eq!(action.position, w.pose.position, "{name} keyframe {k}");
            assert_eq!(action.rotation, w.pose.rotation.canonical(), "{name} keyframe {k}");
            assert_eq!(action.gripper_open, w.gripper_open, "{name} keyframe {k}");
            assert_eq!(action.ignore_collisions, w.ignore_collisions, "{name} keyframe {k}");
        }
        // Depth survives the 24-bit encoding to far better than a millimetre.
        let (ours, theirs) = (&demo.episode.frames[3].cameras[0], &episode.frames[3].cameras[0]);
        let worst = ours
            .depth
            .metres
            .iter()
            .zip(&theirs.depth.metres)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        assert!(worst < 1e-5, "{worst}");
        assert_eq!(ours.rgb, theirs.rgb);
    }
}

#[test]
fn rendered_depth_lands_on_the_table_and_on_object_faces() {
    let task = task_by_name("stack_blocks").unwrap();
    let demo = demonstrate(task, 4).unwrap();
    let files = episode_files(&demo.episode).unwrap();
    let at = find_episodes(&files).into_iter().next().unwrap();
    let episode = import_episode(&files, &at).unwrap();
    let scene = sgrv2::sim::tasks::reset(task, 4, Palette::Training);
    let cameras = rig(&scene.gripper.pose);
    let (mut on_table, mut on_blocks) = (0, 0);
    for (c, rig_camera) in cameras.iter().enumerate() {
        let hits = hit_objects(&scene, rig_camera);
        let view = &episode.frames[0].cameras[c];
        let points = view.camera.unproject_depth(&view.depth.metres);
        for (p, hit) in points.iter().zip(&hits) {
            let Some(i) = *hit else { continue };
            let object = &scene.objects[i];
            if object.name == "table" {
                assert!((p[2] - 0.75).abs() <= 1e-3, "{}: table point at z {}", view.name, p[2]);
                on_table += 1;
            } else if let Shape::Box { half } = object.shape
                && (object.name.contains("block") || object.name.starts_with("distractor"))
            {
                let b = scene.object_box(i);
                let local = b.axes.transpose() * (nalgebra::Vector3::from(*p) - b.centre);
                let outside =
                    (0..3).map(|a| local[a].abs() - half[a]).fold(f64::NEG_INFINITY, f64::max);
                assert!(outside.abs() <= 1e-3, "{}: {outside} off {}", view.name, object.name);
                on_blocks += 1;
            }
        }
    }
    assert!(on_table > 10_000 && on_blocks > 100, "{on_table} table and {on_blocks} block points");
}

#[test]
fn the_wrist_camera_rides_on_the_gripper() {
    let task = task_by_name("reach_target").unwrap();
    let demo = demonstrate(task, 8).unwrap();
    let first = &demo.episode.frames[0];
    let last = demo.episode.frames.last().unwrap();
    let offset = |f: &sgrv2::data::Observation| {
        let wrist = &f.cameras[3];
        assert_eq!(wrist.name, "wrist");
        f.gripper_pose.inverse().transform_matrix(&wrist.camera.extrinsics)
    };
    let (a, b) = (offset(first), offset(last));
    for r in 0..4 {
        for c in 0..4 {
            assert!(
                (a[r][c] - b[r][c]).abs() < 1e-9,
                "the offset in the gripper frame is constant"
            );
        }
    }
    assert_ne!(first.cameras[3].camera.extrinsics, last.cameras[3].camera.extrinsics);
    assert_eq!(first.cameras[0].camera.extrinsics, last.cameras[0].camera.extrinsics);
}

#[test]
fn a_timeline_import_decodes_only_the_frames_the_timeline_predicts_from() {
    use sgrv2::data::rlbench::{EpisodeImages, import_episode_with};
    use sgrv2::data::{DataError, training_samples};
    let demo = demonstrate(task_by_name("stack_blocks").unwrap(), 3).unwrap();
    let mut files = episode_files(&demo.episode).unwrap();
    files.origin = "suite/stack_blocks/variation0/episodes/episode0".into();
    let at = find_episodes(&files).into_iter().next().unwrap();
    let all = import_episode(&files, &at).unwrap();
    let timeline = import_episode_with(&files, &at, EpisodeImages::Timeline).unwrap();
    let keyframes = discover_keyframes(&all);
    assert_eq!(discover_keyframes(&timeline), keyframes);
    let starts: Vec<usize> =
        training_samples(&all, &keyframes, None).iter().map(|s| s.frame).collect();
    assert!(starts.len() >= 3 && starts[0] == 0, "{starts:?} of {} frames", all.frames.len());
    for (t, (a, b)) in all.frames.iter().zip(&timeline.frames).enumerate() {
        if starts.contains(&t) {
            assert_eq!(a, b, "frame {t} is decoded as a full import decodes it");
        } else {
            assert!(b.cameras.is_empty(), "frame {t} is not decoded");
            assert_eq!(
                (a.gripper_pose, &a.joint_velocities),
                (b.gripper_pose, &b.joint_velocities)
            );
            let err = b.point_cloud(&SceneBounds::RLBENCH).unwrap_err();
            assert!(matches!(err, DataError::NoImages { .. }), "{err}");
            assert!(err.to_string().ends_with(&format!("frame {t}: its camera images were not decoded (only the keyframe timeline's were)")), "{err}");
        }
    }
    assert_eq!(
        training_samples(&timeline, &keyframes, None),
        training_samples(&all, &keyframes, None)
    );
}

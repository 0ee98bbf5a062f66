//! A fresh scene of a suite task for the studies that look at one object's points (`yaw-cue`,
//! `yaw-probe`): the environment, the object, the start observation, and for every camera pixel the
//! scene object the renderer says it measures.

use anyhow::Context;
use sgrv2::data::Observation;
use sgrv2::sim::render::hit_objects;
use sgrv2::sim::rig::rig;
use sgrv2::sim::{Env, Palette, Task};

/// First seed of the studies' scenes, which no training or evaluation uses.
pub const FIRST_SEED: u64 = 300_000;

/// One scene with its object and per-pixel hits.
pub struct StudyScene {
    /// The environment at its start.
    pub env: Env,
    /// The studied object's index in the scene.
    pub object: usize,
    /// The start observation.
    pub obs: Observation,
    /// Per camera, per pixel (row-major): the scene object hit (`None`: the robot or nothing).
    pub hits: Vec<Vec<Option<usize>>>,
}

impl StudyScene {
    /// Scene `seed` of `task` (named `task_name` in messages) with its object `object`.
    pub fn new(
        task: &'static dyn Task,
        task_name: &str,
        seed: u64,
        object: &str,
    ) -> anyhow::Result<Self> {
        let env = Env::new(task, seed, Palette::Training);
        let scene = env.scene();
        let index = scene
            .find(object)
            .with_context(|| format!("--object {object}: task {task_name} has no such object"))?;
        let obs = env.observe();
        let hits =
            rig(&scene.gripper.pose).iter().map(|camera| hit_objects(scene, camera)).collect();
        Ok(Self { env, object: index, obs, hits })
    }

    /// The scene object that point `pixel` (camera, pixel index) measures.
    pub fn hit(&self, (camera, pixel): (u8, u32)) -> Option<usize> {
        self.hits[usize::from(camera)][pixel as usize]
    }
}

//! An RLBench-style task suite in pure Rust: scenes on the RLBench table seen by the standard 4-camera
//! rig, a ray-casting renderer for RGB and metric depth, scripted experts whose demonstrations carry
//! the signals RLBench's keyframe heuristic reads, kinematic keyframe execution with grasp / release /
//! press / push / turn rules and success checks, and closed-loop environments for keyframe and
//! dense control. Deterministic by seed;
//! runs natively and in wasm.

pub mod demo;
pub mod dense_env;
pub mod dense_expert;
pub mod detours;
pub mod env;
pub mod motion;
pub mod palette;
pub mod random_actions;
pub mod render;
pub mod rig;
pub mod robot;
pub mod scene;
pub mod shapes;
pub mod sheet;
pub mod tasks;

pub use demo::{
    DemoError, Demonstration, demonstrate, demonstrate_with_detours, demonstration_episodes,
};
pub use dense_env::DenseEnv;
pub use dense_expert::DenseExpert;
pub use detours::Detour;
pub use env::{Env, StepResult};
pub use palette::Palette;
pub use tasks::{ExpertYaw, Task, Waypoint, all_tasks, task_by_name};

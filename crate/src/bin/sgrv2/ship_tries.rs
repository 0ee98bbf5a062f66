//! The runs `sgrv2 ship` trains for a keyframe model: training seed 0 first, and the next seed while
//! a finished run does not fit its own training demonstrations (`sgrv2::eval::fit`). Each try is
//! its own run folder, so an interrupted `ship` resumes the try it was in.

use super::ship::Args;
use crate::train;
use anyhow::Context;
use sgrv2::eval::{FIT_LIMIT_M, TrainingFit, training_fit};
use sgrv2::policy::Policy;
use sgrv2::sim::task_by_name;
use sgrv2::train::{StepLog, read_log, wall_seconds};
use std::path::{Path, PathBuf};

/// One training seed `ship` tried.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Try {
    /// The training seed (`sgrv2 train --seed`).
    pub seed: u64,
    /// Its run folder.
    pub run: PathBuf,
    /// Its training wall time (seconds).
    pub wall_s: f64,
    /// Its fit to its training demonstrations.
    pub fit: TrainingFit,
}

impl Try {
    /// "keyframe K X.XX cm off" for the worst keyframe of its training demonstrations.
    pub fn worst(&self) -> String {
        match self.fit.worst_keyframe() {
            Some((k, error)) => format!("keyframe {k} {:.2} cm off", 100.0 * error),
            None => "no keyframe".into(),
        }
    }
}

/// The try closest to fitting: the one whose worst keyframe is least off (the one that fits, when
/// one does). `None` for no tries.
pub fn closest(tries: &[Try]) -> Option<&Try> {
    let worst = |t: &Try| t.fit.worst_keyframe().map_or(f64::INFINITY, |(_, e)| e);
    tries.iter().min_by(|a, b| worst(a).total_cmp(&worst(b)))
}

/// The run folder of training seed `seed`: `<runs>/<name>` for seed 0, `<runs>/<name>_seed<seed>`
/// for the retries.
pub fn run_folder(runs: &Path, name: &str, seed: u64) -> PathBuf {
    match seed {
        0 => runs.join(name),
        _ => runs.join(format!("{name}_seed{seed}")),
    }
}

/// The shipped training arguments of `args.task` for training seed `seed` in `run`.
pub fn shipped_try(args: &Args, seed: u64, run: PathBuf, resume: bool) -> train::Args {
    train::shipped(&args.task, run, resume, args.backend.clone())
        .with_seed(seed)
        .with_semantic(args.semantic.clone())
}

/// Trains (or resumes, or reads back) training seeds 0, 1, ... up to `args.tries` until one fits
/// its training demonstrations: every try ([`closest`] is the one to ship).
pub fn train_until_fit(args: &Args, name: &str) -> anyhow::Result<Vec<Try>> {
    let task = task_by_name(&args.task).with_context(|| format!("task `{}`", args.task))?;
    anyhow::ensure!(args.tries > 0, "--tries 0: train at least one seed");
    let mut tries = Vec::new();
    for seed in 0..args.tries {
        let run = run_folder(&args.runs, name, seed);
        let model = run.join("model");
        let train = shipped_try(args, seed, run.clone(), run.join("log.jsonl").is_file());
        if !model.join("model.safetensors").is_file() {
            train::run(&train)?;
        }
        let policy = Policy::load_dir(&model, &args.backend.device()?)?;
        let demo_seeds: Vec<u64> = (train.demo_seed..train.demo_seed + train.demos).collect();
        let fit = training_fit(&policy, task, &demo_seeds)?;
        let log: Vec<StepLog> = read_log(&run)?;
        let wall_s = wall_seconds(log.iter().map(|l| l.seconds));
        let tried = Try { seed, run, wall_s, fit };
        let fits = tried.fit.fits();
        eprintln!(
            "{}: training seed {seed}: on its training demonstrations the worst is {} (limit {:.0} \
             cm){}",
            args.task,
            tried.worst(),
            100.0 * FIT_LIMIT_M,
            if fits { "" } else { ": did not fit, training the next seed" }
        );
        tries.push(tried);
        if fits {
            return Ok(tries);
        }
    }
    let figures: Vec<String> =
        tries.iter().map(|t| format!("seed {}: {}", t.seed, t.worst())).collect();
    eprintln!(
        "{}: warning: no training seed of the {} tried fits its training demonstrations within {:.0} \
         cm ({}); shipping the closest, and its card says so (`--tries` trains more; \
         docs/studies/seeds.md says why a seed fails)",
        args.task,
        args.tries,
        100.0 * FIT_LIMIT_M,
        figures.join(", ")
    );
    Ok(tries)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sgrv2::eval::{KeyframeError, OfflineReport};

    /// A try of `seed` whose keyframes are `errors` metres off.
    fn tried(seed: u64, errors: &[f64]) -> Try {
        let error = |&position_m: &f64| KeyframeError {
            position_m,
            rotation_deg: 0.0,
            gripper_right: true,
            collision_right: true,
        };
        let offline = OfflineReport::from_errors(errors.iter().map(error).enumerate());
        let fit = TrainingFit { demo_seeds: vec![0], offline };
        Try { seed, run: run_folder(Path::new("runs"), "stack_blocks", seed), wall_s: 1.0, fit }
    }

    #[test]
    fn the_try_to_ship_is_the_one_that_fits_or_else_the_least_off() {
        let tries = [tried(0, &[0.01, 0.108]), tried(1, &[0.02, 0.009])];
        assert!(!tries[0].fit.fits() && tries[1].fit.fits());
        assert_eq!(closest(&tries).unwrap().seed, 1);
        assert_eq!(tries[0].worst(), "keyframe 1 10.80 cm off");
        let none_fits = [tried(0, &[0.08]), tried(1, &[0.05]), tried(2, &[0.11])];
        assert_eq!(closest(&none_fits).unwrap().seed, 1);
        assert!(closest(&[]).is_none());
        assert_eq!(tries[1].run, Path::new("runs/stack_blocks_seed1"));
        assert_eq!(tries[0].run, Path::new("runs/stack_blocks"));
    }
}

//! The `sgrv2` command line: inspect RLBench episodes, describe and run the network, benchmark.

/// `println!` through [`stdout::write`]: quiet when the pipe closes.
macro_rules! outln {
    () => { $crate::stdout::write(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::stdout::write(format_args!("{}\n", format_args!($($arg)*))) };
}

/// `print!` through [`stdout::write`].
macro_rules! out {
    ($($arg:tt)*) => { $crate::stdout::write(format_args!($($arg)*)) };
}

mod bench;
mod dense_weights;
mod eval;
mod forward;
mod generate;
mod info;
mod inspect;
mod options;
mod predict;
mod progress;
mod semantic_layers;
mod ship;
mod ship_dense;
mod ship_tries;
mod site;
mod stdout;
mod study;
mod study_scene;
mod train;
mod train_dense;
mod twin_scenes;
mod yaw_cue;
mod yaw_probe;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// SGRv2 keyframe policy tools.
#[derive(Parser)]
#[command(name = "sgrv2", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print an episode's frames, cameras, keyframes, in-bounds points and keyframe actions.
    Inspect(inspect::Args),
    /// The network's layers and parameter counts per part.
    Info(info::Args),
    /// The policy on one observation of an episode, beside the episode's next keyframe.
    Predict(predict::Args),
    /// The network on arrays from a safetensors file (parity checks against the authors' code).
    Forward(forward::Args),
    /// Demonstrations of the task suite in RLBench's layout (`--list` for the tasks).
    Generate(generate::Args),
    /// Trains a policy with the authors' recipe.
    Train(Box<train::Args>),
    /// Evaluates a policy on a suite task: closed-loop success and offline errors.
    Eval(eval::Args),
    /// Trains (or finishes) a suite task's shipped model, evaluates it and writes `models/<task>/`.
    Ship(ship::Args),
    /// The paper's experiments on the suite: `ablations` (Table 3) and `demos` (sample efficiency).
    #[command(subcommand)]
    Study(study::Study),
    /// The demo page's data: the shipped models, a sample episode per task, a manifest.
    Site(site::Args),
    /// Benchmarks that print tables.
    #[command(subcommand)]
    Bench(bench::Bench),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect(args) => inspect::run(&args),
        Command::Info(args) => info::run(&args),
        Command::Predict(args) => predict::run(&args),
        Command::Forward(args) => forward::run(&args),
        Command::Generate(args) => generate::run(&args),
        Command::Train(args) => train::run(&args),
        Command::Eval(args) => eval::run(&args),
        Command::Ship(args) => ship::run(&args),
        Command::Site(args) => site::run(&args),
        Command::Study(s) => study::run(&s),
        Command::Bench(b) => bench::run(&b),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

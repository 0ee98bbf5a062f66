//! The `sgrv2` command line: inspect RLBench episodes and benchmark the preprocessing.

mod bench;
mod inspect;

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
    /// Benchmarks that print tables.
    #[command(subcommand)]
    Bench(bench::Bench),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect(args) => inspect::run(&args),
        Command::Bench(b) => bench::run(&b),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

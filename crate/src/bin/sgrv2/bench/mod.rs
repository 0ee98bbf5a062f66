//! `sgrv2 bench ...`: benchmarks that print tables (figures, never assertions), one file each, and the
//! timing helpers they share.

mod network;
mod preprocess;
mod suite;
mod train;

use std::time::Instant;

/// The benchmarks.
#[derive(clap::Subcommand)]
pub enum Bench {
    /// One RLBench frame: decode -> 4 cameras -> crop -> FPS to 4800 -> 4096 points.
    Preprocess(preprocess::Args),
    /// Network latency per preset at batch 1: the index plan and the tensor forward, separately.
    Network(network::Args),
    /// The task suite: rendering one observation (4 cameras) and one closed-loop step, per task.
    Suite(suite::Args),
    /// Training steps per second on a backend, and what a step's time goes to.
    Train(train::Args),
}

/// Median and minimum of timings, in milliseconds.
pub fn summary(seconds: &[f64]) -> (f64, f64) {
    let mut s = seconds.to_vec();
    s.sort_by(f64::total_cmp);
    let median = if s.is_empty() { f64::NAN } else { s[s.len() / 2] };
    (median * 1e3, s.first().copied().unwrap_or(f64::NAN) * 1e3)
}

/// Runs `f` once to warm up, then `repeats` times; the timings (seconds) and the last result.
pub fn time<T>(repeats: usize, mut f: impl FnMut() -> T) -> (Vec<f64>, T) {
    let mut out = f();
    let mut seconds = Vec::with_capacity(repeats);
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        out = f();
        seconds.push(t.elapsed().as_secs_f64());
    }
    (seconds, out)
}

/// Runs a benchmark.
pub fn run(bench: &Bench) -> anyhow::Result<()> {
    match bench {
        Bench::Preprocess(args) => preprocess::run(args),
        Bench::Network(args) => network::run(args),
        Bench::Suite(args) => suite::run(args),
        Bench::Train(args) => train::run(args),
    }
}

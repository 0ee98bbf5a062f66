//! `sgrv2 bench network`: network latency per preset at batch 1, the index plan (FPS, ball query,
//! 3-NN) and the tensor forward separately, on a backend.

use super::{summary, time};
use crate::options::BackendArg;
use sgrv2::data::PointSampling;
use sgrv2::geometry::SceneBounds;
use sgrv2::policy::{NetworkPoints, Perturb, PointSource, preprocess};
use std::path::PathBuf;

/// Arguments of `sgrv2 bench network`.
#[derive(clap::Args)]
pub struct Args {
    /// An RLBench episode folder; frame 0's cloud is the input.
    episode: PathBuf,
    /// Presets to time, comma-separated.
    #[arg(long, default_value = "tiny,s,xl")]
    presets: String,
    /// Points the network sees (every preset is run at this size).
    #[arg(long, default_value_t = 4096)]
    points: usize,
    /// Timed repetitions after one warm-up run.
    #[arg(long, default_value_t = 5)]
    repeats: usize,
    #[command(flatten)]
    backend: BackendArg,
}

/// Runs `sgrv2 bench network`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    use sgrv2::model::{BatchArrays, NetworkInput};
    let episode = sgrv2::data::rlbench::import_episode_dir(&args.episode)?;
    let bounds = SceneBounds::RLBENCH;
    let sampling = PointSampling::deterministic(args.points);
    let source = PointSource::Observation(&episode.frames[0]);
    let NetworkPoints { xyz, rgb, .. } =
        preprocess(source, &bounds, &sampling, Perturb::default())?;
    let proprio = [1.0, 0.04, 0.04, 1.0];
    let device = args.backend.device()?;
    outln!(
        "network latency, batch 1, {} points of {} frame 0, backend {} ({} repeats, medians)",
        args.points,
        episode.name,
        args.backend.name,
        args.repeats
    );
    outln!(
        "{:<8} {:>12} {:>16} {:>14} {:>12}",
        "preset",
        "parameters",
        "index plan ms",
        "forward ms",
        "total ms"
    );
    for name in args.presets.split(',').map(str::trim) {
        let mut config = crate::options::preset("--presets", name)?;
        config.num_points = args.points;
        let model = config.init(&device);
        let (t_plan, input) = time(args.repeats, || {
            NetworkInput::from_arrays(
                &config,
                &BatchArrays::cloud(&xyz, &rgb, None, &proprio),
                &device,
            )
        });
        let input = input?;
        let (t_forward, _) = time(args.repeats, || {
            let out = model.forward(&input);
            out.translation.into_data().num_elements()
                + out.point_targets.into_data().num_elements()
        });
        let (plan, _) = summary(&t_plan);
        let (forward, _) = summary(&t_forward);
        outln!(
            "{name:<8} {:>12} {plan:>16.1} {forward:>14.1} {:>12.1}",
            model.trainable_params(),
            plan + forward
        );
    }
    Ok(())
}

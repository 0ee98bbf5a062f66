//! `sgrv2 forward`: the network on arrays from a safetensors file, for parity checks against the
//! authors' PyTorch code. The input holds `xyz [B, N, 3]` (normalized), `rgb [B, N, 3]` (in [-1, 1]),
//! `proprio [B, 4]` and optionally `semantic [B, S, N]` (names may carry an `input.` prefix), fed
//! straight to the network; the output holds every aggregated and per-point output.

use crate::info::network_config;
use crate::options::BackendArg;
use anyhow::Context;
use sgrv2::model::NetworkInput;
use sgrv2::model::tensor_file::{Array, TensorFile, output_arrays, write_floats};
use sgrv2::model::weights::load_weights;
use std::path::PathBuf;
use web_time::Instant;

/// Arguments of `sgrv2 forward`.
#[derive(clap::Args)]
pub struct Args {
    /// `xl`, `l`, `b`, `s` or `tiny`.
    #[arg(long, default_value = "xl")]
    preset: String,
    /// A network configuration file (JSON) instead of a preset.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Weights (safetensors, the authors' state-dict names).
    #[arg(long)]
    weights: PathBuf,
    /// Input arrays (safetensors).
    #[arg(long)]
    input: PathBuf,
    /// Where to write the outputs (safetensors).
    #[arg(long)]
    output: PathBuf,
    #[command(flatten)]
    backend: BackendArg,
}

/// Runs `sgrv2 forward`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let mut config = network_config(&args.preset, args.config.as_deref())?;
    let input_name = args.input.display().to_string();
    let bytes = std::fs::read(&args.input).with_context(|| format!("{input_name}: cannot read"))?;
    let file = TensorFile::parse(&bytes, &input_name)?;
    let prefixes = ["input."];
    let get = |name: &str| -> anyhow::Result<Array<f32>> {
        file.floats(name, &prefixes)?
            .with_context(|| format!("{input_name}: no tensor `{name}` (or `input.{name}`)"))
    };
    let (xyz, rgb, proprio) = (get("xyz")?, get("rgb")?, get("proprio")?);
    let semantic = file.floats("semantic", &prefixes)?;
    let [batch, points] = match xyz.shape.as_slice() {
        [b, n, 3] => [*b, *n],
        other => {
            anyhow::bail!("{input_name}: `xyz` has shape {other:?}, expected [B, N, 3]");
        }
    };
    if let Some(s) = &semantic {
        match s.shape.as_slice() {
            [b, c, n] if *b == batch && *n == points => {
                // The features enter the slot directly: no projection in this network.
                config = config.with_semantic_features();
                config.semantic_channels = Some(*c);
            }
            other => {
                anyhow::bail!(
                    "{input_name}: `semantic` has shape {other:?}, expected [{batch}, S, {points}]"
                );
            }
        }
    }
    let device = args.backend.device()?;
    let mut model = config.init(&device);
    let weights_name = args.weights.display().to_string();
    let weights =
        std::fs::read(&args.weights).with_context(|| format!("{weights_name}: cannot read"))?;
    let report = load_weights(&mut model, weights, &weights_name)?;
    let t = Instant::now();
    let input = NetworkInput::from_arrays(
        &config,
        batch,
        &xyz.values,
        &rgb.values,
        &proprio.values,
        semantic.as_ref().map(|s| s.values.as_slice()),
        &device,
    )
    .with_context(|| input_name.clone())?;
    let out = model.forward(&input);
    let arrays = output_arrays(&out)?;
    let seconds = t.elapsed().as_secs_f64();
    std::fs::write(&args.output, write_floats(&arrays)?)
        .with_context(|| format!("{}: cannot write", args.output.display()))?;
    outln!(
        "forward of preset `{}` on {batch} x {points} points: {:.1} ms; {} weight tensors loaded, {} \
         unused; wrote {}",
        config.name,
        seconds * 1e3,
        report.applied,
        report.unexpected.len(),
        args.output.display()
    );
    Ok(())
}

//! `sgrv2 forward`: the network on arrays from a safetensors file, for parity checks against the
//! authors' PyTorch code. The input holds `xyz [B, N, 3]` (normalized), `rgb [B, N, 3]` (in [-1, 1]),
//! `proprio [B, 4]` and optionally `semantic [B, S, N]` (names may carry an `input.` prefix), fed
//! straight to the network; the output holds every aggregated and per-point output.

use crate::info::network_config;
use burn::prelude::*;
use sgrv2::model::NetworkInput;
use sgrv2::tensor_file::{Array, TensorFile, output_arrays, write_floats};
use sgrv2::weights::load_weights;
use std::error::Error;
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
}

/// Runs `sgrv2 forward`.
pub fn run(args: &Args) -> Result<(), Box<dyn Error>> {
    let mut config = network_config(&args.preset, args.config.as_deref())?;
    let input_name = args.input.display().to_string();
    let bytes =
        std::fs::read(&args.input).map_err(|e| format!("{input_name}: cannot read: {e}"))?;
    let file = TensorFile::parse(&bytes, &input_name)?;
    let prefixes = ["input."];
    let get = |name: &str| -> Result<Array<f32>, Box<dyn Error>> {
        file.floats(name, &prefixes)?
            .ok_or_else(|| format!("{input_name}: no tensor `{name}` (or `input.{name}`)").into())
    };
    let (xyz, rgb, proprio) = (get("xyz")?, get("rgb")?, get("proprio")?);
    let semantic = file.floats("semantic", &prefixes)?;
    let [batch, points] = match xyz.shape.as_slice() {
        [b, n, 3] => [*b, *n],
        other => {
            return Err(
                format!("{input_name}: `xyz` has shape {other:?}, expected [B, N, 3]").into()
            );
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
                return Err(format!(
                    "{input_name}: `semantic` has shape {other:?}, expected [{batch}, S, {points}]"
                )
                .into());
            }
        }
    }
    let device = Device::flex();
    let mut model = config.init(&device);
    let weights_name = args.weights.display().to_string();
    let weights =
        std::fs::read(&args.weights).map_err(|e| format!("{weights_name}: cannot read: {e}"))?;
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
    .map_err(|e| format!("{input_name}: {e}"))?;
    let out = model.forward(&input);
    let arrays = output_arrays(&out)?;
    let seconds = t.elapsed().as_secs_f64();
    std::fs::write(&args.output, write_floats(&arrays)?)
        .map_err(|e| format!("{}: cannot write: {e}", args.output.display()))?;
    println!(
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

//! `sgrv2 forward`: the network on arrays from a safetensors file, for parity checks against the
//! authors' PyTorch code. The input holds `xyz [B, N, 3]` (normalized), `rgb [B, N, 3]` (in [-1, 1]),
//! `proprio [B, 4]`, and for a network with the semantic slot either `semantic [B, S, N]` (per-point
//! features, fed straight to the slot) or, with `--semantic ENCODER`, the cameras' `images
//! [B, cameras, 3, H, W]` (in [-1, 1]) and each point's pixel `sample_index [B, N]`
//! (`(camera * H + row) * W + column`), which the whole semantic branch runs on. Names may carry an `input.`
//! prefix. The output holds every aggregated and per-point output, and `semantic` (the per-point
//! features the slot received) when the branch ran.

use crate::info::network_config;
use crate::options::BackendArg;
use anyhow::Context;
use burn::prelude::*;
use sgrv2::model::semantic::{PixelTaps, pixels_from_flat};
use sgrv2::model::tensor_file::{Array, TensorFile, output_arrays, to_array, write_floats};
use sgrv2::model::weights::load_weights_file;
use sgrv2::model::{BatchArrays, NetworkInput, SemanticSource, SgrV2, Trace};
use sgrv2::policy::semantic_input::camera_maps;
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
    /// With the semantic branch of this 2-D encoder (`clip`, the authors', or `mobilenet_v2`),
    /// run on the input's `images` and `sample_index`.
    #[arg(long, value_name = "ENCODER")]
    semantic: Option<String>,
    /// Weights under the authors' state-dict names: safetensors, or their PyTorch checkpoint (a
    /// `torch.save`d state dict, or their training's `SGR_Agent.pt`).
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
    if let Some(name) = &args.semantic {
        let encoder = crate::options::semantic_encoder(name, None)?;
        anyhow::ensure!(
            semantic.is_none(),
            "{input_name}: holds per-point `semantic` features; --semantic runs the branch on \
             `images` instead"
        );
        config = config.with_semantic(encoder);
    }
    let device = args.backend.device()?;
    let mut model = config.init(&device);
    let report = load_weights_file(&mut model, &args.weights)?;
    let t = Instant::now();
    let branch = match config.semantic_encoder {
        Some(_) => Some(semantic_branch(&model, &file, &input_name, &device)?),
        None => None,
    };
    let source = match (&branch, &semantic) {
        (Some((maps, taps)), _) => Some(SemanticSource::Maps(maps.clone(), taps)),
        (None, Some(s)) => Some(SemanticSource::Features(&s.values)),
        (None, None) => None,
    };
    let arrays = BatchArrays {
        batch,
        xyz: &xyz.values,
        rgb: &rgb.values,
        normal: None,
        proprio: &proprio.values,
        semantic: source,
    };
    let input =
        NetworkInput::from_arrays(&config, &arrays, &device).with_context(|| input_name.clone())?;
    let mut trace = if branch.is_some() { Trace::on() } else { Trace::off() };
    let out = model.forward_traced(&input, &mut trace);
    let mut arrays = output_arrays(&out)?;
    if let Some(features) = trace.get("semantic") {
        arrays.push(("semantic".into(), to_array(features.clone())?));
    }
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

/// The trunk's maps of the input's `images` and the taps of its `sample_index`.
fn semantic_branch(
    model: &SgrV2,
    file: &TensorFile<'_>,
    input_name: &str,
    device: &Device,
) -> anyhow::Result<(Tensor<4>, PixelTaps)> {
    let images = file.floats("images", &["input."])?.with_context(|| {
        format!("{input_name}: no tensor `images` (or `input.images`) for the semantic branch")
    })?;
    let [batch, cameras, height, width] = match images.shape.as_slice() {
        [b, c, 3, h, w] => [*b, *c, *h, *w],
        other => anyhow::bail!(
            "{input_name}: `images` has shape {other:?}, expected [B, cameras, 3, H, W]"
        ),
    };
    let sample = ["sample_index", "input.sample_index"]
        .iter()
        .find_map(|name| file.ints(name).transpose())
        .transpose()?
        .with_context(|| {
            format!("{input_name}: no tensor `sample_index` for the semantic branch")
        })?;
    let pixels = pixels_from_flat(&sample.values, cameras, [height, width])
        .with_context(|| input_name.to_string())?;
    let data = TensorData::new(images.values, [batch * cameras, 3, height, width]);
    let maps = camera_maps(model, Tensor::from_data(data, device))?;
    let [_, _, h, w] = maps.dims();
    let taps = PixelTaps::new(&pixels, batch, cameras, [height, width], [h, w])?;
    Ok((maps, taps))
}

//! `sgrv2 info --preset P`: the network's layers and its parameter counts per part, and with
//! `--save-weights` its seeded initial weights (a file of the network's size, for the page's drop).

use crate::options::BackendArg;
use anyhow::Context;
use sgrv2::model::SgrV2Config;
use sgrv2::model::params::state_dict_shapes;
use sgrv2::model::semantic::SemanticTrunk;

/// Parameters of CLIP's attention pool, which the authors' checkpoints carry and their semantic
/// branch never runs (`README-semantic.md`).
const CLIP_ATTENTION_POOL: usize = 14_789_632;

/// Arguments of `sgrv2 info`.
#[derive(clap::Args)]
pub struct Args {
    /// `xl` (the authors'), `l`, `b`, `s` or `tiny`.
    #[arg(long, default_value = "xl")]
    preset: String,
    /// With the semantic branch of this 2-D encoder: `clip` (the authors') or `mobilenet_v2` (its
    /// frozen trunk, the `C -> 4 x width` projection and the fusion after stage 2).
    #[arg(long, value_name = "ENCODER")]
    semantic: Option<String>,
    /// A network configuration file (JSON) instead of a preset.
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Also write the network's initial weights (burn's initialisation seeded by `--seed`, the
    /// trunk's too) as a safetensors weights file: untrained, a file of the network's real size,
    /// for trying its load and latency (the page's checkpoint drop, `predict --weights`).
    #[arg(long, value_name = "FILE")]
    save_weights: Option<std::path::PathBuf>,
    /// The seed of `--save-weights`.
    #[arg(long, default_value_t = 0, requires = "save_weights")]
    seed: u64,
    #[command(flatten)]
    backend: BackendArg,
}

/// Resolves `--preset` / `--config` to a network configuration.
pub fn network_config(
    preset: &str,
    config: Option<&std::path::Path>,
) -> anyhow::Result<SgrV2Config> {
    let config: SgrV2Config = match config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("{}: cannot read", path.display()))?;
            let config: SgrV2Config =
                serde_json::from_str(&text).with_context(|| format!("{}", path.display()))?;
            config.validate().with_context(|| format!("{}", path.display()))?;
            config
        }
        None => crate::options::preset("--preset", preset)?,
    };
    Ok(config)
}

/// The part of the network a state-dict name belongs to.
fn part(name: &str) -> String {
    let segments: Vec<&str> = name.split('.').collect();
    match segments.as_slice() {
        ["point_network", "encoder", "encoder", stage, ..] => format!("encoder stage {stage}"),
        ["point_network", "decoder", "decoder", stage, ..] => format!("decoder stage {stage}"),
        ["point_network", "head", ..] => "segmentation head".into(),
        ["rgb_preprocess" | "proprio_preprocess", ..] => "input embedding".into(),
        ["downsample_layer_list", ..] => "semantic projection".into(),
        [head, ..] if head.starts_with("f_trans") || head.starts_with("f_attention") => {
            "translation head".into()
        }
        [head, ..] if head.starts_with("f_rot_grip_collision") => {
            "rotation/gripper/collision head".into()
        }
        [_, ..] => "weight heads (rotation, gripper, collision)".into(),
        [] => "?".into(),
    }
}

/// Runs `sgrv2 info`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let mut config = network_config(&args.preset, args.config.as_deref())?;
    if let Some(name) = &args.semantic {
        let encoder = crate::options::semantic_encoder(name, None)?;
        config = config.with_semantic(encoder);
    }
    let device = args.backend.device()?;
    device.seed(args.seed);
    let model = config.init(&device);
    if let Some(path) = &args.save_weights {
        sgrv2::model::weights::save_weights_file(&model, path)?;
        let bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        eprintln!("wrote {} ({:.1} MB, seed {})", path.display(), bytes as f64 / 1e6, args.seed);
    }
    // The frozen trunk is counted on its own: it is not trained.
    let frozen = model.frozen_params();
    let (network, trunk) = model.without_trunk();
    let shapes = state_dict_shapes(&network);
    let mut parts: Vec<(String, usize, usize)> = Vec::new();
    for (name, shape) in &shapes {
        let trainable = !name.ends_with(".running_mean") && !name.ends_with(".running_var");
        let p = part(name);
        let count = if trainable { shape.iter().product() } else { 0 };
        // Every BatchNorm also has PyTorch's `num_batches_tracked`.
        let entries = if name.ends_with(".running_var") { 2 } else { 1 };
        match parts.iter_mut().find(|(n, _, _)| *n == p) {
            Some(entry) => {
                entry.1 += count;
                entry.2 += entries;
            }
            None => parts.push((p, count, entries)),
        }
    }
    let trainable: usize = parts.iter().map(|p| p.1).sum();
    let tensors: usize = parts.iter().map(|p| p.2).sum();
    if args.json {
        let v = serde_json::json!({
            "config": config,
            "trainable_parameters": trainable,
            "frozen_trunk_parameters": trunk.as_ref().map(|_| frozen),
            "state_dict_tensors": tensors,
            "parts": parts.iter().map(|(n, c, t)| serde_json::json!({"part": n, "parameters": c, "tensors": t})).collect::<Vec<_>>(),
        });
        outln!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    let b = &config.backbone;
    let channels = b.stage_channels();
    outln!(
        "SGRv2 preset `{}`: {} points, PointNeXt width {}",
        config.name,
        config.num_points,
        b.width
    );
    let mut points = config.num_points;
    for (stage, &c) in channels.iter().enumerate() {
        points /= b.strides[stage];
        let blocks = if stage == 0 {
            "Conv1d head".to_string()
        } else {
            let radii: Vec<String> =
                (0..b.blocks[stage]).map(|k| format!("{:.1}", b.block_radius(stage, k))).collect();
            format!(
                "set abstraction + {} InvResMLP, radii [{}], {} neighbours",
                b.blocks[stage] - 1,
                radii.join(", "),
                b.nsample
            )
        };
        outln!("  stage {stage}: {points:>5} points x {c:>4} channels  {blocks}");
    }
    if let Some(s) = config.semantic_channels {
        match (config.semantic_encoder, config.semantic_projection) {
            (Some(encoder), Some(c)) => outln!(
                "  semantic branch: frozen {} trunk, its {c}-channel map projected to {s} channels, \
                 read at each point's pixel and fused after stage 2",
                encoder.name()
            ),
            _ => outln!("  semantic features: {s} channels, fused after stage 2"),
        }
    }
    let a = &config.ablation;
    outln!(
        "  ablations: no decoder {}, absolute position {}, uniform weights {}",
        a.no_decoder,
        a.absolute_position,
        a.uniform_weights
    );
    outln!();
    outln!("{:<44} {:>12} {:>8}", "part", "parameters", "tensors");
    for (name, count, t) in &parts {
        outln!("{name:<44} {count:>12} {t:>8}");
    }
    outln!("{:<44} {trainable:>12} {tensors:>8}", "total (trainable; state-dict tensors)");
    if let Some(trunk) = &trunk {
        outln!("{:<44} {frozen:>12}", "frozen 2-D trunk (not trained, not counted above)");
        if matches!(trunk, SemanticTrunk::Clip(_)) {
            outln!(
                "  the authors' checkpoints also carry CLIP's attention pool ({CLIP_ATTENTION_POOL} \
                 parameters), which the branch never runs"
            );
        }
    }
    Ok(())
}

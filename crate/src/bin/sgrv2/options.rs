//! The options several commands share, resolved in one place each: `--backend` (every command that
//! runs a network), the network presets (`--preset`, `--presets`), the suite's tasks (`--task`), the
//! semantic encoder (`--semantic`), a policy as a folder or a weights file (`--model`, `--weights`),
//! and where the fetched third-party files live.

use anyhow::Context;
use burn::prelude::Device;
use sgrv2::model::SgrV2Config;
use sgrv2::sim::{Task, all_tasks, task_by_name};

/// torchvision's ImageNet MobileNetV2 weights, as `scripts/fetch-assets.sh` names them.
pub const MOBILENET_V2_WEIGHTS: &str = "mobilenet_v2-b0353104.pth";

/// Where `scripts/fetch-assets.sh` puts the third-party file `name`:
/// `${XDG_CACHE_HOME:-$HOME/.cache}/sgrv2/weights/`.
pub fn fetched_asset(name: &str) -> std::path::PathBuf {
    let cache = std::env::var_os("XDG_CACHE_HOME")
        .map(std::path::PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| std::path::PathBuf::from(h).join(".cache")))
        .unwrap_or_else(|| std::path::PathBuf::from("/tmp/.cache"));
    cache.join("sgrv2/weights").join(name)
}

/// The semantic encoder of `--semantic NAME` (and `--semantic-layer` for MobileNetV2).
pub fn semantic_encoder(
    name: &str,
    layer: Option<usize>,
) -> anyhow::Result<sgrv2::model::semantic::SemanticEncoder> {
    use sgrv2::model::semantic::SemanticEncoder;
    let encoder = SemanticEncoder::by_name(name)
        .with_context(|| format!("--semantic {name}: expected `clip` or `mobilenet_v2`"))?;
    match (encoder, layer) {
        (SemanticEncoder::MobileNetV2 { .. }, Some(layer)) => {
            let encoder = SemanticEncoder::MobileNetV2 { layer };
            encoder.channels().with_context(|| {
                format!("--semantic-layer {layer}: MobileNetV2's `features` has blocks 0 ..= 18")
            })?;
            Ok(encoder)
        }
        (SemanticEncoder::Clip, Some(_)) => {
            anyhow::bail!("--semantic-layer: CLIP's branch reads layer 4 only")
        }
        (encoder, None) => Ok(encoder),
    }
}

/// The preset `name` (`xl`, `l`, `b`, `s`, `tiny`); `flag` names the option in the error.
pub fn preset(flag: &str, name: &str) -> anyhow::Result<SgrV2Config> {
    SgrV2Config::by_name(name)
        .with_context(|| format!("{flag} {name}: not one of xl, l, b, s, tiny"))
}

/// The suite task `name`; the error lists the tasks.
pub fn task(name: &str) -> anyhow::Result<&'static dyn Task> {
    task_by_name(name).with_context(|| {
        let names: Vec<&str> = all_tasks().iter().map(|t| t.name()).collect();
        format!("--task {name}: unknown; the tasks are {}", names.join(", "))
    })
}

/// `--backend NAME`.
#[derive(clap::Args, Clone, Debug)]
pub struct BackendArg {
    /// The burn backend: `flex` (pure-Rust CPU, always built), or `ndarray`, `cpu`, `tch`, `wgpu`
    /// when the binary is built with the matching `backend-*` / `wgpu` feature.
    #[arg(long = "backend", default_value = "flex")]
    pub name: String,
}

impl Default for BackendArg {
    fn default() -> Self {
        Self { name: "flex".into() }
    }
}

impl BackendArg {
    /// The device of the backend, if this binary was built with it.
    pub fn device(&self) -> anyhow::Result<Device> {
        match self.name.as_str() {
            "flex" => Ok(Device::flex()),
            // NOTE: burn 0.22 deprecates ndarray in favour of flex; it stays here only to be measured.
            #[cfg(feature = "backend-ndarray")]
            #[allow(deprecated)]
            "ndarray" => Ok(Device::ndarray()),
            #[cfg(feature = "backend-cpu")]
            "cpu" => Ok(Device::cpu()),
            // NOTE: burn 0.22 deprecates tch too; measured here against flex for training and inference.
            #[cfg(feature = "backend-tch")]
            #[allow(deprecated)]
            "tch" => Ok(Device::libtorch()),
            #[cfg(feature = "wgpu")]
            "wgpu" => Ok(Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)),
            other => anyhow::bail!(
                "--backend {other}: not built into this binary (build with --features backend-{other}, or wgpu)"
            ),
        }
    }
}

/// A policy on the command line: a model folder, or a weights file with the network it fits.
#[derive(clap::Args, Clone, Debug)]
pub struct ModelArg {
    /// A model folder (`config.json`, `model.safetensors`).
    #[arg(long, conflicts_with = "weights")]
    pub model: Option<std::path::PathBuf>,
    /// A weights file instead: safetensors, or the authors' PyTorch checkpoint (a `torch.save`d
    /// state dict, or their training's `SGR_Agent.pt`), run with `--preset` / `--network-config`
    /// and the authors' bounds and sampling.
    #[arg(long)]
    pub weights: Option<std::path::PathBuf>,
    /// The network of `--weights`: `xl` (the authors'), `l`, `b`, `s` or `tiny`.
    #[arg(long, default_value = "xl")]
    pub preset: String,
    /// The network of `--weights` as a configuration file (JSON) instead of a preset.
    #[arg(long)]
    pub network_config: Option<std::path::PathBuf>,
}

impl ModelArg {
    /// Where the policy comes from, if given.
    pub fn source(&self) -> anyhow::Result<Option<sgrv2::policy::PolicySource>> {
        use sgrv2::policy::{PolicyConfig, PolicySource};
        Ok(match (&self.model, &self.weights) {
            (Some(dir), _) => Some(PolicySource::Folder(dir.clone())),
            (None, Some(file)) => {
                let network =
                    crate::info::network_config(&self.preset, self.network_config.as_deref())?;
                Some(PolicySource::Weights {
                    file: file.clone(),
                    config: Box::new(PolicyConfig::new(network)),
                })
            }
            (None, None) => None,
        })
    }
}

//! The model folder: `config.json` (a [`PolicyConfig`]) and `model.safetensors` (the weights under the
//! authors' state-dict names), read from bytes (the page fetches them) or from a directory; or,
//! natively, a weights file on its own (the authors' PyTorch checkpoints included) with a
//! configuration given beside it ([`PolicySource`]).

use super::config::PolicyConfig;
use super::predict::Policy;
use crate::model::ModelError;
use crate::model::weights::load_weights;
use burn::prelude::*;

impl Policy {
    /// A policy from a model folder's `config.json` text and `model.safetensors` bytes; `origin`
    /// names the folder in errors.
    pub fn from_bytes(
        config_json: &str,
        weights: Vec<u8>,
        origin: &str,
        device: &Device,
    ) -> Result<Self, ModelError> {
        let config = PolicyConfig::from_folder_json(config_json, origin)?;
        let config_file = format!("{origin}/config.json");
        let mut policy = Self::new(config, device)
            .map_err(|e| ModelError::Weights { file: config_file, reason: e.to_string() })?;
        let weights_file = format!("{origin}/model.safetensors");
        policy.load_report = Some(load_weights(&mut policy.model, weights, &weights_file)?);
        Ok(policy)
    }

    /// A policy from a model folder (`config.json` + `model.safetensors`).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn load_dir(dir: &std::path::Path, device: &Device) -> Result<Self, ModelError> {
        let (config, weights) = read_folder(dir)?;
        Self::from_bytes(&config, weights, &dir.display().to_string(), device)
    }

    /// Writes the model folder: `config.json` and `model.safetensors`.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn save_dir(&self, dir: &std::path::Path) -> Result<(), ModelError> {
        let io = |path: &std::path::Path, e: std::io::Error| ModelError::Weights {
            file: path.display().to_string(),
            reason: e.to_string(),
        };
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        let path = dir.join("config.json");
        let config = serde_json::to_string_pretty(&self.config).map_err(|e| {
            ModelError::Weights { file: path.display().to_string(), reason: e.to_string() }
        })?;
        std::fs::write(&path, config).map_err(|e| io(&path, e))?;
        crate::model::weights::save_weights_file(&self.model, &dir.join("model.safetensors"))
    }
}

/// A model folder's `config.json` text and `model.safetensors` bytes, errors naming the file.
#[cfg(not(target_arch = "wasm32"))]
pub fn read_folder(dir: &std::path::Path) -> Result<(String, Vec<u8>), ModelError> {
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read(&path).map_err(|e| ModelError::Weights {
            file: path.display().to_string(),
            reason: e.to_string(),
        })
    };
    let config = String::from_utf8_lossy(&read("config.json")?).into_owned();
    Ok((config, read("model.safetensors")?))
}

/// Where a policy comes from, natively.
#[cfg(not(target_arch = "wasm32"))]
#[derive(Clone, Debug, PartialEq)]
pub enum PolicySource {
    /// A model folder (`config.json` + `model.safetensors`).
    Folder(std::path::PathBuf),
    /// A weights file (safetensors, or the authors' `.pth` / `SGR_Agent.pt`) with its configuration.
    Weights {
        /// The file.
        file: std::path::PathBuf,
        /// The network, bounds and sampling it is run with.
        config: Box<PolicyConfig>,
    },
}

#[cfg(not(target_arch = "wasm32"))]
impl PolicySource {
    /// The folder or file, for reports and messages.
    pub fn path(&self) -> &std::path::Path {
        match self {
            Self::Folder(dir) => dir,
            Self::Weights { file, .. } => file,
        }
    }

    /// The policy on `device`.
    pub fn load(&self, device: &Device) -> Result<Policy, ModelError> {
        match self {
            Self::Folder(dir) => Policy::load_dir(dir, device),
            Self::Weights { file, config } => {
                let mut policy = Policy::new(config.as_ref().clone(), device)?;
                let report = crate::model::weights::load_weights_file(&mut policy.model, file)?;
                policy.load_report = Some(report);
                Ok(policy)
            }
        }
    }
}

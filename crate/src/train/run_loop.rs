//! What keyframe and dense training share around their step: the run folder's settings (written, or
//! on resume first checked against the saved ones), the log (the resumed lines written back, then
//! one line a step), and the batch builder, a thread that draws the next batch from the run's
//! random stream while the step before runs.

use super::config::TrainConfig;
use super::error::{TrainError, io};
use super::run_folder::check_same_settings;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, sync_channel};
use std::thread::Scope;

/// Creates the run folder `run` and writes `config` to its `train_config.json`; with `resume`, a
/// saved file with other settings is refused first, naming the field.
pub(crate) fn write_settings(
    config: &TrainConfig,
    run: &Path,
    resume: bool,
) -> Result<(), TrainError> {
    std::fs::create_dir_all(run).map_err(|e| io(run, e))?;
    let path = run.join("train_config.json");
    let json = serde_json::to_string_pretty(config).map_err(|e| io(run, e))?;
    if resume && let Ok(text) = std::fs::read_to_string(&path) {
        // A file saved before a setting existed is read back with its default, as its run used it.
        let saved = serde_json::from_str::<TrainConfig>(&text)
            .ok()
            .and_then(|c| serde_json::to_string(&c).ok())
            .unwrap_or(text);
        check_same_settings(&saved, &json, &path)?;
    }
    std::fs::write(&path, json).map_err(|e| io(&path, e))
}

/// A run's `log.jsonl`, one JSON object a step.
pub(crate) struct RunLog {
    file: std::fs::File,
    path: PathBuf,
}

impl RunLog {
    /// The log of `run`, written anew with the `resumed` lines.
    pub(crate) fn create<L: Serialize>(run: &Path, resumed: &[L]) -> Result<Self, TrainError> {
        let path = run.join("log.jsonl");
        let file = std::fs::File::create(&path).map_err(|e| io(&path, e))?;
        let mut log = Self { file, path };
        for line in resumed {
            log.write(line)?;
        }
        Ok(log)
    }

    /// Appends `line`.
    pub(crate) fn write<L: Serialize>(&mut self, line: &L) -> Result<(), TrainError> {
        let json = serde_json::to_string(line).map_err(|e| io(&self.path, e))?;
        writeln!(self.file, "{json}").map_err(|e| io(&self.path, e))
    }
}

/// Draws `count` batches with `draw` on a thread of `scope`, one ahead of the receiver (the builder
/// waits until the step before has taken its batch). It stops after a failed draw, and when the
/// receiver is dropped (the training loop stopped on an error).
pub(crate) fn prefetch<'scope, B: Send + 'scope>(
    scope: &'scope Scope<'scope, '_>,
    count: usize,
    mut draw: impl FnMut() -> Result<B, TrainError> + Send + 'scope,
) -> Receiver<Result<B, TrainError>> {
    let (sender, batches) = sync_channel(1);
    scope.spawn(move || {
        for _ in 0..count {
            let batch = draw();
            let failed = batch.is_err();
            if sender.send(batch).is_err() || failed {
                break;
            }
        }
    });
    batches
}

//! The progress bars of long commands (training steps, closed-loop episodes, DAgger rollouts): one
//! look, indicatif's template per bar.

use indicatif::{ProgressBar, ProgressStyle};

/// The template of a training run's bar: steps, their rate, and the loss in the message.
pub const STEPS: &str = "{bar:30} {pos}/{len} steps, {per_sec}, ETA {eta} {msg}";

/// `bar` drawn with `template` (indicatif's syntax; the default bar should it not parse).
pub fn styled(bar: ProgressBar, template: &str) -> ProgressBar {
    bar.with_style(
        ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()),
    )
}

//! An optional record of intermediate tensors, named as the parity fixtures name them (`enc.stage2.f`,
//! `dec.fp1`, `head_out`, ...), for bisecting a port against the authors' network.

use burn::prelude::*;

/// Named intermediates, kept only when switched on.
#[derive(Debug, Default)]
pub struct Trace {
    enabled: bool,
    /// The recorded tensors in the order they were computed.
    pub entries: Vec<(String, Tensor<3>)>,
}

impl Trace {
    /// A trace that records nothing.
    pub fn off() -> Self {
        Self::default()
    }

    /// A trace that records every intermediate.
    pub fn on() -> Self {
        Self { enabled: true, entries: Vec::new() }
    }

    /// Records `tensor` under `name` when switched on.
    pub fn record(&mut self, name: String, tensor: &Tensor<3>) {
        if self.enabled {
            self.entries.push((name, tensor.clone()));
        }
    }

    /// The tensor recorded under `name`.
    pub fn get(&self, name: &str) -> Option<&Tensor<3>> {
        self.entries.iter().find(|(n, _)| n == name).map(|(_, t)| t)
    }
}

//! Parameter counting and naming: the network's tensors under the authors' state-dict names.

use super::weights::to_authors_name;
use burn::module::Module;
use burn::store::{BurnToPyTorchAdapter, ModuleSnapshot};

/// Every tensor of `module` as `(authors' state-dict name, shape)`, BatchNorm running statistics
/// included, in the module's order.
pub fn state_dict_shapes<M: Module + ModuleSnapshot>(module: &M) -> Vec<(String, Vec<usize>)> {
    module
        .collect(None, Some(Box::new(BurnToPyTorchAdapter)), true)
        .into_iter()
        .map(|t| (to_authors_name(&t.name), t.shape.to_vec()))
        .collect()
}

/// Trainable parameters: every tensor but BatchNorm's running statistics.
pub fn trainable_params<M: Module + ModuleSnapshot>(module: &M) -> usize {
    state_dict_shapes(module)
        .iter()
        .filter(|(name, _)| !name.ends_with(".running_mean") && !name.ends_with(".running_var"))
        .map(|(_, shape)| shape.iter().product::<usize>())
        .sum()
}

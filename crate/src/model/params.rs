//! Parameter counting and naming: the network's tensors under the authors' state-dict names.

use super::weights::to_authors_name;
use burn::module::Module;
use burn::store::{BurnToPyTorchAdapter, ModuleSnapshot};

/// Every tensor of `module` as `(state-dict name, shape)`, named by `name` from our tensor path
/// (after burn-store's PyTorch adapter), BatchNorm running statistics included, in the module's
/// order.
pub fn shapes_named<M: Module + ModuleSnapshot>(
    module: &M,
    name: impl Fn(&str) -> String,
) -> Vec<(String, Vec<usize>)> {
    module
        .collect(None, Some(Box::new(BurnToPyTorchAdapter)), true)
        .into_iter()
        .map(|t| (name(&t.name), t.shape.to_vec()))
        .collect()
}

/// [`shapes_named`] under the authors' SGRv2 names (a network without its semantic trunk; see
/// `SgrV2::state_dict_shapes` for the whole network).
pub fn state_dict_shapes<M: Module + ModuleSnapshot>(module: &M) -> Vec<(String, Vec<usize>)> {
    shapes_named(module, to_authors_name)
}

/// Parameters: every tensor but BatchNorm's running statistics.
pub fn trainable_params<M: Module + ModuleSnapshot>(module: &M) -> usize {
    state_dict_shapes(module)
        .iter()
        .filter(|(name, _)| !name.ends_with(".running_mean") && !name.ends_with(".running_var"))
        .map(|(_, shape)| shape.iter().product::<usize>())
        .sum()
}

//! The authors' CLIP ResNet-50 trunk against their float32 run
//! (`../shared/reference/parity/sgrv2_b_clip.safetensors`, `README-semantic.md`): from the fixture's
//! camera images, our preprocessing gives `debug.clip.input`, and the trunk with the file's
//! float16 weights gives `debug.clip.stem`, `layer1` ... `layer4` (camera 0) and
//! `layer4_allcams`, each within the README's tolerance; the projection (`downsample_layer_list.0`,
//! loaded with the point network) gives `debug.sem.proj`, and the projected maps resized to the
//! image and read at the fixture's sampled pixels give `output.semantic`. The trunk has 23,527,264
//! parameters, float32 weights load to the same trunk, and a file that does not fit names itself
//! and the tensors.

#![cfg(not(target_arch = "wasm32"))]
#![allow(clippy::unwrap_used, clippy::panic)]

use burn::nn::conv::Conv2dConfig;
use burn::prelude::*;
use burn::tensor::f16;
use safetensors::{Dtype, SafeTensors, tensor::TensorView};
use sgrv2::model::SgrV2Config;
use sgrv2::model::params::trainable_params;
use sgrv2::model::semantic::SemanticEncoder;
use sgrv2::model::semantic::clip_resnet::weights::load_clip_weights;
use sgrv2::model::semantic::clip_resnet::{Bottleneck, ClipResNet};
use sgrv2::model::semantic::resize::bilinear_resize;
use sgrv2::model::tensor_file::{Array, TensorFile, to_array};
use sgrv2::model::weights::load_weights;
use sgrv2::policy::clip_input::clip_input;

const FILE: &str = "sgrv2_b_clip.safetensors";
const CAMERAS: usize = 4;

fn fixture() -> Vec<u8> {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/reference/parity")
        .join(FILE);
    std::fs::read(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()))
}

fn floats(file: &TensorFile<'_>, name: &str) -> Array<f32> {
    file.floats(name, &[]).unwrap().unwrap_or_else(|| panic!("{FILE} has no `{name}`"))
}

/// The four cameras' images as the authors' network receives them (on `[-1, 1]`).
///
/// # Shapes
/// `-> [4, 3, 128, 128]` (front, left shoulder, right shoulder, wrist).
fn camera_images(file: &TensorFile<'_>, device: &Device) -> Tensor<4> {
    let images = floats(file, "input.images"); // [1, 4, 3, 128, 128]
    assert_eq!(images.shape, [1, CAMERAS, 3, 128, 128]);
    Tensor::from_data(TensorData::new(images.values, [CAMERAS, 3, 128, 128]), device)
}

/// The trunk loaded from `bytes`, and the attention-pool entries the loader passed over.
fn the_authors_trunk(bytes: Vec<u8>, device: &Device) -> (ClipResNet, Vec<String>) {
    let mut model = ClipResNet::new(device);
    let report = load_clip_weights(&mut model, bytes, FILE).unwrap();
    assert_eq!(report.applied, 275);
    // The loader reports names without their `semantic_model.` prefix. Of the trunk's 330 stored
    // entries, only the 55 `num_batches_tracked` go unused.
    let (pool, trunk): (Vec<String>, Vec<String>) = report
        .unexpected
        .into_iter()
        .filter(|name| {
            ["conv", "bn", "layer", "attnpool"].iter().any(|head| name.starts_with(head))
        })
        .partition(|name| name.starts_with("attnpool."));
    assert_eq!(trunk.len(), 55, "{trunk:?}");
    assert!(trunk.iter().all(|name| name.ends_with("num_batches_tracked")), "{trunk:?}");
    (model, pool)
}

/// Compares `ours` with the file's `name` within `tolerance`, printing the errors.
fn check(file: &TensorFile<'_>, name: &str, ours: Tensor<4>, tolerance: f32) {
    let theirs = floats(file, name);
    let ours = to_array(ours).unwrap();
    assert_eq!(ours.values.len(), theirs.values.len(), "{name}: {:?}", theirs.shape);
    let error =
        ours.values.iter().zip(&theirs.values).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
    let largest = theirs.values.iter().map(|v| v.abs()).fold(0.0, f32::max);
    println!(
        "{name} {:?}: max abs error {error:.2e} (tolerance {tolerance:.0e}), relative to max |value| \
         {largest:.3} {:.2e}",
        theirs.shape,
        error / largest
    );
    assert!(error <= tolerance, "{name}: max abs error {error:e} > {tolerance:e}");
}

#[test]
fn the_semantic_pipeline_matches_the_authors_stage_by_stage_within_the_readmes_tolerances() {
    let device = Device::flex();
    let bytes = fixture();
    let file = TensorFile::parse(&bytes, FILE).unwrap();
    let (model, pool) = the_authors_trunk(bytes.clone(), &device);
    assert!(pool.is_empty(), "{pool:?}");
    assert_eq!(trainable_params(&model), 23_527_264);

    let input = clip_input(camera_images(&file, &device)); // [4, 3, 256, 256]
    check(&file, "debug.clip.input", input.clone().narrow(0, 0, 1), 3e-6);
    let out = model.forward(input);
    assert_eq!(out.stem_conv.dims(), [CAMERAS, 64, 128, 128]);
    check(&file, "debug.clip.stem", out.stem.narrow(0, 0, 1), 2e-5);
    let [layer1, layer2, layer3, layer4] = out.layers;
    check(&file, "debug.clip.layer1", layer1.narrow(0, 0, 1), 1e-4);
    check(&file, "debug.clip.layer2", layer2.narrow(0, 0, 1), 3e-4);
    check(&file, "debug.clip.layer3", layer3.narrow(0, 0, 1), 8e-4);
    check(&file, "debug.clip.layer4", layer4.clone().narrow(0, 0, 1), 2e-3);
    check(&file, "debug.clip.layer4_allcams", layer4.clone(), 2e-3);

    // README steps 6 and 7, and the flattening and gather of steps 10 and 11.
    let mut network = SgrV2Config::b().with_semantic(SemanticEncoder::Clip).init(&device);
    load_weights(&mut network, bytes.clone(), FILE).unwrap();
    let projected = network.downsample_layer_list[0].forward(layer4); // [4, 128, 8, 8]
    check(&file, "debug.sem.proj", projected.clone(), 1e-3);
    let pixels = 128 * 128;
    let upsampled = to_array(bilinear_resize(projected, 128)).unwrap(); // [4, 128, 128, 128]
    assert_eq!(upsampled.shape, [CAMERAS, 128, 128, 128]);
    let sample = file.ints("input.sample_index").unwrap().unwrap(); // [1, 4096]
    let semantic: Vec<f32> = (0..128)
        .flat_map(|c| {
            let upsampled = &upsampled.values;
            sample.values.iter().map(move |&i| {
                let (camera, pixel) = (i as usize / pixels, i as usize % pixels);
                upsampled[(camera * 128 + c) * pixels + pixel]
            })
        })
        .collect();
    let semantic =
        Tensor::<1>::from_floats(semantic.as_slice(), &device).reshape([1, 128, 1, 4096]);
    check(&file, "output.semantic", semantic, 9e-4);
}

/// The fixture's trunk with every float tensor as float32, and two of CLIP's attention-pool
/// entries (one float16, one float32, as the authors' module holds them).
fn as_float32_with_an_attention_pool(bytes: &[u8]) -> Vec<u8> {
    let file = SafeTensors::deserialize(bytes).unwrap();
    let mut tensors: Vec<(String, Dtype, Vec<usize>, Vec<u8>)> = file
        .tensors()
        .into_iter()
        .filter(|(name, _)| name.starts_with("semantic_model."))
        .map(|(name, view)| match view.dtype() {
            Dtype::F16 => {
                let values = view
                    .data()
                    .chunks_exact(2)
                    .flat_map(|b| f16::from_le_bytes([b[0], b[1]]).to_f32().to_le_bytes());
                (name, Dtype::F32, view.shape().to_vec(), values.collect())
            }
            dtype => (name, dtype, view.shape().to_vec(), view.data().to_vec()),
        })
        .collect();
    tensors.push((
        "semantic_model.attnpool.c_proj.bias".into(),
        Dtype::F16,
        vec![1024],
        vec![0; 2048],
    ));
    tensors.push((
        "semantic_model.attnpool.positional_embedding".into(),
        Dtype::F32,
        vec![50, 2048],
        vec![0; 50 * 2048 * 4],
    ));
    let views = tensors.iter().map(|(name, dtype, shape, data)| {
        (name.clone(), TensorView::new(*dtype, shape.clone(), data).unwrap())
    });
    safetensors::serialize(views, None).unwrap()
}

#[test]
fn float32_weights_load_to_the_same_trunk_and_the_attention_pool_is_ignored() {
    let device = Device::flex();
    let bytes = fixture();
    let (float16, _) = the_authors_trunk(bytes.clone(), &device);
    let (float32, pool) = the_authors_trunk(as_float32_with_an_attention_pool(&bytes), &device);
    assert_eq!(pool.len(), 2, "{pool:?}");
    let images =
        Tensor::<4>::random([1, 3, 64, 64], burn::tensor::Distribution::Normal(0.0, 1.0), &device);
    let [a, b] = [float16, float32]
        .map(|model| to_array(model.forward(images.clone()).layers[3].clone()).unwrap());
    assert_eq!(a, b);
}

#[test]
fn a_file_that_does_not_fit_names_the_file_and_the_tensors() {
    let device = Device::flex();
    // A stem of 16 channels, and a fourth block in `layer4` the file does not have.
    let mut model = ClipResNet::new(&device);
    model.conv1 = Conv2dConfig::new([3, 16], [3, 3]).with_bias(false).init(&device);
    model.layer4.push(Bottleneck::new(2048, 512, 1, &device));
    let error = load_clip_weights(&mut model, fixture(), FILE).unwrap_err().to_string();
    println!("{error}");
    assert!(error.starts_with(FILE), "{error}");
    assert!(
        error.contains(
            "tensor `semantic_model.conv1.weight` has shape [32, 3, 3, 3], the network needs [16, 3, 3, 3]"
        ),
        "{error}"
    );
    for missing in
        ["semantic_model.layer4.3.conv1.weight", "semantic_model.layer4.3.bn3.running_var"]
    {
        assert!(error.contains(missing), "{missing} in {error}");
    }

    let error = load_clip_weights(
        &mut ClipResNet::new(&device),
        b"not safetensors".to_vec(),
        "junk.safetensors",
    )
    .unwrap_err()
    .to_string();
    println!("{error}");
    assert!(error.starts_with("junk.safetensors"), "{error}");
}

//! Parity with the authors' PyTorch modules: the fixtures in `../shared/reference/parity/` hold seeded
//! weights under the authors' state-dict names, one input, every output and the intermediates of every
//! stage. The port must reproduce every index exactly and every float within the README's tolerances.

use burn::prelude::*;
use sgrv2::model::plan::CloudPlan;
use sgrv2::model::semantic::{PixelTaps, SemanticEncoder, pixels_from_flat};
use sgrv2::model::tensor_file::{Array, TensorFile, output_arrays, to_array};
use sgrv2::model::weights::load_weights;
use sgrv2::model::{BatchArrays, NetworkInput, SemanticSource, SgrV2, SgrV2Config, Trace};
use sgrv2::policy::semantic_input::camera_maps;
use sgrv2_tests::repo_root;

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(repo_root().join("../shared/reference/parity").join(name)).unwrap()
}

fn max_diff(a: &Array<f32>, b: &Array<f32>) -> f32 {
    assert_eq!(a.values.len(), b.values.len(), "sizes {:?} vs {:?}", a.shape, b.shape);
    a.values.iter().zip(&b.values).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

/// The semantic branch's input from the fixture's camera images and sampled pixels: the trunk's
/// maps, and the taps of the points' pixels.
fn semantic_maps(model: &SgrV2, file: &TensorFile<'_>, device: &Device) -> (Tensor<4>, PixelTaps) {
    let images = file.floats("input.images", &[]).unwrap().unwrap(); // [B, cameras, 3, H, W]
    let [b, cameras, _, h, w] = images.shape[..] else { panic!("images {:?}", images.shape) };
    let images = Tensor::from_data(TensorData::new(images.values, [b * cameras, 3, h, w]), device);
    let maps = camera_maps(model, images).unwrap();
    let sample = file.ints("input.sample_index").unwrap().unwrap(); // [B, N]
    let pixels = pixels_from_flat(&sample.values, cameras, [h, w]).unwrap();
    let [_, _, mh, mw] = maps.dims();
    (maps, PixelTaps::new(&pixels, b, cameras, [h, w], [mh, mw]).unwrap())
}

struct Run {
    file: Vec<u8>,
    config: SgrV2Config,
}

impl Run {
    fn new(name: &str, config: SgrV2Config) -> Self {
        Self { file: fixture(name), config }
    }

    fn check(&self, tolerances: &[(&str, f32)]) {
        let device = Device::flex();
        let file = TensorFile::parse(&self.file, "fixture").unwrap();
        let get = |n: &str| file.floats(n, &[]).unwrap().unwrap_or_else(|| panic!("no {n}"));
        let xyz = get("input.xyz");
        let rgb = get("input.rgb");
        let proprio = get("input.proprio");
        let semantic = file.floats("input.semantic", &[]).unwrap();
        let mut model = self.config.init(&device);
        let report = load_weights(&mut model, self.file.clone(), "fixture").unwrap();
        assert!(report.applied > 100, "{report:?}");

        // Indices, exactly.
        let points: Vec<[f32; 3]> =
            xyz.values.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
        let plan = CloudPlan::new(&self.config.backbone, &points, true);
        for stage in 1..5 {
            let want = file.ints(&format!("debug.idx.fps.stage{stage}")).unwrap().unwrap();
            let got: Vec<i64> = plan.fps[stage].iter().map(|&i| i64::from(i)).collect();
            assert_eq!(got, want.values, "fps stage {stage}");
            for (block, grouping) in plan.groupings[stage].iter().enumerate() {
                let module = if block == 0 {
                    format!("point_network.encoder.encoder.{stage}.0")
                } else {
                    format!("point_network.encoder.encoder.{stage}.{block}.convs")
                };
                let want = file.ints(&format!("debug.idx.ballquery.{module}")).unwrap().unwrap();
                let got: Vec<i64> = grouping.indices.iter().map(|&i| i64::from(i)).collect();
                assert_eq!(got, want.values, "ball query {module}");
            }
        }
        for j in 0..4 {
            let module = format!("point_network.decoder.decoder.{j}.0");
            let want = file.ints(&format!("debug.idx.three_nn.{module}")).unwrap().unwrap();
            let got: Vec<i64> =
                plan.interpolation_indices[j].iter().flatten().map(|&i| i64::from(i)).collect();
            assert_eq!(got, want.values, "three_nn {module}");
            let want = get(&format!("debug.feat.three_nn_weight.{module}"));
            let got = Array {
                shape: want.shape.clone(),
                values: plan.interpolation_weights[j].iter().flatten().copied().collect(),
            };
            assert!(max_diff(&got, &want) <= 1e-6, "three_nn weights {module}");
        }

        let branch = self.config.semantic_encoder.map(|_| semantic_maps(&model, &file, &device));
        let source = match (&branch, &semantic) {
            (Some((maps, taps)), _) => Some(SemanticSource::Maps(maps.clone(), taps)),
            (None, Some(s)) => Some(SemanticSource::Features(&s.values)),
            (None, None) => None,
        };
        let arrays = BatchArrays {
            semantic: source,
            ..BatchArrays::cloud(&xyz.values, &rgb.values, None, &proprio.values)
        };
        let input = NetworkInput::from_arrays(&self.config, &arrays, &device).unwrap();
        let mut trace = Trace::on();
        let out = model.forward_traced(&input, &mut trace);
        let mut report = Vec::new();
        for (name, tensor) in &trace.entries {
            // Most stages are `debug.feat.*`; the branch's projection is `debug.sem.proj`, and the
            // per-point features it gives the slot are `output.semantic`.
            let found = ["debug.feat.", "debug.", "output."].iter().find_map(|prefix| {
                let key = format!("{prefix}{name}");
                file.floats(&key, &[]).unwrap().map(|want| (key, want))
            });
            if let Some((key, want)) = found {
                report.push((key, max_diff(&to_array(tensor.clone()).unwrap(), &want)));
            }
        }
        for (name, got) in output_arrays(&out).unwrap() {
            let want = get(&format!("output.{name}"));
            report.push((format!("output.{name}"), max_diff(&got, &want)));
        }
        for (name, diff) in &report {
            println!("{name:<48} {diff:.3e}");
        }
        for (prefix, tol) in tolerances {
            for (name, diff) in report.iter().filter(|(n, _)| n.starts_with(prefix)) {
                assert!(diff <= tol, "{name}: {diff:.3e} > {tol:.1e}");
            }
        }
    }
}

#[test]
fn s_without_semantic() {
    Run::new("sgrv2_s_nosem.safetensors", SgrV2Config::s()).check(&[
        ("output.translation", 4e-6),
        ("output.rotation_probs", 2e-6),
        ("output.gripper_probs", 4e-6),
        ("output.collision_probs", 5e-6),
        ("output.point_targets", 3e-5),
        ("output.point_weights", 2e-6),
    ]);
}

#[test]
fn b_without_semantic() {
    Run::new("sgrv2_b_nosem.safetensors", SgrV2Config::b()).check(&[
        ("output.translation", 2e-5),
        ("output.rotation_probs", 6e-6),
        ("output.gripper_probs", 8e-6),
        ("output.collision_probs", 8e-6),
        ("output.point_targets", 3e-4),
        ("output.point_weights", 2e-6),
    ]);
}

#[test]
fn b_with_semantic_features() {
    Run::new("sgrv2_b_semfeat.safetensors", SgrV2Config::b().with_semantic_features()).check(&[
        ("output.translation", 2e-5),
        ("output.rotation_probs", 9e-6),
        ("output.gripper_probs", 7e-6),
        ("output.collision_probs", 3e-6),
        ("output.point_targets", 2e-4),
        ("output.point_weights", 2e-6),
        ("debug.feat.sem", 0.0),
    ]);
}

#[test]
fn b_with_the_clip_branch() {
    // Every output and every stage the fixture stores, at the "tol" column of
    // `README-semantic.md` (the whole pipeline from the camera images, CLIP included). Stage 0
    // comes before the fusion and has no row; it gets stage 1's.
    let config = SgrV2Config::b().with_semantic(SemanticEncoder::Clip);
    Run::new("sgrv2_b_clip.safetensors", config).check(&[
        ("output.translation", 6e-5),
        ("output.rotation_probs", 6e-5),
        ("output.gripper_probs", 1e-4),
        ("output.collision_probs", 2e-5),
        ("output.point_targets", 3e-3),
        ("output.point_weights", 3e-5),
        ("output.semantic", 9e-4),
        ("debug.sem.proj", 1e-3),
        ("debug.feat.rgb_emb", 2e-6),
        ("debug.feat.proprio_emb", 2e-6),
        ("debug.feat.enc.stage0.f", 6e-5),
        ("debug.feat.enc.stage1.f", 6e-5),
        ("debug.feat.enc.stage2.f", 3e-4),
        ("debug.feat.sem.stage", 8e-4),
        ("debug.feat.enc.stage3.in", 8e-4),
        ("debug.feat.enc.stage3.f", 2e-3),
        ("debug.feat.enc.stage4.f", 5e-3),
        ("debug.feat.dec.fp", 7e-3),
        ("debug.feat.decoder_out", 7e-3),
        ("debug.feat.head_out", 2e-2),
        ("debug.feat.trans_stem", 2e-2),
        ("debug.feat.rgc_stem", 2e-2),
    ]);
}

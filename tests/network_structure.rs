//! The network's tensors against the authors': every state-dict name and shape of
//! `../shared/reference/state-dict-keys/`, and the trainable parameter counts of the spec.

use burn::prelude::*;
use sgrv2::model::SgrV2Config;
use sgrv2::model::semantic::SemanticEncoder;
use sgrv2_tests::repo_root;

/// `(name, shape)` of every tensor in a reference list, without `num_batches_tracked` and without
/// CLIP's attention pool (`semantic_model.attnpool.*`), which the semantic branch never runs.
fn reference(file: &str) -> Vec<(String, Vec<usize>)> {
    let path = repo_root().join("../shared/reference/state-dict-keys").join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|line| {
            let mut cols = line.split('\t');
            let name = cols.next().unwrap().to_string();
            let shape = cols.next().unwrap().trim_matches(['[', ']']);
            let shape = shape.split(',').filter_map(|d| d.trim().parse().ok()).collect();
            (name, shape)
        })
        .filter(|(n, _)| {
            !n.ends_with("num_batches_tracked") && !n.starts_with("semantic_model.attnpool.")
        })
        .collect()
}

fn ours(config: &SgrV2Config) -> Vec<(String, Vec<usize>)> {
    let model = config.init(&Device::flex());
    let mut v = model.state_dict_shapes();
    v.sort();
    v
}

fn check(config: SgrV2Config, file: &str) {
    let mut want = reference(file);
    want.sort();
    let got = ours(&config);
    let missing: Vec<_> = want.iter().filter(|w| !got.contains(w)).collect();
    let extra: Vec<_> = got.iter().filter(|g| !want.contains(g)).collect();
    assert!(missing.is_empty() && extra.is_empty(), "{file}: missing {missing:?}\nextra {extra:?}");
}

#[test]
fn s_without_semantic_matches_the_authors_state_dict() {
    check(SgrV2Config::s(), "sgrv2_s_nosem.txt");
}

#[test]
fn s_with_semantic_matches_the_authors_state_dict() {
    check(SgrV2Config::s().with_semantic(SemanticEncoder::Clip), "sgrv2_s_sem.txt");
}

#[test]
fn xl_without_semantic_matches_the_authors_state_dict() {
    check(SgrV2Config::xl(), "sgrv2_xl_nosem.txt");
}

#[test]
fn xl_with_semantic_matches_the_authors_state_dict() {
    check(SgrV2Config::xl().with_semantic(SemanticEncoder::Clip), "sgrv2_xl_sem.txt");
}

#[test]
fn trainable_parameter_counts_match_the_spec() {
    let device = Device::flex();
    assert_eq!(SgrV2Config::xl().init(&device).trainable_params(), 42_245_315);
    assert_eq!(SgrV2Config::s().init(&device).trainable_params(), 1_453_507);
    let xl_clip = SgrV2Config::xl().with_semantic(SemanticEncoder::Clip).init(&device);
    assert_eq!(xl_clip.trainable_params(), 42_900_931);
    assert_eq!(xl_clip.frozen_params(), 23_527_264);
    assert_eq!(SgrV2Config::b().init(&device).trainable_params(), 4_489_123);
    // The parity fixture's B-semfeat network (4,521,891) leaves out the 2048 -> 128 projection.
    let projection = 2048 * 128 + 128;
    assert_eq!(
        SgrV2Config::b().with_semantic(SemanticEncoder::Clip).init(&device).trainable_params(),
        4_521_891 + projection
    );
    // State-dict tensors (with num_batches_tracked, as the spec counts them): 388 and 150.
    let bn = |c: &SgrV2Config| {
        c.init(&device)
            .state_dict_shapes()
            .iter()
            .filter(|(n, _)| n.ends_with("running_var"))
            .count()
    };
    let tensors = |c: &SgrV2Config| c.init(&device).state_dict_shapes().len() + bn(c);
    assert_eq!(tensors(&SgrV2Config::xl()), 388);
    assert_eq!(tensors(&SgrV2Config::s()), 150);
}

//! SOM, NG, MNG, MSOM, γ-SOM through the framework: paper presets parse and are the
//! models' defaults, checkpoints resume bit-identically (including the pending
//! SOM-family update), unknown preset keys are rejected by name.

use crate::support;
use sonnplan::sonn::preset::Preset;
use sonnplan::sonn::trainer::{train, TrainOptions};
use sonnplan::sonn::ModelKind;

const MINE: [ModelKind; 5] = [
    ModelKind::Som,
    ModelKind::Ng,
    ModelKind::Mng,
    ModelKind::Msom,
    ModelKind::GammaSom,
];

/// The paper preset with a small map, so the test data can initialise it.
fn small(kind: ModelKind) -> Preset {
    let mut p = Preset::paper(kind).unwrap();
    match kind {
        ModelKind::Ng | ModelKind::Mng => {
            p.params.insert("n_neurons".into(), 60.into());
            p.params.insert("chl".into(), true.into());
        }
        _ => {
            p.params.insert("rows".into(), 6.into());
            p.params.insert("cols".into(), 9.into());
        }
    }
    p
}

#[test]
fn paper_presets_parse_and_match_the_defaults() {
    use sonnplan::sonn::{gamma_som, mng, msom, ng, som};
    fn same<P: serde::de::DeserializeOwned + PartialEq + std::fmt::Debug>(k: ModelKind, d: P) {
        let p = Preset::paper(k).unwrap();
        assert_eq!(p.train.runs, 4, "{k}: R = 4");
        let parsed: P = P::deserialize(toml::Value::Table(p.params)).unwrap();
        assert_eq!(parsed, d, "{k}: preset = Default");
    }
    same(ModelKind::Som, som::SomParams::default());
    same(ModelKind::Ng, ng::NgParams::default());
    same(ModelKind::Mng, mng::MngParams::default());
    same(ModelKind::Msom, msom::MsomParams::default());
    same(ModelKind::GammaSom, gamma_som::GammaSomParams::default());
}

#[test]
fn unknown_keys_are_named() {
    for k in MINE {
        let mut p = Preset::paper(k).unwrap();
        p.params.insert("sigma_zero".into(), 1.0.into());
        let text = format!(
            "[model]\nkind = \"{k}\"\n[params]\n{}",
            toml::to_string(&p.params).unwrap()
        );
        let e = Preset::parse(&text, "t").unwrap_err().to_string();
        assert!(e.contains("sigma_zero"), "{k}: {e}");
    }
}

#[test]
fn resume_is_bit_identical() {
    let data = support::synthetic(12, 20, 5); // N = 240
    for k in MINE {
        let p = small(k);
        let (straight, resumed) = support::straight_and_resumed(&data, &p, 2, 250, 480);
        assert_eq!(resumed.model().steps(), 480);
        assert_eq!(resumed.model().graph(), straight.model().graph(), "{k}");
        let a = support::checkpoint(&data, straight).to_bytes().unwrap();
        let b = support::checkpoint(&data, resumed).to_bytes().unwrap();
        assert!(a == b, "{k}: resumed state differs from straight training");
    }
}

#[test]
fn models_report_kind_dof_and_bmu_distance() {
    let data = support::synthetic(6, 20, 9);
    for k in MINE {
        let mut m = support::build_model(&data, &small(k), 1);
        assert_eq!(m.kind(), k);
        assert_eq!(m.model().dof(), 6);
        assert_eq!(m.model().last_bmu_distance(), None);
        train(m.model_mut(), &data, 1, &TrainOptions::default()).unwrap();
        let d = m.model().last_bmu_distance().unwrap();
        assert!(d.is_finite() && d >= 0.0);
        let edges = m.model().graph().n_edges();
        match k {
            ModelKind::Ng | ModelKind::Mng => assert!(m.model().no_edges_reason().is_none()),
            _ => assert_eq!(edges, 6 * 8 + 9 * 5),
        }
    }
}

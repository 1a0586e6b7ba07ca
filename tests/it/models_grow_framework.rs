//! MGNG, γ-GNG and SGNG in the shared framework: paper presets, checkpoints, bad params.

use crate::support;
use sonnplan::sonn::gamma_gng::GammaGngParams;
use sonnplan::sonn::mgng::MgngParams;
use sonnplan::sonn::preset::{Preset, PresetError};
use sonnplan::sonn::sgng::SgngParams;
use sonnplan::sonn::ModelKind;

const KINDS: [ModelKind; 3] = [ModelKind::Mgng, ModelKind::GammaGng, ModelKind::Sgng];

#[test]
fn paper_presets_are_the_param_defaults() {
    let p = Preset::paper(ModelKind::Mgng).unwrap();
    assert_eq!(p.train.runs, 4);
    let parsed: MgngParams = p.params.clone().try_into().unwrap();
    assert_eq!(parsed, MgngParams::default());
    let p = Preset::paper(ModelKind::GammaGng).unwrap();
    let parsed: GammaGngParams = p.params.clone().try_into().unwrap();
    assert_eq!(parsed, GammaGngParams::default());
    assert_eq!(parsed.depth, 3);
    let p = Preset::paper(ModelKind::Sgng).unwrap();
    let parsed: SgngParams = p.params.clone().try_into().unwrap();
    assert_eq!(parsed, SgngParams::default());
}

#[test]
fn unknown_and_out_of_range_keys_are_named() {
    for kind in KINDS {
        let text = format!("[model]\nkind = \"{kind}\"\n[params]\nlamda = 20\n");
        let e = Preset::parse(&text, "x").unwrap_err();
        assert!(matches!(e, PresetError::Params { .. }), "{e}");
        assert!(e.to_string().contains("lamda"), "{e}");
        let text = format!("[model]\nkind = \"{kind}\"\n[params]\neta_n = 2.0\n");
        let e = Preset::parse(&text, "x").unwrap_err();
        assert!(e.to_string().contains("eta_n"), "{e}");
    }
}

#[test]
fn old_entropy_keys_are_refused_with_the_new_key() {
    for (kind, line, new) in [
        ("msom", "entropy_window = 5", "entropy_alpha.window"),
        ("mng", "entropy_gain = 0.2", "entropy_alpha.gain"),
        ("gamma-som", "alpha_max = 0.4", "entropy_alpha.alpha_max"),
        (
            "mgng",
            "entropy_alpha = { mu = 0.5 }",
            "entropy_alpha.momentum",
        ),
        (
            "gamma-gng",
            "entropy_alpha = { kappa = 0.2 }",
            "entropy_alpha.gain",
        ),
    ] {
        let text = format!("[model]\nkind = \"{kind}\"\n[params]\n{line}\n");
        let e = Preset::parse(&text, "old.toml").unwrap_err().to_string();
        assert!(
            e.contains(new) && e.contains("no longer read"),
            "{kind}: {e}"
        );
    }
    // The one form works for every context model, and `true` means the defaults.
    for kind in ["msom", "mng", "gamma-som", "mgng", "gamma-gng"] {
        for line in [
            "entropy_alpha = true",
            "entropy_alpha = { window = 9, momentum = 0.5 }",
        ] {
            let text = format!("[model]\nkind = \"{kind}\"\n[params]\n{line}\n");
            assert!(Preset::parse(&text, "new.toml").is_ok(), "{kind}: {line}");
        }
    }
}

#[test]
fn resume_is_bit_identical() {
    let data = support::synthetic(30, 20, 3); // N = 600
    for kind in KINDS {
        let preset = Preset::paper(kind).unwrap();
        let (straight, resumed) = support::straight_and_resumed(&data, &preset, 0, 500, 1100);
        assert_eq!(resumed.model().steps(), 1100);
        assert_eq!(resumed.kind(), kind);
        let a = support::checkpoint(&data, straight).to_bytes().unwrap();
        let b = support::checkpoint(&data, resumed).to_bytes().unwrap();
        assert!(
            a == b,
            "{kind}: resumed state differs from straight training"
        );
    }
}

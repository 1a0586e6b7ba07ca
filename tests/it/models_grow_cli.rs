//! MGNG, γ-GNG and SGNG end to end through the binary: `train --model X` without
//! `--preset` (the paper preset), `eval` with the same JSON fields as GNG, `plot network`.

use crate::support;

#[test]
fn train_eval_plot_with_paper_presets() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("d.csv");
    sonnplan::data::write_csv(&csv, &support::synthetic(20, 15, 6)).unwrap();
    let csv = csv.to_str().unwrap();
    // GNG's eval keys are the reference.
    let gck = dir.path().join("gng.ckpt");
    let gck = gck.to_str().unwrap();
    let (ok, out, err) = support::output(&[
        "train", "--model", "gng", "--data", csv, "--out", gck, "--quiet", "--runs", "1",
    ]);
    assert!(ok, "{out}{err}");
    let eval = |ck: &str| support::eval_json(ck, csv, "10");
    let gv = eval(gck);
    let gkeys: Vec<&String> = gv.as_object().unwrap().keys().collect();
    for kind in ["mgng", "gamma-gng", "sgng"] {
        let ck = dir.path().join(format!("{kind}.ckpt"));
        let ck = ck.to_str().unwrap();
        let (ok, out, err) = support::output(&[
            "train", "--model", kind, "--data", csv, "--out", ck, "--quiet", "--runs", "1",
        ]);
        assert!(ok, "{kind}: {out}{err}");
        // 300 samples, λ = 20 → 15 insertions (SGNG: two nodes each, from 4 nodes).
        let v = eval(ck);
        let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
        assert_eq!(keys, gkeys, "{kind}: eval JSON fields differ from GNG's");
        assert_eq!(v["model"], kind);
        let n = v["neurons"].as_u64().unwrap() + v["deleted_neurons"].as_u64().unwrap();
        let expect = if kind == "sgng" { 4 + 2 * 15 } else { 4 + 15 };
        assert_eq!(n, expect, "{kind}: neurons + deleted");
        let png = dir.path().join(format!("{kind}.png"));
        let (ok, out, err) = support::output(&[
            "plot",
            "network",
            "--model-file",
            ck,
            "--data",
            csv,
            "--joints",
            "0,1,2",
            "--out",
            png.to_str().unwrap(),
        ]);
        assert!(ok, "{kind}: {out}{err}");
        assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    }
}

//! End to end through the binary: train (stop + resume), eval JSON, and clear errors.

use crate::support;

#[test]
fn train_resume_eval() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("d.csv");
    sonnplan::data::write_csv(&csv, &support::synthetic(30, 20, 4)).unwrap();
    let (csv, ck) = (csv.to_str().unwrap(), dir.path().join("g.ckpt"));
    let ck = ck.to_str().unwrap();
    let preset = "configs/presets/gng-1.4.toml";
    // Stop half-way, resume to the end: same state as one go.
    let (ok, out, err) = support::output(&[
        "train",
        "--model",
        "gng",
        "--preset",
        preset,
        "--data",
        csv,
        "--out",
        ck,
        "--stop-at",
        "300",
        "--quiet",
    ]);
    assert!(ok, "{out}{err}");
    assert!(out.contains("not finished"), "{out}");
    let (ok, out, err) = support::output(&[
        "train", "--model", "gng", "--preset", preset, "--data", csv, "--out", ck, "--resume", ck,
        "--quiet", "--reduce",
    ]);
    assert!(ok, "{out}{err}");
    assert!(
        out.contains("steps 300..600 of 600") && out.contains("reduction"),
        "{out}"
    );
    let one = dir.path().join("one.ckpt");
    let (ok, _, err) = support::output(&[
        "train",
        "--model",
        "gng",
        "--preset",
        preset,
        "--data",
        csv,
        "--out",
        one.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(ok, "{err}");
    assert_eq!(std::fs::read(ck).unwrap(), std::fs::read(&one).unwrap());

    let v = support::eval_json(ck, csv, "20");
    for k in [
        "model",
        "neurons",
        "edges",
        "edges_reduced",
        "qe",
        "cm",
        "cm_reduced",
        "te",
        "components",
        "unreachable_pairs",
    ] {
        assert!(!v[k].is_null(), "missing {k}: {out}");
    }
    for k in [
        "success_rate",
        "resolution_median",
        "length_median",
        "max_jump_deg_median",
        "detour_median",
    ] {
        assert!(!v["paths"][k].is_null(), "missing paths.{k}: {out}");
    }
    assert_eq!(v["model"], "gng");
    assert_eq!(
        v["neurons"].as_u64().unwrap(),
        4 + 600 / 20 - v["deleted_neurons"].as_u64().unwrap()
    );

    // Errors: wrong model for the checkpoint, other data on resume, bad preset key.
    let (ok, _, err) = support::output(&[
        "train", "--model", "som", "--preset", preset, "--data", csv, "--out", ck,
    ]);
    assert!(!ok && err.contains("gng"), "{err}");
    let other = dir.path().join("o.csv");
    sonnplan::data::write_csv(&other, &support::synthetic(3, 20, 5)).unwrap();
    let (ok, _, err) = support::output(&[
        "train",
        "--model",
        "gng",
        "--data",
        other.to_str().unwrap(),
        "--out",
        ck,
        "--resume",
        ck,
    ]);
    assert!(!ok && err.contains("other data"), "{err}");
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        std::fs::read_to_string(preset)
            .unwrap()
            .replace("blocked", "blocks"),
    )
    .unwrap();
    let (ok, _, err) = support::output(&[
        "train",
        "--model",
        "gng",
        "--preset",
        bad.to_str().unwrap(),
        "--data",
        csv,
        "--out",
        ck,
    ]);
    assert!(!ok && err.contains("blocks"), "{err}");
}

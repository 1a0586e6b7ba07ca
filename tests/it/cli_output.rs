//! What the binary writes: nothing but its output on a closed pipe, no path of
//! the exporting machine in a graph's meta JSON, and no reduced edge count for
//! the SOM family in `eval`.

use std::os::unix::process::ExitStatusExt as _;
use std::process::Stdio;

use crate::support::{output as run, sonnplan as bin};

use sonnplan::graph::file::{fingerprint, GraphFile};

/// Trains `model` with `preset` on a small synthetic data set into `dir/NAME.ckpt`.
fn train(dir: &std::path::Path, model: &str, preset: &str) -> (String, String) {
    let csv = dir.join("d.csv");
    sonnplan::data::write_csv(&csv, &crate::support::synthetic(30, 20, 4)).unwrap();
    let ck = dir.join(format!("{model}.ckpt"));
    let (csv, ck) = (
        csv.to_str().unwrap().to_string(),
        ck.to_str().unwrap().to_string(),
    );
    let (ok, out, err) = run(&[
        "train", "--model", model, "--preset", preset, "--data", &csv, "--out", &ck, "--quiet",
    ]);
    assert!(ok, "{out}{err}");
    (csv, ck)
}

#[test]
fn a_closed_pipe_ends_every_command_quietly() {
    let file = "tests/data/v1-small.sonn";
    for args in [
        &["inspect", "--json", file][..],
        &["inspect", file],
        &["verify", file],
        &["--help"],
    ] {
        // The reader is gone before the command starts: its first write fails.
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let o = bin()
            .args(args)
            .stdout(writer)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            o.status.success() || o.status.signal() == Some(libc::SIGPIPE),
            "{args:?}: {:?} {err}",
            o.status
        );
    }
}

#[test]
fn exported_meta_names_the_checkpoint_not_its_path() {
    let dir = tempfile::tempdir().unwrap();
    let (_, ck) = train(dir.path(), "gng", "configs/presets/gng-1.4.toml");
    let out = dir.path().join("g.sonn");
    let (ok, o, err) = run(&[
        "export",
        "--model-file",
        &ck,
        "--out",
        out.to_str().unwrap(),
        "--reduce",
    ]);
    assert!(ok, "{o}{err}");
    let f = GraphFile::open(&out).unwrap();
    let meta = f.meta_json().unwrap();
    let dir_s = dir.path().to_str().unwrap();
    assert!(!meta.contains(dir_s), "the meta holds a local path: {meta}");
    let v: serde_json::Value = serde_json::from_str(meta).unwrap();
    assert_eq!(v["checkpoint"], "gng.ckpt", "{meta}");
    let want: String = fingerprint(&std::fs::read(&ck).unwrap())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(v["checkpoint_digest"], want.as_str(), "{meta}");
}

#[test]
fn eval_reports_no_reduced_edges_for_a_som() {
    let dir = tempfile::tempdir().unwrap();
    // A 4×4 lattice: the paper preset's 100×100 would take minutes.
    let preset = dir.path().join("som.toml");
    let text = std::fs::read_to_string("configs/presets/som-paper.toml")
        .unwrap()
        .replace("rows = 100", "rows = 4")
        .replace("cols = 100", "cols = 4")
        .replace("runs = 4", "runs = 1");
    std::fs::write(&preset, text).unwrap();
    let (csv, ck) = train(dir.path(), "som", preset.to_str().unwrap());
    let (ok, out, err) = run(&[
        "eval",
        "--model-file",
        &ck,
        "--data",
        &csv,
        "--queries",
        "5",
        "--no-cm",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["model"], "som");
    assert_eq!(v["edges"], 24, "a 4×4 lattice has 24 edges: {out}");
    assert!(v["edges_reduced"].is_null(), "{out}");
}

//! Publishing: permissions, atomic replacement under a live mapping, no temp
//! files left behind, and the checked-in version-1 file.

use std::os::unix::fs::PermissionsExt;

use crate::support::graph_file::{synth_graph, TestArm};
use sonnplan::graph::file::{GraphFile, GraphMeta, WriteError};
use sonnplan::plan::export::{build_image, write_graph, WriteOptions};

fn meta(version: u64) -> GraphMeta {
    GraphMeta {
        model_kind: "gng".into(),
        graph_version: version,
        ..GraphMeta::default()
    }
}

#[test]
fn written_file_is_owner_only_by_default() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("g.sonn");
    write_graph(
        &p,
        &synth_graph(50, 2, 1),
        &meta(1),
        &TestArm,
        &WriteOptions::default(),
    )
    .unwrap();
    let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600);
}

#[test]
fn mode_is_configurable() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("g.sonn");
    let opts = WriteOptions {
        mode: 0o644,
        ..WriteOptions::default()
    };
    write_graph(&p, &synth_graph(50, 2, 1), &meta(1), &TestArm, &opts).unwrap();
    let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o644);
}

#[test]
fn replacing_a_published_file_keeps_old_mappings_intact() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("g.sonn");
    let g1 = synth_graph(60, 2, 1);
    let g2 = synth_graph(90, 2, 2);
    write_graph(&p, &g1, &meta(1), &TestArm, &WriteOptions::default()).unwrap();
    let old = GraphFile::open(&p).unwrap();
    write_graph(&p, &g2, &meta(2), &TestArm, &WriteOptions::default()).unwrap();
    let new = GraphFile::open(&p).unwrap();
    // The old mapping still reads the old inode, completely.
    assert_eq!(old.graph_version(), 1);
    assert_eq!(old.n_neurons(), 60);
    assert_eq!(old.weights().len(), 60 * 6);
    assert_eq!(new.graph_version(), 2);
    assert_eq!(new.n_neurons(), 90);
    // Only the published file remains: no temporary files.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("g.sonn")]);
}

#[test]
fn failed_write_leaves_the_old_file_and_no_temp() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("g.sonn");
    write_graph(
        &p,
        &synth_graph(40, 2, 1),
        &meta(1),
        &TestArm,
        &WriteOptions::default(),
    )
    .unwrap();
    // A graph with the wrong dof fails before any I/O.
    let g7 = sonnplan::graph::Graph::new(7, vec![0.0; 14], vec![[0, 1]]).unwrap();
    let e = write_graph(&p, &g7, &meta(2), &TestArm, &WriteOptions::default()).unwrap_err();
    assert!(matches!(e, WriteError::DofMismatch { graph: 7, robot: 6 }));
    // Into a missing directory: an I/O error naming the path.
    let e = write_graph(
        &dir.path().join("missing/g.sonn"),
        &synth_graph(40, 2, 1),
        &meta(2),
        &TestArm,
        &WriteOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, WriteError::Io { .. }), "{e}");
    assert_eq!(GraphFile::open(&p).unwrap().graph_version(), 1);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn non_finite_weights_are_refused_at_write() {
    let g =
        sonnplan::graph::Graph::new(6, vec![0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0], vec![]).unwrap();
    let e = build_image(&g, &meta(1), &TestArm, &WriteOptions::default()).unwrap_err();
    assert!(matches!(e, WriteError::NonFiniteWeight { neuron: 0 }));
}

/// The checked-in `tests/data/v1-small.sonn` (format version 1): regenerate with
/// `SONNPLAN_REGEN_TESTDATA=1 cargo test --test it graph_file_publish::` only when
/// deliberately changing the v1 writer (which should not happen: bump the version).
const V1: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/v1-small.sonn");

fn v1_graph() -> (sonnplan::graph::Graph, GraphMeta) {
    let meta = GraphMeta {
        model_kind: "gng".into(),
        params_digest: sonnplan::graph::file::fingerprint(b"v1-small params"),
        data_digest: sonnplan::graph::file::fingerprint(b"v1-small data"),
        graph_version: 1,
        reduced: true,
        created_unix_ms: Some(1_765_584_000_000),
        meta_json: Some(r#"{"note":"v1 upgrade-test fixture"}"#.into()),
    };
    (synth_graph(40, 2, 2026), meta)
}

#[test]
fn reads_the_released_v1_file() {
    let (g, meta) = v1_graph();
    if std::env::var_os("SONNPLAN_REGEN_TESTDATA").is_some() {
        let (img, _) = build_image(&g, &meta, &TestArm, &WriteOptions::default()).unwrap();
        std::fs::write(V1, img).unwrap();
    }
    let f = GraphFile::open(V1).expect("this build must read format v1");
    assert_eq!(f.header().version, 1);
    assert_eq!(f.n_neurons(), 40);
    assert_eq!(f.n_edges(), g.n_edges());
    assert_eq!(f.graph_version(), 1);
    assert_eq!(f.model_kind(), "gng");
    assert!(f.reduced());
    assert_eq!(f.header().created_unix_ms, 1_765_584_000_000);
    assert_eq!(f.header().data_digest, meta.data_digest);
    assert_eq!(f.meta_json(), meta.meta_json.as_deref());
    let w: Vec<f32> = g.weights().iter().map(|&v| v as f32).collect();
    assert_eq!(f.weights(), &w[..]);
    assert_eq!(f.edges(), g.edges());
    // While this build writes v1, it must write exactly the released bytes:
    // a layout change without a version bump fails here.
    if sonnplan::graph::file::FORMAT_VERSION == 1 {
        let (img, _) = build_image(&g, &meta, &TestArm, &WriteOptions::default()).unwrap();
        assert!(
            img == std::fs::read(V1).unwrap(),
            "v1 layout changed without a version bump"
        );
    }
}

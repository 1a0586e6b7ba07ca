//! Write → open → the same graph: weights (f32 of the f64), edges, CSR, nearest
//! neighbours equal to brute force, sweep bounds that contain the sampled sweep.

use crate::support;
use crate::support::graph_file::{queries, synth_graph, TestArm};
use sonnplan::graph::file::{GraphFile, GraphMeta, ReadOptions};
use sonnplan::plan::export::{point_segment_distance, write_graph, ToolFk, WriteOptions};
use sonnplan::plan::GraphView;

fn meta() -> GraphMeta {
    GraphMeta {
        model_kind: "gng".into(),
        params_digest: sonnplan::graph::file::fingerprint(b"params"),
        data_digest: sonnplan::graph::file::fingerprint(b"data"),
        graph_version: 7,
        reduced: true,
        created_unix_ms: Some(1_700_000_000_000),
        meta_json: Some(r#"{"model":"gng"}"#.into()),
    }
}

#[test]
fn round_trip_preserves_graph() {
    let g = synth_graph(300, 2, 1);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.sonn");
    let rep = write_graph(&path, &g, &meta(), &TestArm, &WriteOptions::default()).unwrap();
    assert_eq!(rep.n_neurons, 300);
    let f = GraphFile::open_with(
        &path,
        ReadOptions {
            expect_dof: Some(6),
        },
    )
    .unwrap();
    assert_eq!(f.file_len() as u64, rep.bytes);
    assert_eq!(f.dof(), 6);
    assert_eq!(f.n_neurons(), g.n_neurons());
    assert_eq!(f.n_edges(), g.n_edges());
    assert_eq!(f.graph_version(), 7);
    assert_eq!(f.model_kind(), "gng");
    assert!(f.reduced());
    assert_eq!(f.header().created_unix_ms, 1_700_000_000_000);
    assert_eq!(f.meta_json(), Some(r#"{"model":"gng"}"#));
    let w32: Vec<f32> = g.weights().iter().map(|&v| v as f32).collect();
    assert_eq!(f.weights(), &w32[..]);
    assert_eq!(f.edges(), g.edges());
    let csr = g.csr();
    assert_eq!(f.offsets(), &csr.offsets[..]);
    let v = f.view();
    for i in 0..g.n_neurons() {
        assert_eq!(GraphView::neighbors(&v, i), csr.neighbors(i));
        for (&j, &e) in v.neighbors_of(i).iter().zip(v.edge_ids_of(i)) {
            assert_eq!(
                f.edges()[e as usize],
                [(i as u32).min(j), (i as u32).max(j)]
            );
        }
        for k in 0..6 {
            assert_eq!(GraphView::weight(&v, i, k), g.weight(i)[k] as f32 as f64);
        }
    }
    assert_eq!(v.edge_id(0, 0), None);
    assert_eq!(v.edge_id(u32::MAX, 0), None);
    for (e, &[a, b]) in g.edges().iter().enumerate() {
        let want = sonnplan::sonn::distance::chebyshev(g.weight(a as usize), g.weight(b as usize));
        assert_eq!(f.edge_lengths()[e], want as f32);
    }
}

#[test]
fn nearest_matches_brute_force() {
    let g = synth_graph(400, 2, 2);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.sonn");
    write_graph(&path, &g, &meta(), &TestArm, &WriteOptions::default()).unwrap();
    let f = GraphFile::open(&path).unwrap();
    let mut qs = queries(500, 3);
    // Queries near neurons (where competitors sit across split planes) and exactly at them.
    let mut rng = support::graph_file::Lcg(31);
    for _ in 0..2000 {
        let i = rng.below(400);
        let scale = [0.01, 0.05, 0.2][rng.below(3)];
        qs.push(std::array::from_fn(|k| {
            f.weight_f32(i)[k] as f64 + (rng.next_f64() - 0.5) * scale
        }));
    }
    // Queries exactly at neurons must find those neurons.
    for i in [0usize, 17, 399] {
        qs.push(std::array::from_fn(|k| f.weight_f32(i)[k] as f64));
    }
    let v = f.view();
    for q in &qs {
        let brute = v.nearest_brute(q);
        assert_eq!(v.nearest_neuron(q), brute, "query {q:?}");
        assert_eq!(GraphView::nearest(&v, q), brute);
        assert_eq!(v.nearest_within(q, brute.1 * (1.0 + 1e-12)), Some(brute));
        if brute.1 > 0.0 {
            assert_eq!(v.nearest_within(q, brute.1 * 0.999), None);
        }
    }
    for i in [0usize, 17, 399] {
        let q: Vec<f64> = f.weight_f32(i).iter().map(|&v| v as f64).collect();
        assert_eq!(GraphView::nearest(&v, &q), (i, 0.0));
    }
}

#[test]
fn sweep_bounds_contain_the_densely_sampled_sweep() {
    let g = synth_graph(200, 2, 4);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.sonn");
    write_graph(&path, &g, &meta(), &TestArm, &WriteOptions::default()).unwrap();
    let f = GraphFile::open(&path).unwrap();
    let arm = TestArm;
    for (e, &[a, b]) in f.edges().iter().enumerate() {
        let s = f.edge_sweep(e);
        let pa = s.a.map(|v| v as f64);
        let pb = s.b.map(|v| v as f64);
        let (qa, qb) = (g.weight(a as usize), g.weight(b as usize));
        for k in 0..=200 {
            let t = k as f64 / 200.0;
            let q: Vec<f64> = qa.iter().zip(qb).map(|(x, y)| x + t * (y - x)).collect();
            let (p, r) = arm.tool_ball(&q);
            let need = point_segment_distance(p, pa, pb) + r;
            assert!(
                need <= s.radius as f64,
                "edge {e}: sweep needs {need}, bound {}",
                s.radius
            );
        }
    }
    for i in 0..f.n_neurons() {
        let (p, r) = arm.tool_ball(g.weight(i));
        let t = f.tool_ball(i);
        assert!((t.p[0] as f64 - p[0]).abs() < 1e-6 && (t.p[2] as f64 - p[2]).abs() < 1e-6);
        assert!(t.radius as f64 >= r);
    }
}

#[test]
fn from_bytes_reads_the_same_image() {
    let g = synth_graph(100, 2, 5);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.sonn");
    write_graph(&path, &g, &meta(), &TestArm, &WriteOptions::default()).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let a = GraphFile::open(&path).unwrap();
    let b = GraphFile::from_bytes(&bytes, ReadOptions::default()).unwrap();
    assert_eq!(a.weights(), b.weights());
    assert_eq!(a.edge_sweeps(), b.edge_sweeps());
    assert!(b.path().is_none());
}

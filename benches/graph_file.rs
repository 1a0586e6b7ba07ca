//! `.sonn` figures: open + validate a 10k-neuron GNG-sized file, nearest
//! neighbour through the flat kd-tree vs brute force, and planning on the
//! mapped file (through its `FileView`) vs the in-memory graph.
//!
//! Run: `cargo bench --bench graph_file`. Results go in `docs/graph-format.md`.

#[path = "../tests/it/support/graph_file.rs"]
mod graph_file_common;

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use graph_file_common::{synth_graph, Lcg, TestArm};
use sonnplan::graph::file::{GraphFile, GraphMeta};
use sonnplan::graph::Graph;
use sonnplan::plan::export::{write_graph, WriteOptions};
use sonnplan::plan::wavefront::Wavefront;
use sonnplan::plan::{GraphView, IndexedGraph};

const N: usize = 10_000;

struct Fixture {
    _dir: tempfile::TempDir,
    path: std::path::PathBuf,
    graph: Graph,
    file: GraphFile,
    /// Queries near neurons (neuron + up to ±0.05 rad per joint), as a controller sends.
    near: Vec<[f64; 6]>,
    /// Uniform queries over [-3, 3]^6 (mostly far from the data).
    uniform: Vec<[f64; 6]>,
    /// Connected neuron pairs.
    pairs: Vec<(u32, u32)>,
}

fn fixture() -> Fixture {
    let t = Instant::now();
    let g = synth_graph(N, 4, 1);
    // The f32-rounded geometry, so file and memory graphs are the same graph.
    let w = g.weights().iter().map(|&v| v as f32 as f64).collect();
    let graph = Graph::new(6, w, g.edges().to_vec()).unwrap();
    eprintln!(
        "synthetic graph: {} neurons, {} edges, mean degree {:.2} ({:.1} s)",
        graph.n_neurons(),
        graph.n_edges(),
        2.0 * graph.n_edges() as f64 / graph.n_neurons() as f64,
        t.elapsed().as_secs_f64()
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g10k.sonn");
    let meta = GraphMeta {
        model_kind: "gng".into(),
        ..GraphMeta::default()
    };
    let rep = write_graph(&path, &graph, &meta, &TestArm, &WriteOptions::default()).unwrap();
    eprintln!(
        "write_graph (test arm FK): {} bytes in {:.1} ms",
        rep.bytes,
        rep.elapsed.as_secs_f64() * 1e3
    );
    let robot = sonnplan::robot::Robot::ur3();
    let rep = write_graph(&path, &graph, &meta, &robot, &WriteOptions::default()).unwrap();
    eprintln!(
        "write_graph (UR3 FK, ≤32 samples/edge): {} bytes in {:.1} ms, max sweep radius {:.3} m",
        rep.bytes,
        rep.elapsed.as_secs_f64() * 1e3,
        rep.max_sweep_radius
    );
    let file = GraphFile::open(&path).unwrap();
    let mut rng = Lcg(77);
    let near = (0..1000)
        .map(|_| {
            let i = rng.below(N);
            std::array::from_fn(|k| graph.weight(i)[k] + (rng.next_f64() - 0.5) * 0.1)
        })
        .collect();
    let uniform = graph_file_common::queries(1000, 78);
    let mut wf = Wavefront::new(N);
    let mut out = Vec::new();
    let mut pairs = Vec::new();
    while pairs.len() < 200 {
        let (a, b) = (rng.below(N) as u32, rng.below(N) as u32);
        if wf.plan_neurons(&file.view(), a, b, &[], &mut out).is_ok() {
            pairs.push((a, b));
        }
    }
    Fixture {
        _dir: dir,
        path,
        graph,
        file,
        near,
        uniform,
        pairs,
    }
}

fn benches(c: &mut Criterion) {
    let fx = fixture();
    let mem = IndexedGraph::new(fx.graph.clone());

    // Preemption-robust figure for shared machines: min and median of single opens.
    let mut ts: Vec<f64> = (0..300)
        .map(|_| {
            let t = Instant::now();
            black_box(GraphFile::open(&fx.path).unwrap());
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ts.sort_by(f64::total_cmp);
    eprintln!(
        "open+validate 10k, 300 single opens: min {:.3} ms, median {:.3} ms, p90 {:.3} ms",
        ts[0], ts[150], ts[270]
    );
    let mut g = c.benchmark_group("open 10k");
    g.bench_function("open+validate", |b| {
        b.iter(|| black_box(GraphFile::open(black_box(&fx.path)).unwrap()))
    });
    // Its parts: the populated mapping alone, and the payload CRC alone.
    g.bench_function("part: map+populate", |b| {
        b.iter(|| {
            let f = std::fs::File::open(&fx.path).unwrap();
            // SAFETY: read-only map of a file nobody modifies during the benchmark.
            let m = unsafe { memmap2::MmapOptions::new().populate().map(&f) }.unwrap();
            black_box(m.len())
        })
    });
    let bytes = std::fs::read(&fx.path).unwrap();
    g.bench_function("part: crc32 payload", |b| {
        b.iter(|| black_box(crc32fast::hash(black_box(&bytes[192..]))))
    });
    g.bench_function("from_bytes (copy+validate)", |b| {
        b.iter(|| {
            black_box(
                GraphFile::from_bytes(
                    black_box(&bytes),
                    sonnplan::graph::file::ReadOptions::default(),
                )
                .unwrap(),
            )
        })
    });
    g.finish();

    let view = fx.file.view();
    let mut g = c.benchmark_group("nearest 10k");
    for (name, qs) in [("near", &fx.near), ("uniform", &fx.uniform)] {
        let mut k = 0;
        g.bench_function(format!("kd-tree/{name}"), |b| {
            b.iter(|| {
                k = (k + 1) % qs.len();
                black_box(view.nearest_neuron(black_box(&qs[k])))
            })
        });
        let mut k = 0;
        let limit = sonnplan::plan::wavefront::DEFAULT_MAX_SNAP;
        g.bench_function(format!("kd-tree within 20°/{name}"), |b| {
            b.iter(|| {
                k = (k + 1) % qs.len();
                black_box(view.nearest_within(black_box(&qs[k]), limit))
            })
        });
        let mut k = 0;
        g.bench_function(format!("brute/{name}"), |b| {
            b.iter(|| {
                k = (k + 1) % qs.len();
                black_box(view.nearest_brute(black_box(&qs[k])))
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("plan 10k");
    let mut wf = Wavefront::new(N);
    let mut out = Vec::with_capacity(N);
    let mut k = 0;
    g.bench_function("bfs/file", |b| {
        b.iter(|| {
            k = (k + 1) % fx.pairs.len();
            let (s, t) = fx.pairs[k];
            black_box(wf.plan_neurons(&view, s, t, &[], &mut out).unwrap())
        })
    });
    let mut k = 0;
    g.bench_function("bfs/memory", |b| {
        b.iter(|| {
            k = (k + 1) % fx.pairs.len();
            let (s, t) = fx.pairs[k];
            black_box(wf.plan_neurons(&mem, s, t, &[], &mut out).unwrap())
        })
    });
    // Full plan (snap both ends + BFS): the file snaps through its kd-tree, the
    // in-memory graph by brute force.
    let mut wf = Wavefront::new(N).with_max_snap(f64::INFINITY);
    let ends: Vec<([f64; 6], [f64; 6])> = fx
        .pairs
        .iter()
        .map(|&(s, t)| {
            let at = |i: u32| std::array::from_fn(|d| view.weight(i as usize, d) + 0.01);
            (at(s), at(t))
        })
        .collect();
    let mut k = 0;
    g.bench_function("plan/file", |b| {
        b.iter(|| {
            k = (k + 1) % ends.len();
            black_box(wf.plan(&view, &ends[k].0, &ends[k].1, &[], &mut out).ok())
        })
    });
    let mut k = 0;
    g.bench_function("plan/memory", |b| {
        b.iter(|| {
            k = (k + 1) % ends.len();
            black_box(wf.plan(&mem, &ends[k].0, &ends[k].1, &[], &mut out).ok())
        })
    });
    g.finish();
}

criterion_group! {
    name = graph_file;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_secs(1));
    targets = benches
}
criterion_main!(graph_file);

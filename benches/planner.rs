//! `Planner::plan` on the demo's graph with every production check on (UR3
//! capsules against the table and barrier, connecting segments, every path
//! edge), start/goal pairs that cross the barrier (first sample of trajectory
//! k, last of k + 1: `sonnplan bench --data`), per search; beside it the
//! request's stages alone, so a reader sees where the time goes.
//!
//! Needs `out/demo/graph.sonn` and `out/demo/data.csv` (`cargo run --release
//! -- demo`). Run: `cargo bench --bench planner`. Results go in `docs/service.md`.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use sonnplan::client::bench::{pairs_from_csv, Pair, Percentiles};
use sonnplan::graph::GraphFile;
use sonnplan::plan::check::{MotionCheck, SceneCheck};
use sonnplan::plan::Planner;
use sonnplan::plan::Search;
use sonnplan::robot::Robot;
use sonnplan::scene::Scene;
use sonnplan::service::ServiceConfig;
use sonnplan_ipc::{PlanRequest, PlanResponse, Status, FLAG_LENGTH_METRIC};

const GRAPH: &str = "out/demo/graph.sonn";
const DATA: &str = "out/demo/data.csv";

fn planner(search: Search) -> Planner<SceneCheck> {
    let cfg = ServiceConfig::default();
    let file = GraphFile::open(GRAPH)
        .expect("out/demo/graph.sonn: run `cargo run --release -- demo` first");
    Planner::new(
        file,
        SceneCheck::new(Robot::ur3(), Scene::table_and_barrier()),
        &cfg.joint_limits,
        cfg.snap_distance,
        cfg.max_searches,
    )
    .expect("the demo graph fits the service settings")
    .with_search(search)
}

fn request(p: &Pair, flags: u32) -> PlanRequest {
    let mut r = PlanRequest::new(1, &p.start[..p.dof], &p.goal[..p.dof], 1_000_000);
    r.flags = flags;
    r
}

/// Per-request compute (ns) over every pair, a few rounds: the distribution the
/// service's `compute_ns` reports, without transport.
fn distribution(
    p: &mut Planner<SceneCheck>,
    pairs: &[Pair],
    flags: u32,
) -> (Percentiles, usize, f64) {
    let mut out = Box::<PlanResponse>::default();
    let mut ns = Vec::new();
    let (mut ok, mut len) = (0, 0.0);
    for round in 0..5 {
        for pair in pairs {
            let req = request(pair, flags);
            let t = Instant::now();
            p.plan(&req, t, &mut out);
            ns.push(t.elapsed().as_nanos() as u64);
            if round == 0 && out.status() == Status::Ok {
                ok += 1;
                len += out.path_length as f64;
            }
        }
    }
    (Percentiles::from_ns(&mut ns), ok, len / ok.max(1) as f64)
}

fn benches(c: &mut Criterion) {
    if !Path::new(GRAPH).exists() || !Path::new(DATA).exists() {
        eprintln!(
            "benches/planner: {GRAPH} or {DATA} missing; run `cargo run --release -- demo` first"
        );
        return;
    }
    let pairs = pairs_from_csv(Path::new(DATA), 6).expect("demo data");
    let searches = [
        ("labels", Search::Labels),
        ("bidirectional", Search::Bidirectional),
        ("wavefront", Search::Wavefront),
    ];
    for (name, search) in searches {
        let mut p = planner(search);
        for (metric, flags) in [("hops", 0), ("length", FLAG_LENGTH_METRIC)] {
            let (pc, ok, len) = distribution(&mut p, &pairs, flags);
            eprintln!(
                "plan {name:>13} {metric:>6}: {} pairs, {ok} OK, mean length {len:.2} rad; compute {}",
                pairs.len(),
                pc.summary()
            );
        }
    }
    // The stages of one request alone (the checker and the file as the planner uses them).
    let file = GraphFile::open(GRAPH).unwrap();
    let mut check = SceneCheck::new(Robot::ur3(), Scene::table_and_barrier());
    let mut ex = sonnplan::plan::Exclusion::new(file.n_edges(), 0);
    check.attach(&file, &mut ex).unwrap();
    let q = |v: &[f32]| -> [f64; 6] { std::array::from_fn(|j| v[j] as f64) };
    let (s0, g0) = (q(&pairs[0].start), q(&pairs[0].goal));
    let view = file.view();
    let mut g = c.benchmark_group("stages");
    g.bench_function("config_free (start)", |b| {
        b.iter(|| black_box(check.config_free(black_box(&s0))))
    });
    g.bench_function("nearest neuron (kd-tree)", |b| {
        b.iter(|| black_box(view.nearest_neuron(black_box(&g0))))
    });
    let (nb, _) = view.nearest_neuron(&s0);
    let w: [f64; 6] = q(file.weight_f32(nb));
    g.bench_function("segment_free (start → neuron)", |b| {
        b.iter(|| black_box(check.segment_free(black_box(&s0), &w)))
    });
    let mut e = 0u32;
    g.bench_function("edge_free (stored bounds)", |b| {
        b.iter(|| {
            e = (e + 7919) % file.n_edges() as u32;
            black_box(check.edge_free(&file, e))
        })
    });
    g.finish();
    let mut g = c.benchmark_group("plan (demo graph, cross-barrier pairs, all checks)");
    for (name, search) in searches {
        let mut p = planner(search);
        let mut out = Box::<PlanResponse>::default();
        let mut k = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % pairs.len();
                let req = request(&pairs[k], 0);
                p.plan(&req, Instant::now(), &mut out);
                black_box(out.status)
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = group;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = benches
}
criterion_main!(group);

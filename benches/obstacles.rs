//! Whole-arm checks of graph edges against request obstacles
//! ([`sonnplan::scene::sweep::segment_free`]): per-edge cost on the demo
//! graph's edges (`out/demo/graph.sonn`, from `sonnplan demo`; falls back to a
//! synthetic graph near the upright pose), 1 and 8 random boxes near the
//! barrier, and the same edges against the static scene for comparison.
//!
//! Run: `cargo bench --bench obstacles`. Results go in `docs/service.md`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use sonnplan::client::bench::barrier_region;
use sonnplan::graph::GraphFile;
use sonnplan::robot::Robot;
use sonnplan::scene::obstacle_spec::random_boxes;
use sonnplan::scene::obstacles::RequestObstacles;
use sonnplan::scene::sweep::segment_free;
use sonnplan::scene::Scene;
use sonnplan_ipc::{Obstacle, MAX_OBSTACLES};

fn edges() -> Vec<(Vec<f64>, Vec<f64>)> {
    let w = |f: &GraphFile, i: u32| -> Vec<f64> {
        f.weight_f32(i as usize).iter().map(|&v| v as f64).collect()
    };
    match GraphFile::open("out/demo/graph.sonn") {
        Ok(f) => f
            .edges()
            .iter()
            .step_by(9)
            .take(2000)
            .map(|&[a, b]| (w(&f, a), w(&f, b)))
            .collect(),
        Err(_) => {
            let g = sonnplan::client::bench::synthetic_graph(2000, 6, 4, -0.4, 0.4, 1);
            let h = std::f64::consts::FRAC_PI_2;
            let up = [0.0, -h, 0.0, -h, 0.0, 0.0];
            let q = |i: u32| -> Vec<f64> {
                g.weight(i as usize)
                    .iter()
                    .zip(up)
                    .map(|(x, u)| x + u)
                    .collect()
            };
            g.edges().iter().map(|&[a, b]| (q(a), q(b))).collect()
        }
    }
}

fn obstacles(n: usize, seed: u64) -> RequestObstacles {
    let (lo, hi) = barrier_region(&Scene::table_and_barrier());
    let mut w = [Obstacle::default(); MAX_OBSTACLES];
    w[..n].copy_from_slice(&random_boxes(n, seed, lo, hi));
    RequestObstacles::from_wire(&w, n as u32).unwrap()
}

fn bench(c: &mut Criterion) {
    let robot = Robot::ur3();
    let es = edges();
    let scene = Scene::table_and_barrier();
    let mut g = c.benchmark_group("edge whole-arm check");
    for n in [1usize, 8] {
        let obs = obstacles(n, 5);
        let blocked = es
            .iter()
            .filter(|(a, b)| segment_free(&robot, &obs, a, b, 0.002).is_err())
            .count();
        println!("{n} obstacles: {blocked} of {} edges blocked", es.len());
        g.bench_function(format!("{n} random boxes, per edge"), |bch| {
            let mut i = 0;
            bch.iter(|| {
                let (a, b) = &es[i % es.len()];
                i += 1;
                black_box(segment_free(&robot, &obs, a, b, 0.002).is_ok())
            })
        });
    }
    g.bench_function("static scene, per edge", |bch| {
        let mut i = 0;
        bch.iter(|| {
            let (a, b) = &es[i % es.len()];
            i += 1;
            black_box(segment_free(&robot, &scene, a, b, 0.002).is_ok())
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);

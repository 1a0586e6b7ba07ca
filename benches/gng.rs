//! GNG step cost at paper scale (~10k neurons), the wavefront on a trained-like graph,
//! and the C-measure's per-source BFS.
//! Run: `cargo bench --bench gng`.

use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sonnplan::graph::Graph;
use sonnplan::plan::{IndexedGraph, Wavefront};
use sonnplan::sonn::distance::Norm;
use sonnplan::sonn::gng::{Gng, GngParams};
use sonnplan::sonn::Model;

fn random_weights(n: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    (0..n)
        .map(|_| (0..6).map(|_| rng.random_range(-2.0..2.0)).collect())
        .collect()
}

/// A chain-of-neighbours graph: each neuron joined to its 2–3 nearest among a
/// local window, like a GNG's (about 2.4 edges per neuron).
fn planning_graph(n: usize, rng: &mut ChaCha8Rng) -> Graph {
    let mut w = Vec::with_capacity(n * 6);
    let mut p = [0.0f64; 6];
    for _ in 0..n {
        for v in &mut p {
            *v += rng.random_range(-0.05..0.05);
        }
        w.extend_from_slice(&p);
    }
    let mut edges = Vec::new();
    for i in 1..n as u32 {
        edges.push([i - 1, i]);
        if i > 50 && rng.random_bool(0.4) {
            edges.push([i, i - rng.random_range(2..50)]);
        }
    }
    Graph::new(6, w, edges).unwrap()
}

/// Smooth 6-D trajectories between random configurations.
fn smooth_data(m: usize, len: usize, seed: u64) -> sonnplan::data::Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut d = sonnplan::data::Dataset::new(6);
    for _ in 0..m {
        let a: Vec<f64> = (0..6).map(|_| rng.random_range(-1.5..1.5)).collect();
        let b: Vec<f64> = (0..6).map(|_| rng.random_range(-1.5..1.5)).collect();
        let mut flat = Vec::with_capacity(len * 6);
        for k in 0..len {
            let s = k as f64 / (len - 1) as f64;
            flat.extend((0..6).map(|j| a[j] + (b[j] - a[j]) * s));
        }
        d.push_trajectory(&flat).unwrap();
    }
    d
}

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    // Random weights, no growth or expiry: the BMU search + bookkeeping alone.
    for norm in [Norm::Euclid, Norm::EuclidCos] {
        let p = GngParams {
            norm,
            lambda: u64::MAX,
            max_edge_age: u32::MAX,
            ..GngParams::default()
        };
        let mut g = Gng::with_weights(&p, &random_weights(10_000, &mut rng), 1).unwrap();
        let xs = random_weights(4096, &mut rng);
        let mut k = 0;
        c.bench_function(&format!("gng step 10k random neurons {norm:?}"), |b| {
            b.iter(|| {
                g.present(&xs[k % xs.len()], false);
                k += 1;
            })
        });
    }
    // A network trained on smooth trajectories to ~10k neurons, then further steps.
    let data = smooth_data(1230, 41, 5);
    let init = sonnplan::sonn::Init {
        data: &data,
        total_steps: 0,
        seed: 1,
    };
    let mut g = Gng::new(&GngParams::default(), &init).unwrap();
    sonnplan::sonn::trainer::train(&mut g, &data, 4, &Default::default()).unwrap();
    let n = data.n_samples();
    let mut k = 0;
    c.bench_function(
        &format!("gng step trained {} neurons EuclidCos", g.n_neurons()),
        |b| {
            b.iter(|| {
                g.present(data.sample(k % n), k % 41 == 0);
                k += 1;
            })
        },
    );
    let g = IndexedGraph::new(planning_graph(10_000, &mut rng));
    let mut wf = Wavefront::new(10_000).with_max_snap(f64::INFINITY);
    let mut out = Vec::with_capacity(10_000);
    let far = [0u32, 9_999];
    c.bench_function("wavefront 10k far pair (neurons given)", |b| {
        b.iter(|| wf.plan_neurons(&g, far[0], far[1], &[], &mut out).unwrap())
    });
    let (s, t) = (g.graph.weight(10).to_vec(), g.graph.weight(9_990).to_vec());
    c.bench_function("wavefront 10k far pair (with NN snap)", |b| {
        b.iter(|| wf.plan(&g, &s, &t, &[], &mut out).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);

//! The goal-directed search is exact: hub-label paths and A* with the label
//! bound (edges excluded) cost exactly what an independent plain BFS /
//! Dijkstra written here finds, in hops and in joint-space length, on random
//! graphs and on a k-NN graph like the service's.

use std::collections::{BinaryHeap, HashSet, VecDeque};

use rand::{Rng, SeedableRng};
use sonnplan::graph::file::Landmarks;
use sonnplan::graph::Graph;
use sonnplan::plan::labels::{astar, build, build_landmarks, Metric};
use sonnplan::plan::{Exclusion, GraphView, IndexedGraph, Scratch};

fn len(g: &Graph, a: u32, b: u32) -> f64 {
    // f32 weights, as the search sees them.
    let (x, y) = (g.weight(a as usize), g.weight(b as usize));
    x.iter()
        .zip(y)
        .map(|(p, q)| {
            let d = (*p as f32 - *q as f32) as f64;
            d * d
        })
        .sum::<f64>()
        .sqrt()
}

/// Plain Dijkstra (hops = unit costs) over an adjacency list, excluded pairs skipped.
fn reference(g: &Graph, metric: Metric, cut: &HashSet<[u32; 2]>, s: u32, t: u32) -> Option<f64> {
    let n = g.n_neurons();
    let mut adj = vec![Vec::new(); n];
    for &[a, b] in g.edges() {
        if !cut.contains(&[a, b]) {
            adj[a as usize].push(b);
            adj[b as usize].push(a);
        }
    }
    if metric == Metric::Hops {
        let mut d = vec![usize::MAX; n];
        let mut q = VecDeque::from([s]);
        d[s as usize] = 0;
        while let Some(v) = q.pop_front() {
            for &u in &adj[v as usize] {
                if d[u as usize] == usize::MAX {
                    d[u as usize] = d[v as usize] + 1;
                    q.push_back(u);
                }
            }
        }
        return (d[t as usize] != usize::MAX).then(|| d[t as usize] as f64);
    }
    let mut d = vec![f64::INFINITY; n];
    let mut h = BinaryHeap::new();
    d[s as usize] = 0.0;
    h.push((std::cmp::Reverse(ordered(0.0)), s));
    while let Some((std::cmp::Reverse(dv), v)) = h.pop() {
        let dv = f64::from_bits(dv);
        if dv > d[v as usize] {
            continue;
        }
        for &u in &adj[v as usize] {
            let nd = dv + len(g, v, u);
            if nd < d[u as usize] {
                d[u as usize] = nd;
                h.push((std::cmp::Reverse(ordered(nd)), u));
            }
        }
    }
    d[t as usize].is_finite().then(|| d[t as usize])
}

fn ordered(x: f64) -> u64 {
    x.to_bits() // non-negative floats order like their bits
}

fn cost(g: &Graph, metric: Metric, p: &[u32]) -> f64 {
    p.windows(2)
        .map(|w| match metric {
            Metric::Hops => 1.0,
            Metric::Length => len(g, w[0], w[1]),
        })
        .sum()
}

fn random_graph(rng: &mut rand::rngs::StdRng, n: usize, dof: usize, extra: usize) -> Graph {
    let w: Vec<f64> = (0..n * dof).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut e = Vec::new();
    // A random spanning-ish forest plus extra random edges (some components stay apart).
    for v in 1..n as u32 {
        if rng.random_bool(0.97) {
            e.push([rng.random_range(0..v), v]);
        }
    }
    for _ in 0..extra {
        let (a, b) = (rng.random_range(0..n as u32), rng.random_range(0..n as u32));
        if a != b {
            e.push([a, b]);
        }
    }
    Graph::new(dof, w, e).unwrap()
}

fn check_graph(g: Graph, rng: &mut rand::rngs::StdRng, pairs: usize) {
    let ig = IndexedGraph::new(g.clone());
    let n = g.n_neurons();
    let none = Exclusion::new(g.n_edges(), 0);
    let mut sc = Scratch::new(n);
    let mut p = Vec::with_capacity(n);
    let built = build(&ig, &none).expect("small degrees");
    let labels = built.view();
    let rows = build_landmarks(&ig, &none, 8);
    let lm = Landmarks {
        count: rows.len() / n,
        dist: &rows,
    };
    for metric in [Metric::Hops, Metric::Length] {
        for k in 0..pairs {
            let (s, t) = (rng.random_range(0..n as u32), rng.random_range(0..n as u32));
            let want = reference(&g, metric, &HashSet::new(), s, t);
            if metric == Metric::Hops {
                // Without exclusions: the labels' own path and distance, by
                // the stored walk steps and by the scan (files without them).
                let scan = sonnplan::graph::file::Labels {
                    walk: &[],
                    ..labels
                };
                for l in [labels, scan] {
                    let found = l.path(&ig, s, t, &mut p);
                    assert_eq!(found, want.is_some(), "{s}->{t}");
                    if let Some(w) = want {
                        assert_eq!((p[0], *p.last().unwrap()), (s, t));
                        for x in p.windows(2) {
                            assert!(ig.neighbors(x[0] as usize).contains(&x[1]), "not an edge");
                        }
                        assert_eq!(cost(&g, metric, &p), w, "{s}->{t}");
                        assert_eq!(l.query(s, t).unwrap().0 as f64, w);
                    }
                }
            } else {
                let h = |v: u32| lm.bound(v, t);
                let got = astar(&ig, h, metric, &mut sc, &none, s, t, &mut p);
                assert_eq!(got.is_some(), want.is_some(), "A* {s}->{t}");
                if let Some(w) = want {
                    let c = cost(&g, metric, &p);
                    assert!((c - w).abs() <= 1e-4 * (1.0 + w), "{s}->{t}: {c} vs {w}");
                }
            }
            // With edges excluded: A* with the label bound.
            let mut ex = Exclusion::new(g.n_edges(), 16);
            let mut cut = HashSet::new();
            if want.is_some() && p.len() > 1 {
                // Cut edges of the optimal path so the answer must change.
                for x in p.windows(2).step_by(2).take(1 + k % 3) {
                    let e = [x[0].min(x[1]), x[0].max(x[1])];
                    cut.insert(e);
                }
            }
            for _ in 0..if g.n_edges() == 0 { 0 } else { k % 5 } {
                let e = g.edges()[rng.random_range(0..g.n_edges())];
                cut.insert(e);
            }
            for e in &cut {
                ex.insert(g.edges().binary_search(e).unwrap() as u32);
            }
            let want = reference(&g, metric, &cut, s, t);
            let got = match metric {
                Metric::Hops => {
                    let h = |v: u32| labels.query(v, t).map(|d| d.0 as f32);
                    astar(&ig, h, metric, &mut sc, &ex, s, t, &mut p)
                }
                Metric::Length => {
                    let h = |v: u32| lm.bound(v, t);
                    astar(&ig, h, metric, &mut sc, &ex, s, t, &mut p)
                }
            };
            assert_eq!(got.is_some(), want.is_some(), "A* {metric:?} {s}->{t}");
            if let Some(w) = want {
                for x in p.windows(2) {
                    let e = [x[0].min(x[1]), x[0].max(x[1])];
                    assert!(!cut.contains(&e), "A* used an excluded edge");
                }
                let c = cost(&g, metric, &p);
                assert!(
                    (c - w).abs() <= 1e-4 * (1.0 + w),
                    "A* {metric:?}: {c} vs {w}"
                );
            }
        }
    }
}

#[test]
fn labels_and_astar_are_exact_on_random_graphs() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    for (n, extra) in [(2, 0), (30, 10), (300, 150), (800, 1200)] {
        let g = random_graph(&mut rng, n, 3, extra);
        check_graph(g, &mut rng, 60);
    }
}

#[test]
fn labels_and_astar_are_exact_on_a_knn_graph() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(12);
    let g = sonnplan::client::bench::synthetic_graph(1500, 6, 4, -1.0, 1.0, 5);
    check_graph(g, &mut rng, 150);
}

fn chain(n: u32) -> IndexedGraph {
    let w: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
    let e: Vec<[u32; 2]> = (1..n).map(|i| [i - 1, i]).collect();
    IndexedGraph::new(Graph::new(1, w, e).unwrap())
}

#[test]
fn labels_on_a_short_chain_are_exact() {
    let n = 200u32;
    let g = chain(n);
    let l = build(&g, &Exclusion::new(g.n_edges(), 0)).expect("a short chain's labels fit");
    let lv = l.view();
    let mut p = Vec::new();
    for (s, t) in [(0, n - 1), (17, 123), (n / 2, 3), (5, 5)] {
        assert_eq!(
            lv.query(s, t).expect("a chain is connected").0,
            s.abs_diff(t)
        );
        assert!(lv.path(&g, s, t, &mut p));
        let want: Vec<u32> = if s <= t {
            (s..=t).collect()
        } else {
            (t..=s).rev().collect()
        };
        assert_eq!(p, want, "{s}->{t}");
    }
}

/// The builder gives up (no labels, the planner searches without them) where
/// it must: a degree above what a label slot holds, and labels over budget —
/// a long chain (the worst case of pruned labeling with a poor hub order: it
/// stops at the budget instead of stalling the export) and a random 3-regular
/// graph (an expander, whose labels grow like the graph).
#[test]
fn labels_give_up_on_high_degree_and_over_budget() {
    use sonnplan::plan::labels::{MAX_LABEL_DEGREE, MAX_MEAN_LABEL};
    let star = |leaves: u32| {
        let w: Vec<f64> = (0..=leaves).map(|i| i as f64).collect();
        let e: Vec<[u32; 2]> = (1..=leaves).map(|i| [0, i]).collect();
        IndexedGraph::new(Graph::new(1, w, e).unwrap())
    };
    let ok = star(MAX_LABEL_DEGREE as u32);
    assert!(build(&ok, &Exclusion::new(ok.n_edges(), 0)).is_some());
    let wide = star(MAX_LABEL_DEGREE as u32 + 1);
    assert!(build(&wide, &Exclusion::new(wide.n_edges(), 0)).is_none());
    let long = chain(20_000);
    assert!(build(&long, &Exclusion::new(long.n_edges(), 0)).is_none());

    let mut rng = rand::rngs::StdRng::seed_from_u64(13);
    let n = 4000u32;
    let mut e = Vec::new();
    for _ in 0..3 {
        // A random perfect matching per round: degree ≤ 3, no structure.
        let mut p: Vec<u32> = (0..n).collect();
        for i in (1..p.len()).rev() {
            p.swap(i, rng.random_range(0..=i));
        }
        for x in p.chunks(2) {
            e.push([x[0].min(x[1]), x[0].max(x[1])]);
        }
    }
    e.sort_unstable();
    e.dedup();
    let w: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let g = IndexedGraph::new(Graph::new(1, w, e).unwrap());
    let none = Exclusion::new(g.n_edges(), 0);
    if let Some(l) = build(&g, &none) {
        panic!(
            "an expander's labels fit {} per node: {} per node",
            MAX_MEAN_LABEL,
            l.entries.len() / n as usize
        );
    }
}

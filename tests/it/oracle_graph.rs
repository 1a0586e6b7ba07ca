//! Graph measures against networkx 3.5 on the same graphs: BFS hop distances (through
//! the C-measure, SPEC §10.3, and the path preservation of the training sequence),
//! connected components, the weighted shortest path used for detours, and the
//! connection reduction (SPEC §11) written out step by step on networkx's
//! connectivity test. networkx is installed by the test.

use crate::support;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sonnplan::data::Dataset;
use sonnplan::graph::Graph;
use sonnplan::metrics::{c_measure, sequence_preservation, shortest_length};
use sonnplan::plan::reduction::{reduce, DEFAULT_THRESHOLD};

/// Sums over a few thousand pairs, added in a different order: rounding only.
const TOL: f64 = 1e-9;

/// `n` neurons in 3-D: three clusters of random points, each joined to its nearest
/// neighbours, a few long random edges inside the first two clusters, and the
/// third cluster left as its own component.
fn graph(n: usize, seed: u64) -> Graph {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let dof = 3;
    let cluster = |i: usize| (3 * i / n).min(2);
    let w: Vec<f64> = (0..n)
        .flat_map(|i| {
            let c = cluster(i) as f64 * 2.0;
            (0..dof)
                .map(|_| c + rng.random_range(-0.5..0.5))
                .collect::<Vec<_>>()
        })
        .collect();
    let d = |a: usize, b: usize| -> f64 {
        (0..dof)
            .map(|k| (w[a * dof + k] - w[b * dof + k]).powi(2))
            .sum::<f64>()
    };
    let mut edges = Vec::new();
    for i in 0..n {
        let mut near: Vec<usize> = (0..n)
            .filter(|&j| j != i && cluster(j) == cluster(i))
            .collect();
        near.sort_by(|&a, &b| d(i, a).total_cmp(&d(i, b)));
        for &j in near.iter().take(2) {
            edges.push([i as u32, j as u32]);
        }
    }
    for _ in 0..n / 4 {
        let a = rng.random_range(0..2 * n / 3);
        let b = rng.random_range(0..2 * n / 3);
        if a != b && cluster(a) == cluster(b) {
            edges.push([a as u32, b as u32]);
        }
    }
    // One bridge between the first two clusters, longer than the threshold.
    edges.push([0, (n / 3) as u32]);
    Graph::new(dof, w, edges).unwrap()
}

fn write_graph(g: &Graph, dir: &std::path::Path) -> (String, String) {
    let e: Vec<f64> = g
        .edges()
        .iter()
        .flat_map(|&[a, b]| [a as f64, b as f64])
        .collect();
    (
        support::python::write_rows(&dir.join("w.txt"), g.weights(), g.dof()),
        support::python::write_rows(&dir.join("e.txt"), &e, 2),
    )
}

/// Loads the graph `G` (nodes 0..n, weights `w`) in the Python script.
fn load(wp: &str, ep: &str) -> String {
    format!(
        "import numpy as np, networkx as nx\n\
w = np.loadtxt({wp:?}, ndmin=2)\n\
G = nx.Graph()\n\
G.add_nodes_from(range(len(w)))\n\
G.add_edges_from((int(a), int(b)) for a, b in np.loadtxt({ep:?}, ndmin=2))\n"
    )
}

#[test]
fn c_measure_and_components_match_networkx_bfs() {
    support::python::ensure_package("networkx", "3.5");
    let g = graph(60, 1);
    let dir = tempfile::tempdir().unwrap();
    let (wp, ep) = write_graph(&g, dir.path());
    let out = support::python::run(
        &format!(
            "{}s, pairs = 0.0, 0\n\
for i, hops in nx.all_pairs_shortest_path_length(G):\n    for j, h in hops.items():\n        if i != j:\n            s += float(np.linalg.norm(w[i] - w[j])) * h\n            pairs += 1\n\
print(repr(s / pairs), pairs, nx.number_connected_components(G))\n",
            load(&wp, &ep)
        ),
        None,
    );
    let v = support::python::numbers(&out);
    let cm = c_measure(&g);
    assert!(
        (cm.cm - v[0]).abs() < TOL,
        "CM ours {} vs networkx {}",
        cm.cm,
        v[0]
    );
    assert_eq!(cm.pairs, v[1] as u64, "reachable ordered pairs");
    assert_eq!(cm.components, v[2] as usize, "components");
    assert!(cm.components >= 2, "the test graph has unreachable pairs");
    assert_eq!(cm.unreachable_pairs, 60 * 59 - cm.pairs);
}

#[test]
fn sequence_preservation_and_shortest_length_match_networkx() {
    support::python::ensure_package("networkx", "3.5");
    let g = graph(45, 2);
    // Trajectories that wander through all three clusters, so that consecutive
    // samples land on the same, adjacent, nearby, far and disconnected neurons.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut data = Dataset::new(3);
    let mut flat_all = Vec::new();
    for _ in 0..6 {
        let flat: Vec<f64> = (0..20 * 3).map(|_| rng.random_range(-0.6..4.6)).collect();
        flat_all.extend_from_slice(&flat);
        data.push_trajectory(&flat).unwrap();
    }
    let dir = tempfile::tempdir().unwrap();
    let (wp, ep) = write_graph(&g, dir.path());
    let xp = support::python::write_rows(&dir.path().join("x.txt"), &flat_all, 3);
    let pairs: Vec<(usize, usize)> = (0..12).map(|k| (k, 44 - k * 3)).collect();
    let out = support::python::run(
        &format!(
            "{}x = np.loadtxt({x:?}, ndmin=2).reshape(6, 20, 3)\n\
for u, v in G.edges():\n    G[u][v]['len'] = float(np.linalg.norm(w[u] - w[v]))\n\
near = lambda q: int(np.argmin(np.linalg.norm(w - q, axis=1)))\n\
n, same, adj, far = 0, 0, 0, 0\n\
for t in x:\n    b = [near(q) for q in t]\n    for a, c in zip(b, b[1:]):\n        h = nx.shortest_path_length(G, a, c) if nx.has_path(G, a, c) else None\n        n += 1\n        same += h == 0\n        adj += h is not None and h <= 1\n        far += h is None or h > 3\n\
print(n, same, adj, far)\n\
for a, c in {pairs:?}:\n    print(repr(nx.dijkstra_path_length(G, a, c, weight='len')) if nx.has_path(G, a, c) else 'none')\n",
            load(&wp, &ep),
            x = xp,
        ),
        None,
    );
    let mut lines = out.lines();
    let v = support::python::numbers(lines.next().unwrap());
    let s = sequence_preservation(&g, &data);
    assert_eq!(s.pairs, v[0] as usize);
    let n = v[0];
    assert!(
        (s.same - v[1] / n).abs() < 1e-12,
        "same {} vs {}",
        s.same,
        v[1] / n
    );
    assert!(
        (s.adjacent - v[2] / n).abs() < 1e-12,
        "adjacent {} vs {}",
        s.adjacent,
        v[2] / n
    );
    assert!(
        (s.far - v[3] / n).abs() < 1e-12,
        "far {} vs {}",
        s.far,
        v[3] / n
    );
    assert!(
        v[3] > 0.0 && v[2] > v[1],
        "the data should reach every case"
    );
    let csr = g.csr();
    let mut unreachable = 0;
    for ((a, b), line) in pairs.iter().zip(lines) {
        let got = shortest_length(&g, &csr, *a, *b);
        match line {
            "none" => {
                assert_eq!(got, None, "{a} -> {b}");
                unreachable += 1;
            }
            l => {
                let want: f64 = l.parse().unwrap();
                let got = got.unwrap_or_else(|| panic!("{a} -> {b} should be reachable"));
                assert!(
                    (got - want).abs() < TOL,
                    "{a} -> {b}: ours {got} vs networkx {want}"
                );
            }
        }
    }
    assert!(unreachable > 0 && unreachable < pairs.len());
}

#[test]
fn reduction_matches_the_paper_steps_on_networkx() {
    support::python::ensure_package("networkx", "3.5");
    let g = graph(90, 3);
    let dir = tempfile::tempdir().unwrap();
    let (wp, ep) = write_graph(&g, dir.path());
    // SPEC §11 as written: candidates L∞ > θ, longest first (ties by (min, max)),
    // each removed if its ends stay connected, in one pass; networkx decides connectivity.
    let out = support::python::run(
        &format!(
            "{}theta = {theta:?}\n\
linf = lambda e: float(np.max(np.abs(w[e[0]] - w[e[1]])))\n\
cand = sorted((tuple(sorted(e)) for e in G.edges() if linf(e) > theta), key=lambda e: (-linf(e), e))\n\
for a, b in cand:\n    G.remove_edge(a, b)\n    if not nx.has_path(G, a, b):\n        G.add_edge(a, b)\n\
bridges = {{tuple(sorted(e)) for e in nx.bridges(G)}}\n\
long = [e for e in cand if G.has_edge(*e)]\n\
print(len(cand), len(long), all(e in bridges for e in long))\n\
print(' '.join(f'{{a}}-{{b}}' for a, b in sorted(tuple(sorted(e)) for e in G.edges())))\n",
            load(&wp, &ep),
            theta = DEFAULT_THRESHOLD,
        ),
        None,
    );
    let mut lines = out.lines();
    let head: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
    let want: Vec<[u32; 2]> = support::python::pairs(lines.next().unwrap())
        .into_iter()
        .map(|(a, b)| [a, b])
        .collect();
    let (red, rep) = reduce(&g, DEFAULT_THRESHOLD);
    assert_eq!(
        rep.candidates,
        head[0].parse::<usize>().unwrap(),
        "candidates"
    );
    assert_eq!(
        rep.remaining_long.len(),
        head[1].parse::<usize>().unwrap(),
        "long edges kept"
    );
    assert_eq!(
        head[2], "True",
        "networkx: every kept long edge is a bridge"
    );
    assert!(rep.remaining_are_bridges);
    assert_eq!(red.edges(), want.as_slice(), "reduced edge set");
    assert!(
        rep.removed > 0 && !rep.remaining_long.is_empty(),
        "the test graph exercises both outcomes"
    );
}

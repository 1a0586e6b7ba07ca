//! Canonical GNG (SPEC §4, Fritzke) against minigng 0.1.1, a published pure-Python
//! GNG that follows Fritzke's steps: same two initial units, same samples in the
//! same order, no shuffling. minigng is installed by the test.
//!
//! minigng starts from two units joined by an edge; ours starts unconnected
//! (SPEC §0.5). The script therefore clears minigng's initial edge, so both begin
//! from the same state. minigng picks the max-error neighbour f from a Python set, so
//! equal errors (a new unit starts with its parent's error) are broken by memory
//! address, differently from run to run; the script makes `max` break ties by unit
//! order, the spec's lowest-index rule. Every other step is minigng's own code.

use crate::support;
use sonnplan::graph::Graph;
use sonnplan::metrics::quantization_error;
use sonnplan::sonn::distance::Norm;
use sonnplan::sonn::gng::{Gng, GngParams, GngVariant};
use sonnplan::sonn::Model;

/// Agreement of weights and QE: same arithmetic, different order (numpy vs a loop),
/// so rounding differences only.
const TOL: f64 = 1e-9;

#[test]
fn gng_matches_minigng_on_the_same_data_and_order() {
    support::python::ensure_package("minigng", "0.1.1");
    let data = support::synthetic(8, 30, 5);
    let dof = data.dof();
    // Small λ and a_max, so that insertions, edge expiry and neuron deletion all happen.
    let p = GngParams {
        variant: GngVariant::Fritzke,
        start_size: 2,
        eta_bmu: 0.1,
        eta_n: 0.01,
        lambda: 10,
        error_decay: 0.995,
        delta: 0.3,
        max_edge_age: 12,
        max_nodes: None,
        norm: Norm::Euclid,
        blocked: 0,
        block_second: false,
    };
    let runs = 3;
    let w0 = vec![data.sample(3).to_vec(), data.sample(100).to_vec()];
    let mut g = Gng::with_weights(&p, &w0, 0).unwrap();
    for _ in 0..runs {
        for s in data.iter() {
            g.present(s.q, s.is_trajectory_start());
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let xp = support::python::write_rows(&dir.path().join("x.txt"), data.flat(), dof);
    let out = support::python::run(
        &format!(
            "import numpy as np\n\
from minigng import MiniGNG\n\
from minigng._growing_neural_gas import Unit\n\
x = np.loadtxt({x:?}, ndmin=2)\n\
import minigng._growing_neural_gas as impl\n\
def first_max(items, key):\n    items = list(items)\n    best = max(key(u) for u in items)\n    return min((u for u in items if key(u) == best), key=g.units.index)\n\
impl.max = first_max\n\
g = MiniGNG(n_epochs=1, sigma={lam}, max_units=10**9, eps_b={eb}, eps_n={en}, max_edge_age={age}, alpha={alpha}, d={d}, shuffle=False)\n\
g.units = [Unit(x[3]), Unit(x[100])]\n\
g.edges = []\n\
g._n_features = x.shape[1]\n\
g._rebuild_protos()\n\
for _ in range({runs}):\n    g.partial_fit(x)\n\
w = np.array([u.prototype for u in g.units])\n\
qe = np.mean(np.min(np.linalg.norm(x[:, None, :] - w[None, :, :], axis=2), axis=1))\n\
idx = {{u: i for i, u in enumerate(g.units)}}\n\
print(len(g.units), len(g.edges), repr(float(qe)))\n\
print(' '.join(f'{{min(idx[e.source], idx[e.target])}}-{{max(idx[e.source], idx[e.target])}}' for e in g.edges))\n\
for r in w:\n    print(' '.join(repr(float(v)) for v in r))\n",
            x = xp,
            lam = p.lambda,
            eb = p.eta_bmu,
            en = p.eta_n,
            age = p.max_edge_age,
            alpha = p.delta,
            d = p.error_decay,
        ),
        None,
    );
    let mut lines = out.lines();
    let head = support::python::numbers(lines.next().unwrap());
    let (n_py, e_py, qe_py) = (head[0] as usize, head[1] as usize, head[2]);
    let mut edges_py = support::python::pairs(lines.next().unwrap());
    edges_py.sort();
    assert_eq!(g.n_neurons(), n_py, "neurons");
    assert_eq!(g.n_edges(), e_py, "edges");
    assert!(g.deleted() > 0, "the run should exercise neuron deletion");
    assert!(n_py > 2 + 10, "the run should exercise insertions");
    // The same network up to the numbering of its neurons: match each minigng unit to
    // our neuron with the same weight, then compare the edges under that matching.
    let py_w: Vec<Vec<f64>> = (0..n_py)
        .map(|_| support::python::numbers(lines.next().unwrap()))
        .collect();
    let ours_w: Vec<Vec<f64>> = (0..n_py).map(|i| g.weight(i)).collect();
    let far = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let mut map = vec![u32::MAX; n_py];
    for (k, w) in py_w.iter().enumerate() {
        let (i, d) = ours_w
            .iter()
            .enumerate()
            .map(|(i, o)| (i, far(o, w)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        assert!(
            d < TOL,
            "minigng unit {k} {w:?} has no neuron of ours within {TOL} (nearest {d})"
        );
        assert_eq!(map[k], u32::MAX);
        map[k] = i as u32;
    }
    let mut used = map.clone();
    used.sort_unstable();
    used.dedup();
    assert_eq!(used.len(), n_py, "the matching is one to one");
    let mut mapped: Vec<(u32, u32)> = edges_py
        .iter()
        .map(|&(a, b)| {
            let (x, y) = (map[a as usize], map[b as usize]);
            (x.min(y), x.max(y))
        })
        .collect();
    mapped.sort_unstable();
    let ours: Vec<(u32, u32)> = g
        .edges_with_ages()
        .iter()
        .map(|&(a, b, _)| (a, b))
        .collect();
    assert_eq!(ours, mapped, "edge sets under the matching");
    let renumbered = map
        .iter()
        .enumerate()
        .filter(|(k, i)| *k as u32 != **i)
        .count();
    assert_eq!(
        renumbered, 0,
        "both number neurons in insertion order and close the gaps of deleted ones"
    );
    let graph: Graph = g.graph();
    let qe = quantization_error(&graph, &data);
    assert!((qe - qe_py).abs() < TOL, "QE ours {qe} vs minigng {qe_py}");
}

//! Connection reduction (SPEC §11): remove long edges (Chebyshev length above a
//! threshold, default 10° = π/18) that have a detour, longest first, one pass.

use super::search::{self, Exclusion, Scratch};
use super::IndexedGraph;
use crate::graph::Graph;
use crate::sonn::distance::chebyshev;

/// The paper's threshold, 10° in radians.
pub const DEFAULT_THRESHOLD: f64 = std::f64::consts::PI / 18.0;

/// What a reduction did.
#[derive(Debug, Clone, PartialEq)]
pub struct ReductionReport {
    /// Edges before.
    pub edges_before: usize,
    /// Edges longer than the threshold before.
    pub candidates: usize,
    /// Edges removed.
    pub removed: usize,
    /// Long edges that remain (each is a bridge of the reduced graph).
    pub remaining_long: Vec<[u32; 2]>,
    /// True if every remaining long edge is a bridge (checked after the pass).
    pub remaining_are_bridges: bool,
}

/// Reduces `g`: candidates with `L∞ > threshold`, sorted by descending `L∞`
/// (ties by (min id, max id)), each removed if its ends stay connected without it.
pub fn reduce(g: &Graph, threshold: f64) -> (Graph, ReductionReport) {
    let n = g.n_neurons();
    let mut cand: Vec<(f64, [u32; 2])> = g
        .edges()
        .iter()
        .map(|&[a, b]| {
            (
                chebyshev(g.weight(a as usize), g.weight(b as usize)),
                [a, b],
            )
        })
        .filter(|(l, _)| *l > threshold)
        .collect();
    // Edges are stored as [min, max], so comparing the pair is the (min id, max id) tie-break.
    cand.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
    // Removing an edge = excluding its id; the connectivity check is the shared
    // bidirectional BFS over the original adjacency.
    let ig = IndexedGraph::new(g.clone());
    let mut ex = Exclusion::new(g.n_edges(), cand.len());
    let mut sc = Scratch::new(n);
    let id = |a: u32, b: u32| search::edge_between(&ig, a, b).expect("candidate is an edge");
    let mut removed = std::collections::HashSet::new();
    let mut remaining_long = Vec::new();
    for &(_, [a, b]) in &cand {
        let e = id(a, b);
        ex.insert(e);
        if search::connected(&ig, &mut sc, &ex, a, b) {
            removed.insert([a, b]);
        } else {
            ex.remove(e);
            remaining_long.push([a, b]);
        }
    }
    // Later removals cannot make an earlier-kept edge a non-bridge (removing edges only
    // disconnects more), but check it explicitly: the report states it as a fact.
    let mut all_bridges = true;
    for &[a, b] in &remaining_long {
        let e = id(a, b);
        ex.insert(e);
        if search::connected(&ig, &mut sc, &ex, a, b) {
            all_bridges = false;
        }
        ex.remove(e);
    }
    let edges: Vec<[u32; 2]> = g
        .edges()
        .iter()
        .copied()
        .filter(|e| !removed.contains(e))
        .collect();
    let report = ReductionReport {
        edges_before: g.n_edges(),
        candidates: cand.len(),
        removed: removed.len(),
        remaining_long,
        remaining_are_bridges: all_bridges,
    };
    (
        g.with_edges(edges).expect("a subset of valid edges"),
        report,
    )
}

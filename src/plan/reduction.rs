//! Connection reduction (SPEC §11): remove long edges (Chebyshev length above a
//! threshold, default 10° = π/18) that have a detour, longest first, one pass.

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

/// Mutable adjacency with removable edges, and stamped BFS scratch.
struct Work {
    adj: Vec<Vec<u32>>,
    mark: Vec<u32>,
    stamp: u32,
    qa: Vec<u32>,
    qb: Vec<u32>,
}

impl Work {
    fn remove(&mut self, a: u32, b: u32) {
        self.adj[a as usize].retain(|&x| x != b);
        self.adj[b as usize].retain(|&x| x != a);
    }
    fn add(&mut self, a: u32, b: u32) {
        self.adj[a as usize].push(b);
        self.adj[b as usize].push(a);
    }

    /// Early-exit bidirectional BFS: are `a` and `b` connected? Expands the smaller frontier.
    fn connected(&mut self, a: u32, b: u32) -> bool {
        if a == b {
            return true;
        }
        // Two stamps per query: side A = s, side B = s + 1.
        self.stamp = self.stamp.wrapping_add(2);
        if self.stamp < 2 {
            self.mark.iter_mut().for_each(|m| *m = 0);
            self.stamp = 2;
        }
        let (sa, sb) = (self.stamp, self.stamp + 1);
        self.mark[a as usize] = sa;
        self.mark[b as usize] = sb;
        self.qa.clear();
        self.qb.clear();
        self.qa.push(a);
        self.qb.push(b);
        while !self.qa.is_empty() && !self.qb.is_empty() {
            let side_a = self.qa.len() <= self.qb.len();
            let (mine, other) = if side_a { (sa, sb) } else { (sb, sa) };
            let frontier = std::mem::take(if side_a { &mut self.qa } else { &mut self.qb });
            let mut next = Vec::new();
            for &v in &frontier {
                for &n in &self.adj[v as usize] {
                    let m = self.mark[n as usize];
                    if m == other {
                        return true;
                    }
                    if m != mine {
                        self.mark[n as usize] = mine;
                        next.push(n);
                    }
                }
            }
            if side_a {
                self.qa = next;
            } else {
                self.qb = next;
            }
        }
        false
    }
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
    let mut w = Work {
        adj: vec![Vec::new(); n],
        mark: vec![0; n],
        stamp: 0,
        qa: Vec::new(),
        qb: Vec::new(),
    };
    for &[a, b] in g.edges() {
        w.add(a, b);
    }
    let mut removed = std::collections::HashSet::new();
    let mut remaining_long = Vec::new();
    for &(_, [a, b]) in &cand {
        w.remove(a, b);
        if w.connected(a, b) {
            removed.insert([a, b]);
        } else {
            w.add(a, b);
            remaining_long.push([a, b]);
        }
    }
    // Later removals cannot make an earlier-kept edge a non-bridge (removing edges only
    // disconnects more), but check it explicitly: the report states it as a fact.
    let mut all_bridges = true;
    for &[a, b] in &remaining_long {
        w.remove(a, b);
        if w.connected(a, b) {
            all_bridges = false;
        }
        w.add(a, b);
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

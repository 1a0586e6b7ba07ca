//! Path preservation along the training trajectories (the study's measure for the
//! paper's hypothesis H2) and the shortest weighted path in a graph (for H3's detours).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use rayon::prelude::*;
use serde::Serialize;

use super::Nearest;
use crate::data::Dataset;
use crate::graph::{Csr, Graph};
use crate::sonn::distance::dist2;

/// How well a graph follows the training trajectories: for every pair of consecutive
/// samples of a trajectory, the hop distance between their nearest neurons.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct SequenceStats {
    /// Consecutive sample pairs measured.
    pub pairs: usize,
    /// Share with the same nearest neuron (the "same BMU for many iterations" of H1).
    pub same: f64,
    /// Share whose nearest neurons are the same or adjacent (≤ 1 hop).
    pub adjacent: f64,
    /// Share more than [`FAR_HOPS`] hops apart, or in different components.
    pub far: f64,
}

/// Hop distance from which a consecutive pair counts as "far" in [`SequenceStats::far`].
pub const FAR_HOPS: usize = 3;

/// Reusable BFS state for [`HopScratch::hops_capped`]: a stamp per vertex and two frontiers.
struct HopScratch {
    seen: Vec<u32>,
    stamp: u32,
    frontier: Vec<u32>,
    next: Vec<u32>,
}

impl HopScratch {
    fn new(n: usize) -> Self {
        HopScratch {
            seen: vec![0; n],
            stamp: 0,
            frontier: Vec::new(),
            next: Vec::new(),
        }
    }

    /// Hops from `a` to `b` in `csr`, if at most `cap`.
    fn hops_capped(&mut self, csr: &Csr, a: usize, b: usize, cap: usize) -> Option<usize> {
        if a == b {
            return Some(0);
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.seen.iter_mut().for_each(|s| *s = 0);
            self.stamp = 1;
        }
        let stamp = self.stamp;
        self.frontier.clear();
        self.frontier.push(a as u32);
        self.seen[a] = stamp;
        for depth in 1..=cap {
            self.next.clear();
            for &u in self.frontier.iter() {
                for &v in csr.neighbors(u as usize) {
                    if v as usize == b {
                        return Some(depth);
                    }
                    if self.seen[v as usize] != stamp {
                        self.seen[v as usize] = stamp;
                        self.next.push(v);
                    }
                }
            }
            if self.next.is_empty() {
                return None;
            }
            std::mem::swap(&mut self.frontier, &mut self.next);
        }
        None
    }
}

/// [`SequenceStats`] of `g` on `data` (nearest neuron by plain Euclidean distance).
pub fn sequence_preservation(g: &Graph, data: &Dataset) -> SequenceStats {
    let near = Nearest::new(g);
    let csr = g.csr();
    let n = g.n_neurons();
    let per_traj: Vec<(usize, usize, usize, usize)> = (0..data.n_trajectories())
        .into_par_iter()
        .map_init(
            || HopScratch::new(n),
            |scratch, t| {
                let tr = data.trajectory(t);
                let bmu: Vec<usize> = tr
                    .chunks_exact(data.dof())
                    .map(|q| near.nearest2(q).0)
                    .collect();
                let (mut pairs, mut same, mut adj, mut far) = (0, 0, 0, 0);
                for w in bmu.windows(2) {
                    let h = scratch.hops_capped(&csr, w[0], w[1], FAR_HOPS);
                    pairs += 1;
                    same += usize::from(h == Some(0));
                    adj += usize::from(matches!(h, Some(0 | 1)));
                    far += usize::from(h.is_none());
                }
                (pairs, same, adj, far)
            },
        )
        .collect();
    let (pairs, same, adj, far) = per_traj.iter().fold((0, 0, 0, 0), |a, b| {
        (a.0 + b.0, a.1 + b.1, a.2 + b.2, a.3 + b.3)
    });
    let share = |k: usize| {
        if pairs == 0 {
            f64::NAN
        } else {
            k as f64 / pairs as f64
        }
    };
    SequenceStats {
        pairs,
        same: share(same),
        adjacent: share(adj),
        far: share(far),
    }
}

/// Length of the shortest path from `a` to `b` in `csr`, edges weighted by the Euclidean
/// distance of their weights (Dijkstra); `None` if `b` is unreachable.
pub fn shortest_length(g: &Graph, csr: &Csr, a: usize, b: usize) -> Option<f64> {
    let n = g.n_neurons();
    let mut dist = vec![f64::INFINITY; n];
    let mut heap = BinaryHeap::new();
    dist[a] = 0.0;
    // Non-negative f64 bit patterns order like the values.
    heap.push(Reverse((0f64.to_bits(), a as u32)));
    while let Some(Reverse((bits, u))) = heap.pop() {
        let (d, u) = (f64::from_bits(bits), u as usize);
        if u == b {
            return Some(d);
        }
        if d > dist[u] {
            continue;
        }
        for &v in csr.neighbors(u) {
            let v = v as usize;
            let nd = d + dist2(g.weight(u), g.weight(v)).sqrt();
            if nd < dist[v] {
                dist[v] = nd;
                heap.push(Reverse((nd.to_bits(), v as u32)));
            }
        }
    }
    None
}

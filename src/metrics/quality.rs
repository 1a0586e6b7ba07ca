//! QE, TE, C-measure and components (SPEC §10.1–10.3).

use rayon::prelude::*;

use crate::data::Dataset;
use crate::graph::{Csr, Graph};
use crate::plan::search::{self, Exclusion, Scratch};
use crate::plan::IndexedGraph;

/// Exact nearest-neuron search: the neurons sorted along the axis their
/// weights spread most on (structure of arrays in that order), each query
/// scanned outward from its place on that axis, nearer side first, until
/// that axis alone puts the next neuron farther than the second best. The
/// distances are the sums a brute force computes (same terms, same order),
/// so the answers are the brute force's, ties included (lowest index).
#[derive(Debug, Clone)]
pub struct Nearest {
    /// `cols[k][p]`: coordinate `k` of the neuron at sorted position `p`.
    cols: Vec<Vec<f64>>,
    /// The neuron index at each sorted position.
    order: Vec<usize>,
    axis: usize,
}

impl Nearest {
    /// Indexes the weights of `g`.
    pub fn new(g: &Graph) -> Self {
        let (n, dof) = (g.n_neurons(), g.dof());
        let spread = |k: usize| {
            let mean = (0..n).map(|i| g.weight(i)[k]).sum::<f64>() / n.max(1) as f64;
            (0..n).map(|i| (g.weight(i)[k] - mean).powi(2)).sum::<f64>()
        };
        let axis = (0..dof)
            .map(|k| (k, spread(k)))
            .fold((0, f64::NEG_INFINITY), |b, c| if c.1 > b.1 { c } else { b })
            .0;
        let mut order: Vec<usize> = (0..n).collect();
        // A graph has at least one coordinate (`Graph::new` refuses dof 0).
        order.sort_by(|&a, &b| {
            g.weight(a)[axis]
                .total_cmp(&g.weight(b)[axis])
                .then(a.cmp(&b))
        });
        let cols = (0..dof)
            .map(|k| order.iter().map(|&i| g.weight(i)[k]).collect())
            .collect();
        Nearest { cols, order, axis }
    }

    /// `(s1, ‖x − w_s1‖, s2)`: the two nearest neurons (ties: lowest index); `s2` is
    /// `usize::MAX` for a one-neuron graph.
    pub fn nearest2(&self, x: &[f64]) -> (usize, f64, usize) {
        let n = self.order.len();
        let (mut s1, mut d1, mut s2, mut d2) =
            (usize::MAX, f64::INFINITY, usize::MAX, f64::INFINITY);
        let along = &self.cols[self.axis];
        let xa = x[self.axis];
        let mid = along.partition_point(|&w| w < xa);
        let (mut lo, mut hi) = (mid, mid);
        while lo > 0 || hi < n {
            let gap = |p: usize| {
                let t = xa - along[p];
                t * t
            };
            let (tl, tr) = (
                if lo > 0 { gap(lo - 1) } else { f64::INFINITY },
                if hi < n { gap(hi) } else { f64::INFINITY },
            );
            let (t2, p) = if lo > 0 && (hi == n || tl <= tr) {
                lo -= 1;
                (tl, lo)
            } else {
                hi += 1;
                (tr, hi - 1)
            };
            // The sum over every axis is at least this axis's term (adding
            // non-negative terms never rounds below it).
            if t2 > d2 {
                break;
            }
            let mut d = 0.0;
            for (c, &xv) in self.cols.iter().zip(x) {
                let t = xv - c[p];
                d += t * t;
            }
            let i = self.order[p];
            if d < d1 || (d == d1 && i < s1) {
                (s2, d2) = (s1, d1);
                (s1, d1) = (i, d);
            } else if d < d2 || (d == d2 && i < s2) {
                (s2, d2) = (i, d);
            }
        }
        (s1, d1.sqrt(), s2)
    }
}

/// `QE = (1/N) Σ_x min_i ‖x − w_i‖` over all samples of `data` (not squared).
pub fn quantization_error(g: &Graph, data: &Dataset) -> f64 {
    if data.is_empty() || g.n_neurons() == 0 {
        return f64::NAN;
    }
    let nn = Nearest::new(g);
    let dof = data.dof();
    let sum: f64 = data
        .flat()
        .par_chunks(dof * 256)
        .map(|block| {
            block
                .chunks_exact(dof)
                .map(|x| nn.nearest2(x).1)
                .sum::<f64>()
        })
        .sum();
    sum / data.n_samples() as f64
}

/// `TE`: fraction of samples whose two nearest neurons are not joined by an edge.
pub fn topographic_error(g: &Graph, data: &Dataset) -> f64 {
    if data.is_empty() || g.n_neurons() < 2 {
        return f64::NAN;
    }
    let nn = Nearest::new(g);
    let csr = g.csr();
    let dof = data.dof();
    let bad: usize = data
        .flat()
        .par_chunks(dof * 256)
        .map(|block| {
            block
                .chunks_exact(dof)
                .filter(|x| {
                    let (s1, _, s2) = nn.nearest2(x);
                    csr.neighbors(s1).binary_search(&(s2 as u32)).is_err()
                })
                .count()
        })
        .sum();
    bad as f64 / data.n_samples() as f64
}

/// C-measure and connectivity of a graph.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CmReport {
    /// Mean over reachable ordered pairs (i ≠ j) of `‖w_i − w_j‖ · hops(i, j)`.
    pub cm: f64,
    /// Reachable ordered pairs `|P|`.
    pub pairs: u64,
    /// Ordered pairs in different components, `M(M−1) − |P|`.
    pub unreachable_pairs: u64,
    /// Connected components (isolated neurons count as one each).
    pub components: usize,
}

/// The C-measure of SPEC §10.3: one BFS per source, parallel over sources.
pub fn c_measure(g: &Graph) -> CmReport {
    let n = g.n_neurons();
    let dof = g.dof();
    let w = g.weights();
    let ig = IndexedGraph::new(g.clone());
    let none = Exclusion::new(g.n_edges(), 0);
    let (sum, pairs) = (0..n)
        .into_par_iter()
        .map_init(
            || Scratch::new(n),
            |sc, s| {
                let ws = &w[s * dof..(s + 1) * dof];
                let reached = search::bfs(&ig, sc, &none, s as u32, None);
                let mut acc = 0.0;
                // Each unordered pair's distance once (from its lower index),
                // counted for both orders below: half the distance work.
                for &v in &sc.queue[1..reached] {
                    let v = v as usize;
                    if v < s {
                        continue;
                    }
                    let wv = &w[v * dof..(v + 1) * dof];
                    let d2: f64 = ws.iter().zip(wv).map(|(a, b)| (a - b) * (a - b)).sum();
                    acc += d2.sqrt() * sc.dist[v] as f64;
                }
                (acc, (reached - 1) as u64)
            },
        )
        .reduce(|| (0.0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    let sum = 2.0 * sum;
    let csr = &ig.csr;
    let all = (n as u64) * (n as u64).saturating_sub(1);
    CmReport {
        cm: if pairs > 0 {
            sum / pairs as f64
        } else {
            f64::NAN
        },
        pairs,
        unreachable_pairs: all - pairs,
        components: components(csr).1,
    }
}

/// Component label of every vertex (labels 0..count, in order of lowest member) and the count.
pub fn components(csr: &Csr) -> (Vec<u32>, usize) {
    let n = csr.n();
    let mut label = vec![u32::MAX; n];
    let mut count = 0u32;
    let mut stack = Vec::new();
    for s in 0..n {
        if label[s] != u32::MAX {
            continue;
        }
        label[s] = count;
        stack.push(s as u32);
        while let Some(v) = stack.pop() {
            for &u in csr.neighbors(v as usize) {
                if label[u as usize] == u32::MAX {
                    label[u as usize] = count;
                    stack.push(u);
                }
            }
        }
        count += 1;
    }
    (label, count as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The two smallest `(distance², index)` by looking at every neuron.
    fn brute(g: &Graph, x: &[f64]) -> (usize, f64, usize) {
        let mut all: Vec<(f64, usize)> = (0..g.n_neurons())
            .map(|i| {
                let d = g.weight(i).iter().zip(x).fold(0.0, |d, (w, v)| {
                    let t = v - w;
                    d + t * t
                });
                (d, i)
            })
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let second = all.get(1).map_or(usize::MAX, |a| a.1);
        (all[0].1, all[0].0.sqrt(), second)
    }

    #[test]
    fn the_sorted_scan_answers_as_the_brute_force_ties_included() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for (n, dof, grid) in [
            (1, 3, false),
            (2, 1, true),
            (300, 6, false),
            (400, 3, true),
            (50, 2, true),
        ] {
            // On a coarse grid many neurons share coordinates and distances.
            let coord = |rng: &mut rand_chacha::ChaCha8Rng| {
                let v: f64 = rng.random_range(-1.0..1.0);
                if grid {
                    (v * 3.0).round() / 3.0
                } else {
                    v
                }
            };
            let weights: Vec<f64> = (0..n * dof).map(|_| coord(&mut rng)).collect();
            let g = Graph::new(dof, weights, vec![]).unwrap();
            let nn = Nearest::new(&g);
            for _ in 0..500 {
                let x: Vec<f64> = (0..dof).map(|_| coord(&mut rng) * 1.2).collect();
                assert_eq!(nn.nearest2(&x), brute(&g, &x), "n {n}, dof {dof}, x {x:?}");
            }
        }
    }
}

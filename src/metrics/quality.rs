//! QE, TE, C-measure and components (SPEC §10.1–10.3).

use rayon::prelude::*;

use crate::data::Dataset;
use crate::graph::{Csr, Graph};
use crate::plan::search::{self, Exclusion, Scratch};
use crate::plan::IndexedGraph;

/// Exact nearest-neuron search over a structure-of-arrays weight copy.
#[derive(Debug, Clone)]
pub struct Nearest {
    cols: Vec<Vec<f64>>,
    n: usize,
}

impl Nearest {
    /// Indexes the weights of `g`.
    pub fn new(g: &Graph) -> Self {
        let n = g.n_neurons();
        let cols = (0..g.dof())
            .map(|k| (0..n).map(|i| g.weight(i)[k]).collect())
            .collect();
        Nearest { cols, n }
    }

    /// Squared distances of `x` to every neuron into `buf`.
    fn fill(&self, x: &[f64], buf: &mut Vec<f64>) {
        buf.clear();
        buf.resize(self.n, 0.0);
        for (c, &xv) in self.cols.iter().zip(x) {
            for (d, &w) in buf.iter_mut().zip(c) {
                let t = xv - w;
                *d += t * t;
            }
        }
    }

    /// `(s1, ‖x − w_s1‖, s2)`: the two nearest neurons (ties: lowest index); `s2` is
    /// `usize::MAX` for a one-neuron graph.
    pub fn nearest2(&self, x: &[f64], buf: &mut Vec<f64>) -> (usize, f64, usize) {
        self.fill(x, buf);
        let (mut s1, mut d1, mut s2, mut d2) =
            (usize::MAX, f64::INFINITY, usize::MAX, f64::INFINITY);
        for (i, &d) in buf.iter().enumerate() {
            if d < d1 {
                s2 = s1;
                d2 = d1;
                s1 = i;
                d1 = d;
            } else if d < d2 {
                s2 = i;
                d2 = d;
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
        .map_init(Vec::new, |buf, block| {
            block
                .chunks_exact(dof)
                .map(|x| nn.nearest2(x, buf).1)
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
        .map_init(Vec::new, |buf, block| {
            block
                .chunks_exact(dof)
                .filter(|x| {
                    let (s1, _, s2) = nn.nearest2(x, buf);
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

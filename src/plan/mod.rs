//! Planning on a learned graph: connection reduction (SPEC §11) and the
//! wavefront search (§12).
//!
//! The planner is written against [`GraphView`], so the same code runs on the
//! in-memory graph during evaluation and on the memory-mapped `.sonn` file in
//! the service (where it must not allocate per request).

pub mod bidir;
pub mod finish;
pub mod reduction;
pub mod smooth;
pub mod timing;
pub mod wavefront;

pub use bidir::BiWavefront;
pub use reduction::{reduce, ReductionReport};
pub use wavefront::{PlanError, PlanInfo, Wavefront};

use crate::graph::{Csr, Graph};

/// Read access to a planning graph: what the wavefront and NN lookup need.
pub trait GraphView {
    /// Joints per neuron.
    fn dof(&self) -> usize;
    /// Number of neurons.
    fn n_neurons(&self) -> usize;
    /// Neighbours of neuron `i`, ascending.
    fn neighbors(&self, i: usize) -> &[u32];
    /// Joint `k` of neuron `i` (radians).
    fn weight(&self, i: usize, k: usize) -> f64;
    /// Nearest neuron to `q` by Euclidean distance (ties: lowest index) and that distance.
    fn nearest(&self, q: &[f64]) -> (usize, f64);
}

/// An in-memory graph with its CSR adjacency, ready for planning.
#[derive(Debug, Clone)]
pub struct IndexedGraph {
    /// The graph.
    pub graph: Graph,
    /// Its adjacency.
    pub csr: Csr,
}

impl IndexedGraph {
    /// Builds the adjacency of `graph`.
    pub fn new(graph: Graph) -> Self {
        let csr = graph.csr();
        IndexedGraph { graph, csr }
    }
}

impl GraphView for IndexedGraph {
    fn dof(&self) -> usize {
        self.graph.dof()
    }
    fn n_neurons(&self) -> usize {
        self.graph.n_neurons()
    }
    #[inline]
    fn neighbors(&self, i: usize) -> &[u32] {
        self.csr.neighbors(i)
    }
    #[inline]
    fn weight(&self, i: usize, k: usize) -> f64 {
        self.graph.weights()[i * self.graph.dof() + k]
    }
    fn nearest(&self, q: &[f64]) -> (usize, f64) {
        // Brute force: evaluation-time only; the service uses the file's kd-tree.
        let mut best = (0usize, f64::INFINITY);
        for i in 0..self.graph.n_neurons() {
            let d = crate::sonn::distance::dist2(q, self.graph.weight(i));
            if d < best.1 {
                best = (i, d);
            }
        }
        (best.0, best.1.sqrt())
    }
}

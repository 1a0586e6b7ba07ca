//! Planning on a learned graph: connection reduction (SPEC §11), the
//! wavefront search (§12), the one search module every search uses
//! ([`search`]), the choice among the searches ([`Search`]), motion checks
//! ([`check`]), request validation ([`request`]), the request planner
//! ([`planner::Planner`]) and what a `.sonn` file holds for it ([`export`]:
//! every section computed and written; [`graph_image`]: the same in memory).
//! Nothing here knows the service: `crate::service` builds on this module,
//! never the reverse; the file format itself is `crate::graph::file`, below it.
//!
//! The searches are written against [`GraphView`], so the same code runs on the
//! in-memory graph during evaluation and on the memory-mapped `.sonn` file in
//! the service (where it must not allocate per request).

pub mod blend;
pub mod bridge;
pub mod check;
pub mod export;
pub mod finish;
pub mod image;
pub mod labels;
pub mod lazy;
pub mod limits;
pub mod planner;
pub mod reduction;
pub mod request;
pub mod search;
pub mod smooth;
pub mod timing;
pub mod wavefront;

pub use check::MotionCheck;
pub use image::{graph_image, labelled_graph_image, ImageError};
pub use planner::Planner;
pub use reduction::{reduce, ReductionReport};
pub use search::{Exclusion, Scratch};
pub use wavefront::{PlanError, PlanInfo, Wavefront};

use crate::graph::file::FileView;
use crate::graph::{Csr, Graph};

/// Graph search of the `.sonn` planner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Search {
    /// The file's hub labels (exact, goal-directed; A* with the label bound once
    /// an edge is excluded); files without labels use `Bidirectional`.
    #[default]
    Labels,
    /// Breadth-first from both ends: same hop count, far fewer neurons labelled.
    Bidirectional,
    /// The spec's wavefront from the goal (`sonnplan::plan::Wavefront`).
    Wavefront,
}

/// Read access to a planning graph: what the wavefront and NN lookup need.
pub trait GraphView {
    /// Joints per neuron.
    fn dof(&self) -> usize;
    /// Number of neurons.
    fn n_neurons(&self) -> usize;
    /// Neighbours of neuron `i`, ascending.
    fn neighbors(&self, i: usize) -> &[u32];
    /// Undirected edge id of each entry of `neighbors(i)` (parallel to it).
    fn edge_ids(&self, i: usize) -> &[u32];
    /// Number of undirected edges (edge ids are `0..n_edges`).
    fn n_edges(&self) -> usize;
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
    /// Edge id (index into `graph.edges()`) of each CSR entry.
    pub edge_ids: Vec<u32>,
}

impl IndexedGraph {
    /// Builds the adjacency of `graph`.
    pub fn new(graph: Graph) -> Self {
        let csr = graph.csr();
        let edge_ids = csr.edge_ids(graph.edges());
        IndexedGraph {
            graph,
            csr,
            edge_ids,
        }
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
    fn edge_ids(&self, i: usize) -> &[u32] {
        &self.edge_ids[self.csr.offsets[i] as usize..self.csr.offsets[i + 1] as usize]
    }
    fn n_edges(&self) -> usize {
        self.graph.n_edges()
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

/// The `.sonn` file as the service plans on it.
impl GraphView for FileView<'_> {
    fn dof(&self) -> usize {
        self.dof
    }
    fn n_neurons(&self) -> usize {
        self.n
    }
    #[inline]
    fn neighbors(&self, i: usize) -> &[u32] {
        self.neighbors_of(i)
    }
    #[inline]
    fn edge_ids(&self, i: usize) -> &[u32] {
        self.edge_ids_of(i)
    }
    fn n_edges(&self) -> usize {
        self.edges.len()
    }
    #[inline]
    fn weight(&self, i: usize, k: usize) -> f64 {
        assert!(k < self.dof);
        self.weights[i * self.dof + k] as f64
    }
    #[inline]
    fn nearest(&self, q: &[f64]) -> (usize, f64) {
        self.nearest_neuron(q)
    }
}

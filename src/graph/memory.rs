//! In-memory graph and its CSR adjacency.

use thiserror::Error;

/// Why a [`Graph`] could not be built.
#[derive(Debug, Error, PartialEq)]
pub enum GraphError {
    /// The weight buffer is not a whole number of `dof`-long vectors.
    #[error("weights have {len} values, not a multiple of dof = {dof}")]
    Ragged {
        /// Number of values given.
        len: usize,
        /// Joint count.
        dof: usize,
    },
    /// An edge names a neuron that does not exist.
    #[error("edge ({a}, {b}) names a neuron >= {n}")]
    IndexOutOfRange {
        /// One end.
        a: u32,
        /// Other end.
        b: u32,
        /// Number of neurons.
        n: usize,
    },
    /// An edge joins a neuron to itself.
    #[error("edge ({a}, {a}) is a self-loop")]
    SelfLoop {
        /// The neuron.
        a: u32,
    },
}

/// Neurons and undirected edges. Edges are stored once each as `[min, max]`,
/// sorted, without duplicates.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Graph {
    dof: usize,
    /// `n × dof` weights (radians).
    weights: Vec<f64>,
    edges: Vec<[u32; 2]>,
}

/// Compressed sparse rows: neighbours of `i` are `neighbors[offsets[i]..offsets[i+1]]`,
/// in ascending index order (the spec's BFS visiting order).
#[derive(Debug, Clone, PartialEq)]
pub struct Csr {
    /// `n + 1` offsets.
    pub offsets: Vec<u32>,
    /// Concatenated neighbour lists, each ascending.
    pub neighbors: Vec<u32>,
}

impl Csr {
    /// Number of vertices.
    pub fn n(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Neighbours of `i`, ascending.
    #[inline]
    pub fn neighbors(&self, i: usize) -> &[u32] {
        &self.neighbors[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Edge id of every entry: `edges` are sorted `[min, max]` (as [`Graph`]
    /// keeps them), so a binary search finds each.
    pub fn edge_ids(&self, edges: &[[u32; 2]]) -> Vec<u32> {
        let mut ids = vec![0u32; self.neighbors.len()];
        for i in 0..self.n() {
            let (lo, hi) = (self.offsets[i] as usize, self.offsets[i + 1] as usize);
            for (e, &j) in ids[lo..hi].iter_mut().zip(&self.neighbors[lo..hi]) {
                let key = [(i as u32).min(j), (i as u32).max(j)];
                *e = edges.binary_search(&key).expect("CSR entry has an edge") as u32;
            }
        }
        ids
    }
}

impl Graph {
    /// Builds a graph; edges may come in any order and orientation, duplicates are merged.
    pub fn new(dof: usize, weights: Vec<f64>, edges: Vec<[u32; 2]>) -> Result<Self, GraphError> {
        if dof == 0 || !weights.len().is_multiple_of(dof) {
            return Err(GraphError::Ragged {
                len: weights.len(),
                dof,
            });
        }
        let n = weights.len() / dof;
        let mut norm = Vec::with_capacity(edges.len());
        for [a, b] in edges {
            if a as usize >= n || b as usize >= n {
                return Err(GraphError::IndexOutOfRange { a, b, n });
            }
            if a == b {
                return Err(GraphError::SelfLoop { a });
            }
            norm.push([a.min(b), a.max(b)]);
        }
        norm.sort_unstable();
        norm.dedup();
        Ok(Graph {
            dof,
            weights,
            edges: norm,
        })
    }

    /// Joints per neuron.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Number of neurons.
    pub fn n_neurons(&self) -> usize {
        self.weights.len() / self.dof
    }

    /// Number of undirected edges (the paper's "# Con.").
    pub fn n_edges(&self) -> usize {
        self.edges.len()
    }

    /// Weight vector of neuron `i`.
    #[inline]
    pub fn weight(&self, i: usize) -> &[f64] {
        &self.weights[i * self.dof..(i + 1) * self.dof]
    }

    /// All weights, flat.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Edges as sorted `[min, max]` pairs.
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.edges
    }

    /// The same neurons with another edge set (used by connection reduction).
    pub fn with_edges(&self, edges: Vec<[u32; 2]>) -> Result<Graph, GraphError> {
        Graph::new(self.dof, self.weights.clone(), edges)
    }

    /// CSR adjacency with ascending neighbour lists.
    pub fn csr(&self) -> Csr {
        let n = self.n_neurons();
        let mut deg = vec![0u32; n + 1];
        for &[a, b] in &self.edges {
            deg[a as usize + 1] += 1;
            deg[b as usize + 1] += 1;
        }
        for i in 0..n {
            deg[i + 1] += deg[i];
        }
        let offsets = deg;
        let mut fill = offsets.clone();
        let mut neighbors = vec![0u32; 2 * self.edges.len()];
        for &[a, b] in &self.edges {
            neighbors[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
            neighbors[fill[b as usize] as usize] = a;
            fill[b as usize] += 1;
        }
        for i in 0..n {
            neighbors[offsets[i] as usize..offsets[i + 1] as usize].sort_unstable();
        }
        Csr { offsets, neighbors }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalises_edges_and_builds_sorted_csr() {
        let g = Graph::new(1, vec![0.0, 1.0, 2.0], vec![[2, 0], [0, 1], [0, 2]]).unwrap();
        assert_eq!(g.edges(), &[[0, 1], [0, 2]]);
        let c = g.csr();
        assert_eq!(c.neighbors(0), &[1, 2]);
        assert_eq!(c.neighbors(1), &[0]);
        assert_eq!(c.neighbors(2), &[0]);
    }

    #[test]
    fn rejects_bad_edges() {
        assert!(matches!(
            Graph::new(1, vec![0.0], vec![[0, 1]]),
            Err(GraphError::IndexOutOfRange { .. })
        ));
        assert_eq!(
            Graph::new(1, vec![0.0, 1.0], vec![[1, 1]]),
            Err(GraphError::SelfLoop { a: 1 })
        );
    }
}

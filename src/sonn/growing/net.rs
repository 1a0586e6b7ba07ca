//! The state every network on the shared stores carries (GNG, MGNG, γ-GNG): neurons,
//! edges, the step counter, the blocked winners and the deletion count, with the
//! bookkeeping that keeps them consistent when neurons come and go.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use super::super::ModelCore;
use super::edges::Edges;
use super::neurons::Neurons;
use super::winners::Blocked;
use crate::graph::Graph;

/// Neurons, edges and counters of a growing network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Net {
    /// Joints per neuron.
    pub dof: usize,
    /// Weights, contexts and errors or counters.
    pub neurons: Neurons,
    /// Edges with ages.
    pub edges: Edges,
    /// Global step counter t.
    pub t: u64,
    /// The last B winners, oldest first (SPEC §0.2).
    pub recent: VecDeque<usize>,
    /// B, the number of blocked winners.
    pub blocked: usize,
    /// Neurons deleted so far (they lost their last edge).
    pub deleted: u64,
    /// Euclidean distance of the last sample to its winner's pre-update weight.
    pub last_dist: Option<f64>,
}

impl Net {
    /// A network of `neurons` without edges, blocking the last `blocked` winners.
    pub fn new(dof: usize, neurons: Neurons, blocked: usize) -> Self {
        Net {
            dof,
            edges: Edges::new(neurons.len()),
            neurons,
            t: 0,
            recent: VecDeque::new(),
            blocked,
            deleted: 0,
            last_dist: None,
        }
    }

    /// The blocking of the next search; `second_too` bars blocked neurons from s2 as well.
    pub fn blocking(&self, second_too: bool) -> Blocked<'_> {
        Blocked {
            recent: &self.recent,
            second_too,
        }
    }

    /// Records winner `s1` in the FIFO of blocked winners.
    pub fn note_winner(&mut self, s1: usize) {
        if self.blocked > 0 {
            self.recent.push_back(s1);
            while self.recent.len() > self.blocked {
                self.recent.pop_front();
            }
        }
    }

    /// Removes neuron `i` with its edges; later neurons shift down by one.
    pub fn remove_neuron(&mut self, i: usize) {
        self.deleted += 1;
        self.edges.remove_node(i);
        self.neurons.remove(i);
        self.recent.retain(|&b| b != i);
        for b in self.recent.iter_mut() {
            if *b > i {
                *b -= 1;
            }
        }
    }

    /// Appends a neuron between `q` and `f` (weight `w`, contexts `c`, counter `e`) and
    /// replaces edge `{q, f}` by `{q, new}`, `{new, f}`; returns the new index.
    pub fn insert_between(&mut self, q: usize, f: usize, w: &[f64], c: &[f64], e: f64) -> usize {
        self.neurons.push(w, c, e);
        self.edges.push_node();
        let l = self.neurons.len() - 1;
        super::insertion::rewire(&mut self.edges, q, f, l);
        l
    }
}

impl ModelCore for Net {
    fn n_neurons(&self) -> usize {
        self.neurons.len()
    }
    fn n_edges(&self) -> usize {
        self.edges.count()
    }
    fn graph(&self) -> Graph {
        Graph::new(self.dof, self.neurons.weights_flat(), self.edges.pairs())
            .expect("edges join existing, distinct neurons and are renumbered with them")
    }
    fn steps(&self) -> u64 {
        self.t
    }
    fn dof(&self) -> usize {
        self.dof
    }
    fn last_bmu_distance(&self) -> Option<f64> {
        self.last_dist
    }
    fn deleted_neurons(&self) -> u64 {
        self.deleted
    }
}

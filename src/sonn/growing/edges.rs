//! Edge stores of the growing models: undirected edges with ages ([`Edges`]; GNG,
//! MGNG, γ-GNG, SGNG's topological links) and directed ones ([`Arcs`]; SGNG's
//! temporal links), both per-node lists in one [`Adjacency`]. Node removal is
//! order-preserving: later nodes shift down by one.

use serde::{Deserialize, Serialize};

/// An entry of a node's list: the other node first, then what the store keeps.
pub trait Entry: Clone {
    /// The other node of the edge (mutable, to renumber).
    fn other_mut(&mut self) -> &mut u32;
}

impl Entry for (u32, u32) {
    fn other_mut(&mut self) -> &mut u32 {
        &mut self.0
    }
}

impl Entry for (u32, u32, bool) {
    fn other_mut(&mut self) -> &mut u32 {
        &mut self.0
    }
}

/// Per-node lists of incident edges, every edge stored at both ends, and the number of
/// edges.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Adjacency<T> {
    adj: Vec<Vec<T>>,
    count: usize,
}

/// Undirected edges with integer ages, as per-node adjacency lists `(neighbour, age)`.
/// Both directions are stored and kept equal, so a node's incident edges are one slice.
pub type Edges = Adjacency<(u32, u32)>;

/// Directed temporal edges with ages, stored at both ends: `(other, age, outgoing)`.
pub type Arcs = Adjacency<(u32, u32, bool)>;

impl<T: Entry> Adjacency<T> {
    /// `n` nodes without edges.
    pub fn new(n: usize) -> Self {
        Adjacency {
            adj: vec![Vec::new(); n],
            count: 0,
        }
    }

    /// Appends a node without edges.
    pub fn push_node(&mut self) {
        self.adj.push(Vec::new());
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.adj.len()
    }

    /// Number of edges (for [`Arcs`], of directed edges).
    pub fn count(&self) -> usize {
        self.count
    }

    /// Number of edges (in or out) at node `i`.
    pub fn degree(&self, i: usize) -> usize {
        self.adj[i].len()
    }

    /// Drops the list of node `i`, whose edges are gone; nodes above `i` shift down by one.
    fn drop_node(&mut self, i: usize) {
        debug_assert!(self.adj[i].is_empty(), "node still has edges");
        self.adj.remove(i);
        let iu = i as u32;
        for list in &mut self.adj {
            for e in list.iter_mut() {
                let o = e.other_mut();
                if *o > iu {
                    *o -= 1;
                }
            }
        }
    }
}

impl Edges {
    /// `(neighbour, age)` of node `i`, in creation order.
    pub fn neighbors(&self, i: usize) -> &[(u32, u32)] {
        &self.adj[i]
    }

    /// Age of edge `{i, j}`, if it exists.
    pub fn age(&self, i: usize, j: usize) -> Option<u32> {
        self.adj[i]
            .iter()
            .find(|(n, _)| *n as usize == j)
            .map(|&(_, a)| a)
    }

    fn set_half(&mut self, i: usize, j: usize, age: u32) -> bool {
        match self.adj[i].iter_mut().find(|(n, _)| *n as usize == j) {
            Some(e) => {
                e.1 = age;
                true
            }
            None => {
                self.adj[i].push((j as u32, age));
                false
            }
        }
    }

    /// Creates edge `{i, j}` with age 0, or resets its age to 0.
    pub fn connect(&mut self, i: usize, j: usize) {
        debug_assert_ne!(i, j, "self-loop");
        let existed = self.set_half(i, j, 0);
        self.set_half(j, i, 0);
        if !existed {
            self.count += 1;
        }
    }

    /// Removes edge `{i, j}`; returns whether it existed.
    pub fn disconnect(&mut self, i: usize, j: usize) -> bool {
        let before = self.adj[i].len();
        self.adj[i].retain(|(n, _)| *n as usize != j);
        if self.adj[i].len() == before {
            return false;
        }
        self.adj[j].retain(|(n, _)| *n as usize != i);
        self.count -= 1;
        true
    }

    /// Adds 1 to the age of edge `{i, j}` (which must exist) on both ends.
    pub fn bump_age(&mut self, i: usize, j: usize) {
        if let Some(e) = self.adj[i].iter_mut().find(|(n, _)| *n as usize == j) {
            e.1 += 1;
            let a = e.1;
            self.set_half(j, i, a);
        }
    }

    /// Adds 1 to the age of every edge at `i`, except the edge to `except`.
    pub fn age_incident(&mut self, i: usize, except: Option<usize>) {
        for k in 0..self.adj[i].len() {
            let (j, _) = self.adj[i][k];
            if Some(j as usize) == except {
                continue;
            }
            self.adj[i][k].1 += 1;
            let a = self.adj[i][k].1;
            self.set_half(j as usize, i, a);
        }
    }

    /// Removes the edges at `i` older than `max_edge_age` (age > max_edge_age) and returns the
    /// nodes (endpoints of removed edges, `i` included) left without any edge, ascending.
    /// Only the winner's edges age, so only they can expire.
    pub fn expire_incident(&mut self, i: usize, max_edge_age: u32) -> Vec<usize> {
        let old: Vec<usize> = self.adj[i]
            .iter()
            .filter(|(_, a)| *a > max_edge_age)
            .map(|(j, _)| *j as usize)
            .collect();
        let mut lost = Vec::new();
        for &j in &old {
            self.disconnect(i, j);
            if self.adj[j].is_empty() {
                lost.push(j);
            }
        }
        if !old.is_empty() && self.adj[i].is_empty() {
            lost.push(i);
        }
        lost.sort_unstable();
        lost
    }

    /// Removes node `i` (its edges too); nodes above `i` shift down by one.
    pub fn remove_node(&mut self, i: usize) {
        let nb: Vec<usize> = self.adj[i].iter().map(|(j, _)| *j as usize).collect();
        for j in nb {
            self.disconnect(i, j);
        }
        self.drop_node(i);
    }

    /// Every edge once, as `[min, max]`, sorted.
    pub fn pairs(&self) -> Vec<[u32; 2]> {
        let mut v = Vec::with_capacity(self.count);
        for (i, list) in self.adj.iter().enumerate() {
            for &(j, _) in list {
                if (i as u32) < j {
                    v.push([i as u32, j]);
                }
            }
        }
        v.sort_unstable();
        v
    }

    /// Every edge once with its age, as `(min, max, age)`, sorted.
    pub fn pairs_with_ages(&self) -> Vec<(u32, u32, u32)> {
        let mut v = Vec::with_capacity(self.count);
        for (i, list) in self.adj.iter().enumerate() {
            for &(j, a) in list {
                if (i as u32) < j {
                    v.push((i as u32, j, a));
                }
            }
        }
        v.sort_unstable();
        v
    }
}

impl Arcs {
    fn find(&mut self, i: usize, j: usize, out: bool) -> Option<&mut (u32, u32, bool)> {
        self.adj[i]
            .iter_mut()
            .find(|(n, _, o)| *n as usize == j && *o == out)
    }

    /// Creates `i → j` at age 0 or resets its age.
    pub fn connect(&mut self, i: usize, j: usize) {
        if let Some(e) = self.find(i, j, true) {
            e.1 = 0;
            self.find(j, i, false).expect("stored at both ends").1 = 0;
        } else {
            self.adj[i].push((j as u32, 0, true));
            self.adj[j].push((i as u32, 0, false));
            self.count += 1;
        }
    }

    /// Removes `i → j`.
    fn remove(&mut self, i: usize, j: usize) {
        self.adj[i].retain(|&(n, _, o)| !(n as usize == j && o));
        self.adj[j].retain(|&(n, _, o)| n as usize != i || o);
        self.count -= 1;
    }

    /// Adds 1 to the age of every arc at `i` except `except = (from, to)`.
    pub fn age_incident(&mut self, i: usize, except: Option<(usize, usize)>) {
        for k in 0..self.adj[i].len() {
            let (j, _, out) = self.adj[i][k];
            let (from, to) = if out {
                (i, j as usize)
            } else {
                (j as usize, i)
            };
            if Some((from, to)) == except {
                continue;
            }
            self.adj[i][k].1 += 1;
            let a = self.adj[i][k].1;
            self.find(j as usize, i, !out)
                .expect("stored at both ends")
                .1 = a;
        }
    }

    /// Removes arcs at `i` with age > `max_age`; returns the other ends.
    pub fn expire_incident(&mut self, i: usize, max_age: u32) -> Vec<usize> {
        let old: Vec<(usize, bool)> = self.adj[i]
            .iter()
            .filter(|(_, a, _)| *a > max_age)
            .map(|&(j, _, o)| (j as usize, o))
            .collect();
        for &(j, out) in &old {
            if out {
                self.remove(i, j);
            } else {
                self.remove(j, i);
            }
        }
        old.into_iter().map(|(j, _)| j).collect()
    }

    /// Removes node `i` and its arcs; nodes above `i` shift down by one.
    pub fn remove_node(&mut self, i: usize) {
        let all: Vec<(usize, bool)> = self.adj[i]
            .iter()
            .map(|&(j, _, o)| (j as usize, o))
            .collect();
        for (j, out) in all {
            if out {
                self.remove(i, j);
            } else {
                self.remove(j, i);
            }
        }
        self.drop_node(i);
    }

    /// Every arc as `(from, to, age)`, sorted.
    pub fn arcs(&self) -> Vec<(u32, u32, u32)> {
        let mut v: Vec<(u32, u32, u32)> = self
            .adj
            .iter()
            .enumerate()
            .flat_map(|(i, l)| {
                l.iter()
                    .filter(|e| e.2)
                    .map(move |&(j, a, _)| (i as u32, j, a))
            })
            .collect();
        v.sort_unstable();
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_age_expire_and_renumber() {
        let mut e = Edges::new(4);
        e.connect(0, 1);
        e.connect(1, 2);
        e.connect(3, 1);
        e.age_incident(1, Some(2));
        assert_eq!(e.pairs_with_ages(), vec![(0, 1, 1), (1, 2, 0), (1, 3, 1)]);
        e.age_incident(1, None);
        // Ages now (0,1)=2, (1,2)=1, (1,3)=2: max age 1 removes the two age-2 edges.
        assert_eq!(e.expire_incident(1, 1), vec![0, 3]);
        assert_eq!(e.count(), 1);
        e.remove_node(0);
        assert_eq!(e.pairs(), vec![[0, 1]]);
    }
}

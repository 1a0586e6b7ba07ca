//! [`FileView`]: typed slices of a validated graph, the one way searches and
//! nearest-neighbour lookups read a `.sonn` file.
//!
//! [`GraphFile`] owns the image and hands out whole sections; per-neuron
//! navigation lives here only, so the planner, the tests and the benchmarks
//! all read a file through the same code.

use super::format::{EdgeSweep, ToolBall};
use super::kdtree;
use super::open::GraphFile;

/// Typed slices of a validated file, made once (a handful of casts) and then
/// used without any per-access conversion: the service takes one view per
/// request. Made by [`GraphFile::view`]; the searches read it as a
/// `crate::plan::GraphView`.
#[derive(Debug, Clone, Copy)]
pub struct FileView<'a> {
    /// Joints per neuron.
    pub dof: usize,
    /// Neurons.
    pub n: usize,
    /// Weights, `n × dof`.
    pub weights: &'a [f32],
    /// CSR offsets, `n + 1`.
    pub offsets: &'a [u32],
    /// Neighbour lists, `2m`.
    pub neighbors: &'a [u32],
    /// Edge id per CSR entry, `2m`.
    pub edge_ids: &'a [u32],
    /// Undirected edges `[min, max]` by edge id.
    pub edges: &'a [[u32; 2]],
    /// Chebyshev length by edge id.
    pub edge_lengths: &'a [f32],
    /// Tool sweep bound by edge id.
    pub edge_sweeps: &'a [EdgeSweep],
    /// Tool position and radius per neuron.
    pub tool_balls: &'a [ToolBall],
    kd_perm: &'a [u32],
    kd_split: &'a [u8],
    kd_points: &'a [f32],
}

impl GraphFile {
    /// Typed slices for planning and lookups (see [`FileView`]).
    pub fn view(&self) -> FileView<'_> {
        FileView {
            dof: self.dof,
            n: self.n,
            weights: self.weights(),
            offsets: self.offsets(),
            neighbors: self.all_neighbors(),
            edge_ids: self.all_edge_ids(),
            edges: self.edges(),
            edge_lengths: self.edge_lengths(),
            edge_sweeps: self.edge_sweeps(),
            tool_balls: self.tool_balls(),
            kd_perm: self.kd_perm(),
            kd_split: self.kd_split(),
            kd_points: self.kd_points(),
        }
    }
}

impl<'a> FileView<'a> {
    /// Neighbours of `i`, strictly ascending. Panics if `i >= n`.
    #[inline]
    pub fn neighbors_of(&self, i: usize) -> &'a [u32] {
        &self.neighbors[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }
    /// Edge ids parallel to [`FileView::neighbors_of`]. Panics if `i >= n`.
    #[inline]
    pub fn edge_ids_of(&self, i: usize) -> &'a [u32] {
        &self.edge_ids[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }
    /// Edge id of the edge between `a` and `b`, if there is one (binary search
    /// in `a`'s list); `None` also for a neuron that does not exist.
    #[inline]
    pub fn edge_id(&self, a: u32, b: u32) -> Option<u32> {
        if a as usize >= self.n {
            return None;
        }
        let k = self.neighbors_of(a as usize).binary_search(&b).ok()?;
        Some(self.edge_ids_of(a as usize)[k])
    }
    /// Weight vector of neuron `i` as stored (f32). Panics if `i >= n`.
    #[inline]
    pub fn weight_f32(&self, i: usize) -> &'a [f32] {
        &self.weights[i * self.dof..(i + 1) * self.dof]
    }
    /// Nearest neuron to `q` (`dof` values) through the kd-tree: `(neuron,
    /// Euclidean distance)`, ties to the lowest index. Panics if `q.len() != dof`.
    #[inline]
    pub fn nearest_neuron(&self, q: &[f64]) -> (usize, f64) {
        assert_eq!(q.len(), self.dof, "query has the wrong number of joints");
        let (i, d2) = kdtree::nearest(self.kd_perm, self.kd_split, self.kd_points, self.dof, q);
        (i, d2.sqrt())
    }
    /// The same answer as [`FileView::nearest_neuron`] by brute force (for tests and benchmarks).
    pub fn nearest_brute(&self, q: &[f64]) -> (usize, f64) {
        assert_eq!(q.len(), self.dof, "query has the wrong number of joints");
        let (i, d2) = kdtree::nearest_brute(self.weights, self.dof, q);
        (i, d2.sqrt())
    }
    /// Nearest neuron within Euclidean distance `max_dist` (kd-tree), `None` if
    /// there is none: what the service needs for its snap limit, and cheap for
    /// far queries, which the limit prunes from the start.
    #[inline]
    pub fn nearest_within(&self, q: &[f64], max_dist: f64) -> Option<(usize, f64)> {
        assert_eq!(q.len(), self.dof, "query has the wrong number of joints");
        let (i, d2) = kdtree::nearest_within(
            self.kd_perm,
            self.kd_split,
            self.kd_points,
            self.dof,
            q,
            max_dist * max_dist,
        );
        (i != usize::MAX).then(|| (i, d2.sqrt()))
    }
    /// The `out.len()` nearest neurons within Euclidean distance `max_dist`
    /// (kd-tree), into `out` as `(neuron, distance)` in order of distance
    /// (ties: lower index first); returns how many. No allocation.
    pub fn k_nearest_within(&self, q: &[f64], max_dist: f64, out: &mut [(usize, f64)]) -> usize {
        assert_eq!(q.len(), self.dof, "query has the wrong number of joints");
        let n = kdtree::k_nearest_within(
            self.kd_perm,
            self.kd_split,
            self.kd_points,
            self.dof,
            q,
            max_dist * max_dist,
            out,
        );
        for c in &mut out[..n] {
            c.1 = c.1.sqrt();
        }
        n
    }
}

// The service shares one validated file between threads.
const _: fn() = || {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<GraphFile>();
    send_sync::<FileView<'static>>();
};

//! The one search module: every graph search of the crate (the spec's
//! wavefront, the bidirectional BFS, the reduction's connectivity checks, the
//! metrics' BFS and the goal-directed A*) runs on a [`Scratch`] and skips the
//! edges of an [`Exclusion`].
//!
//! Both are allocated once (sized to the graph) and reused: per-node and
//! per-edge entries carry a stamp, so starting a new search or a new request
//! is one increment, never a clear. Nothing here allocates once sized.

use super::GraphView;

/// Marks at or above this value are reserved (see [`Exclusion::exclude_always`]).
const ALWAYS: u32 = u32::MAX;

/// Undirected edges (by edge id) a search must not use.
///
/// Two layers: edges excluded *for this request* ([`Exclusion::insert`],
/// forgotten by [`Exclusion::clear`]) and edges excluded *always*
/// ([`Exclusion::exclude_always`]: e.g. edges whose whole-arm sweep collides
/// with the static scene). `contains` is one load and two compares.
#[derive(Debug, Clone, Default)]
pub struct Exclusion {
    mark: Vec<u32>,
    cur: u32,
    /// Request-layer ids, in insertion order.
    list: Vec<u32>,
    always: usize,
}

impl Exclusion {
    /// Room for edge ids `0..n_edges`; the request list is reserved for `cap` ids
    /// (more grow it once).
    pub fn new(n_edges: usize, cap: usize) -> Self {
        Exclusion {
            mark: vec![0; n_edges],
            cur: 1,
            list: Vec::with_capacity(cap),
            always: 0,
        }
    }

    /// Grows to `n_edges` (allocates only when larger than before).
    pub fn ensure(&mut self, n_edges: usize) {
        if self.mark.len() < n_edges {
            self.mark.resize(n_edges, 0);
        }
    }

    /// Forgets the request layer (O(1); the always layer stays).
    pub fn clear(&mut self) {
        self.list.clear();
        self.cur += 1;
        if self.cur == ALWAYS {
            for m in self.mark.iter_mut().filter(|m| **m != ALWAYS) {
                *m = 0;
            }
            self.cur = 1;
        }
    }

    /// Excludes `e` for this request; false if it was excluded already.
    #[inline]
    pub fn insert(&mut self, e: u32) -> bool {
        let m = &mut self.mark[e as usize];
        if *m == self.cur || *m == ALWAYS {
            return false;
        }
        *m = self.cur;
        self.list.push(e);
        true
    }

    /// Allows `e` again in this request (not one excluded always).
    pub fn remove(&mut self, e: u32) {
        if self.mark[e as usize] == self.cur {
            self.mark[e as usize] = 0;
            if let Some(k) = self.list.iter().rposition(|&x| x == e) {
                self.list.swap_remove(k);
            }
        }
    }

    /// Allows again the request-layer ids inserted after the first `len`
    /// (undoes a tentative batch of exclusions).
    pub fn truncate(&mut self, len: usize) {
        for &e in &self.list[len.min(self.list.len())..] {
            if self.mark[e as usize] == self.cur {
                self.mark[e as usize] = 0;
            }
        }
        self.list.truncate(len);
    }

    /// Excludes `e` for every request (until [`Exclusion::reset_always`]).
    pub fn exclude_always(&mut self, e: u32) {
        if self.mark[e as usize] != ALWAYS {
            self.mark[e as usize] = ALWAYS;
            self.always += 1;
        }
    }

    /// Drops both layers.
    pub fn reset_always(&mut self) {
        self.mark.iter_mut().for_each(|m| *m = 0);
        self.list.clear();
        self.cur = 1;
        self.always = 0;
    }

    /// Whether a search must skip edge `e`.
    #[inline]
    pub fn contains(&self, e: u32) -> bool {
        let m = self.mark[e as usize];
        m == self.cur || m == ALWAYS
    }

    /// Edges excluded for this request (insertion order).
    pub fn request_ids(&self) -> &[u32] {
        &self.list
    }

    /// Count of the request layer.
    pub fn len(&self) -> usize {
        self.list.len()
    }

    /// True if the request layer is empty.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// Count of the always layer.
    pub fn always_len(&self) -> usize {
        self.always
    }

    /// Excludes, for this request, each undirected pair `[a, b]` that is an edge of `g`
    /// (pairs that are not edges are ignored). The wavefront's pair-list API.
    pub fn insert_pairs(&mut self, g: &impl GraphView, pairs: &[[u32; 2]]) {
        for &[a, b] in pairs {
            if let Some(e) = edge_between(g, a, b) {
                self.insert(e);
            }
        }
    }
}

/// Edge id of `a`–`b` in `g`, if they are adjacent.
#[inline]
pub fn edge_between(g: &impl GraphView, a: u32, b: u32) -> Option<u32> {
    if a as usize >= g.n_neurons() {
        return None;
    }
    let k = g.neighbors(a as usize).binary_search(&b).ok()?;
    Some(g.edge_ids(a as usize)[k])
}

/// Per-node search state, stamped: a node's `dist`/`parent` are valid only
/// while `seen(v)` (its stamp is the current one). `mark` is a second stamped
/// bit per node; `queue` holds `n` nodes and `layers` level boundaries.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    stamp: Vec<u32>,
    mark: Vec<u32>,
    cur: u32,
    /// Hop distance (or a search's own integer label).
    pub dist: Vec<u32>,
    /// Real-valued distance (A*, Dijkstra).
    pub cost: Vec<f32>,
    /// Parent node toward the search's root.
    pub parent: Vec<u32>,
    /// Nodes in visiting order (FIFO of a BFS), `n` long.
    pub queue: Vec<u32>,
    /// Level boundaries into `queue` (level-synchronous searches).
    pub layers: Vec<u32>,
    /// Binary heap of `(key, node)` for the priority searches.
    pub heap: Vec<(f32, u32)>,
}

impl Scratch {
    /// Buffers for graphs of up to `n` nodes.
    pub fn new(n: usize) -> Self {
        let mut s = Scratch::default();
        s.ensure(n);
        s
    }

    /// Grows to `n` nodes (allocates only when larger than before).
    pub fn ensure(&mut self, n: usize) {
        if self.stamp.len() < n {
            self.stamp.resize(n, 0);
            self.mark.resize(n, 0);
            self.dist.resize(n, 0);
            self.cost.resize(n, 0.0);
            self.parent.resize(n, 0);
            self.queue.resize(n, 0);
            self.layers.reserve(n + 1);
            self.heap.reserve(n.max(16) * 2);
        }
    }

    /// Starts a new search: every node unseen and unmarked (O(1)).
    pub fn begin(&mut self) {
        self.cur = self.cur.wrapping_add(1);
        if self.cur == 0 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.mark.iter_mut().for_each(|s| *s = 0);
            self.cur = 1;
        }
    }

    /// Starts a search with two stamps (side A = the returned first, side B = the second).
    fn begin2(&mut self) -> (u32, u32) {
        self.begin();
        let a = self.cur;
        self.begin();
        (a, self.cur)
    }

    /// Whether `v` was reached in the current search.
    #[inline]
    pub fn seen(&self, v: usize) -> bool {
        self.stamp[v] == self.cur
    }

    /// Marks `v` reached with distance and parent.
    #[inline]
    pub fn visit(&mut self, v: usize, dist: u32, parent: u32) {
        self.stamp[v] = self.cur;
        self.dist[v] = dist;
        self.parent[v] = parent;
    }

    /// Hop label of `v` if reached in the current search.
    #[inline]
    pub fn label(&self, v: usize) -> Option<u32> {
        self.seen(v).then(|| self.dist[v])
    }

    /// Sets the second bit of `v` for the current search.
    #[inline]
    pub fn set_mark(&mut self, v: usize) {
        self.mark[v] = self.cur;
    }

    /// The second bit of `v` in the current search.
    #[inline]
    pub fn marked(&self, v: usize) -> bool {
        self.mark[v] == self.cur
    }

    /// Appends `from` and its parents up to and including `root` to `out`.
    #[inline]
    pub fn push_chain(&self, from: u32, root: u32, out: &mut Vec<u32>) {
        let mut x = from;
        out.push(x);
        while x != root {
            x = self.parent[x as usize];
            out.push(x);
        }
    }
}

/// Breadth-first search from `root` over edges not in `ex`, in ascending
/// neighbour order; stops as soon as `target` is labelled (`None`: never).
/// Labels are in `sc.dist`, parents in `sc.parent`, the order in
/// `sc.queue[..returned]`. Returns the number of labelled nodes.
pub fn bfs(
    g: &impl GraphView,
    sc: &mut Scratch,
    ex: &Exclusion,
    root: u32,
    target: Option<u32>,
) -> usize {
    sc.ensure(g.n_neurons());
    sc.begin();
    sc.visit(root as usize, 0, root);
    sc.queue[0] = root;
    let mut tail = 1;
    if target == Some(root) {
        return 1;
    }
    let mut head = 0;
    while head < tail {
        let v = sc.queue[head];
        head += 1;
        let lv = sc.dist[v as usize];
        let (nb, ids) = (g.neighbors(v as usize), g.edge_ids(v as usize));
        for (&u, &e) in nb.iter().zip(ids) {
            if sc.seen(u as usize) || ex.contains(e) {
                continue;
            }
            sc.visit(u as usize, lv + 1, v);
            sc.queue[tail] = u;
            tail += 1;
            if target == Some(u) {
                return tail;
            }
        }
    }
    tail
}

/// Bidirectional BFS: a shortest path in hops `start → goal` over edges not in
/// `ex`, written to `out` (cleared; no allocation when `out` has capacity for
/// the path). Expands the smaller frontier by a whole level at a time. Returns
/// the hop count, `None` if not connected. With `out = None` it only answers
/// connectivity (the reduction's check).
pub fn bidirectional(
    g: &impl GraphView,
    sc: &mut Scratch,
    ex: &Exclusion,
    start: u32,
    goal: u32,
    out: Option<&mut Vec<u32>>,
) -> Option<u32> {
    let n = g.n_neurons();
    sc.ensure(n);
    if start == goal {
        if let Some(o) = out {
            o.clear();
            o.push(start);
        }
        return Some(0);
    }
    let (sa, sb) = sc.begin2();
    let stamps = [sa, sb];
    // Side A grows up from queue[0], side B down from queue[n-1]; a node is
    // owned by one side only, so one parent array serves both.
    sc.stamp[start as usize] = sa;
    sc.stamp[goal as usize] = sb;
    sc.parent[start as usize] = start;
    sc.parent[goal as usize] = goal;
    sc.dist[start as usize] = 0;
    sc.dist[goal as usize] = 0;
    sc.queue[0] = start;
    sc.queue[n - 1] = goal;
    // [head, tail) of each side's current level, as positions in its own direction.
    let mut lvl = [(0usize, 1usize), (0usize, 1usize)];
    let pos = |side: usize, k: usize| if side == 0 { k } else { n - 1 - k };
    let meet = loop {
        let (la, lb) = (lvl[0].1 - lvl[0].0, lvl[1].1 - lvl[1].0);
        if la == 0 || lb == 0 {
            return None;
        }
        let s = if la <= lb { 0 } else { 1 };
        let (mine, other) = (stamps[s], stamps[1 - s]);
        let (head, tail) = lvl[s];
        let mut t = tail;
        // Every node of this level has the same distance on its side, so the
        // best meeting is the one with the closest node of the other side;
        // the level is scanned to its end to find it.
        let mut best: Option<(usize, u32, u32)> = None;
        for k in head..tail {
            let v = sc.queue[pos(s, k)];
            let dv = sc.dist[v as usize];
            let (nb, ids) = (g.neighbors(v as usize), g.edge_ids(v as usize));
            for (&u, &e) in nb.iter().zip(ids) {
                let su = sc.stamp[u as usize];
                if su == mine || ex.contains(e) {
                    continue;
                }
                if su == other {
                    if best.is_none_or(|(_, _, b)| sc.dist[u as usize] < sc.dist[b as usize]) {
                        best = Some((s, v, u));
                    }
                    continue;
                }
                if best.is_some() {
                    continue;
                }
                sc.stamp[u as usize] = mine;
                sc.parent[u as usize] = v;
                sc.dist[u as usize] = dv + 1;
                sc.queue[pos(s, t)] = u;
                t += 1;
            }
        }
        if let Some(m) = best {
            break m;
        }
        lvl[s] = (tail, t);
    };
    // The edge v–u joins side s (v) to the other side (u).
    let (s, v, u) = meet;
    let (a_end, b_end) = if s == 0 { (v, u) } else { (u, v) };
    let hops = sc.dist[a_end as usize] + sc.dist[b_end as usize] + 1;
    if let Some(out) = out {
        out.clear();
        sc.push_chain(a_end, start, out);
        out.reverse();
        sc.push_chain(b_end, goal, out);
    }
    Some(hops)
}

/// Whether `a` and `b` are connected over edges not in `ex`.
pub fn connected(g: &impl GraphView, sc: &mut Scratch, ex: &Exclusion, a: u32, b: u32) -> bool {
    bidirectional(g, sc, ex, a, b, None).is_some()
}

/// Squared joint-space Euclidean length of the step `u`–`v` (weights as stored).
#[inline]
pub fn step_length2(g: &impl GraphView, u: usize, v: usize) -> f64 {
    let mut d = 0.0;
    for k in 0..g.dof() {
        let t = g.weight(u, k) - g.weight(v, k);
        d += t * t;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Graph;
    use crate::plan::IndexedGraph;

    fn grid(w: u32, h: u32) -> IndexedGraph {
        let mut x = Vec::new();
        let mut e = Vec::new();
        for r in 0..h {
            for c in 0..w {
                x.extend([c as f64, r as f64]);
                let i = r * w + c;
                if c > 0 {
                    e.push([i - 1, i]);
                }
                if r > 0 {
                    e.push([i - w, i]);
                }
            }
        }
        IndexedGraph::new(Graph::new(2, x, e).unwrap())
    }

    #[test]
    fn exclusion_layers() {
        let mut ex = Exclusion::new(10, 4);
        assert!(ex.insert(3));
        assert!(!ex.insert(3));
        ex.exclude_always(5);
        assert!(ex.contains(3) && ex.contains(5) && !ex.contains(4));
        ex.clear();
        assert!(!ex.contains(3) && ex.contains(5));
        assert!(!ex.insert(5), "an always-excluded edge is not re-listed");
        ex.insert(4);
        ex.remove(4);
        assert!(!ex.contains(4) && ex.is_empty());
        assert_eq!(ex.always_len(), 1);
    }

    #[test]
    fn bidirectional_matches_bfs_hops_with_exclusions() {
        let g = grid(9, 7);
        let mut sc = Scratch::new(63);
        let mut sc2 = Scratch::new(63);
        let mut ex = Exclusion::new(g.csr.neighbors.len() / 2, 8);
        let mut p = Vec::with_capacity(63);
        for k in 0..200u32 {
            ex.clear();
            for j in 0..(k % 9) {
                ex.insert((k * 31 + j * 17) % (ex.mark.len() as u32));
            }
            let (s, t) = (k % 63, (k * 7 + 5) % 63);
            let h = bidirectional(&g, &mut sc, &ex, s, t, Some(&mut p));
            bfs(&g, &mut sc2, &ex, s, None);
            assert_eq!(h, sc2.label(t as usize), "{s}->{t}");
            if let Some(h) = h {
                assert_eq!(p.len(), h as usize + 1);
                assert_eq!((p[0], *p.last().unwrap()), (s, t));
                for w in p.windows(2) {
                    let e = edge_between(&g, w[0], w[1]).expect("adjacent");
                    assert!(!ex.contains(e));
                }
            }
        }
    }
}

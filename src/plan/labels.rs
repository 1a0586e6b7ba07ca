//! The exact goal-directed searches and the structure they read from the
//! `.sonn` file: building it (export time) and searching with it. The
//! structure's layout and lookups are the format's ([`crate::graph::file::Labels`]).
//!
//! **Hops: hub labels** (pruned landmark labeling, Akiba, Iwata & Yoshida
//! 2013), an exact distance oracle. Every node `v` keeps a label: entries
//! `(hub, d(v, hub), parent slot)` sorted by hub rank, such that for every
//! pair `s, t` some common hub lies on a shortest `s–t` path, so `d(s, t)` is
//! a merge of two short sorted lists. The labels come from one pruned BFS per
//! hub in rank order; a node is labelled only if it is expanded, so its parent
//! toward the hub carries the same hub one step closer: a path unpacks by
//! following parents from `s` and from `t` up to the hub, with no search.
//!
//! **Length: A\* with landmark bounds (ALT)**. Joint-space-length labels were
//! four times the hop labels on the demo graph (130 entries per node, 16 MB),
//! so the length metric keeps `L` landmark distance rows instead (Goldberg &
//! Harrelson 2005): `h(v) = max_l |d(l, t) − d(l, v)|`.
//!
//! Exactness under request-time exclusions: the structures describe the
//! graph they were built on; with edges excluded, distances only grow, so
//! label and landmark distances stay admissible, consistent A\* bounds
//! ([`astar`]): the planner unpacks the label path while nothing is excluded
//! and runs A\* with the bound after an exclusion.

use super::search::{Exclusion, Scratch};
use super::GraphView;
use crate::graph::file::{LabelEntry, Labels, SELF_SLOT};

/// Which metric: hop count or joint-space length (Euclidean, rad).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Metric {
    /// Every edge costs 1.
    Hops = 0,
    /// An edge costs the Euclidean distance of its two neurons (f32 weights).
    Length = 1,
}

/// Largest degree hub labels can describe (slots are bytes).
pub const MAX_LABEL_DEGREE: usize = 254;
/// Most label entries per node on average before [`build`] gives up.
pub const MAX_MEAN_LABEL: usize = 128;

/// Hop labels built in memory (export time).
#[derive(Debug, Clone, Default)]
pub struct BuiltLabels {
    /// `n + 1` offsets.
    pub offsets: Vec<u32>,
    /// All entries.
    pub entries: Vec<LabelEntry>,
    /// Rank → node.
    pub order: Vec<u32>,
    /// Per entry `[parent's entry for the same hub, parent]` ([`Labels::walk`]).
    pub walk: Vec<[u32; 2]>,
}

impl BuiltLabels {
    /// A borrowed view.
    pub fn view(&self) -> Labels<'_> {
        Labels {
            offsets: &self.offsets,
            entries: &self.entries,
            order: &self.order,
            walk: &self.walk,
        }
    }
}

/// Cost of the step `u → v` in `metric` (f32 like the stored weights).
#[inline]
pub fn edge_cost(g: &impl GraphView, metric: Metric, u: usize, v: usize) -> f32 {
    match metric {
        Metric::Hops => 1.0,
        Metric::Length => super::search::step_length2(g, u, v).sqrt() as f32,
    }
}

/// The hub order: a few full searches count how often each node lies on a
/// shortest-path tree (a cheap betweenness estimate), degree breaks ties.
pub fn hub_order(g: &impl GraphView, ex: &Exclusion) -> Vec<u32> {
    let n = g.n_neurons();
    let mut score = vec![0u64; n];
    let mut sc = Scratch::new(n);
    let mut sub = vec![0u64; n];
    let samples = 64.min(n);
    for k in 0..samples {
        let root = ((k as u64 * 2_654_435_761) % n as u64) as u32;
        let reached = super::search::bfs(g, &mut sc, ex, root, None);
        // Subtree sizes of the BFS tree, leaves first.
        for &v in &sc.queue[..reached] {
            sub[v as usize] = 1;
        }
        for &v in sc.queue[1..reached].iter().rev() {
            let p = sc.parent[v as usize] as usize;
            sub[p] += sub[v as usize];
        }
        for &v in &sc.queue[..reached] {
            score[v as usize] += sub[v as usize];
        }
    }
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by_key(|&v| {
        (
            std::cmp::Reverse(score[v as usize]),
            std::cmp::Reverse(g.neighbors(v as usize).len()),
            v,
        )
    });
    order
}

/// Builds the hop labels of `g` without the edges in `ex`; `None` if a
/// degree exceeds [`MAX_LABEL_DEGREE`] or the labels exceed
/// [`MAX_MEAN_LABEL`] entries per node on average.
pub fn build(g: &impl GraphView, ex: &Exclusion) -> Option<BuiltLabels> {
    let n = g.n_neurons();
    if (0..n).any(|v| g.neighbors(v).len() > MAX_LABEL_DEGREE) {
        return None;
    }
    // Labels grow quadratically on long chains with a poor hub order: give up
    // (the planner then searches without them) rather than stall the export.
    let budget = n.saturating_mul(MAX_MEAN_LABEL);
    let mut total = 0usize;
    let order = hub_order(g, ex);
    let mut lab: Vec<Vec<LabelEntry>> = vec![Vec::new(); n];
    // Distances of the current hub's own label, by hub rank (MAX = absent).
    let mut hub_d = vec![u32::MAX; n];
    let mut dist = vec![u32::MAX; n];
    let mut slot = vec![SELF_SLOT; n];
    let mut touched: Vec<u32> = Vec::new();
    let mut queue = std::collections::VecDeque::new();
    for (rank, &h) in order.iter().enumerate() {
        for e in &lab[h as usize] {
            hub_d[e.hub as usize] = e.dist as u32;
        }
        hub_d[rank] = 0;
        dist[h as usize] = 0;
        slot[h as usize] = SELF_SLOT;
        touched.push(h);
        queue.push_back(h);
        while let Some(v) = queue.pop_front() {
            let d = dist[v as usize];
            if !settle(
                &mut lab[v as usize],
                &hub_d,
                rank as u32,
                slot[v as usize],
                d,
            ) {
                continue;
            }
            total += 1;
            if total > budget {
                return None;
            }
            for (&u, &e) in g.neighbors(v as usize).iter().zip(g.edge_ids(v as usize)) {
                if ex.contains(e) || dist[u as usize] != u32::MAX {
                    continue;
                }
                dist[u as usize] = d + 1;
                let k = g
                    .neighbors(u as usize)
                    .binary_search(&v)
                    .expect("symmetric");
                slot[u as usize] = k as u8;
                touched.push(u);
                queue.push_back(u);
            }
        }
        for &v in &touched {
            dist[v as usize] = u32::MAX;
        }
        touched.clear();
        for e in &lab[h as usize] {
            hub_d[e.hub as usize] = u32::MAX;
        }
        hub_d[rank] = u32::MAX;
    }
    let mut offsets = Vec::with_capacity(n + 1);
    let mut entries = Vec::new();
    offsets.push(0u32);
    for l in &lab {
        // Pushed in rank order already: sorted by hub.
        entries.extend_from_slice(l);
        offsets.push(entries.len() as u32);
    }
    let walk = walk_steps(g, &offsets, &entries, &order);
    Some(BuiltLabels {
        offsets,
        entries,
        order,
        walk,
    })
}

/// Each entry's step toward its hub: the parent its slot names and the
/// parent's entry for the same hub (present: the parent was expanded with
/// that hub, see [`build`]). A hub's own entry steps to itself.
fn walk_steps(
    g: &impl GraphView,
    offsets: &[u32],
    entries: &[LabelEntry],
    order: &[u32],
) -> Vec<[u32; 2]> {
    let label = |v: u32| &entries[offsets[v as usize] as usize..offsets[v as usize + 1] as usize];
    let mut walk = Vec::with_capacity(entries.len());
    for v in 0..order.len() as u32 {
        for (k, e) in label(v).iter().enumerate() {
            if e.slot == SELF_SLOT {
                walk.push([offsets[v as usize] + k as u32, v]);
                continue;
            }
            let u = g.neighbors(v as usize)[e.slot as usize];
            let j = label(u)
                .binary_search_by_key(&e.hub, |x| x.hub)
                .expect("a parent carries its child's hub");
            walk.push([offsets[u as usize] + j as u32, u]);
        }
    }
    walk
}

/// `count` landmarks (farthest-point selection in the length metric) and
/// their distance rows, without the edges in `ex`. Row-major `n × count`.
pub fn build_landmarks(g: &impl GraphView, ex: &Exclusion, count: usize) -> Vec<f32> {
    let n = g.n_neurons();
    let count = count.min(n);
    let mut rows = vec![f32::INFINITY; n * count];
    let mut near = vec![f32::INFINITY; n]; // distance to the closest chosen landmark
    let mut sc = Scratch::new(n);
    let mut out = Vec::new();
    let mut next = 0u32;
    for l in 0..count {
        let d = dijkstra_all(g, &mut sc, ex, next, &mut out);
        for v in 0..n {
            rows[v * count + l] = d[v];
            near[v] = near[v].min(d[v]);
        }
        // Next: the node farthest from every landmark; unreachable ones first.
        next = (0..n)
            .max_by(|&a, &b| near[a].total_cmp(&near[b]).then(b.cmp(&a)))
            .unwrap_or(0) as u32;
    }
    rows
}

/// Length distances from `root` to every node (Dijkstra; export time).
fn dijkstra_all(
    g: &impl GraphView,
    sc: &mut Scratch,
    ex: &Exclusion,
    root: u32,
    out: &mut Vec<u32>,
) -> Vec<f32> {
    let n = g.n_neurons();
    let mut d = vec![f32::INFINITY; n];
    let zero = |_: u32| Some(0.0);
    // A* with a zero bound and an unreachable target settles everything.
    let _ = astar(g, zero, Metric::Length, sc, ex, root, u32::MAX, out);
    for (v, dv) in d.iter_mut().enumerate() {
        if sc.marked(v) {
            *dv = sc.cost[v];
        }
    }
    d
}

/// Pruned search step: labels `v` with the current hub unless its labels
/// already certify distance `d` (then it is neither labelled nor expanded).
#[inline]
fn settle(lab: &mut Vec<LabelEntry>, hub_d: &[u32], rank: u32, slot: u8, d: u32) -> bool {
    if lab
        .iter()
        .any(|e| hub_d[e.hub as usize].saturating_add(e.dist as u32) <= d)
    {
        return false;
    }
    lab.push(LabelEntry {
        hub: rank,
        dist: d.min(u16::MAX as u32) as u16,
        slot,
        pad: 0,
    });
    true
}

/// Searching with the file's labels (the view and its lookups are
/// [`crate::graph::file::Labels`], with the format).
impl<'a> Labels<'a> {
    /// One step from `v` (its entry `e` for hub rank `hub`) toward the hub:
    /// the parent and its entry; `None` if the labels are inconsistent.
    #[inline]
    fn step(
        &self,
        g: &impl GraphView,
        v: u32,
        e: &LabelEntry,
        hub: u32,
    ) -> Option<(u32, &'a LabelEntry)> {
        let u = *g.neighbors(v as usize).get(e.slot as usize)?;
        let eu = self.entry(u, hub)?;
        (e.dist.checked_sub(1) == Some(eu.dist)).then_some((u, eu))
    }

    /// A shortest path (hops) `s … t` of `g` (the graph the labels were built
    /// on) into `out` (cleared; no allocation when its capacity holds the
    /// path); false if not connected or if the labels do not describe `g`.
    pub fn path(&self, g: &impl GraphView, s: u32, t: u32, out: &mut Vec<u32>) -> bool {
        out.clear();
        if !self.walk.is_empty() {
            return self.walk_path(g, s, t, out);
        }
        let Some((es, et)) = self.meet(s, t) else {
            return false;
        };
        let (hub, last) = (es.hub, es.dist as usize + et.dist as usize);
        let Some(&h) = self.order.get(hub as usize) else {
            return false;
        };
        if last >= g.n_neurons() {
            return false;
        }
        out.resize(last + 1, 0);
        out[0] = s;
        out[last] = t;
        // Both halves walk toward the hub in one loop: their loads are
        // independent, so the memory latencies of the two chains overlap.
        // Every step lowers the distance by one (a node at distance 0 that is
        // not the hub has no step), so the loop ends within `last` steps.
        let (mut a, mut ea, mut b, mut eb) = (s, es, t, et);
        while a != h || b != h {
            if a != h {
                let Some((u, eu)) = self.step(g, a, ea, hub) else {
                    return false;
                };
                (a, ea) = (u, eu);
                out[(es.dist - ea.dist) as usize] = a;
            }
            if b != h {
                let Some((u, eu)) = self.step(g, b, eb, hub) else {
                    return false;
                };
                (b, eb) = (u, eu);
                out[last - (et.dist - eb.dist) as usize] = b;
            }
        }
        // Both halves filled their positions only if the hub's own entry is
        // at distance 0 (a crafted label set could say otherwise).
        ea.dist == 0 && eb.dist == 0
    }

    /// [`Self::path`] over the walk steps: one load per hop and half, the two
    /// halves' chains interleaved so their memory latencies overlap. The
    /// steps were validated at open (each lowers the distance by one along an
    /// edge, ending at the hub), so the walk needs no checks of its own.
    fn walk_path(&self, g: &impl GraphView, s: u32, t: u32, out: &mut Vec<u32>) -> bool {
        let Some((mut a, mut b)) = self.meet_at(s, t) else {
            return false;
        };
        let (da, db) = (self.entries[a].dist as usize, self.entries[b].dist as usize);
        let last = da + db;
        if last >= g.n_neurons() {
            return false;
        }
        out.resize(last + 1, 0);
        out[0] = s;
        out[last] = t;
        for k in 1..=da.max(db) {
            if k <= da {
                let [next, u] = self.walk[a];
                out[k] = u;
                a = next as usize;
            }
            if k <= db {
                let [next, u] = self.walk[b];
                out[last - k] = u;
                b = next as usize;
            }
        }
        true
    }
}

/// A* from `s` to `t` over edges not in `ex` with the bound `h(v)` of
/// `d(v, t)` (`None`: `t` unreachable from `v`). `h` must be admissible and
/// consistent: label or landmark distances of a graph that contains every
/// edge not in `ex`, or zero (Dijkstra). Path into `out`; returns its cost.
#[allow(clippy::too_many_arguments)]
pub fn astar(
    g: &impl GraphView,
    h: impl Fn(u32) -> Option<f32>,
    metric: Metric,
    sc: &mut Scratch,
    ex: &Exclusion,
    s: u32,
    t: u32,
    out: &mut Vec<u32>,
) -> Option<f32> {
    out.clear();
    sc.ensure(g.n_neurons());
    sc.begin();
    sc.heap.clear();
    let hs = h(s)?;
    sc.visit(s as usize, 0, s);
    sc.cost[s as usize] = 0.0;
    push(&mut sc.heap, (key(metric, 0.0, hs), s));
    while let Some((_, v)) = pop(&mut sc.heap) {
        if sc.marked(v as usize) {
            continue;
        }
        sc.set_mark(v as usize);
        if v == t {
            sc.push_chain(t, s, out);
            out.reverse();
            return Some(sc.cost[t as usize]);
        }
        let gv = sc.cost[v as usize];
        for (&u, &e) in g.neighbors(v as usize).iter().zip(g.edge_ids(v as usize)) {
            if ex.contains(e) || sc.marked(u as usize) {
                continue;
            }
            let nd = gv + edge_cost(g, metric, v as usize, u as usize);
            if !sc.seen(u as usize) || nd < sc.cost[u as usize] {
                let Some(hu) = h(u) else { continue };
                sc.visit(u as usize, 0, v);
                sc.cost[u as usize] = nd;
                push(&mut sc.heap, (key(metric, nd, hu), u));
            }
        }
    }
    None
}

/// The heap key `g + h`; for hops (integer costs) ties go to the node nearer
/// the goal (`h / 1024` < 1 keeps the order of `g + h`, so the search stays
/// exact): with excluded edges whole plateaus of equal `g + h` exist, and
/// this walks one of them instead of expanding it breadth first.
#[inline]
pub(super) fn key(metric: Metric, g: f32, h: f32) -> f32 {
    match metric {
        Metric::Hops => g + h + h.min(1023.0) / 1024.0,
        Metric::Length => g + h,
    }
}

/// A heap entry: its key first.
pub trait Keyed: Copy {
    /// The priority (smallest first).
    fn key(&self) -> f32;
}

impl Keyed for (f32, u32) {
    #[inline]
    fn key(&self) -> f32 {
        self.0
    }
}

/// Binary min-heap push on a preallocated vector (no allocation within capacity).
#[inline]
pub(super) fn push<T: Keyed>(h: &mut Vec<T>, x: T) {
    h.push(x);
    let mut i = h.len() - 1;
    while i > 0 {
        let p = (i - 1) / 2;
        if h[p].key() <= h[i].key() {
            break;
        }
        h.swap(p, i);
        i = p;
    }
}

#[inline]
pub(super) fn pop<T: Keyed>(h: &mut Vec<T>) -> Option<T> {
    let last = h.pop()?;
    if h.is_empty() {
        return Some(last);
    }
    let top = std::mem::replace(&mut h[0], last);
    let n = h.len();
    let mut i = 0;
    loop {
        let (l, r) = (2 * i + 1, 2 * i + 2);
        let mut m = i;
        if l < n && h[l].key() < h[m].key() {
            m = l;
        }
        if r < n && h[r].key() < h[m].key() {
            m = r;
        }
        if m == i {
            break;
        }
        h.swap(i, m);
        i = m;
    }
    Some(top)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Graph;
    use crate::plan::IndexedGraph;

    #[test]
    fn a_label_set_shifted_at_its_top_hub_gives_no_path_or_a_real_one() {
        // Every entry of the top hub one hop too far, its own entry included:
        // the distances still add up, but the walks stop one short of the hub.
        let n = 40u32;
        let w: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let e: Vec<[u32; 2]> = (1..n).map(|i| [i - 1, i]).collect();
        let g = IndexedGraph::new(Graph::new(1, w, e).unwrap());
        let mut built = build(&g, &Exclusion::new(g.n_edges(), 0)).expect("labels of a chain");
        // The scan walk (a file without the walk section): the one that reads distances.
        built.walk.clear();
        for en in built.entries.iter_mut().filter(|en| en.hub == 0) {
            en.dist += 1;
        }
        let labels = built.view();
        let mut out = Vec::new();
        let mut refused = 0;
        for s in 0..n {
            for t in 0..n {
                if !labels.path(&g, s, t, &mut out) {
                    refused += 1;
                    continue;
                }
                assert_eq!((out[0], *out.last().unwrap()), (s, t), "{out:?}");
                for p in out.windows(2) {
                    assert_eq!(p[0].abs_diff(p[1]), 1, "{s} → {t}: not a path: {out:?}");
                }
            }
        }
        assert!(refused > 0, "the shift changed no answer");
    }
}

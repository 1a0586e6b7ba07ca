//! Bidirectional lazy A* over edges that may be blocked (request obstacles)
//! and the hop bound it searches with (the heap and edge costs of
//! [`super::labels`]).

use super::labels::{edge_cost, pop, push, Keyed, Metric};
use super::search::Exclusion;
use super::GraphView;
use crate::graph::file::Labels;

impl Keyed for LazyEntry {
    #[inline]
    fn key(&self) -> f32 {
        self.key
    }
}

/// A pending step of [`lazy_bidir`]: reach `node` from the settled `via`
/// over edge `edge` ([`NO_EDGE`]: an edge known to be free).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LazyEntry {
    /// [`lazy_key`] of `node` through `via`.
    pub key: f32,
    /// The node reached.
    pub node: u32,
    /// The settled node it is reached from.
    pub via: u32,
    /// The edge still to be decided, or [`NO_EDGE`].
    pub edge: u32,
}

/// [`LazyEntry::edge`] of a step whose edge needs no decision.
pub const NO_EDGE: u32 = u32::MAX;

/// What is known of an edge without an exact check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Known {
    /// Free (no request obstacle comes near its stored swept boxes, or
    /// decided free before).
    Free,
    /// Decided blocked before.
    Blocked,
    /// To be decided by [`LazyEdges::decide`].
    Unknown,
}

/// What [`lazy_bidir`] asks about edges.
pub trait LazyEdges {
    /// What is known of edge `e` without an exact check.
    fn known(&mut self, e: u32) -> Known;
    /// The exact verdict of edge `e` (true: free); `None` stops the search
    /// (its deadline passed).
    fn decide(&mut self, e: u32) -> Option<bool>;
}

/// How a [`lazy_bidir`] run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LazyEnd {
    /// A path (in `out`) of this cost over free edges.
    Found(f32),
    /// No path over free edges: every edge reachable from one end was decided.
    NoPath,
    /// [`LazyEdges::decide`] stopped the search.
    Stopped,
}

/// The heap key of a lazy step: `g + h`; for hops (integer costs) ties go
/// first to steps over edges known to be free (a node they reach needs no
/// check), then to the node nearer the goal. Both tie-breaks add less than
/// one (`0.5` and `h / 2048`), so `floor(key)` is `g + h` ([`lower`]) and the
/// order of `g + h` is kept: the search stays exact.
#[inline]
pub fn lazy_key(metric: Metric, g: f32, h: f32, sure: bool) -> f32 {
    match metric {
        Metric::Hops => g + h + if sure { 0.0 } else { 0.5 } + h.min(1023.0) / 2048.0,
        Metric::Length => g + h,
    }
}

/// The `g + h` of a [`lazy_key`].
#[inline]
fn lower(metric: Metric, key: f32) -> f32 {
    match metric {
        Metric::Hops => key.floor(),
        Metric::Length => key,
    }
}

/// One node of a direction: stamps and cost side by side, so a step reads
/// one cache line per node.
#[derive(Debug, Clone, Copy, Default)]
struct Node {
    /// Reached in the search of this stamp (`cost`, `parent` valid).
    seen: u32,
    /// Settled in the search of this stamp.
    settled: u32,
    cost: f32,
    parent: u32,
}

/// The nodes of one direction, reset in O(1) per search.
#[derive(Debug, Clone, Default)]
pub struct Nodes {
    v: Vec<Node>,
    cur: u32,
}

impl Nodes {
    fn begin(&mut self, n: usize) {
        if self.v.len() < n {
            self.v.resize(n, Node::default());
        }
        self.cur = self.cur.wrapping_add(1);
        if self.cur == 0 {
            self.v.iter_mut().for_each(|x| *x = Node::default());
            self.cur = 1;
        }
    }
    #[inline]
    fn seen(&self, v: u32) -> bool {
        self.v[v as usize].seen == self.cur
    }
    #[inline]
    fn marked(&self, v: u32) -> bool {
        self.v[v as usize].settled == self.cur
    }
    #[inline]
    fn cost(&self, v: u32) -> f32 {
        self.v[v as usize].cost
    }
    #[inline]
    fn visit(&mut self, v: u32, parent: u32, cost: f32) {
        let x = &mut self.v[v as usize];
        (x.seen, x.parent, x.cost) = (self.cur, parent, cost);
    }
    #[inline]
    fn settle(&mut self, v: u32, parent: u32, cost: f32) {
        self.visit(v, parent, cost);
        self.v[v as usize].settled = self.cur;
    }
    /// Appends `from` and its parents up to and including `root` to `out`.
    fn push_chain(&self, from: u32, root: u32, out: &mut Vec<u32>) {
        let mut x = from;
        out.push(x);
        while x != root {
            x = self.v[x as usize].parent;
            out.push(x);
        }
    }
}

/// The buffers of one direction of [`lazy_bidir`] (no allocation within
/// their capacity: the heap needs room for one entry per directed edge).
#[derive(Debug, Clone, Default)]
pub struct LazySide {
    /// Marks, costs and parents of the direction's nodes.
    pub sc: Nodes,
    /// Its pending steps.
    pub heap: Vec<LazyEntry>,
}

impl LazySide {
    /// Room for `n` nodes and `m` edges.
    pub fn new(n: usize, m: usize) -> Self {
        LazySide {
            sc: Nodes {
                v: vec![Node::default(); n],
                cur: 0,
            },
            heap: Vec::with_capacity(2 * m + 1),
        }
    }
}

/// What one step of a direction did.
enum Step {
    /// Settled this node at this cost.
    Settled(u32, f32),
    /// Popped an entry that settled nothing (stale, or its edge blocked).
    Nothing,
    /// [`LazyEdges::decide`] stopped.
    Stopped,
    /// No entries left: every node reachable from the root is settled.
    Empty,
}

/// One direction: its buffers, root and bound.
struct Dir<'a, H> {
    sc: &'a mut Nodes,
    heap: &'a mut Vec<LazyEntry>,
    root: u32,
    h: H,
}

impl<H: FnMut(u32) -> Option<f32>> Dir<'_, H> {
    /// Starts at the root; false if the bound says the target is not connected.
    fn start(&mut self, n: usize, metric: Metric) -> bool {
        self.sc.begin(n);
        self.heap.clear();
        let Some(h) = (self.h)(self.root) else {
            return false;
        };
        let r = self.root;
        self.sc.visit(r, r, 0.0);
        let key = lazy_key(metric, 0.0, h, true);
        push(
            self.heap,
            LazyEntry {
                key,
                node: r,
                via: r,
                edge: NO_EDGE,
            },
        );
        true
    }

    /// The least `g + h` of a pending step (a lower bound on every free
    /// path between the roots not yet found by this direction).
    #[inline]
    fn lower(&self, metric: Metric) -> f32 {
        self.heap
            .first()
            .map_or(f32::INFINITY, |x| lower(metric, x.key))
    }

    /// Pops one step: a node is settled once, through a decided-free or
    /// known-free edge, with the least cost among such paths (`h`
    /// consistent: the proof of A* carries over, since an entry is settled
    /// only after its edge was found free).
    #[inline]
    fn step(
        &mut self,
        g: &impl GraphView,
        metric: Metric,
        ex: &Exclusion,
        edges: &mut impl LazyEdges,
    ) -> Step {
        let Some(x) = pop(self.heap) else {
            return Step::Empty;
        };
        let u = x.node;
        if self.sc.marked(u) {
            return Step::Nothing;
        }
        if x.edge != NO_EDGE {
            match edges.decide(x.edge) {
                None => return Step::Stopped,
                Some(false) => return Step::Nothing,
                Some(true) => {}
            }
        }
        let gu = if u == self.root {
            0.0
        } else {
            self.sc.cost(x.via) + edge_cost(g, metric, x.via as usize, u as usize)
        };
        let sc = &mut *self.sc;
        sc.settle(u, x.via, gu);
        for (&w, &e) in g.neighbors(u as usize).iter().zip(g.edge_ids(u as usize)) {
            if ex.contains(e) || sc.marked(w) {
                continue;
            }
            let nd = gu + edge_cost(g, metric, u as usize, w as usize);
            // A sure step at no greater cost makes any other entry useless.
            if sc.seen(w) && nd >= sc.cost(w) {
                continue;
            }
            let sure = match edges.known(e) {
                Known::Blocked => continue,
                Known::Free => true,
                Known::Unknown => false,
            };
            let Some(hw) = (self.h)(w) else { continue };
            if sure {
                sc.visit(w, u, nd);
            }
            let key = lazy_key(metric, nd, hw, sure);
            let edge = if sure { NO_EDGE } else { e };
            push(
                self.heap,
                LazyEntry {
                    key,
                    node: w,
                    via: u,
                    edge,
                },
            );
        }
        Step::Settled(u, gu)
    }
}

/// Bidirectional lazy A\* (Cohen, Phillips & Likhachev's lazy weighted A\*
/// with weight 1, one search from each end, interleaved): an edge that is not
/// known to be free is decided only when a search is about to settle a node
/// through it, so the exact checks are spent on the best path candidates
/// alone, and both searches share every verdict. Each step goes to the
/// direction with fewer pending entries, so an end the obstacles wall off is
/// proved cut off at about the cost of its own side. A node settled by both
/// gives a path; the best such cost `μ` is optimal once `μ` is at most the
/// least pending `g + h` of either direction (each direction's least pending
/// `g + h` bounds every free path it has not settled: the first unsettled
/// node of an optimal path has an entry through its settled predecessor).
/// `hs` bounds the distance to `t`, `ht` the distance to `s`. Edges in `ex`
/// are skipped.
#[allow(clippy::too_many_arguments)]
pub fn lazy_bidir(
    g: &impl GraphView,
    (hs, ht): (
        impl FnMut(u32) -> Option<f32>,
        impl FnMut(u32) -> Option<f32>,
    ),
    metric: Metric,
    (fw, bw): (&mut LazySide, &mut LazySide),
    ex: &Exclusion,
    edges: &mut impl LazyEdges,
    (s, t): (u32, u32),
    out: &mut Vec<u32>,
) -> LazyEnd {
    out.clear();
    if s == t {
        out.push(s);
        return LazyEnd::Found(0.0);
    }
    let n = g.n_neurons();
    let mut f = Dir {
        sc: &mut fw.sc,
        heap: &mut fw.heap,
        root: s,
        h: hs,
    };
    let mut b = Dir {
        sc: &mut bw.sc,
        heap: &mut bw.heap,
        root: t,
        h: ht,
    };
    if !f.start(n, metric) || !b.start(n, metric) {
        return LazyEnd::NoPath;
    }
    let (mut best, mut meet) = (f32::INFINITY, u32::MAX);
    loop {
        if best.is_finite() && (best <= f.lower(metric) || best <= b.lower(metric)) {
            break;
        }
        let forward = f.heap.len() <= b.heap.len();
        let step = if forward {
            f.step(g, metric, ex, edges)
        } else {
            b.step(g, metric, ex, edges)
        };
        match step {
            Step::Nothing => {}
            Step::Stopped => return LazyEnd::Stopped,
            // Every node reachable from this root is settled: a meeting
            // found is the best one (the other root is among them).
            Step::Empty if best.is_finite() => break,
            Step::Empty => return LazyEnd::NoPath,
            Step::Settled(u, gu) => {
                let other = if forward { &*b.sc } else { &*f.sc };
                if other.marked(u) && gu + other.cost(u) < best {
                    best = gu + other.cost(u);
                    meet = u;
                }
            }
        }
    }
    f.sc.push_chain(meet, s, out);
    out.reverse();
    out.pop();
    b.sc.push_chain(meet, t, out);
    LazyEnd::Found(best)
}

/// The hop distance to one goal from the file's hub labels, as an A\* bound:
/// the goal's label is spread into a table by hub rank once per goal, so a
/// bound is one pass over a node's label (no merge).
#[derive(Debug, Clone, Default)]
pub struct HopBound {
    /// Hops from the goal to each hub rank (`u32::MAX`: not in its label).
    to_goal: Vec<u32>,
    goal: Option<u32>,
    /// Per node `[stamp, bound]`: bounds already computed for this goal.
    cache: Vec<[u32; 2]>,
    stamp: u32,
}

impl HopBound {
    /// Room for `n` hub ranks.
    pub fn new(n: usize) -> Self {
        HopBound {
            to_goal: vec![u32::MAX; n],
            goal: None,
            cache: vec![[0, 0]; n],
            stamp: 0,
        }
    }

    /// Sets the goal (the labels must be the ones of every later [`Self::bound`]).
    pub fn set_goal(&mut self, l: &Labels<'_>, t: u32) {
        if self.goal == Some(t) {
            return;
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.cache.iter_mut().for_each(|c| *c = [0, 0]);
            self.stamp = 1;
        }
        if let Some(old) = self.goal.take() {
            for e in l.of(old) {
                self.to_goal[e.hub as usize] = u32::MAX;
            }
        }
        for e in l.of(t) {
            if let Some(d) = self.to_goal.get_mut(e.hub as usize) {
                *d = e.dist as u32;
            }
        }
        self.goal = Some(t);
    }

    /// Forgets the goal (before the labels change).
    pub fn reset(&mut self) {
        self.to_goal.iter_mut().for_each(|d| *d = u32::MAX);
        self.goal = None;
        self.stamp = self.stamp.wrapping_add(1);
    }

    /// Hops from `v` to the goal in the labels' graph; `None`: not connected.
    #[inline]
    pub fn bound(&mut self, l: &Labels<'_>, v: u32) -> Option<f32> {
        let c = self.cache[v as usize];
        let best = if c[0] == self.stamp {
            c[1]
        } else {
            let b = self.scan(l, v);
            self.cache[v as usize] = [self.stamp, b];
            b
        };
        (best != u32::MAX).then_some(best as f32)
    }

    #[inline]
    fn scan(&self, l: &Labels<'_>, v: u32) -> u32 {
        let mut best = u32::MAX;
        for e in l.of(v) {
            let d = self.to_goal[e.hub as usize];
            if d != u32::MAX {
                best = best.min(d + e.dist as u32);
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};

    use super::*;
    use crate::graph::Graph;
    use crate::plan::search::{bfs, Scratch};
    use crate::plan::{GraphView, IndexedGraph};

    /// Edges decided by a fixed blocked set, each verdict kept.
    struct Fixed<'a> {
        blocked: &'a [bool],
        decided: Vec<u32>,
    }

    impl LazyEdges for Fixed<'_> {
        fn known(&mut self, e: u32) -> Known {
            if self.decided.contains(&e) {
                if self.blocked[e as usize] {
                    Known::Blocked
                } else {
                    Known::Free
                }
            } else {
                Known::Unknown
            }
        }
        fn decide(&mut self, e: u32) -> Option<bool> {
            // An entry pushed before the other direction decided its edge.
            if !self.decided.contains(&e) {
                self.decided.push(e);
            }
            Some(!self.blocked[e as usize])
        }
    }

    #[test]
    fn the_bidirectional_lazy_search_finds_the_fewest_free_hops_or_proves_none() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (mut found, mut cut) = (0, 0);
        for round in 0..60 {
            // A ring of rungs (many equal shortest paths) plus random chords.
            let n = 60 + rng.random_range(0..80u32);
            let mut e: Vec<[u32; 2]> = (0..n).map(|i| [i, (i + 1) % n]).collect();
            for _ in 0..n / 2 {
                let (a, b) = (rng.random_range(0..n), rng.random_range(0..n));
                if a != b && !e.iter().any(|x| *x == [a, b] || *x == [b, a]) {
                    e.push([a, b]);
                }
            }
            let w: Vec<f64> = (0..n).map(|i| i as f64).collect();
            let g = IndexedGraph::new(Graph::new(1, w, e).unwrap());
            let m = g.n_edges();
            let share = [0.1, 0.3, 0.5][round % 3];
            let blocked: Vec<bool> = (0..m).map(|_| rng.random_bool(share)).collect();
            let none = Exclusion::new(m, 0);
            let mut free_ex = Exclusion::new(m, m);
            for (i, _) in blocked.iter().enumerate().filter(|(_, b)| **b) {
                free_ex.insert(i as u32);
            }
            let (s, t) = (rng.random_range(0..n), rng.random_range(0..n));
            // The reference: BFS over the free edges.
            let mut sc = Scratch::new(n as usize);
            bfs(&g, &mut sc, &free_ex, s, Some(t));
            let want = sc.label(t as usize);
            // The bounds: exact hops in the graph without obstacles, as the
            // hub labels give (consistent, and admissible with edges removed).
            let to = |root: u32| {
                let mut sc = Scratch::new(n as usize);
                bfs(&g, &mut sc, &none, root, None);
                (0..n as usize)
                    .map(|v| sc.label(v).map(|d| d as f32))
                    .collect::<Vec<_>>()
            };
            let (ht, hs) = (to(t), to(s));
            for zero in [false, true] {
                let h = |d: &Vec<Option<f32>>, x: u32| if zero { Some(0.0) } else { d[x as usize] };
                let mut sides = [(); 2].map(|_| LazySide::new(n as usize, m));
                let [fw, bw] = &mut sides;
                let mut edges = Fixed {
                    blocked: &blocked,
                    decided: Vec::new(),
                };
                let mut out = Vec::new();
                let hb = (|x| h(&ht, x), |x| h(&hs, x));
                let end = lazy_bidir(
                    &g,
                    hb,
                    Metric::Hops,
                    (fw, bw),
                    &none,
                    &mut edges,
                    (s, t),
                    &mut out,
                );
                match (end, want) {
                    (LazyEnd::Found(c), Some(d)) => {
                        assert_eq!(c, d as f32, "round {round}: {s} → {t}");
                        assert_eq!(out.len(), d as usize + 1, "{out:?}");
                        assert_eq!((out[0], out[out.len() - 1]), (s, t));
                        for p in out.windows(2) {
                            let k = g.neighbors(p[0] as usize).iter().position(|&v| v == p[1]);
                            let k = k.expect("a path step is an edge");
                            let id = g.edge_ids(p[0] as usize)[k];
                            assert!(
                                !blocked[id as usize],
                                "round {round}: blocked edge {id} on {out:?}"
                            );
                        }
                        found += 1;
                    }
                    (LazyEnd::NoPath, None) => cut += 1,
                    other => panic!("round {round}: {s} → {t}: {other:?}"),
                }
            }
        }
        assert!(found > 20 && cut > 5, "found {found}, cut {cut}");
    }
}

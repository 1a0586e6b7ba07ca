//! Lazy A* over edges that may be blocked (request obstacles) and the hop
//! bound it searches with (the heap and edge costs of [`super::labels`]).

use super::labels::{edge_cost, key, pop, push, Keyed, Metric};
use super::search::{Exclusion, Scratch};
use super::GraphView;
use crate::graph::file::Labels;

impl Keyed for LazyEntry {
    #[inline]
    fn key(&self) -> f32 {
        self.key
    }
}

/// A pending step of [`lazy_astar`]: reach `node` from the settled `via`
/// over edge `edge` ([`NO_EDGE`]: an edge known to be free).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LazyEntry {
    /// `g + h` of `node` through `via`.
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

/// What [`lazy_astar`] asks about edges.
pub trait LazyEdges {
    /// True if edge `e` is free without a check (e.g. no request obstacle
    /// comes near its stored swept boxes); false: it must be decided.
    fn sure_free(&mut self, e: u32) -> bool;
    /// The exact verdict of edge `e` (true: free); `None` stops the search
    /// (its deadline passed).
    fn decide(&mut self, e: u32) -> Option<bool>;
}

/// How a [`lazy_astar`] run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LazyEnd {
    /// A path (in `out`) of this cost over free edges.
    Found(f32),
    /// No path over free edges: every edge reachable from `s` was decided.
    NoPath,
    /// [`LazyEdges::decide`] stopped the search.
    Stopped,
    /// The search settled its budget of nodes without an answer.
    Budget,
}

/// Lazy A\* (Cohen, Phillips & Likhachev's lazy weighted A\* with weight 1):
/// like [`astar`], but an edge that is not [`LazyEdges::sure_free`] is decided
/// only when the search is about to settle a node through it, so the exact
/// checks are spent on the edges of the best path candidates alone. Every
/// node is settled once, through a decided-free or sure-free edge, with the
/// least cost among such paths (`h` consistent: the proof of A\* carries over,
/// since an entry is settled only after its edge was found free). Edges in
/// `ex` are skipped; a decided-blocked edge is not inserted there (the caller
/// keeps its verdicts). At most `budget` nodes are settled. Uses `sc` and
/// `heap` (no allocation within their capacity: `heap` needs room for one
/// entry per directed edge).
#[allow(clippy::too_many_arguments)]
pub fn lazy_astar(
    g: &impl GraphView,
    mut h: impl FnMut(u32) -> Option<f32>,
    metric: Metric,
    sc: &mut Scratch,
    heap: &mut Vec<LazyEntry>,
    ex: &Exclusion,
    edges: &mut impl LazyEdges,
    (s, t, budget): (u32, u32, usize),
    out: &mut Vec<u32>,
) -> LazyEnd {
    out.clear();
    let mut settled = 0usize;
    sc.ensure(g.n_neurons());
    sc.begin();
    heap.clear();
    let Some(hs) = h(s) else {
        return LazyEnd::NoPath;
    };
    sc.visit(s as usize, 0, s);
    sc.cost[s as usize] = 0.0;
    push(
        heap,
        LazyEntry {
            key: key(metric, 0.0, hs),
            node: s,
            via: s,
            edge: NO_EDGE,
        },
    );
    while let Some(x) = pop(heap) {
        let u = x.node;
        if sc.marked(u as usize) {
            continue;
        }
        if x.edge != NO_EDGE {
            match edges.decide(x.edge) {
                None => return LazyEnd::Stopped,
                Some(false) => continue,
                Some(true) => {}
            }
        }
        let gu = if u == s {
            0.0
        } else {
            sc.cost[x.via as usize] + edge_cost(g, metric, x.via as usize, u as usize)
        };
        if settled == budget {
            return LazyEnd::Budget;
        }
        settled += 1;
        sc.set_mark(u as usize);
        sc.visit(u as usize, 0, x.via);
        sc.cost[u as usize] = gu;
        if u == t {
            sc.push_chain(t, s, out);
            out.reverse();
            return LazyEnd::Found(gu);
        }
        for (&w, &e) in g.neighbors(u as usize).iter().zip(g.edge_ids(u as usize)) {
            if ex.contains(e) || sc.marked(w as usize) {
                continue;
            }
            let nd = gu + edge_cost(g, metric, u as usize, w as usize);
            // A sure step at no greater cost makes any other entry useless.
            if sc.seen(w as usize) && nd >= sc.cost[w as usize] {
                continue;
            }
            let Some(hw) = h(w) else { continue };
            let edge = if edges.sure_free(e) {
                sc.visit(w as usize, 0, u);
                sc.cost[w as usize] = nd;
                NO_EDGE
            } else {
                e
            };
            push(
                heap,
                LazyEntry {
                    key: key(metric, nd, hw),
                    node: w,
                    via: u,
                    edge,
                },
            );
        }
    }
    LazyEnd::NoPath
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

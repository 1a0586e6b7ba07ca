//! A bidirectional wavefront that returns exactly the path of [`super::Wavefront`]
//! (SPEC §12), with a search that grows from both ends.
//!
//! Why it gives the same path: the spec's descent from `b_s` steps, at position k,
//! to a neighbour whose goal distance is one less, i.e. to a neighbour that lies on
//! some shortest `b_s`–`b_g` path at position k + 1. This planner computes that set
//! directly:
//! 1. Level-synchronous BFS from both ends, always expanding the smaller frontier by a
//!    whole level. When the sides first meet while side S goes from level L to L + 1
//!    (the other side complete to level Lo), the distance is `D = L + 1 + Lo` and the
//!    meeting nodes are exactly the shortest-path nodes at that position.
//! 2. Backwards over each side's BFS layers, a node is on a shortest path iff it has a
//!    neighbour on a shortest path one layer further in.
//! 3. The descent picks, among the shortest-path neighbours at position k + 1, the
//!    smallest Euclidean step, then the lowest index: the spec's candidate set and
//!    tie-breaks, so the result is identical (checked by a proptest against the
//!    reference).

use super::wavefront::{snap, PlanError, PlanInfo, DEFAULT_MAX_SNAP};
use super::GraphView;

/// Per-side BFS state.
#[derive(Debug, Clone, Default)]
struct Side {
    label: Vec<u32>,
    seen: Vec<u32>,
    mark: Vec<u32>,
    /// Nodes in BFS order; `layers[l]..layers[l+1]` is level l.
    order: Vec<u32>,
    layers: Vec<u32>,
}

impl Side {
    fn resize(&mut self, n: usize) {
        if self.label.len() < n {
            self.label.resize(n, 0);
            self.seen.resize(n, 0);
            self.mark.resize(n, 0);
            self.order.reserve(n);
            self.layers.reserve(n + 1);
        }
    }
    fn start(&mut self, root: usize, stamp: u32) {
        self.order.clear();
        self.layers.clear();
        self.seen[root] = stamp;
        self.label[root] = 0;
        self.order.push(root as u32);
        self.layers.push(0);
        self.layers.push(1);
    }
    fn level(&self) -> u32 {
        (self.layers.len() - 2) as u32
    }
    fn frontier_len(&self) -> usize {
        let k = self.layers.len();
        (self.layers[k - 1] - self.layers[k - 2]) as usize
    }
}

/// Bidirectional planner; same contract as [`super::Wavefront::plan`].
#[derive(Debug, Clone)]
pub struct BiWavefront {
    s: Side,
    g: Side,
    stamp: u32,
    /// Snap limit (radians).
    pub max_snap: f64,
}

#[inline]
fn is_excluded(excluded: &[[u32; 2]], a: u32, b: u32) -> bool {
    excluded
        .iter()
        .any(|e| (e[0] == a && e[1] == b) || (e[0] == b && e[1] == a))
}

impl BiWavefront {
    /// Buffers for graphs of up to `n_neurons` neurons.
    pub fn new(n_neurons: usize) -> Self {
        let mut b = BiWavefront {
            s: Side::default(),
            g: Side::default(),
            stamp: 0,
            max_snap: DEFAULT_MAX_SNAP,
        };
        b.s.resize(n_neurons);
        b.g.resize(n_neurons);
        b
    }

    /// With another snap limit (radians).
    pub fn with_max_snap(mut self, max_snap: f64) -> Self {
        self.max_snap = max_snap;
        self
    }

    /// Plans like [`super::Wavefront::plan`] and returns the same path.
    pub fn plan(
        &mut self,
        g: &impl GraphView,
        start: &[f64],
        goal: &[f64],
        excluded: &[[u32; 2]],
        out: &mut Vec<u32>,
    ) -> Result<PlanInfo, PlanError> {
        out.clear();
        if g.n_neurons() == 0 {
            return Err(PlanError::EmptyGraph);
        }
        let (bs, ds, bg, dg) = snap(g, start, goal, self.max_snap)?;
        let (hops, visited) = self.plan_neurons(g, bs as u32, bg as u32, excluded, out)?;
        Ok(PlanInfo {
            start: bs as u32,
            goal: bg as u32,
            start_distance: ds,
            goal_distance: dg,
            hops,
            visited,
        })
    }

    /// Plans between two neurons; returns (hops, labelled neurons).
    pub fn plan_neurons(
        &mut self,
        g: &impl GraphView,
        bs: u32,
        bg: u32,
        excluded: &[[u32; 2]],
        out: &mut Vec<u32>,
    ) -> Result<(u32, u32), PlanError> {
        out.clear();
        let n = g.n_neurons();
        self.s.resize(n);
        self.g.resize(n);
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            for side in [&mut self.s, &mut self.g] {
                side.seen.iter_mut().for_each(|v| *v = 0);
                side.mark.iter_mut().for_each(|v| *v = 0);
            }
            self.stamp = 1;
        }
        let st = self.stamp;
        out.push(bs);
        if bs == bg {
            return Ok((0, 1));
        }
        self.s.start(bs as usize, st);
        self.g.start(bg as usize, st);
        // 1. Expand the smaller frontier level by level until the sides meet.
        let s_met = loop {
            if self.s.frontier_len() == 0 || self.g.frontier_len() == 0 {
                return Err(PlanError::NoPath {
                    start: bs,
                    goal: bg,
                });
            }
            let expand_s = self.s.frontier_len() <= self.g.frontier_len();
            let (me, other) = if expand_s {
                (&mut self.s, &self.g)
            } else {
                (&mut self.g, &self.s)
            };
            let k = me.layers.len();
            let (lo, hi) = (me.layers[k - 2] as usize, me.layers[k - 1] as usize);
            let next = me.level() + 1;
            let mut met = false;
            for idx in lo..hi {
                let v = me.order[idx];
                for &u in g.neighbors(v as usize) {
                    let uu = u as usize;
                    if me.seen[uu] == st || is_excluded(excluded, v, u) {
                        continue;
                    }
                    me.seen[uu] = st;
                    me.label[uu] = next;
                    me.order.push(u);
                    if other.seen[uu] == st {
                        met = true;
                    }
                }
            }
            let len = me.order.len() as u32;
            me.layers.push(len);
            if met {
                break expand_s;
            }
        };
        // The side that just expanded has level Ls (its newest layer) holding the meeting nodes.
        let (ls, lo) = (self.s.level(), self.g.level());
        let (meet_side_s, d) = (s_met, ls + lo);
        // 2. Mark shortest-path nodes. Meeting layer: nodes of the newest layer of the
        // expanding side that the other side has labelled.
        {
            let (me, other) = if meet_side_s {
                (&mut self.s, &mut self.g)
            } else {
                (&mut self.g, &mut self.s)
            };
            let k = me.layers.len();
            for idx in me.layers[k - 2] as usize..me.layers[k - 1] as usize {
                let v = me.order[idx] as usize;
                if other.seen[v] == st {
                    me.mark[v] = st;
                    other.mark[v] = st;
                }
            }
        }
        for side in [&mut self.s, &mut self.g] {
            // Top marked layer: the meeting layer (level ls on the S side or lo on the G side).
            let top = side.level();
            for l in (0..top).rev() {
                let (a, b) = (
                    side.layers[l as usize] as usize,
                    side.layers[l as usize + 1] as usize,
                );
                for idx in a..b {
                    let v = side.order[idx];
                    let on = g.neighbors(v as usize).iter().any(|&u| {
                        let uu = u as usize;
                        side.seen[uu] == st
                            && side.mark[uu] == st
                            && side.label[uu] == l + 1
                            && !is_excluded(excluded, v, u)
                    });
                    if on {
                        side.mark[v as usize] = st;
                    }
                }
            }
        }
        // 3. Descent over positions 1..=d.
        let dof = g.dof();
        let mut cur = bs as usize;
        for k in 1..=d {
            let mut best = usize::MAX;
            let mut best_d = f64::INFINITY;
            for &u in g.neighbors(cur) {
                let uu = u as usize;
                let on = if k <= ls {
                    self.s.seen[uu] == st && self.s.mark[uu] == st && self.s.label[uu] == k
                } else {
                    self.g.seen[uu] == st && self.g.mark[uu] == st && self.g.label[uu] == d - k
                };
                if !on || is_excluded(excluded, cur as u32, u) {
                    continue;
                }
                let mut dd = 0.0;
                for j in 0..dof {
                    let t = g.weight(uu, j) - g.weight(cur, j);
                    dd += t * t;
                }
                if dd < best_d || best == usize::MAX {
                    best = uu;
                    best_d = dd;
                }
            }
            debug_assert!(best != usize::MAX, "a shortest-path node has a successor");
            cur = best;
            out.push(cur as u32);
        }
        let visited = (self.s.order.len() + self.g.order.len()) as u32;
        Ok((d, visited))
    }
}

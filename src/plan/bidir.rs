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

use super::search::{Exclusion, Scratch};
use super::wavefront::{PlanError, WavefrontPlanner, DEFAULT_MAX_SNAP};
use super::GraphView;

/// Per-side BFS state on the shared [`Scratch`]: `dist` = level, `mark` = on a
/// shortest path, `queue[..len]` = nodes in BFS order, `layers[l]..layers[l+1]` = level l.
#[derive(Debug, Clone, Default)]
struct Side {
    sc: Scratch,
    len: usize,
}

impl Side {
    fn start(&mut self, root: usize) {
        self.sc.begin();
        self.sc.layers.clear();
        self.sc.visit(root, 0, root as u32);
        self.sc.queue[0] = root as u32;
        self.len = 1;
        self.sc.layers.push(0);
        self.sc.layers.push(1);
    }
    fn level(&self) -> u32 {
        (self.sc.layers.len() - 2) as u32
    }
    fn frontier_len(&self) -> usize {
        let k = self.sc.layers.len();
        (self.sc.layers[k - 1] - self.sc.layers[k - 2]) as usize
    }
    #[inline]
    fn on(&self, v: usize, level: u32) -> bool {
        self.sc.seen(v) && self.sc.marked(v) && self.sc.dist[v] == level
    }
}

/// Bidirectional planner; the same contract as [`super::Wavefront`] ([`WavefrontPlanner`]).
#[derive(Debug, Clone)]
pub struct BiWavefront {
    s: Side,
    g: Side,
    ex: Exclusion,
    /// Snap limit (radians).
    pub max_snap: f64,
}

impl BiWavefront {
    /// Buffers for graphs of up to `n_neurons` neurons.
    pub fn new(n_neurons: usize) -> Self {
        BiWavefront {
            s: Side {
                sc: Scratch::new(n_neurons),
                len: 0,
            },
            g: Side {
                sc: Scratch::new(n_neurons),
                len: 0,
            },
            ex: Exclusion::new(0, 64),
            max_snap: DEFAULT_MAX_SNAP,
        }
    }

    /// With another snap limit (radians).
    pub fn with_max_snap(mut self, max_snap: f64) -> Self {
        self.max_snap = max_snap;
        self
    }
}

/// [`WavefrontPlanner::plan`] returns the same path as [`super::Wavefront`]'s.
impl WavefrontPlanner for BiWavefront {
    fn max_snap(&self) -> f64 {
        self.max_snap
    }

    fn plan_neurons(
        &mut self,
        g: &impl GraphView,
        bs: u32,
        bg: u32,
        excluded: &[[u32; 2]],
        out: &mut Vec<u32>,
    ) -> Result<(u32, u32), PlanError> {
        out.clear();
        let n = g.n_neurons();
        self.s.sc.ensure(n);
        self.g.sc.ensure(n);
        self.ex.ensure(g.n_edges());
        self.ex.clear();
        self.ex.insert_pairs(g, excluded);
        let ex = &self.ex;
        out.push(bs);
        if bs == bg {
            return Ok((0, 1));
        }
        self.s.start(bs as usize);
        self.g.start(bg as usize);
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
            let k = me.sc.layers.len();
            let (lo, hi) = (me.sc.layers[k - 2] as usize, me.sc.layers[k - 1] as usize);
            let next = me.level() + 1;
            let mut met = false;
            for idx in lo..hi {
                let v = me.sc.queue[idx];
                let (nb, ids) = (g.neighbors(v as usize), g.edge_ids(v as usize));
                for (&u, &e) in nb.iter().zip(ids) {
                    let uu = u as usize;
                    if me.sc.seen(uu) || ex.contains(e) {
                        continue;
                    }
                    me.sc.visit(uu, next, v);
                    me.sc.queue[me.len] = u;
                    me.len += 1;
                    if other.sc.seen(uu) {
                        met = true;
                    }
                }
            }
            let len = me.len as u32;
            me.sc.layers.push(len);
            if met {
                break expand_s;
            }
        };
        // The side that just expanded has level Ls (its newest layer) holding the meeting nodes.
        let (ls, lo) = (self.s.level(), self.g.level());
        let d = ls + lo;
        // 2. Mark shortest-path nodes. Meeting layer: nodes of the newest layer of the
        // expanding side that the other side has labelled.
        {
            let (me, other) = if s_met {
                (&mut self.s, &mut self.g)
            } else {
                (&mut self.g, &mut self.s)
            };
            let k = me.sc.layers.len();
            for idx in me.sc.layers[k - 2] as usize..me.sc.layers[k - 1] as usize {
                let v = me.sc.queue[idx] as usize;
                if other.sc.seen(v) {
                    me.sc.set_mark(v);
                    other.sc.set_mark(v);
                }
            }
        }
        for side in [&mut self.s, &mut self.g] {
            // Top marked layer: the meeting layer (level ls on the S side or lo on the G side).
            let top = side.level();
            for l in (0..top).rev() {
                let (a, b) = (
                    side.sc.layers[l as usize] as usize,
                    side.sc.layers[l as usize + 1] as usize,
                );
                for idx in a..b {
                    let v = side.sc.queue[idx];
                    let (nb, ids) = (g.neighbors(v as usize), g.edge_ids(v as usize));
                    let on = nb
                        .iter()
                        .zip(ids)
                        .any(|(&u, &e)| side.on(u as usize, l + 1) && !ex.contains(e));
                    if on {
                        side.sc.set_mark(v as usize);
                    }
                }
            }
        }
        // 3. Descent over positions 1..=d.
        let mut cur = bs as usize;
        for k in 1..=d {
            let mut best = usize::MAX;
            let mut best_d = f64::INFINITY;
            let (nb, ids) = (g.neighbors(cur), g.edge_ids(cur));
            for (&u, &e) in nb.iter().zip(ids) {
                let uu = u as usize;
                let on = if k <= ls {
                    self.s.on(uu, k)
                } else {
                    self.g.on(uu, d - k)
                };
                if !on || ex.contains(e) {
                    continue;
                }
                let dd = super::search::step_length2(g, uu, cur);
                if dd < best_d || best == usize::MAX {
                    best = uu;
                    best_d = dd;
                }
            }
            debug_assert!(best != usize::MAX, "a shortest-path node has a successor");
            cur = best;
            out.push(cur as u32);
        }
        let visited = (self.s.len + self.g.len) as u32;
        Ok((d, visited))
    }
}

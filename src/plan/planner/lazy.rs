//! Request obstacles on the roadmap: the edges a request may block are
//! decided lazily, only where the search's best path candidates need them,
//! and each verdict is kept for the rest of the request; when the obstacles
//! cut every roadmap path, a bridge joins the two parts.
//!
//! Which edges may be blocked is the checker's broad phase
//! ([`MotionCheck::edge_may_be_blocked`]: for [`crate::plan::check::SceneCheck`]
//! the stored per-capsule swept boxes against the obstacles' boxes, a few
//! nanoseconds per edge); the others are taken without a check. The verdict
//! of an edge that may be blocked is [`MotionCheck::edge_free`]: the
//! vectorized whole-arm check of the pairs the boxes could not clear.

use std::time::Instant;

use super::LabelUse;
use super::Planner;
use crate::graph::GraphFile;
use crate::plan::bridge::{BridgeFail, Meet};
use crate::plan::check::MotionCheck;
use crate::plan::labels::Metric;
use crate::plan::lazy::{self, Known, LazyEdges, LazyEnd};

/// The per-request verdicts of decided edges: `mark[e] >> 1 == stamp` when
/// edge `e` was decided in this request, bit 0 then says free.
#[derive(Debug, Clone, Default)]
pub(super) struct Verdicts {
    mark: Vec<u32>,
    /// The same per neuron: its configuration against the obstacles.
    node: Vec<u32>,
    /// `near[e] == stamp`: the workspace map lists edge `e` in a cell an
    /// obstacle's box meets (valid while `use_map`).
    near: Vec<u32>,
    /// `broad[e] == stamp`: the edge's own swept boxes meet an obstacle's
    /// box (the broad phase ran on it in this request and could not clear it).
    broad: Vec<u32>,
    /// The map was read for this request: an edge not `near` is free.
    use_map: bool,
    stamp: u32,
    /// Edges decided by the exact check in this request.
    pub(super) checked: u32,
    /// Of those, blocked.
    pub(super) blocked: u32,
}

impl Verdicts {
    pub(super) fn new(n_neurons: usize, n_edges: usize) -> Self {
        Verdicts {
            mark: vec![0; n_edges],
            node: vec![0; n_neurons],
            near: vec![0; n_edges],
            broad: vec![0; n_edges],
            use_map: false,
            stamp: 0,
            checked: 0,
            blocked: 0,
        }
    }

    /// Forgets every verdict (O(1) but once in 2³¹ requests).
    pub(super) fn begin(&mut self) {
        self.stamp += 1;
        if self.stamp >= 1 << 31 {
            self.mark.iter_mut().for_each(|m| *m = 0);
            self.node.iter_mut().for_each(|m| *m = 0);
            self.near.iter_mut().for_each(|m| *m = 0);
            self.broad.iter_mut().for_each(|m| *m = 0);
            self.stamp = 1;
        }
        self.checked = 0;
        self.blocked = 0;
        self.use_map = false;
    }

    /// Marks the edges the file's workspace map lists near the checker's
    /// obstacles (once per request; nothing without a map or obstacle boxes).
    fn read_map<C: MotionCheck>(&mut self, c: &C, file: &GraphFile) {
        let (Some(map), Some(_)) = (file.workspace_map(), c.obstacle_aabb(0)) else {
            return;
        };
        let (near, stamp) = (&mut self.near, self.stamp);
        let mut k = 0;
        while let Some((lo, hi)) = c.obstacle_aabb(k) {
            // Rounded outward past the stored boxes' f32.
            let lo = lo.map(|v| v - 1e-5);
            let hi = hi.map(|v| v + 1e-5);
            map.edges_near(lo, hi, |e| near[e as usize] = stamp);
            k += 1;
        }
        self.use_map = true;
    }

    /// A verdict as `mark` and `node` store it: this request's stamp, then free.
    #[inline]
    fn stamped(&self, free: bool) -> u32 {
        self.stamp << 1 | free as u32
    }

    /// The verdict a stored `m` holds for this request.
    #[inline]
    fn read(&self, m: u32) -> Option<bool> {
        (m >> 1 == self.stamp).then_some(m & 1 == 1)
    }

    #[inline]
    fn get(&self, e: u32) -> Option<bool> {
        self.read(self.mark[e as usize])
    }

    /// What is known of neuron `i` in this request.
    #[inline]
    fn node_known(&self, i: u32) -> Option<bool> {
        self.read(self.node[i as usize])
    }

    #[inline]
    fn node_set(&mut self, i: u32, free: bool) {
        self.node[i as usize] = self.stamped(free);
    }

    /// Whether neuron `i` is free, deciding it once per request.
    #[inline]
    fn neuron_free<C: MotionCheck>(&mut self, c: &mut C, file: &GraphFile, i: u32) -> bool {
        if let Some(free) = self.node_known(i) {
            return free;
        }
        let free = c.neuron_free(file, i);
        self.node_set(i, free);
        free
    }

    /// Marks edge `e` free as the broad phase cleared it (no exact check).
    #[inline]
    fn clear(&mut self, e: u32) {
        self.mark[e as usize] = self.stamped(true);
    }

    #[inline]
    fn set(&mut self, e: u32, free: bool) {
        self.mark[e as usize] = self.stamped(free);
        self.checked += 1;
        self.blocked += !free as u32;
    }
}

/// The lazy search's view of the checker: cached verdicts, the broad phase
/// for the rest, and the request's deadline.
struct Decide<'a, C: MotionCheck> {
    checker: &'a mut C,
    file: &'a GraphFile,
    verdicts: &'a mut Verdicts,
    until: Instant,
}

impl<C: MotionCheck> LazyEdges for Decide<'_, C> {
    /// The map first (an edge listed in no obstacle's cell is free with one
    /// load), then the verdicts, then the edge's own swept boxes (the
    /// verdict kept, so each edge pays that test once per request).
    #[inline]
    fn known(&mut self, e: u32) -> Known {
        let v = &mut *self.verdicts;
        if v.use_map && v.near[e as usize] != v.stamp {
            return Known::Free;
        }
        match v.get(e) {
            Some(true) => Known::Free,
            Some(false) => Known::Blocked,
            None if v.broad[e as usize] == v.stamp => Known::Unknown,
            None if !self.checker.edge_may_be_blocked(self.file, e) => {
                v.clear(e);
                Known::Free
            }
            None => {
                v.broad[e as usize] = v.stamp;
                Known::Unknown
            }
        }
    }

    fn decide(&mut self, e: u32) -> Option<bool> {
        match self.known(e) {
            Known::Free => return Some(true),
            Known::Blocked => return Some(false),
            Known::Unknown => {}
        }
        if Instant::now() > self.until {
            return None;
        }
        // A neuron inside an obstacle blocks all its edges at one state
        // check, paid only after a blocked edge; a free edge's sweep covers
        // its ends, which are then free too.
        let [a, b] = self.file.edges()[e as usize];
        let v = &mut *self.verdicts;
        let free = v.node_known(a) != Some(false)
            && v.node_known(b) != Some(false)
            && self.checker.edge_free(self.file, e);
        if free {
            v.node_set(a, true);
            v.node_set(b, true);
        } else {
            v.neuron_free(self.checker, self.file, a);
            v.neuron_free(self.checker, self.file, b);
        }
        self.verdicts.set(e, free);
        Some(free)
    }
}

/// How the search over the edges a request leaves free ended.
pub(super) enum Searched {
    /// A path in `Planner::path`, every edge free.
    Path,
    /// No path over free edges.
    Cut,
    /// The deadline passed.
    Deadline,
}

impl<C: MotionCheck> Planner<C> {
    /// Whether every edge of the current path is free: cached verdicts, the
    /// broad phase, and the exact check for the rest (up to the first
    /// blocked one); `None` when the deadline passed.
    pub(super) fn path_free(&mut self, until: Instant) -> Option<bool> {
        let view = self.file.view();
        let mut d = Decide {
            checker: &mut self.checker,
            file: &self.file,
            verdicts: &mut self.verdicts,
            until,
        };
        for k in 0..self.path.len().saturating_sub(1) {
            let e = view
                .edge_id(self.path[k], self.path[k + 1])
                .expect("a path step is an edge");
            if !d.decide(e)? {
                return Some(false);
            }
        }
        Some(true)
    }

    /// The best path from `bs` to `bg` in `metric` over the edges this
    /// request leaves free (exact: bidirectional lazy A* with the file's
    /// labels or landmarks as the bound where they hold every searched edge,
    /// [`lazy::lazy_bidir`]).
    pub(super) fn lazy_search(
        &mut self,
        bs: u32,
        bg: u32,
        metric: Metric,
        until: Instant,
    ) -> Searched {
        self.verdicts.read_map(&self.checker, &self.file);
        let v = self.file.view();
        let bound_ok = self.label_use[metric as usize] != LabelUse::None;
        let mut d = Decide {
            checker: &mut self.checker,
            file: &self.file,
            verdicts: &mut self.verdicts,
            until,
        };
        let [fw, bw] = &mut self.lazy;
        let (ex, path) = (&self.ex, &mut self.path);
        let sides = (fw, bw);
        let ends = (bs, bg);
        let end = match (metric, bound_ok) {
            (Metric::Hops, true) if self.file.labels().is_some() => {
                let l = self.file.labels().expect("checked");
                let [hf, hb] = &mut self.hop_bound;
                hf.set_goal(&l, bg);
                hb.set_goal(&l, bs);
                let h = (|x: u32| hf.bound(&l, x), |x: u32| hb.bound(&l, x));
                lazy::lazy_bidir(&v, h, metric, sides, ex, &mut d, ends, path)
            }
            (Metric::Length, true) if self.file.landmarks().is_some() => {
                let l = self.file.landmarks().expect("checked");
                let h = (|x: u32| l.bound(x, bg), |x: u32| l.bound(x, bs));
                lazy::lazy_bidir(&v, h, metric, sides, ex, &mut d, ends, path)
            }
            _ => {
                let h = (|_: u32| Some(0.0), |_: u32| Some(0.0));
                lazy::lazy_bidir(&v, h, metric, sides, ex, &mut d, ends, path)
            }
        };
        match end {
            LazyEnd::Found(_) => Searched::Path,
            LazyEnd::NoPath => Searched::Cut,
            LazyEnd::Stopped => Searched::Deadline,
        }
    }

    /// A bridge across a cut: RRT-Connect between the neurons `bs` and `bg`
    /// (its path in `self.bridge.path()`, `bs` … `bg`), within `until`.
    pub(super) fn bridge_cut(
        &mut self,
        bs: u32,
        bg: u32,
        seed: u64,
        until: Instant,
    ) -> Result<Meet, BridgeFail> {
        if self.bridge.max_nodes() == 0 {
            return Err(BridgeFail::Exhausted);
        }
        let dof = self.file.dof();
        let mut w = [0f64; sonnplan_ipc::MAX_DOF];
        self.bridge.clear();
        for (side, n) in [(false, bs), (true, bg)] {
            for (d, s) in w.iter_mut().zip(self.file.weight_f32(n as usize)) {
                *d = *s as f64;
            }
            self.bridge.add_root(side, &w[..dof], n);
        }
        self.bridge.run(&mut self.checker, None, seed, until)
    }
}

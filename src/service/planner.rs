//! The planning core behind the transport: request validation, nearest
//! neurons, breadth-first search with edge exclusion, collision checks of the
//! path's segments, and writing waypoints straight into the response.
//!
//! Everything a request touches is allocated in [`GraphPlanner::new`]; `plan`
//! does not allocate (tested with a counting allocator in
//! `tests/service_no_alloc.rs`).

use std::time::Instant;

use sonnplan_ipc::{
    Detail, PlanRequest, PlanResponse, Status, KNOWN_FLAGS, MAX_DOF, MAX_WAYPOINTS,
};

use crate::graph::Graph;

use super::config::JointBox;

/// What the server reports about the planner (status service).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PlannerInfo {
    /// A graph is loaded and requests are planned.
    pub ready: bool,
    /// Graph dof.
    pub dof: u32,
    /// Neurons.
    pub n_neurons: u32,
    /// Edges.
    pub n_edges: u32,
    /// Graph version.
    pub version: u64,
}

/// The planning core. `plan` fills `status`, `dof`, `detail`, `detail_index`,
/// `searches`, `excluded_edges`, `n_waypoints` and `waypoints` of `out`
/// (the server writes `id`, `graph_version` and `compute_ns`). It must not
/// allocate and must honour `req.deadline_us` counted from `started`.
/// `Send` because the hot-swap loader builds planners on its own thread and
/// drops replaced ones there.
pub trait Planner: Send {
    /// Graph facts for the status service.
    fn info(&self) -> PlannerInfo;
    /// Plans one request into `out` (all header fields of `out` are zero on entry).
    fn plan(&mut self, req: &PlanRequest, started: Instant, out: &mut PlanResponse);
}

/// Checks of a segment's sweep against the scene.
pub trait EdgeChecker: Send {
    /// True if moving in joint space from `a` to `b` (both `dof` long) is collision-free.
    fn segment_free(&mut self, a: &[f32], b: &[f32]) -> bool;
}

/// Nothing collides (no scene configured).
#[derive(Debug, Default, Clone, Copy)]
pub struct NoCollisions;

impl EdgeChecker for NoCollisions {
    fn segment_free(&mut self, _a: &[f32], _b: &[f32]) -> bool {
        true
    }
}

/// Stand-in scene until the workspace scene is wired in: boxes in joint
/// space; a segment collides if it passes through one (exact slab test).
#[derive(Debug, Clone, Default)]
pub struct JointBoxes {
    boxes: Vec<([f32; MAX_DOF], [f32; MAX_DOF])>,
}

impl JointBoxes {
    /// From config boxes (entries beyond `MAX_DOF` are ignored).
    pub fn new(boxes: &[JointBox]) -> Self {
        let boxes = boxes
            .iter()
            .map(|b| {
                let mut lo = [f32::NEG_INFINITY; MAX_DOF];
                let mut hi = [f32::INFINITY; MAX_DOF];
                for (d, s) in lo.iter_mut().zip(&b.lo) {
                    *d = *s;
                }
                for (d, s) in hi.iter_mut().zip(&b.hi) {
                    *d = *s;
                }
                (lo, hi)
            })
            .collect();
        Self { boxes }
    }
}

impl EdgeChecker for JointBoxes {
    fn segment_free(&mut self, a: &[f32], b: &[f32]) -> bool {
        'boxes: for (lo, hi) in &self.boxes {
            let (mut t0, mut t1) = (0.0f32, 1.0f32);
            for j in 0..a.len() {
                let d = b[j] - a[j];
                if d.abs() < 1e-12 {
                    if a[j] < lo[j] || a[j] > hi[j] {
                        continue 'boxes;
                    }
                } else {
                    let (mut ta, mut tb) = ((lo[j] - a[j]) / d, (hi[j] - a[j]) / d);
                    if ta > tb {
                        std::mem::swap(&mut ta, &mut tb);
                    }
                    t0 = t0.max(ta);
                    t1 = t1.min(tb);
                    if t0 > t1 {
                        continue 'boxes;
                    }
                }
            }
            return false;
        }
        true
    }
}

/// A validation failure: status, detail, joint index.
pub type Refusal = (Status, Detail, u32);

/// Validates a request against the served dof and joint limits. `dof` is
/// checked first, then flags, deadline, finiteness, unused entries, obstacles, limits.
pub fn validate(req: &PlanRequest, dof: usize, limits: &[[f32; 2]]) -> Result<(), Refusal> {
    let inv = |d: Detail, i: usize| Err((Status::InvalidRequest, d, i as u32));
    if req.dof as usize != dof || dof == 0 || dof > MAX_DOF {
        return inv(Detail::DofMismatch, 0);
    }
    if req.flags & !KNOWN_FLAGS != 0 {
        return inv(Detail::UnknownFlags, 0);
    }
    // Known on the wire, not yet carried out by this planner.
    let unsupported =
        sonnplan_ipc::FLAG_SMOOTH | sonnplan_ipc::FLAG_TIMED | sonnplan_ipc::FLAG_LENGTH_METRIC;
    if req.flags & unsupported != 0 {
        return inv(Detail::FlagCombination, 0);
    }
    if req.deadline_us == 0 {
        return inv(Detail::ZeroDeadline, 0);
    }
    for j in 0..dof {
        if !req.start[j].is_finite() {
            return inv(Detail::NonFiniteStart, j);
        }
        if !req.goal[j].is_finite() {
            return inv(Detail::NonFiniteGoal, j);
        }
    }
    for j in dof..MAX_DOF {
        if req.start[j] != 0.0 || req.goal[j] != 0.0 {
            return inv(Detail::UnusedJointsNotZero, j);
        }
    }
    if req.flags & sonnplan_ipc::FLAG_OBSTACLES != 0 {
        return inv(Detail::ObstaclesUnsupported, 0);
    }
    if req.n_obstacles != 0
        || req
            .obstacles
            .iter()
            .any(|o| *o != sonnplan_ipc::Obstacle::default())
    {
        return inv(Detail::ObstaclesNotZero, 0);
    }
    for (j, [lo, hi]) in limits.iter().enumerate().take(dof) {
        if req.start[j] < *lo || req.start[j] > *hi {
            return Err((Status::OutOfLimits, Detail::StartOutOfLimits, j as u32));
        }
    }
    for (j, [lo, hi]) in limits.iter().enumerate().take(dof) {
        if req.goal[j] < *lo || req.goal[j] > *hi {
            return Err((Status::OutOfLimits, Detail::GoalOutOfLimits, j as u32));
        }
    }
    Ok(())
}

/// Answers every request with NOT_READY (no graph loaded yet).
#[derive(Debug, Default)]
pub struct NotReady;

impl Planner for NotReady {
    fn info(&self) -> PlannerInfo {
        PlannerInfo::default()
    }

    fn plan(&mut self, req: &PlanRequest, _started: Instant, out: &mut PlanResponse) {
        out.status = Status::NotReady as u32;
        out.dof = req.dof.min(MAX_DOF as u32);
    }
}

/// Why a [`GraphPlanner`] could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlannerError {
    /// The graph has more joints than the wire carries.
    #[error("graph has dof {0}, the wire carries at most {MAX_DOF}")]
    DofTooLarge(usize),
    /// The graph has no neurons.
    #[error("graph has no neurons; train or export a non-empty graph")]
    Empty,
    /// Joint limits do not cover every joint.
    #[error("joint_limits has {limits} entries, the graph has dof {dof}; give one [low, high] per joint")]
    Limits {
        /// Entries given.
        limits: usize,
        /// Graph dof.
        dof: usize,
    },
    /// A neuron weight is NaN or infinite.
    #[error("neuron {0} has a NaN or infinite weight; the graph is corrupt")]
    NonFinite(usize),
}

/// The built-in planner over an in-memory [`Graph`]: brute-force nearest
/// neuron, BFS from goal to start, colliding edges excluded and searched again.
pub struct GraphPlanner<C: EdgeChecker> {
    dof: usize,
    n: usize,
    n_edges: usize,
    version: u64,
    /// `n × dof` weights, f32 (the wire's precision).
    w: Vec<f32>,
    offsets: Vec<u32>,
    neighbors: Vec<u32>,
    limits: Vec<[f32; 2]>,
    snap2: f32,
    max_searches: u32,
    checker: C,
    // Per-request scratch, sized once; epoch stamps avoid clearing.
    epoch: u32,
    seen: Vec<u32>,
    parent: Vec<u32>,
    queue: Vec<u32>,
    /// Per CSR slot: epoch in which the directed edge was excluded.
    excluded: Vec<u32>,
    path: Vec<u32>,
}

impl<C: EdgeChecker> GraphPlanner<C> {
    /// Builds the planner and all its buffers.
    pub fn new(
        graph: &Graph,
        version: u64,
        limits: &[[f32; 2]],
        snap_distance: f32,
        max_searches: u32,
        checker: C,
    ) -> Result<Self, PlannerError> {
        let dof = graph.dof();
        let n = graph.n_neurons();
        if dof > MAX_DOF {
            return Err(PlannerError::DofTooLarge(dof));
        }
        if n == 0 {
            return Err(PlannerError::Empty);
        }
        if limits.len() < dof {
            return Err(PlannerError::Limits {
                limits: limits.len(),
                dof,
            });
        }
        let w: Vec<f32> = graph.weights().iter().map(|&x| x as f32).collect();
        if let Some(i) = w.iter().position(|x| !x.is_finite()) {
            return Err(PlannerError::NonFinite(i / dof));
        }
        let csr = graph.csr();
        let slots = csr.neighbors.len();
        Ok(Self {
            dof,
            n,
            n_edges: graph.n_edges(),
            version,
            w,
            offsets: csr.offsets,
            neighbors: csr.neighbors,
            limits: limits[..dof].to_vec(),
            snap2: snap_distance * snap_distance,
            max_searches,
            checker,
            epoch: 0,
            seen: vec![0; n],
            parent: vec![0; n],
            queue: vec![0; n],
            excluded: vec![0; slots],
            path: Vec::with_capacity(n),
        })
    }

    #[inline]
    fn weight(&self, i: usize) -> &[f32] {
        &self.w[i * self.dof..(i + 1) * self.dof]
    }

    fn nearest(&self, q: &[f32]) -> (usize, f32) {
        let mut best = (0usize, f32::INFINITY);
        for (i, w) in self.w.chunks_exact(self.dof).enumerate() {
            let mut d2 = 0.0f32;
            for j in 0..self.dof {
                let d = w[j] - q[j];
                d2 += d * d;
            }
            if d2 < best.1 {
                best = (i, d2);
            }
        }
        best
    }

    /// CSR slot of the directed edge a→b.
    fn slot(&self, a: u32, b: u32) -> Option<usize> {
        let lo = self.offsets[a as usize] as usize;
        let hi = self.offsets[a as usize + 1] as usize;
        self.neighbors[lo..hi]
            .binary_search(&b)
            .ok()
            .map(|k| lo + k)
    }

    /// BFS from `goal` to `start` over non-excluded edges; fills `self.path`
    /// start → goal. Returns false if unreachable.
    fn search(&mut self, start: u32, goal: u32, req_epoch: u32) -> bool {
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            // Wrapped: clear stamps once every 2^32 searches.
            self.seen.fill(0);
            self.excluded.fill(0);
            self.epoch = 1;
        }
        let e = self.epoch;
        self.path.clear();
        let (mut head, mut tail) = (0usize, 0usize);
        self.seen[goal as usize] = e;
        self.parent[goal as usize] = goal;
        self.queue[tail] = goal;
        tail += 1;
        let mut found = start == goal;
        while head < tail && !found {
            let u = self.queue[head];
            head += 1;
            let lo = self.offsets[u as usize] as usize;
            let hi = self.offsets[u as usize + 1] as usize;
            for s in lo..hi {
                if self.excluded[s] == req_epoch {
                    continue;
                }
                let v = self.neighbors[s];
                if self.seen[v as usize] != e {
                    self.seen[v as usize] = e;
                    self.parent[v as usize] = u;
                    if v == start {
                        found = true;
                        break;
                    }
                    self.queue[tail] = v;
                    tail += 1;
                }
            }
        }
        if !found {
            return false;
        }
        let mut v = start;
        self.path.push(v);
        while v != goal {
            v = self.parent[v as usize];
            self.path.push(v);
        }
        true
    }
}

/// Sets the refusal fields of `out`.
#[inline]
fn refuse(out: &mut PlanResponse, (s, d, i): Refusal) {
    out.status = s as u32;
    out.detail = d as u32;
    out.detail_index = i;
    out.n_waypoints = 0;
}

impl<C: EdgeChecker> Planner for GraphPlanner<C> {
    fn info(&self) -> PlannerInfo {
        PlannerInfo {
            ready: true,
            dof: self.dof as u32,
            n_neurons: self.n as u32,
            n_edges: self.n_edges as u32,
            version: self.version,
        }
    }

    fn plan(&mut self, req: &PlanRequest, started: Instant, out: &mut PlanResponse) {
        out.dof = self.dof as u32;
        if let Err(r) = validate(req, self.dof, &self.limits) {
            return refuse(out, r);
        }
        let dof = self.dof;
        let deadline_ns = req.deadline_us as u128 * 1000;
        let expired = |t: Instant| t.elapsed().as_nanos() > deadline_ns;
        let start = &req.start[..dof];
        let goal = &req.goal[..dof];
        let (s, ds) = self.nearest(start);
        if ds > self.snap2 {
            return refuse(out, (Status::StartUnreachable, Detail::None, 0));
        }
        let (g, dg) = self.nearest(goal);
        if dg > self.snap2 {
            return refuse(out, (Status::GoalUnreachable, Detail::None, 0));
        }
        if expired(started) {
            return refuse(out, (Status::DeadlineExceeded, Detail::None, 0));
        }
        // The connections start → neuron and neuron → goal cannot be routed around.
        let (ws, wg) = (self.weight(s).as_ptr(), self.weight(g).as_ptr());
        // SAFETY: `w` is not mutated while these slices live; raw pointers only
        // sidestep the borrow of `self` by `checker`.
        let (ws, wg) = unsafe {
            (
                std::slice::from_raw_parts(ws, dof),
                std::slice::from_raw_parts(wg, dof),
            )
        };
        if !self.checker.segment_free(start, ws) || !self.checker.segment_free(wg, goal) {
            return refuse(out, (Status::InCollision, Detail::None, 0));
        }
        // One exclusion epoch per request: an edge excluded now is skipped by
        // every re-search of this request only.
        let req_epoch = self.epoch.wrapping_add(1).max(1);
        let mut excluded = 0u32;
        let mut searches = 0u32;
        loop {
            if searches >= self.max_searches {
                out.searches = searches;
                out.excluded_edges = excluded;
                return refuse(out, (Status::InCollision, Detail::None, 0));
            }
            searches += 1;
            let found = self.search(s as u32, g as u32, req_epoch);
            out.searches = searches;
            out.excluded_edges = excluded;
            if !found {
                let st = if excluded > 0 {
                    Status::InCollision
                } else {
                    Status::NoPath
                };
                return refuse(out, (st, Detail::None, 0));
            }
            if self.path.len() + 2 > MAX_WAYPOINTS {
                return refuse(out, (Status::PathTooLong, Detail::None, 0));
            }
            let mut bad = None;
            for k in 0..self.path.len() - 1 {
                let (a, b) = (self.path[k] as usize, self.path[k + 1] as usize);
                let (pa, pb) = (self.weight(a).as_ptr(), self.weight(b).as_ptr());
                // SAFETY: as above.
                let (wa, wb) = unsafe {
                    (
                        std::slice::from_raw_parts(pa, dof),
                        std::slice::from_raw_parts(pb, dof),
                    )
                };
                if !self.checker.segment_free(wa, wb) {
                    bad = Some((a as u32, b as u32));
                    break;
                }
            }
            match bad {
                Some((a, b)) => {
                    for (x, y) in [(a, b), (b, a)] {
                        if let Some(slot) = self.slot(x, y) {
                            self.excluded[slot] = req_epoch;
                        }
                    }
                    excluded += 1;
                    if expired(started) {
                        return refuse(out, (Status::DeadlineExceeded, Detail::None, 0));
                    }
                }
                None => break,
            }
        }
        // Write start, path, goal straight into the (shared-memory) response.
        let mut row = 0usize;
        out.waypoints[row][..dof].copy_from_slice(start);
        row += 1;
        for k in 0..self.path.len() {
            let i = self.path[k] as usize;
            out.waypoints[row][..dof].copy_from_slice(&self.w[i * dof..(i + 1) * dof]);
            row += 1;
        }
        out.waypoints[row][..dof].copy_from_slice(goal);
        row += 1;
        out.n_waypoints = row as u32;
        out.status = Status::Ok as u32;
        // Keep request epochs and search epochs apart: the next request's
        // exclusion epoch must not equal an old stamp in `excluded`.
        self.epoch = self.epoch.wrapping_add(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize) -> Graph {
        let w: Vec<f64> = (0..n).map(|i| i as f64 * 0.1).collect();
        let e = (0..n as u32 - 1).map(|i| [i, i + 1]).collect();
        Graph::new(1, w, e).unwrap()
    }

    fn plan<C: EdgeChecker>(p: &mut GraphPlanner<C>, s: f32, g: f32) -> PlanResponse {
        let mut out = PlanResponse::default();
        let req = PlanRequest::new(1, &[s], &[g], 1_000_000);
        p.plan(&req, Instant::now(), &mut out);
        out
    }

    #[test]
    fn plans_along_a_line() {
        let mut p = GraphPlanner::new(&line(5), 1, &[[-1.0, 1.0]], 0.2, 8, NoCollisions).unwrap();
        let r = plan(&mut p, 0.01, 0.39);
        assert_eq!(r.status(), Status::Ok);
        let ys: Vec<f32> = (0..r.n_waypoints as usize)
            .map(|i| r.waypoints[i][0])
            .collect();
        assert_eq!(ys, vec![0.01, 0.0, 0.1, 0.2, 0.3, 0.4, 0.39]);
    }

    #[test]
    fn excluded_edges_lead_to_detours_or_in_collision() {
        // Square 0-1-2 and 0-3-2 in 2-D; a box blocks the 0-1-2 side.
        let g = Graph::new(
            2,
            vec![0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0],
            vec![[0, 1], [1, 2], [0, 3], [3, 2]],
        )
        .unwrap();
        let lim = [[-5.0, 5.0]; 2];
        let boxes = JointBoxes::new(&[JointBox {
            lo: vec![0.9, 0.4],
            hi: vec![1.1, 0.6],
        }]);
        let mut p = GraphPlanner::new(&g, 1, &lim, 0.2, 8, boxes).unwrap();
        let mut out = PlanResponse::default();
        p.plan(
            &PlanRequest::new(1, &[0.0, 0.0], &[1.0, 1.0], 1000),
            Instant::now(),
            &mut out,
        );
        assert_eq!(out.status(), Status::Ok);
        assert_eq!(out.waypoint(2), &[0.0, 1.0]);
        assert_eq!(out.searches, 2);
        let boxes = JointBoxes::new(&[JointBox {
            lo: vec![-0.5, 0.4],
            hi: vec![1.5, 0.6],
        }]);
        let mut p = GraphPlanner::new(&g, 1, &lim, 0.2, 8, boxes).unwrap();
        let mut out = PlanResponse::default();
        p.plan(
            &PlanRequest::new(1, &[0.0, 0.0], &[1.0, 1.0], 1000),
            Instant::now(),
            &mut out,
        );
        assert_eq!(out.status(), Status::InCollision);
    }

    #[test]
    fn validation_statuses() {
        let mut p = GraphPlanner::new(&line(3), 1, &[[-1.0, 1.0]], 0.2, 8, NoCollisions).unwrap();
        assert_eq!(plan(&mut p, f32::NAN, 0.0).status(), Status::InvalidRequest);
        assert_eq!(plan(&mut p, 2.0, 0.0).status(), Status::OutOfLimits);
        assert_eq!(plan(&mut p, -0.9, 0.0).status(), Status::StartUnreachable);
        assert_eq!(plan(&mut p, 0.0, 0.9).status(), Status::GoalUnreachable);
        let mut out = PlanResponse::default();
        let mut req = PlanRequest::new(1, &[0.0], &[0.1], 0);
        p.plan(&req, Instant::now(), &mut out);
        assert_eq!(
            (out.status(), out.detail),
            (Status::InvalidRequest, Detail::ZeroDeadline as u32)
        );
        req.deadline_us = 10;
        req.flags = 1 << 7;
        p.plan(&req, Instant::now(), &mut out);
        assert_eq!(out.detail, Detail::UnknownFlags as u32);
        let g = Graph::new(1, vec![0.0, 0.5], vec![]).unwrap();
        let mut p = GraphPlanner::new(&g, 1, &[[-1.0, 1.0]], 0.2, 8, NoCollisions).unwrap();
        assert_eq!(plan(&mut p, 0.0, 0.5).status(), Status::NoPath);
        let mut p =
            GraphPlanner::new(&line(300), 1, &[[-1.0, 40.0]], 0.2, 8, NoCollisions).unwrap();
        assert_eq!(plan(&mut p, 0.0, 29.9).status(), Status::PathTooLong);
    }
}

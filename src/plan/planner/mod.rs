//! The request planner: one [`Planner`] over the mapped `.sonn` graph
//! ([`GraphFile`]), generic over what checks motions ([`MotionCheck`]).
//!
//! Per request: validate; snap start and goal once each (kd-tree); check the
//! connecting segments (a free segment implies a free end, so start and goal
//! are checked on their own only when a connection fails). An end whose
//! nearest neuron within the snap distance is not reachable tries the
//! [`REACH_CANDIDATES`] nearest within [`REACH_RADIUS`] in order of distance,
//! and then a bridge ([`super::bridge`]: a bounded RRT-Connect from the end
//! to any neuron, seeded from the request, within its deadline). Then the
//! fast search (hub labels, nothing excluded) and a check of its path: edges
//! the checker's broad phase clears cost nothing, the others are decided by
//! the exact check. A blocked path starts the lazy search (`lazy.rs`): A*
//! from both ends with the file's label or landmark bounds, deciding an
//! edge only when a search settles a node through it, each verdict kept for
//! the request and shared by both directions, so
//! the answer is the best path over the free edges. When the request's
//! obstacles cut every roadmap path, a bridge joins the two ends' neurons
//! (`DONE_BRIDGED_CUT`); else `IN_COLLISION`. Everything is sized at
//! construction: `plan` does not allocate
//! (`tests/no_alloc.rs`).

use std::time::{Duration, Instant};

use sonnplan_ipc::{
    Detail, PlanRequest, PlanResponse, Status, DONE_BRIDGED_CUT, DONE_BRIDGED_GOAL,
    DONE_BRIDGED_START, FLAG_LENGTH_METRIC, FLAG_TIMED, MAX_DOF, MAX_WAYPOINTS,
};

mod connect;
mod lazy;

use connect::{request_seed, End, Joined};
use lazy::{Searched, Verdicts};

use super::bridge::{Bridge, BridgeFail};
use super::check::{CheckError, MotionCheck};
use super::finish::finish;
use super::labels::{self, Metric};
use super::lazy::{HopBound, LazySide};
use super::request::{validate, Refusal};
use super::search::{self, Exclusion, Scratch};
use super::timing::Limits;
use super::wavefront::{wavefront, PlanError};
use super::Search;
use crate::graph::GraphFile;

/// Default snap distance (Euclidean, rad): how far start and goal may be from
/// the neuron they connect to (the service's `snap_distance`).
pub const SNAP_DISTANCE: f32 = 0.6;
/// Default searches per request (the service's `max_searches`).
pub const MAX_SEARCHES: u32 = 64;
/// Neurons tried per end (nearest first) when the nearest one within the
/// snap distance is missing or its connecting segment collides.
pub const REACH_CANDIDATES: usize = 8;
/// How far (Euclidean, rad) those neurons may be from the end: about twice
/// the snap distance, so that an end a few tenths of a radian per joint off
/// the training data still finds neurons to try before a bridge is grown.
pub const REACH_RADIUS: f64 = 1.2;
/// Of those, how many seed the bridge's second tree (the bridge's region
/// step reaches any other neuron).
pub const BRIDGE_ROOTS: usize = 4;
/// Nodes per bridge tree unless [`Planner::with_bridge_nodes`] says otherwise.
pub const BRIDGE_NODES: usize = 256;

/// Why a [`Planner`] could not be built.
#[derive(Debug, thiserror::Error)]
pub enum PlannerError {
    /// The graph has more joints than the wire carries.
    #[error("graph has dof {0}, the wire carries at most {MAX_DOF}")]
    DofTooLarge(usize),
    /// Joint limits do not cover every joint.
    #[error("joint_limits has {limits} entries, the graph has dof {dof}; give one [low, high] per joint")]
    Limits {
        /// Entries given.
        limits: usize,
        /// Graph dof.
        dof: usize,
    },
    /// The motion checker cannot plan on this file.
    #[error(transparent)]
    Check(#[from] CheckError),
    /// A graph could not be turned into a `.sonn` image (empty, non-finite, too large).
    #[error("the graph cannot be planned on")]
    Image(#[source] super::ImageError),
}

/// Plans on a mapped `.sonn` graph with the checks of `C`.
pub struct Planner<C: MotionCheck> {
    file: GraphFile,
    checker: C,
    search: Search,
    snap: f64,
    limits: Vec<[f32; 2]>,
    max_searches: u32,
    sc: Scratch,
    ex: Exclusion,
    path: Vec<u32>,
    /// This request's verdicts of the edges its obstacles may block.
    verdicts: Verdicts,
    /// The lazy search's buffers, from the start and from the goal.
    lazy: [LazySide; 2],
    /// The hop labels spread for the goal and the start (its bounds).
    hop_bound: [HopBound; 2],
    /// The goal's bridge (goal … neuron) while a cut is bridged.
    goal_bridge: Vec<[f32; MAX_DOF]>,
    /// Nodes grown by the bridges used in this request.
    bridge_nodes: u32,
    /// How the file's hub labels may be used, per metric.
    label_use: [LabelUse; 2],
    /// Joint limits for `FLAG_TIMED` (none: the flag is refused).
    timing: Option<Limits>,
    /// Joins ends that no straight segment joins to the roadmap.
    bridge: Bridge,
    /// The start's bridge (start … neuron) while the goal's is grown.
    start_bridge: Vec<[f32; MAX_DOF]>,
    /// The k nearest neurons of an end (kd-tree), nearest first.
    near: [(usize, f64); REACH_CANDIDATES],
}

/// How hub labels built at export relate to the edges this planner searches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LabelUse {
    /// No labels, or built on edges this planner excludes: not used.
    None,
    /// Built on exactly the edges this planner searches: paths come from the
    /// labels directly (until an edge is excluded in a request).
    Exact,
    /// Built on a superset of the searched edges: an A* bound only.
    Bound,
}

/// Sets the refusal fields of `out`.
#[inline]
pub fn refuse(out: &mut PlanResponse, (s, d, i): Refusal) {
    out.status = s as u32;
    out.detail = d as u32;
    out.detail_index = i;
    out.n_waypoints = 0;
}

impl<C: MotionCheck> Planner<C> {
    /// Builds the planner and every buffer a request needs.
    pub fn new(
        file: GraphFile,
        mut checker: C,
        limits: &[[f32; 2]],
        snap_distance: f32,
        max_searches: u32,
    ) -> Result<Self, PlannerError> {
        let dof = file.dof();
        if dof > MAX_DOF {
            return Err(PlannerError::DofTooLarge(dof));
        }
        if limits.len() < dof {
            return Err(PlannerError::Limits {
                limits: limits.len(),
                dof,
            });
        }
        let n = file.n_neurons();
        // Room for every edge in the request layer: the broad phase may exclude many.
        let mut ex = Exclusion::new(file.n_edges(), file.n_edges());
        checker.attach(&file, &mut ex)?;
        let label_use = [Metric::Hops, Metric::Length].map(|m| label_use(&file, &ex, m));
        Ok(Planner {
            label_use,
            checker,
            search: Search::default(),
            snap: snap_distance as f64,
            limits: limits[..dof].to_vec(),
            max_searches,
            sc: Scratch::new(n),
            ex,
            path: Vec::with_capacity(n),
            verdicts: Verdicts::new(n, file.n_edges()),
            lazy: [(); 2].map(|_| LazySide::new(n, file.n_edges())),
            hop_bound: [(); 2].map(|_| HopBound::new(n)),
            goal_bridge: Vec::with_capacity(2 * BRIDGE_NODES + 1),
            bridge_nodes: 0,
            bridge: Bridge::new(&limits[..dof], BRIDGE_NODES),
            start_bridge: Vec::with_capacity(2 * BRIDGE_NODES + 1),
            near: [(0, 0.0); REACH_CANDIDATES],
            file,
            timing: None,
        })
    }

    /// With bridge trees of `nodes` nodes each (0: no bridge; an end no
    /// straight segment joins is refused as before).
    pub fn with_bridge_nodes(mut self, nodes: usize) -> Self {
        self.bridge = Bridge::new(&self.limits, nodes);
        self.start_bridge = Vec::with_capacity(2 * nodes + 1);
        self.goal_bridge = Vec::with_capacity(2 * nodes + 1);
        self
    }

    /// With time parameterisation (`FLAG_TIMED`) under `limits`; limits for
    /// another dof are not used (the flag is then refused as a flag combination).
    pub fn with_timing(mut self, limits: Limits) -> Self {
        self.timing = (limits.dof() == self.file.dof()).then_some(limits);
        self
    }

    /// With another graph search.
    pub fn with_search(mut self, search: Search) -> Self {
        self.search = search;
        self
    }

    /// The mapped graph.
    pub fn file(&self) -> &GraphFile {
        &self.file
    }

    /// The motion checker (e.g. for smoothing after a plan: the same checks).
    pub fn checker_mut(&mut self) -> &mut C {
        &mut self.checker
    }

    /// Edges excluded for every request (the checker's static verdicts).
    pub fn always_excluded(&self) -> usize {
        self.ex.always_len()
    }

    /// The neuron path of the last `OK` plan (`b_s … b_g`).
    pub fn last_path(&self) -> &[u32] {
        &self.path
    }

    /// How the file's labels of `metric` are used.
    pub fn label_use(&self, metric: Metric) -> LabelUse {
        self.label_use[metric as usize]
    }

    fn run_search(&mut self, bs: u32, bg: u32, metric: Metric) -> Result<(), PlanError> {
        let no_path = PlanError::NoPath {
            start: bs,
            goal: bg,
        };
        let v = self.file.view();
        let use_ = self.label_use[metric as usize];
        let usable = self.search == Search::Labels && use_ != LabelUse::None;
        let (sc, ex, path) = (&mut self.sc, &self.ex, &mut self.path);
        match metric {
            Metric::Hops if usable => {
                let l = self.file.labels().expect("label_use checked it");
                // The labels' graph holds every searched edge (`label_use`):
                // no path there, none here; and its shortest path is one here
                // too when none of its edges is excluded (the distance cannot
                // shrink by removing edges). Checking that is O(hops), where a
                // search grows with the graph: on larger graphs the checker
                // excludes a few edges the file's flags let through (its tool
                // sweep test), so the labels only bound the search there.
                if !l.path(&v, bs, bg, path) {
                    return Err(no_path);
                }
                if use_ == LabelUse::Exact && ex.is_empty() {
                    return Ok(());
                }
                let free = |p: &[u32]| v.edge_id(p[0], p[1]).is_some_and(|e| !ex.contains(e));
                if path.windows(2).all(free) {
                    return Ok(());
                }
                // An edge of it is excluded: the labels would bound an A*
                // search, but it queries a label per node it reaches; the
                // bidirectional BFS below is exact as well and cheaper after
                // a detour (demo graph, a box on the path: request p50 0.9
                // against 1.2 ms).
            }
            Metric::Length if usable => {
                let l = self.file.landmarks().expect("label_use checked it");
                let h = |x: u32| l.bound(x, bg);
                return labels::astar(&v, h, metric, sc, ex, bs, bg, path)
                    .map(|_| ())
                    .ok_or(no_path);
            }
            Metric::Length => {
                return labels::astar(&v, |_| Some(0.0), metric, sc, ex, bs, bg, path)
                    .map(|_| ())
                    .ok_or(no_path);
            }
            Metric::Hops => {}
        }
        match self.search {
            Search::Wavefront => {
                wavefront(&v, &mut self.sc, &self.ex, bs, bg, &mut self.path).map(|_| ())
            }
            Search::Bidirectional | Search::Labels => {
                search::bidirectional(&v, &mut self.sc, &self.ex, bs, bg, Some(&mut self.path))
                    .map(|_| ())
                    .ok_or(PlanError::NoPath {
                        start: bs,
                        goal: bg,
                    })
            }
        }
    }

    /// Plans one request into `out` (the server writes `id`, `graph_version`
    /// and `compute_ns`); honours `req.deadline_us` counted from `started`.
    pub fn plan(&mut self, req: &PlanRequest, started: Instant, out: &mut PlanResponse) {
        let dof = self.file.dof();
        out.dof = dof as u32;
        (out.searches, out.excluded_edges) = (0, 0);
        (out.edges_checked, out.bridge_nodes) = (0, 0);
        self.bridge_nodes = 0;
        if let Err(r) = validate(req, dof, &self.limits) {
            return refuse(out, r);
        }
        if req.flags & FLAG_TIMED != 0 && self.timing.is_none() {
            return refuse(out, (Status::InvalidRequest, Detail::FlagCombination, 0));
        }
        if let Err(r) = self.checker.begin(req) {
            return refuse(out, r);
        }
        let deadline_ns = req.deadline_us as u128 * 1000;
        let expired = |t: Instant| t.elapsed().as_nanos() > deadline_ns;
        let mut s = [0f64; MAX_DOF];
        let mut g = [0f64; MAX_DOF];
        for j in 0..dof {
            s[j] = req.start[j] as f64;
            g[j] = req.goal[j] as f64;
        }
        let (s, g) = (&s[..dof], &g[..dof]);
        // A free connecting segment implies free ends (the sweep's bound
        // covers them), so the ends are checked on their own only when a
        // connection fails: the statuses stay as if start and goal were
        // checked first, at two forward kinematics less per request.
        let until = started + Duration::from_micros(req.deadline_us as u64);
        // The same request grows the same bridges.
        let seed = request_seed(req);
        let bs = match self.connect(s, End::Start, seed, until) {
            Ok(j) => j,
            Err(e) => return refuse(out, self.ends_refusal(s, g, End::Start, e)),
        };
        self.start_bridge.clear();
        if let Joined::Bridged(_) = bs {
            self.start_bridge.extend_from_slice(self.bridge.path());
        }
        let bg = match self.connect(g, End::Goal, seed ^ 1, until) {
            Ok(j) => j,
            Err(e) => return refuse(out, self.ends_refusal(s, g, End::Goal, e)),
        };
        self.goal_bridge.clear();
        if let Joined::Bridged(_) = bg {
            self.goal_bridge.extend_from_slice(self.bridge.path());
        }
        // Rows between an end and its neuron: the bridge without both.
        let inner = |p: &[[f32; MAX_DOF]]| p.len().saturating_sub(2);
        let extra = inner(&self.start_bridge) + inner(&self.goal_bridge);
        let (bs, bg) = (bs.neuron(), bg.neuron());
        let metric = if req.flags & FLAG_LENGTH_METRIC != 0 {
            Metric::Length
        } else {
            Metric::Hops
        };
        self.ex.clear();
        self.verdicts.begin();
        let report = |out: &mut PlanResponse, v: &Verdicts, bridge_nodes: u32| {
            out.excluded_edges = v.blocked;
            out.edges_checked = v.checked;
            out.bridge_nodes = bridge_nodes;
        };
        // The fast search first (labels, no exclusions); only when its path
        // is blocked, the lazy search over the edges left free, which decides
        // an edge only when its best path candidate needs it.
        out.searches = 1;
        match self.run_search(bs, bg, metric) {
            Ok(()) => {}
            Err(PlanError::NoPath { .. }) => {
                return refuse(out, (Status::NoPath, Detail::None, 0));
            }
            // Snapping happened above; the searches return no other error.
            Err(
                PlanError::EmptyGraph
                | PlanError::Dof { .. }
                | PlanError::StartTooFar { .. }
                | PlanError::GoalTooFar { .. },
            ) => return refuse(out, (Status::Internal, Detail::None, 0)),
        }
        // Too long already before any check (a detour is no shorter).
        if self.path.len() + 2 + extra > MAX_WAYPOINTS {
            return refuse(out, (Status::PathTooLong, Detail::None, 0));
        }
        let mut cut = false;
        match self.path_free(until) {
            None => {
                report(out, &self.verdicts, self.bridge_nodes);
                return refuse(out, (Status::DeadlineExceeded, Detail::None, 0));
            }
            Some(true) => {}
            Some(false) if self.max_searches < 2 => {
                report(out, &self.verdicts, self.bridge_nodes);
                return refuse(out, (Status::InCollision, Detail::None, 0));
            }
            Some(false) => {
                out.searches = 2;
                let fail = match self.lazy_search(bs, bg, metric, until) {
                    Searched::Path => None,
                    Searched::Deadline => Some(Status::DeadlineExceeded),
                    Searched::Cut => match self.bridge_cut(bs, bg, seed ^ 2, until) {
                        Ok(m) => {
                            self.bridge_nodes += m.nodes as u32;
                            cut = true;
                            None
                        }
                        Err(BridgeFail::Deadline) => Some(Status::DeadlineExceeded),
                        Err(BridgeFail::Exhausted | BridgeFail::NoRoot) => {
                            Some(Status::InCollision)
                        }
                    },
                };
                report(out, &self.verdicts, self.bridge_nodes);
                if let Some(st) = fail {
                    return refuse(out, (st, Detail::None, 0));
                }
                // Every edge of the path was decided free or cleared by the
                // broad phase; this pass reads those verdicts again.
                if !cut && self.path_free(until) != Some(true) {
                    return refuse(out, (Status::DeadlineExceeded, Detail::None, 0));
                }
            }
        }
        report(out, &self.verdicts, self.bridge_nodes);
        if cut {
            // The bridge's rows (bs … bg) stand for the path; the neurons
            // it joins are the path's ends.
            self.path.clear();
            self.path.extend_from_slice(&[bs, bg]);
        }
        let body = if cut {
            self.bridge.path().len()
        } else {
            self.path.len()
        };
        if body + 2 + extra > MAX_WAYPOINTS {
            return refuse(out, (Status::PathTooLong, Detail::None, 0));
        }
        if expired(started) {
            return refuse(out, (Status::DeadlineExceeded, Detail::None, 0));
        }
        // Start, its bridge, path neurons (or the cut's bridge), the goal's
        // bridge, goal, straight into the response.
        out.waypoints[0][..dof].copy_from_slice(&req.start[..dof]);
        let mut row = 1;
        let sb = &self.start_bridge;
        for r in sb.iter().skip(1).take(inner(sb)) {
            out.waypoints[row][..dof].copy_from_slice(&r[..dof]);
            row += 1;
        }
        if cut {
            for r in self.bridge.path() {
                out.waypoints[row][..dof].copy_from_slice(&r[..dof]);
                row += 1;
            }
        } else {
            for &i in &self.path {
                out.waypoints[row][..dof].copy_from_slice(self.file.weight_f32(i as usize));
                row += 1;
            }
        }
        let mut bridged = if sb.is_empty() { 0 } else { DONE_BRIDGED_START };
        if !self.goal_bridge.is_empty() {
            // goal … neuron, walked backwards.
            let gb = &self.goal_bridge;
            for r in gb.iter().rev().skip(1).take(inner(gb)) {
                out.waypoints[row][..dof].copy_from_slice(&r[..dof]);
                row += 1;
            }
            bridged |= DONE_BRIDGED_GOAL;
        }
        if cut {
            bridged |= DONE_BRIDGED_CUT;
        }
        out.waypoints[row][..dof].copy_from_slice(&req.goal[..dof]);
        // Smoothing (its checks are this checker's) and timing, within the deadline.
        let timing = self.timing.as_ref();
        finish(
            req.flags,
            out,
            row + 1,
            dof,
            until,
            &mut self.checker,
            timing,
        );
        if metric == Metric::Length {
            out.done_flags |= FLAG_LENGTH_METRIC;
        }
        out.done_flags |= bridged;
        out.status = Status::Ok as u32;
    }
}

/// How `file`'s labels of `metric` relate to the edges searched with `ex`
/// (its always layer, at construction).
fn label_use(file: &GraphFile, ex: &Exclusion, metric: Metric) -> LabelUse {
    let Some(info) = file.label_info() else {
        return LabelUse::None;
    };
    let present = match metric {
        Metric::Hops => file.labels().is_some(),
        Metric::Length => file.landmarks().is_some(),
    };
    if !present {
        return LabelUse::None;
    }
    let flags = file.edge_arm_free();
    let (mut same, mut superset) = (true, true);
    for e in 0..file.n_edges() as u32 {
        let left_out = info.without_arm_blocked == 1 && flags.is_some_and(|f| f[e as usize] == 0);
        let excluded = ex.contains(e);
        same &= left_out == excluded;
        // The labels' graph holds every edge we search: bounds stay admissible.
        superset &= !left_out || excluded;
    }
    match (same, superset) {
        (true, _) => LabelUse::Exact,
        (false, true) => LabelUse::Bound,
        _ => LabelUse::None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Graph;
    use crate::plan::check::{JointBox, JointBoxes, NoChecks};
    use crate::plan::graph_image;
    use crate::plan::MotionCheck;

    fn line(n: usize) -> Graph {
        let w: Vec<f64> = (0..n).map(|i| i as f64 * 0.1).collect();
        let e = (0..n as u32 - 1).map(|i| [i, i + 1]).collect();
        Graph::new(1, w, e).unwrap()
    }

    fn planner<C: MotionCheck>(g: &Graph, lim: &[[f32; 2]], c: C) -> Planner<C> {
        Planner::new(graph_image(g, 1).unwrap(), c, lim, 0.2, 8).unwrap()
    }

    fn plan<C: MotionCheck>(p: &mut Planner<C>, s: &[f32], g: &[f32]) -> PlanResponse {
        let mut out = PlanResponse::default();
        let req = PlanRequest::new(1, s, g, 1_000_000);
        p.plan(&req, Instant::now(), &mut out);
        out
    }

    #[test]
    fn plans_along_a_line_with_both_searches() {
        for search in [Search::Bidirectional, Search::Wavefront] {
            let mut p = planner(&line(5), &[[-1.0, 1.0]], NoChecks).with_search(search);
            let r = plan(&mut p, &[0.01], &[0.39]);
            assert_eq!(r.status(), Status::Ok);
            let ys: Vec<f32> = (0..r.n_waypoints as usize)
                .map(|i| r.waypoints[i][0])
                .collect();
            assert_eq!(ys, vec![0.01, 0.0, 0.1, 0.2, 0.3, 0.4, 0.39]);
            assert!((r.path_length - 0.42).abs() < 1e-5, "{}", r.path_length);
            assert_eq!(r.raw_waypoints, r.n_waypoints);
        }
    }

    fn square() -> Graph {
        // Square 0-1-2 and 0-3-2 in 2-D.
        Graph::new(
            2,
            vec![0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0],
            vec![[0, 1], [1, 2], [0, 3], [3, 2]],
        )
        .unwrap()
    }

    fn boxes(lo: [f32; 2], hi: [f32; 2]) -> JointBoxes {
        JointBoxes::new(&[JointBox {
            lo: lo.to_vec(),
            hi: hi.to_vec(),
        }])
    }

    #[test]
    fn excluded_edges_lead_to_detours_or_in_collision() {
        let lim = [[-5.0, 5.0]; 2];
        let mut p = planner(&square(), &lim, boxes([0.9, 0.4], [1.1, 0.6]));
        let out = plan(&mut p, &[0.0, 0.0], &[1.0, 1.0]);
        assert_eq!(out.status(), Status::Ok);
        assert_eq!(out.waypoint(2), &[0.0, 1.0]);
        assert_eq!((out.searches, out.excluded_edges), (2, 1));
        // A wall across both ways: without a bridge, IN_COLLISION; with
        // one, a way around the wall whose every segment is free.
        let wall = boxes([-0.5, 0.4], [1.5, 0.6]);
        let mut p = planner(&square(), &lim, wall.clone()).with_bridge_nodes(0);
        let out = plan(&mut p, &[0.0, 0.0], &[1.0, 1.0]);
        assert_eq!(out.status(), Status::InCollision);
        assert_eq!(out.detail, Detail::None as u32);
        assert_eq!(out.done_flags & DONE_BRIDGED_CUT, 0);
        let mut check = wall.clone();
        let mut p = planner(&square(), &lim, wall);
        let out = plan(&mut p, &[0.0, 0.0], &[1.0, 1.0]);
        assert_eq!(out.status(), Status::Ok);
        assert_eq!(out.done_flags & DONE_BRIDGED_CUT, DONE_BRIDGED_CUT);
        assert!(out.bridge_nodes > 0 && out.edges_checked >= 3);
        let row = |i: usize| [out.waypoints[i][0] as f64, out.waypoints[i][1] as f64];
        let n = out.n_waypoints as usize;
        assert_eq!((row(0), row(n - 1)), ([0.0, 0.0], [1.0, 1.0]));
        for i in 0..n - 1 {
            assert!(
                check.segment_free(&row(i), &row(i + 1)).is_ok(),
                "segment {i}"
            );
        }
        // The next request starts with no exclusions again.
        let out = plan(&mut p, &[0.0, 0.0], &[1.0, 0.0]);
        assert_eq!((out.status(), out.searches), (Status::Ok, 1));
    }

    #[test]
    fn collisions_at_the_ends_name_their_side() {
        let lim = [[-5.0, 5.0]; 2];
        // A box around the start itself.
        let mut p = planner(&square(), &lim, boxes([-0.15, -0.15], [-0.05, -0.05]));
        let out = plan(&mut p, &[-0.1, -0.1], &[1.0, 1.0]);
        assert_eq!(out.detail, Detail::StartInCollision as u32);
        let out = plan(&mut p, &[1.0, 1.0], &[-0.1, -0.1]);
        assert_eq!(out.detail, Detail::GoalInCollision as u32);
        // A thin wall between the start and every neuron; without a bridge
        // no other neuron helps.
        let mut p =
            planner(&square(), &lim, boxes([-0.06, -1.0], [-0.04, 1.5])).with_bridge_nodes(0);
        let out = plan(&mut p, &[-0.1, 0.0], &[1.0, 1.0]);
        assert_eq!(
            (out.status(), out.detail),
            (Status::InCollision, Detail::StartSegmentCollides as u32)
        );
        let out = plan(&mut p, &[1.0, 1.0], &[-0.1, 0.0]);
        assert_eq!(out.detail, Detail::GoalSegmentCollides as u32);
        assert_eq!(out.n_waypoints, 0);
    }

    #[test]
    fn a_blocked_connection_falls_back_to_the_next_neuron() {
        // Neurons 0 (0,0) and 1 (0,0.15) joined to 2 (1,0); a wall cuts the start
        // (−0.1, 0.02) from neuron 0 only.
        let g = Graph::new(2, vec![0.0, 0.0, 0.0, 0.15, 1.0, 0.0], vec![[0, 2], [1, 2]]).unwrap();
        let lim = [[-5.0, 5.0]; 2];
        let mut p = planner(&g, &lim, boxes([-0.06, -1.0], [-0.04, 0.05]));
        let out = plan(&mut p, &[-0.1, 0.02], &[1.0, 0.0]);
        assert_eq!(out.status(), Status::Ok);
        assert_eq!(out.waypoint(1), &[0.0, 0.15]);
    }

    /// A line of neurons along y = 0 and a U of walls around (1, 1) that
    /// opens upwards (`closed`: and a lid): no straight segment from the
    /// pocket reaches a neuron.
    fn pocket(closed: bool) -> (Graph, JointBoxes) {
        let w = (0..21).flat_map(|i| [i as f64 * 0.1, 0.0]).collect();
        let e = (0..20).map(|i| [i, i + 1]).collect();
        let mut walls = vec![
            ([0.8, 0.8], [0.85, 1.3]),
            ([1.15, 0.8], [1.2, 1.3]),
            ([0.8, 0.8], [1.2, 0.85]),
        ];
        if closed {
            walls.push(([0.8, 1.25], [1.2, 1.3]));
        }
        let b: Vec<JointBox> = walls
            .iter()
            .map(|(lo, hi)| JointBox {
                lo: lo.to_vec(),
                hi: hi.to_vec(),
            })
            .collect();
        (Graph::new(2, w, e).unwrap(), JointBoxes::new(&b))
    }

    #[test]
    fn an_end_in_a_pocket_is_bridged_the_same_way_every_time() {
        let (g, walls) = pocket(false);
        let lim = [[-3.0, 3.0]; 2];
        let mut check = walls.clone();
        let mut p = planner(&g, &lim, walls);
        let out = plan(&mut p, &[1.0, 1.0], &[2.0, 0.0]);
        assert_eq!(out.status(), Status::Ok, "detail {}", out.detail);
        assert_eq!(out.done_flags & DONE_BRIDGED_START, DONE_BRIDGED_START);
        let n = out.n_waypoints as usize;
        assert!(n > 3);
        // Every row the wire carries, and every segment between them, free.
        let row = |i: usize| [out.waypoints[i][0] as f64, out.waypoints[i][1] as f64];
        let mut left_the_pocket = false;
        for i in 0..n - 1 {
            assert!(
                check.segment_free(&row(i), &row(i + 1)).is_ok(),
                "segment {i}"
            );
            left_the_pocket |= row(i)[1] > 1.3;
        }
        assert!(
            left_the_pocket,
            "a free path out of the U goes over its walls"
        );
        // Same request, same path (also after another request).
        plan(&mut p, &[0.5, 0.0], &[1.5, 0.0]);
        let again = plan(&mut p, &[1.0, 1.0], &[2.0, 0.0]);
        assert_eq!(again.n_waypoints, out.n_waypoints);
        assert_eq!(again.waypoints[..n], out.waypoints[..n]);
        // The goal side, walked backwards.
        let back = plan(&mut p, &[2.0, 0.0], &[1.0, 1.0]);
        assert_eq!(back.status(), Status::Ok);
        assert_eq!(back.done_flags & DONE_BRIDGED_GOAL, DONE_BRIDGED_GOAL);
        assert_eq!(back.waypoint(back.n_waypoints as usize - 1), &[1.0, 1.0]);
    }

    #[test]
    fn an_enclosed_end_is_unreachable_with_the_bridge_named() {
        let (g, walls) = pocket(true);
        let lim = [[-3.0, 3.0]; 2];
        let mut p = planner(&g, &lim, walls.clone()).with_bridge_nodes(64);
        let out = plan(&mut p, &[1.0, 1.0], &[2.0, 0.0]);
        assert_eq!(
            (out.status(), out.detail),
            (Status::StartUnreachable, Detail::BridgeExhausted as u32)
        );
        let out = plan(&mut p, &[2.0, 0.0], &[1.0, 1.0]);
        assert_eq!(
            (out.status(), out.detail),
            (Status::GoalUnreachable, Detail::BridgeExhausted as u32)
        );
        // A budget too large for the deadline: the deadline ends the bridge.
        let mut p = planner(&g, &lim, walls).with_bridge_nodes(1 << 20);
        let mut out = PlanResponse::default();
        let req = PlanRequest::new(1, &[1.0, 1.0], &[2.0, 0.0], 2_000);
        let t = Instant::now();
        p.plan(&req, t, &mut out);
        assert_eq!(
            (out.status(), out.detail),
            (Status::StartUnreachable, Detail::BridgeDeadline as u32)
        );
        assert_eq!(out.n_waypoints, 0);
    }

    #[test]
    fn validation_statuses() {
        let mut p = planner(&line(3), &[[-1.0, 1.0]], NoChecks);
        assert_eq!(
            plan(&mut p, &[f32::NAN], &[0.0]).status(),
            Status::InvalidRequest
        );
        assert_eq!(plan(&mut p, &[2.0], &[0.0]).status(), Status::OutOfLimits);
        // Farther than the snap distance: joined within the reach radius.
        let out = plan(&mut p, &[-0.9], &[0.0]);
        assert_eq!((out.status(), out.done_flags), (Status::Ok, 0));
        assert_eq!(out.waypoint(1), &[0.0]);
        let mut far = planner(&line(3), &[[-3.0, 3.0]], NoChecks).with_bridge_nodes(0);
        assert_eq!(
            plan(&mut far, &[-2.9], &[0.0]).status(),
            Status::StartUnreachable
        );
        assert_eq!(
            plan(&mut far, &[0.0], &[2.9]).status(),
            Status::GoalUnreachable
        );
        // With a bridge, nothing free is too far.
        let mut far = planner(&line(3), &[[-3.0, 3.0]], NoChecks);
        let out = plan(&mut far, &[-2.9], &[2.9]);
        assert_eq!(out.status(), Status::Ok);
        assert_eq!(out.done_flags, DONE_BRIDGED_START | DONE_BRIDGED_GOAL);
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
        let mut p = planner(&g, &[[-1.0, 1.0]], NoChecks);
        assert_eq!(plan(&mut p, &[0.0], &[0.5]).status(), Status::NoPath);
        let mut p = planner(&line(300), &[[-1.0, 40.0]], NoChecks);
        assert_eq!(plan(&mut p, &[0.0], &[29.9]).status(), Status::PathTooLong);
    }
}

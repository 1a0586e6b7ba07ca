//! The production planner: the memory-mapped `.sonn` graph
//! ([`GraphFile`]: kd-tree nearest neuron, CSR, per-edge tool-sweep bounds),
//! the spec's wavefront ([`Wavefront`]) and the table-and-barrier [`Scene`].
//!
//! Per request: validate; wavefront from the goal neuron with the excluded
//! edges skipped; check every path edge's sweep capsule (stored in the file,
//! conservative) against the scene; exclude a colliding edge and search again
//! until a free path, no path, the search budget or the deadline. Buffers are
//! sized at construction; `plan` does not allocate.

use std::time::Instant;

use sonnplan_ipc::{Detail, PlanRequest, PlanResponse, Status, MAX_DOF, MAX_WAYPOINTS};

use crate::graph::GraphFile;
use crate::plan::wavefront::snap;
use crate::plan::{PlanError, Wavefront};
use crate::scene::Scene;

use super::bidir::Bidir;
use super::config::Search;
use super::planner::{validate, Planner, PlannerInfo, Refusal};

/// Why a [`FilePlanner`] could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FilePlannerError {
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
}

/// Plans on a mapped `.sonn` graph with the scene check.
pub struct FilePlanner {
    file: GraphFile,
    scene: Option<Scene>,
    wave: Wavefront,
    bidir: Bidir,
    search: Search,
    snap: f64,
    limits: Vec<[f32; 2]>,
    max_searches: u32,
    excluded: Vec<[u32; 2]>,
    path: Vec<u32>,
}

impl FilePlanner {
    /// Builds the planner; `scene = None` checks nothing (no obstacles).
    pub fn new(
        file: GraphFile,
        scene: Option<Scene>,
        limits: &[[f32; 2]],
        snap_distance: f32,
        max_searches: u32,
    ) -> Result<Self, FilePlannerError> {
        let dof = file.dof();
        if dof > MAX_DOF {
            return Err(FilePlannerError::DofTooLarge(dof));
        }
        if limits.len() < dof {
            return Err(FilePlannerError::Limits {
                limits: limits.len(),
                dof,
            });
        }
        let n = file.n_neurons();
        Ok(Self {
            wave: Wavefront::new(n).with_max_snap(snap_distance as f64),
            bidir: Bidir::new(n),
            search: Search::default(),
            snap: snap_distance as f64,
            scene,
            limits: limits[..dof].to_vec(),
            max_searches,
            excluded: Vec::with_capacity(max_searches as usize),
            path: Vec::with_capacity(n),
            file,
        })
    }

    /// With another graph search.
    pub fn with_search(mut self, search: Search) -> Self {
        self.search = search;
        self
    }

    /// Snapping and search by [`Search::Bidirectional`], with the wavefront's results.
    fn bidir_plan(&mut self, s: &[f64], g: &[f64]) -> Result<(u32, u32), PlanError> {
        let (bs, _, bg, _) = snap(&self.file, s, g, self.snap)?;
        let (bs, bg) = (bs as u32, bg as u32);
        if self
            .bidir
            .search(&self.file, bs, bg, &self.excluded, &mut self.path)
        {
            Ok((bs, bg))
        } else {
            Err(PlanError::NoPath {
                start: bs,
                goal: bg,
            })
        }
    }

    /// The mapped graph.
    pub fn file(&self) -> &GraphFile {
        &self.file
    }

    /// Edge id of neuron pair `u`–`v` (adjacent on a path).
    fn edge_id(&self, u: u32, v: u32) -> Option<usize> {
        let nb = self.file.neighbors_of(u as usize);
        let k = nb.binary_search(&v).ok()?;
        Some(self.file.edge_ids_of(u as usize)[k] as usize)
    }

    fn edge_free(&self, e: usize) -> bool {
        let Some(scene) = &self.scene else {
            return true;
        };
        let s = self.file.edge_sweep(e);
        let f = |p: [f32; 3]| [p[0] as f64, p[1] as f64, p[2] as f64];
        !scene.capsule_hits(f(s.a), f(s.b), s.radius as f64)
    }

    fn neuron_free(&self, i: usize) -> bool {
        let Some(scene) = &self.scene else {
            return true;
        };
        let t = self.file.tool_ball(i);
        let p = [t.p[0] as f64, t.p[1] as f64, t.p[2] as f64];
        !scene.capsule_hits(p, p, t.radius as f64)
    }
}

fn refuse(out: &mut PlanResponse, (s, d, i): Refusal) {
    out.status = s as u32;
    out.detail = d as u32;
    out.detail_index = i;
    out.n_waypoints = 0;
}

impl Planner for FilePlanner {
    fn info(&self) -> PlannerInfo {
        PlannerInfo {
            ready: true,
            dof: self.file.dof() as u32,
            n_neurons: self.file.n_neurons() as u32,
            n_edges: self.file.n_edges() as u32,
            version: self.file.graph_version(),
        }
    }

    fn plan(&mut self, req: &PlanRequest, started: Instant, out: &mut PlanResponse) {
        let dof = self.file.dof();
        out.dof = dof as u32;
        if let Err(r) = validate(req, dof, &self.limits) {
            return refuse(out, r);
        }
        let deadline_ns = req.deadline_us as u128 * 1000;
        let mut s = [0f64; MAX_DOF];
        let mut g = [0f64; MAX_DOF];
        for j in 0..dof {
            s[j] = req.start[j] as f64;
            g[j] = req.goal[j] as f64;
        }
        self.excluded.clear();
        let mut searches = 0u32;
        loop {
            if searches >= self.max_searches {
                return refuse(out, (Status::InCollision, Detail::None, 0));
            }
            searches += 1;
            out.searches = searches;
            out.excluded_edges = self.excluded.len() as u32;
            let r = match self.search {
                Search::Wavefront => self
                    .wave
                    .plan(
                        &self.file,
                        &s[..dof],
                        &g[..dof],
                        &self.excluded,
                        &mut self.path,
                    )
                    .map(|i| (i.start, i.goal)),
                Search::Bidirectional => self.bidir_plan(&s[..dof], &g[..dof]),
            };
            match r {
                Ok((bs, bg)) => {
                    if searches == 1
                        && (!self.neuron_free(bs as usize) || !self.neuron_free(bg as usize))
                    {
                        // The snapped-to neurons themselves collide: no path helps.
                        return refuse(out, (Status::InCollision, Detail::None, 0));
                    }
                }
                Err(PlanError::StartTooFar { .. }) => {
                    return refuse(out, (Status::StartUnreachable, Detail::None, 0))
                }
                Err(PlanError::GoalTooFar { .. }) => {
                    return refuse(out, (Status::GoalUnreachable, Detail::None, 0))
                }
                Err(PlanError::NoPath { .. }) => {
                    let st = if self.excluded.is_empty() {
                        Status::NoPath
                    } else {
                        Status::InCollision
                    };
                    return refuse(out, (st, Detail::None, 0));
                }
                Err(_) => return refuse(out, (Status::InvalidRequest, Detail::DofMismatch, 0)),
            }
            if self.path.len() + 2 > MAX_WAYPOINTS {
                return refuse(out, (Status::PathTooLong, Detail::None, 0));
            }
            let mut bad = None;
            for k in 0..self.path.len().saturating_sub(1) {
                let (u, v) = (self.path[k], self.path[k + 1]);
                match self.edge_id(u, v) {
                    Some(e) if self.edge_free(e) => {}
                    _ => {
                        bad = Some([u.min(v), u.max(v)]);
                        break;
                    }
                }
            }
            match bad {
                None => break,
                Some(e) => {
                    if self.excluded.len() == self.excluded.capacity() {
                        return refuse(out, (Status::InCollision, Detail::None, 0));
                    }
                    self.excluded.push(e);
                    if started.elapsed().as_nanos() > deadline_ns {
                        return refuse(out, (Status::DeadlineExceeded, Detail::None, 0));
                    }
                }
            }
        }
        if started.elapsed().as_nanos() > deadline_ns {
            return refuse(out, (Status::DeadlineExceeded, Detail::None, 0));
        }
        // Start, path neurons, goal, straight into the response.
        out.waypoints[0][..dof].copy_from_slice(&req.start[..dof]);
        let mut row = 1;
        for &i in &self.path {
            out.waypoints[row][..dof].copy_from_slice(self.file.weight_f32(i as usize));
            row += 1;
        }
        out.waypoints[row][..dof].copy_from_slice(&req.goal[..dof]);
        out.n_waypoints = row as u32 + 1;
        out.status = Status::Ok as u32;
    }
}

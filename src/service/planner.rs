//! The service's view of a planner: the object-safe [`Planner`] trait the
//! server and hot swap hold (`Box<dyn Planner>`), its implementation for the
//! request planner [`crate::plan::Planner`], and [`NotReady`]. Request
//! validation is the planner's own (`crate::plan::request`).

use std::time::Instant;

use sonnplan_ipc::{PlanRequest, PlanResponse, Status, MAX_DOF};

use crate::plan::MotionCheck;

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

impl<C: MotionCheck> Planner for crate::plan::Planner<C> {
    fn info(&self) -> PlannerInfo {
        let file = self.file();
        PlannerInfo {
            ready: true,
            dof: file.dof() as u32,
            n_neurons: file.n_neurons() as u32,
            n_edges: file.n_edges() as u32,
            version: file.graph_version(),
        }
    }

    fn plan(&mut self, req: &PlanRequest, started: Instant, out: &mut PlanResponse) {
        crate::plan::Planner::plan(self, req, started, out)
    }
}

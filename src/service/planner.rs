//! The service's view of a planner: the object-safe [`Planner`] trait the
//! server and hot swap hold (`Box<dyn Planner>`), request validation, and
//! [`NotReady`]. The planner itself is [`crate::plan::Planner`].

use std::time::Instant;

use sonnplan_ipc::{Detail, PlanRequest, PlanResponse, Status, KNOWN_FLAGS, MAX_DOF};

pub use crate::plan::planner::PlannerError;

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
    // With FLAG_OBSTACLES the checker validates them (`MotionCheck::begin`).
    if req.flags & sonnplan_ipc::FLAG_OBSTACLES == 0
        && (req.n_obstacles != 0
            || req
                .obstacles
                .iter()
                .any(|o| *o != sonnplan_ipc::Obstacle::default()))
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

//! Request validation: what every plan request must satisfy before a search
//! runs (dof, flags, deadline, finite and unused entries, obstacle fields,
//! joint limits), and the [`Refusal`] a failed check answers with.

use sonnplan_ipc::{Detail, PlanRequest, Status, KNOWN_FLAGS, MAX_DOF};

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

//! What the planner does to a found, checked path before it answers: smooth
//! it (`FLAG_SMOOTH`), time it (`FLAG_TIMED`), and fill the response fields
//! that describe the result (`done_flags`, `raw_waypoints`, `n_waypoints`,
//! `path_length`, `duration_s`, `times`).

use std::time::Instant;

use sonnplan_ipc::trajectory::path_length;
use sonnplan_ipc::{PlanResponse, FLAG_SMOOTH, FLAG_TIMED};

use super::check::MotionCheck;
use super::smooth::{smooth, Smoothed};
use super::timing::{time_path, Limits};

/// Finishes `out`, whose rows `waypoints[..n]` (each `dof` long) are the
/// checked path: smooths it with `check` (the checks the path passed) until
/// `until` if `flags` asks,
/// times it with `timing` if `flags` asks (the caller refuses `FLAG_TIMED`
/// without limits beforehand). Returns what smoothing did (`None` if not asked).
/// Allocates nothing.
pub fn finish<C: MotionCheck + ?Sized>(
    flags: u32,
    out: &mut PlanResponse,
    n: usize,
    dof: usize,
    until: Instant,
    check: &mut C,
    timing: Option<&Limits>,
) -> Option<Smoothed> {
    out.raw_waypoints = n as u32;
    let mut n = n;
    let mut done = 0;
    let mut report = None;
    if flags & FLAG_SMOOTH != 0 {
        let s = smooth(&mut out.waypoints, n, dof, until, check);
        n = s.n;
        if s.finished {
            done |= FLAG_SMOOTH;
        }
        report = Some(s);
    }
    out.n_waypoints = n as u32;
    out.path_length = path_length(&out.waypoints[..n], dof) as f32;
    if flags & FLAG_TIMED != 0 {
        if let Some(l) = timing {
            out.duration_s = time_path(&out.waypoints[..n], l, &mut out.times) as f32;
            done |= FLAG_TIMED;
        }
    }
    out.done_flags |= done;
    report
}

//! What the planner does to a found, checked path before it answers: smooth
//! it (`FLAG_SMOOTH`), time it (`FLAG_TIMED`), and fill the response fields
//! that describe the result (`done_flags`, `raw_waypoints`, `n_waypoints`,
//! `path_length`, `duration_s`, `times`, `blends`).

use std::time::Instant;

use sonnplan_ipc::trajectory::path_length;
use sonnplan_ipc::{PlanResponse, FLAG_SMOOTH, FLAG_TIMED};

use super::check::MotionCheck;
use super::smooth::{smooth, Smoothed};
use super::timing::{time_path, Limits, Timed};

/// What [`finish`] did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Finished {
    /// What smoothing did (`None` if not asked).
    pub smoothed: Option<Smoothed>,
    /// What timing did (`None` if not asked, or the path could not be timed).
    pub timed: Option<Timed>,
}

/// Finishes `out`, whose rows `waypoints[..n]` (each `dof` long) are the
/// checked path: smooths it with `check` (the checks the path passed) until
/// `until` if `flags` asks,
/// times it with `timing` if `flags` asks (the caller refuses `FLAG_TIMED`
/// without limits beforehand; blends are checked with `check` until `until`,
/// see [`super::timing`]). Allocates nothing.
pub fn finish<C: MotionCheck + ?Sized>(
    flags: u32,
    out: &mut PlanResponse,
    n: usize,
    dof: usize,
    until: Instant,
    check: &mut C,
    timing: Option<&Limits>,
) -> Finished {
    out.raw_waypoints = n as u32;
    let mut n = n;
    let mut done = 0;
    let mut report = Finished::default();
    if flags & FLAG_SMOOTH != 0 {
        let s = smooth(&mut out.waypoints, n, dof, until, check);
        n = s.n;
        if s.finished {
            done |= FLAG_SMOOTH;
        }
        report.smoothed = Some(s);
    }
    out.path_length = path_length(&out.waypoints[..n], dof) as f32;
    if flags & FLAG_TIMED != 0 {
        if let Some(l) = timing {
            let t = time_path(
                &mut out.waypoints,
                n,
                l,
                &mut out.times,
                &mut out.blends,
                until,
                check,
            );
            // Stops repeat rows (no length added); without room, untimed.
            if let Some(t) = t {
                n = t.n;
                out.duration_s = t.duration as f32;
                done |= FLAG_TIMED;
            }
            report.timed = t;
        }
    }
    out.n_waypoints = n as u32;
    out.done_flags |= done;
    report
}

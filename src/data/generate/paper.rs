//! One paper-style candidate: five tool-down waypoints over the barrier, one IK branch,
//! the spline timed by minimum jerk.

use super::spline::{catmull_rom, chord_knots, min_jerk};

use std::f64::consts::PI;

use super::{accept, GenerateConfig, Reject};
use crate::robot::{ik::tool_down_pose, Robot};
use crate::scene::Scene;

/// The elbow-up, wrist-down reference the first IK solution is chosen near.
pub(super) fn reference_for(x: f64, y: f64) -> [f64; 6] {
    [y.atan2(x), -1.0, 1.9, -2.5, -PI / 2.0, 0.0]
}

/// Tool yaw pointing radially: wrist 3 then barely turns while the base pans.
pub(super) fn yaw_at(p: [f64; 3]) -> f64 {
    p[1].atan2(p[0])
}

/// Builds and checks one candidate from `a` to `b` (tool0 xy positions).
pub(super) fn candidate(
    cfg: &GenerateConfig,
    robot: &Robot,
    scene: &Scene,
    a: [f64; 2],
    b: [f64; 2],
    via_extra: f64,
) -> Result<(Vec<f64>, f64), Reject> {
    let (ra, rb) = (a[0].hypot(a[1]), b[0].hypot(b[1]));
    let (aa, ab) = (a[1].atan2(a[0]), b[1].atan2(b[0]));
    let (rm, am) = (0.5 * (ra + rb), 0.5 * (aa + ab));
    let way = [
        [a[0], a[1], cfg.tool_height],
        [a[0], a[1], cfg.lift_height],
        [rm * am.cos(), rm * am.sin(), cfg.via_height + via_extra],
        [b[0], b[1], cfg.lift_height],
        [b[0], b[1], cfg.tool_height],
    ];
    let mut qs: Vec<Vec<f64>> = Vec::with_capacity(way.len());
    let mut reference = reference_for(a[0], a[1]).to_vec();
    for p in way {
        let q = robot
            .ik_nearest(&tool_down_pose(p, yaw_at(p)), &reference)
            .ok_or(Reject::Ik)?;
        reference = q.clone();
        qs.push(q);
    }
    let dof = robot.dof();
    let knots = chord_knots(&qs);
    // Duration: enough samples that the fastest joint moves about `step_target` per
    // step at its peak (measured on a fine evaluation of the timed spline).
    let fine = 400;
    let mut prev = qs[0].clone();
    let mut cur = vec![0.0; dof];
    let mut peak = 0.0f64; // max |dq_j/dτ|
    for k in 1..=fine {
        catmull_rom(&qs, &knots, min_jerk(k as f64 / fine as f64), &mut cur);
        for j in 0..dof {
            peak = peak.max((cur[j] - prev[j]).abs() * fine as f64);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    let n = ((peak / cfg.step_target).ceil() as usize + 1).clamp(cfg.samples, cfg.max_samples);
    let mut flat = vec![0.0; n * dof];
    for k in 0..n {
        let s = min_jerk(k as f64 / (n - 1) as f64);
        catmull_rom(&qs, &knots, s, &mut flat[k * dof..(k + 1) * dof]);
    }
    accept(cfg, robot, scene, flat, cfg.max_step)
}

//! One planner-style candidate: tilted poses, private via points, a piecewise-linear
//! joint path smoothed by Chaikin and resampled at a constant Chebyshev speed.

use super::paper::{reference_for, yaw_at};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

use super::{accept, GenerateConfig, Reject};
use crate::robot::{ik::tool_down_pose, Robot};
use crate::scene::Scene;

/// A tool pose at `p`: straight down turned by `yaw` about the vertical, then the tool
/// axis tilted by `tilt` about the horizontal axis at angle `dir`.
pub(super) fn tilted_pose(p: [f64; 3], yaw: f64, tilt: f64, dir: f64) -> nalgebra::Isometry3<f64> {
    use nalgebra::{Unit, UnitQuaternion, Vector3};
    let down = tool_down_pose(p, yaw);
    let axis = Unit::new_normalize(Vector3::new(dir.cos(), dir.sin(), 0.0));
    let r = UnitQuaternion::from_axis_angle(&axis, tilt) * down.rotation;
    nalgebra::Isometry3::from_parts(down.translation, r)
}

/// One pass of Chaikin corner cutting; the end points stay.
pub(super) fn chaikin(pts: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut out = Vec::with_capacity(2 * pts.len());
    out.push(pts[0].clone());
    for w in pts.windows(2) {
        let lerp = |t: f64| -> Vec<f64> {
            w[0].iter()
                .zip(&w[1])
                .map(|(a, b)| a + t * (b - a))
                .collect()
        };
        out.push(lerp(0.25));
        out.push(lerp(0.75));
    }
    out.push(pts[pts.len() - 1].clone());
    out
}

pub(super) fn chebyshev(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// `n` samples at equal Chebyshev arc length along the polyline `pts`.
pub(super) fn resample(pts: &[Vec<f64>], n: usize, dof: usize) -> Vec<f64> {
    let mut cum = vec![0.0];
    for w in pts.windows(2) {
        cum.push(cum[cum.len() - 1] + chebyshev(&w[0], &w[1]).max(1e-12));
    }
    let total = cum[cum.len() - 1];
    let mut flat = Vec::with_capacity(n * dof);
    let mut seg = 0;
    for k in 0..n {
        let s = total * k as f64 / (n - 1) as f64;
        while seg + 2 < cum.len() && cum[seg + 1] < s {
            seg += 1;
        }
        let t = ((s - cum[seg]) / (cum[seg + 1] - cum[seg])).clamp(0.0, 1.0);
        flat.extend(
            pts[seg]
                .iter()
                .zip(&pts[seg + 1])
                .map(|(a, b)| a + t * (b - a)),
        );
    }
    flat
}

/// Builds and checks one planner-style candidate from `a` to `b`; `seed` drives every
/// random choice of this candidate (redraws included).
pub(super) fn planner_candidate(
    cfg: &GenerateConfig,
    robot: &Robot,
    scene: &Scene,
    a: [f64; 2],
    b: [f64; 2],
    seed: u64,
) -> Result<(Vec<f64>, f64), Reject> {
    let ps = &cfg.planner;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut last = Reject::Ik;
    for _ in 0..ps.attempts.max(1) {
        match planner_attempt(cfg, robot, scene, a, b, &mut rng) {
            Ok(r) => return Ok(r),
            Err(e) => last = e,
        }
    }
    Err(last)
}

pub(super) fn planner_attempt(
    cfg: &GenerateConfig,
    robot: &Robot,
    scene: &Scene,
    a: [f64; 2],
    b: [f64; 2],
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<f64>, f64), Reject> {
    let ps = &cfg.planner;
    let orient = |p: [f64; 3], rng: &mut ChaCha8Rng| {
        let yaw = yaw_at(p) + rng.random_range(-ps.yaw_max..=ps.yaw_max);
        let tilt = rng.random_range(0.0..=ps.tilt_max);
        let dir = rng.random_range(0.0..2.0 * PI);
        tilted_pose(p, yaw, tilt, dir)
    };
    let (ra, rb) = (a[0].hypot(a[1]), b[0].hypot(b[1]));
    let (aa, ab) = (a[1].atan2(a[0]), b[1].atan2(b[0]));
    let n_via = rng.random_range(1..=ps.via_max.max(1));
    let mut fr: Vec<f64> = (0..n_via).map(|_| rng.random_range(0.15..0.85)).collect();
    fr.sort_by(f64::total_cmp);
    let mut poses = vec![orient([a[0], a[1], cfg.tool_height], rng)];
    for f in fr {
        let r = ra + f * (rb - ra) + rng.random_range(-ps.via_radial..=ps.via_radial);
        let ang = aa + f * (ab - aa);
        let z = rng.random_range(ps.via_height[0]..=ps.via_height[1]);
        poses.push(orient([r * ang.cos(), r * ang.sin(), z], rng));
    }
    poses.push(orient([b[0], b[1], cfg.tool_height], rng));
    let mut qs: Vec<Vec<f64>> = Vec::with_capacity(poses.len());
    let mut reference = reference_for(a[0], a[1]).to_vec();
    for pose in &poses {
        let q = robot.ik_nearest(pose, &reference).ok_or(Reject::Ik)?;
        // Stay on the reference's wrist branch (q4 < 0), as the paper style does.
        if q[4] >= 0.0 {
            return Err(Reject::Ik);
        }
        reference = q.clone();
        qs.push(q);
    }
    for _ in 0..ps.smooth_passes {
        qs = chaikin(&qs);
    }
    let dof = robot.dof();
    let arc: f64 = qs.windows(2).map(|w| chebyshev(&w[0], &w[1])).sum();
    let step = rng.random_range(ps.step_min..=ps.step_max);
    let n = ((arc / step).ceil() as usize + 1).clamp(cfg.samples, cfg.max_samples);
    let flat = resample(&qs, n, dof);
    accept(cfg, robot, scene, flat, ps.max_step)
}

//! Simulated training trajectories in the paper's set-up.
//!
//! Start and target tool positions lie on a 5 cm lattice over the table, on the
//! left (y > 0) and right (y < 0) of the barrier, inside the arm's comfortable reach
//! (an annulus around the base), with the tool pointing straight down a few cm above
//! the table. Each candidate trajectory joins one start to one target, over the
//! barrier:
//!
//! 1. Five Cartesian waypoints: the start, a lift point above it, a via point above
//!    the barrier (polar midpoint of start and target), a lift point above the target,
//!    the target; all tool-down. Each is solved with the analytic IK nearest the
//!    previous solution (the first nearest an elbow-up, wrist-down reference), so the
//!    waypoints stay on one IK branch.
//! 2. A C¹ Catmull–Rom spline (chord-length knots) through the five joint waypoints, timed with a
//!    minimum-jerk law `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵` (zero velocity and acceleration at
//!    both ends) and sampled at a fixed time step.
//! 3. Acceptance: every sample inside the URDF limits; no joint changes by more than
//!    `max_step` rad between samples (the continuity bound) nor faster than its URDF
//!    velocity limit; every segment between consecutive samples collision-free for
//!    the whole arm by [`Scene::segment_free`] with `margin`.
//!
//! The `planner` style ([`Style::Planner`], `sonnplan generate --style planner`) keeps the
//! same start/target lattice and pairs but makes each trajectory look like a sampling
//! planner's output rather than one spline family:
//!
//! 1. Start and target poses get their own tool orientation: a random yaw about the
//!    vertical and a random tilt of the tool axis away from straight down (≤ `tilt_max`).
//! 2. One to `via_max` Cartesian via points private to the trajectory (random fraction of
//!    the way in polar coordinates, random radial offset, random height, random
//!    orientation); no lift point is shared between trajectories of one start.
//! 3. The joint waypoints are joined by straight joint-space segments (an RRT-like
//!    piecewise-linear path), smoothed by `smooth_passes` of Chaikin corner cutting
//!    (endpoints kept) and resampled at a constant Chebyshev speed with a per-trajectory
//!    random sample spacing in `step_min..step_max`: the step bound (`planner.max_step`)
//!    is its own setting, not tied to the 10° reduction threshold.
//! 4. The same acceptance as the paper style (limits, step and velocity bound, every
//!    segment collision-free for the whole arm by [`Scene::segment_free`]). A rejected
//!    candidate is redrawn up to `attempts` times with new random vias.
//!
//! Candidates are evaluated in parallel (rayon) but each one depends only on the seed
//! and its index, and results are collected in candidate order: the output is
//! deterministic for a seed whatever the thread count.
//!
//! Here: the settings, their checks, the lattice, acceptance and the parallel run;
//! [`paper`] and [`planner`] build one candidate of each style, [`spline`] times the
//! paper style's path.

mod paper;
mod planner;
mod spline;

use super::Dataset;
use crate::robot::Robot;
use crate::scene::Scene;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};
use thiserror::Error;

use paper::candidate;
use planner::planner_candidate;

/// Which family of trajectories the generator makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Style {
    /// Lift, via over the barrier, lower: one C¹ spline family, tool pointing down.
    #[default]
    Paper,
    /// Planner-like: private random via points, varied tool orientation, smoothed
    /// piecewise-linear joint paths at a constant speed.
    Planner,
}

impl Style {
    /// The CLI name (`paper`, `planner`).
    pub fn name(self) -> &'static str {
        match self {
            Style::Paper => "paper",
            Style::Planner => "planner",
        }
    }
}

impl std::str::FromStr for Style {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "paper" => Ok(Style::Paper),
            "planner" => Ok(Style::Planner),
            _ => Err(format!("unknown style '{s}': choose paper or planner")),
        }
    }
}

/// Settings of the planner style (`[planner]` in a generator TOML).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerStyle {
    /// Largest tilt of the tool axis away from straight down (rad).
    pub tilt_max: f64,
    /// Largest tool yaw offset from radial (rad), uniform in ±yaw_max.
    pub yaw_max: f64,
    /// Most private via points per trajectory (at least one).
    pub via_max: usize,
    /// Lowest and highest tool0 height of a via point (m).
    pub via_height: [f64; 2],
    /// Largest radial offset of a via point from the polar line start–target (m).
    pub via_radial: f64,
    /// Chaikin corner-cutting passes over the joint polyline.
    pub smooth_passes: usize,
    /// Per-trajectory sample spacing (Chebyshev rad) is uniform in `[step_min, step_max]`.
    pub step_min: f64,
    /// See `step_min`.
    pub step_max: f64,
    /// Largest allowed joint change between consecutive samples (rad).
    pub max_step: f64,
    /// Redraws of a rejected candidate's random vias.
    pub attempts: usize,
}

impl Default for PlannerStyle {
    fn default() -> Self {
        PlannerStyle {
            tilt_max: 0.5,
            yaw_max: 0.8,
            via_max: 3,
            via_height: [0.16, 0.34],
            via_radial: 0.08,
            smooth_passes: 2,
            step_min: 0.03,
            step_max: 0.14,
            max_step: 0.3,
            attempts: 6,
        }
    }
}

/// Parameters of the generator; the defaults reproduce the paper's scale
/// (36 starts × 36 targets = 1,296 candidates, 1,230 kept by default; 21–81 samples each, about 41 on average).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GenerateConfig {
    /// Trajectory family (`paper` default, `planner`).
    pub style: Style,
    /// Settings used by the planner style only.
    pub planner: PlannerStyle,
    /// Seed of all random choices (direction, via height, order).
    pub seed: u64,
    /// Keep at most this many trajectories (a seeded subset); `None` = all feasible.
    pub trajectories: Option<usize>,
    /// Lattice spacing of start/target positions (m).
    pub grid_spacing: f64,
    /// Positions closer than this to the barrier plane y = 0 are not used (m).
    pub min_abs_y: f64,
    /// Smallest x of a position (m).
    pub min_x: f64,
    /// Inner radius of the reach annulus around the base axis (m).
    pub min_radius: f64,
    /// Outer radius of the reach annulus (m).
    pub max_radius: f64,
    /// Height of tool0 at start and target (m above the table top; the tool capsule
    /// reaches 6 cm further down).
    pub tool_height: f64,
    /// Height of tool0 at the lift points above start and target (m).
    pub lift_height: f64,
    /// Height of tool0 at the via point above the barrier (m), before jitter.
    pub via_height: f64,
    /// Random extra via height, uniform in `[0, via_jitter]` (m).
    pub via_jitter: f64,
    /// Fewest samples per trajectory.
    pub samples: usize,
    /// Most samples per trajectory.
    pub max_samples: usize,
    /// Aimed-for largest joint change per step (rad): long motions get more samples.
    pub step_target: f64,
    /// Time step between samples (s).
    pub dt: f64,
    /// Largest allowed joint change between consecutive samples (rad).
    pub max_step: f64,
    /// Collision margin of the segment check (m).
    pub margin: f64,
}

impl Default for GenerateConfig {
    fn default() -> Self {
        GenerateConfig {
            style: Style::Paper,
            planner: PlannerStyle::default(),
            seed: 1,
            // The paper's scale: its GNG counts (4 + 4·N/20 = 10149) imply
            // N ≈ 50,700 samples per run, ≈ 1,230 trajectories of ≈ 41 samples.
            trajectories: Some(1230),
            grid_spacing: 0.05,
            min_abs_y: 0.10,
            min_x: 0.05,
            min_radius: 0.18,
            max_radius: 0.42,
            tool_height: 0.10,
            lift_height: 0.20,
            via_height: 0.26,
            via_jitter: 0.04,
            samples: 21,
            max_samples: 81,
            step_target: 0.157,
            dt: 0.1,
            max_step: 0.17,
            margin: 0.01,
        }
    }
}

/// Why generation failed.
#[derive(Debug, Error, PartialEq)]
pub enum GenerateError {
    /// A configuration value is out of its range.
    #[error("generate config: `{key}` {why}")]
    BadConfig {
        /// The key.
        key: &'static str,
        /// What is allowed.
        why: &'static str,
    },
    /// The grid settings leave no start or no target position.
    #[error("the start/target grid is empty ({starts} starts, {targets} targets); widen min_radius..max_radius or lower min_abs_y/min_x")]
    EmptyGrid {
        /// Start positions.
        starts: usize,
        /// Target positions.
        targets: usize,
    },
    /// Fewer feasible trajectories than requested (or none at all).
    #[error("only {kept} of {candidates} candidates are feasible but {requested} were requested; ask for fewer trajectories or relax the scene")]
    TooFew {
        /// Trajectories requested.
        requested: usize,
        /// Trajectories found.
        kept: usize,
        /// Candidates tried.
        candidates: usize,
    },
}

/// What the generator did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GenerateReport {
    /// Start positions on the left side.
    pub starts: usize,
    /// Target positions on the right side.
    pub targets: usize,
    /// Candidates evaluated.
    pub candidates: usize,
    /// Trajectories kept.
    pub kept: usize,
    /// Samples in the data set.
    pub samples: usize,
    /// Rejected: a waypoint has no IK solution within the limits.
    pub rejected_ik: usize,
    /// Rejected: a spline sample leaves the joint limits.
    pub rejected_limits: usize,
    /// Rejected: some segment collides (or comes closer than the margin).
    pub rejected_collision: usize,
    /// Rejected: a step exceeds `max_step` or a velocity limit.
    pub rejected_too_fast: usize,
    /// Largest per-step joint change in the kept data (rad).
    pub max_step_seen: f64,
    /// Wall-clock time.
    pub elapsed: Duration,
}

impl GenerateReport {
    /// Total rejected candidates.
    pub fn rejected(&self) -> usize {
        self.rejected_ik + self.rejected_limits + self.rejected_collision + self.rejected_too_fast
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Reject {
    Ik,
    Limits,
    Collision,
    TooFast,
}

/// Lattice positions on the left side (y > 0); the right side is its mirror image.
pub fn grid_positions(cfg: &GenerateConfig) -> Vec<[f64; 2]> {
    let h = cfg.grid_spacing;
    let n = (cfg.max_radius / h).ceil() as i64 + 1;
    let mut out = Vec::new();
    for i in -n..=n {
        for j in 0..=n {
            let (x, y) = (i as f64 * h, j as f64 * h);
            let r = x.hypot(y);
            // Small tolerances so lattice points exactly on a bound are kept.
            if y >= cfg.min_abs_y - 1e-9
                && x >= cfg.min_x - 1e-9
                && r >= cfg.min_radius - 1e-9
                && r <= cfg.max_radius + 1e-9
            {
                out.push([x, y]);
            }
        }
    }
    out
}

fn validate(cfg: &GenerateConfig) -> Result<(), GenerateError> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    let checks: [(&'static str, bool, &'static str); 8] = [
        (
            "grid_spacing",
            pos(cfg.grid_spacing),
            "must be positive (m)",
        ),
        (
            "samples",
            cfg.samples >= 2 && cfg.max_samples >= cfg.samples,
            "must be at least 2 and at most max_samples",
        ),
        (
            "step_target",
            pos(cfg.step_target),
            "must be positive (rad)",
        ),
        ("dt", pos(cfg.dt), "must be positive (s)"),
        ("max_step", pos(cfg.max_step), "must be positive (rad)"),
        ("margin", pos(cfg.margin), "must be positive (m)"),
        (
            "max_radius",
            cfg.max_radius.is_finite() && cfg.max_radius > cfg.min_radius,
            "must exceed min_radius",
        ),
        (
            "tool_height",
            cfg.tool_height.is_finite()
                && cfg.lift_height.is_finite()
                && cfg.via_height.is_finite()
                && cfg.via_jitter.is_finite()
                && cfg.via_jitter >= 0.0,
            "heights and jitter must be finite, jitter non-negative",
        ),
    ];
    for (key, ok, why) in checks {
        if !ok {
            return Err(GenerateError::BadConfig { key, why });
        }
    }
    if cfg.style == Style::Planner {
        let ps = &cfg.planner;
        let checks: [(&'static str, bool, &'static str); 5] = [
            (
                "planner.step_min",
                pos(ps.step_min) && ps.step_max.is_finite() && ps.step_max >= ps.step_min,
                "must be positive and at most planner.step_max (rad)",
            ),
            (
                "planner.max_step",
                pos(ps.max_step),
                "must be positive (rad)",
            ),
            (
                "planner.via_height",
                ps.via_height.iter().all(|v| v.is_finite()) && ps.via_height[1] >= ps.via_height[0],
                "must be [low, high] with low <= high (m)",
            ),
            (
                "planner.tilt_max",
                [ps.tilt_max, ps.yaw_max, ps.via_radial]
                    .iter()
                    .all(|v| v.is_finite() && *v >= 0.0),
                "tilt_max, yaw_max and via_radial must be finite and non-negative",
            ),
            (
                "planner.attempts",
                ps.attempts >= 1 && ps.via_max >= 1,
                "attempts and via_max must be at least 1",
            ),
        ];
        for (key, ok, why) in checks {
            if !ok {
                return Err(GenerateError::BadConfig { key, why });
            }
        }
    }
    if cfg.trajectories == Some(0) {
        return Err(GenerateError::BadConfig {
            key: "trajectories",
            why: "must be at least 1",
        });
    }
    Ok(())
}

/// The acceptance shared by both styles: limits, step and velocity bound, whole-arm
/// collision check of every segment. Returns the samples and their largest step.
pub(super) fn accept(
    cfg: &GenerateConfig,
    robot: &Robot,
    scene: &Scene,
    flat: Vec<f64>,
    step_bound: f64,
) -> Result<(Vec<f64>, f64), Reject> {
    let dof = robot.dof();
    for q in flat.chunks_exact(dof) {
        robot.check_limits(q).map_err(|_| Reject::Limits)?;
    }
    let mut max_step = 0.0f64;
    for w in flat.windows(2 * dof).step_by(dof) {
        for j in 0..dof {
            let d = (w[dof + j] - w[j]).abs();
            max_step = max_step.max(d);
            if d > step_bound || d / cfg.dt > robot.limits()[j].velocity {
                return Err(Reject::TooFast);
            }
        }
    }
    for w in flat.windows(2 * dof).step_by(dof) {
        scene
            .segment_free(robot, &w[..dof], &w[dof..], cfg.margin)
            .map_err(|_| Reject::Collision)?;
    }
    Ok((flat, max_step))
}

/// Generates the training set; see the module docs for the method.
pub fn generate(
    cfg: &GenerateConfig,
    robot: &Robot,
    scene: &Scene,
) -> Result<(Dataset, GenerateReport), GenerateError> {
    validate(cfg)?;
    let t0 = Instant::now();
    let left = grid_positions(cfg);
    let right: Vec<[f64; 2]> = left.iter().map(|p| [p[0], -p[1]]).collect();
    if left.is_empty() {
        return Err(GenerateError::EmptyGrid {
            starts: 0,
            targets: 0,
        });
    }
    // All (left, right) pairs; a seeded coin decides the direction of each, a seeded
    // shuffle the presentation order (the order SONN trainers see).
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let mut pairs: Vec<([f64; 2], [f64; 2], f64)> = Vec::with_capacity(left.len() * right.len());
    for l in &left {
        for r in &right {
            let extra = rng.random_range(0.0..=cfg.via_jitter);
            if rng.random_bool(0.5) {
                pairs.push((*l, *r, extra));
            } else {
                pairs.push((*r, *l, extra));
            }
        }
    }
    use rand::seq::SliceRandom;
    pairs.shuffle(&mut rng);

    let want = cfg.trajectories.unwrap_or(pairs.len());
    let bar = crate::progress::bar(want.min(pairs.len()) as u64, "generate");
    let mut report = GenerateReport {
        starts: left.len(),
        targets: right.len(),
        ..Default::default()
    };
    let mut data = Dataset::new(robot.dof());
    let mut next = 0;
    // Evaluate in chunks so that a small subset does not pay for all candidates.
    while data.n_trajectories() < want && next < pairs.len() {
        let missing = want - data.n_trajectories();
        let chunk = (missing + missing / 8 + 8).min(pairs.len() - next);
        let results: Vec<Result<(Vec<f64>, f64), Reject>> = pairs[next..next + chunk]
            .par_iter()
            .enumerate()
            .map(|(k, (a, b, extra))| {
                let r = match cfg.style {
                    Style::Paper => candidate(cfg, robot, scene, *a, *b, *extra),
                    Style::Planner => {
                        // Each candidate's own stream: the seed and its position only.
                        let idx = (next + k) as u64;
                        let seed = cfg.seed ^ idx.wrapping_mul(0x9E37_79B9_7F4A_7C15);
                        planner_candidate(cfg, robot, scene, *a, *b, seed)
                    }
                };
                if r.is_ok() {
                    bar.inc(1);
                }
                r
            })
            .collect();
        next += chunk;
        for r in results {
            report.candidates += 1;
            match r {
                Ok((flat, step)) if data.n_trajectories() < want => {
                    report.max_step_seen = report.max_step_seen.max(step);
                    data.push_trajectory(&flat)
                        .expect("generated samples are finite and whole");
                }
                Ok(_) => report.candidates -= 1, // surplus of the last chunk: not used
                Err(Reject::Ik) => report.rejected_ik += 1,
                Err(Reject::Limits) => report.rejected_limits += 1,
                Err(Reject::Collision) => report.rejected_collision += 1,
                Err(Reject::TooFast) => report.rejected_too_fast += 1,
            }
        }
    }
    bar.finish_and_clear();
    report.kept = data.n_trajectories();
    report.samples = data.n_samples();
    report.elapsed = t0.elapsed();
    if report.kept == 0 || (cfg.trajectories.is_some() && report.kept < want) {
        return Err(GenerateError::TooFew {
            requested: want,
            kept: report.kept,
            candidates: report.candidates,
        });
    }
    Ok((data, report))
}

#[cfg(test)]
mod tests {
    use super::spline::{catmull_rom, chord_knots};
    use super::*;

    #[test]
    fn grid_has_paper_scale() {
        let g = grid_positions(&GenerateConfig::default());
        assert_eq!(g.len(), 36);
        assert!(g.iter().all(|p| p[1] >= 0.1 - 1e-9));
    }

    #[test]
    fn spline_interpolates_waypoints() {
        let pts = vec![vec![0.0], vec![1.0], vec![3.0], vec![2.0], vec![0.0]];
        let mut o = [0.0];
        let knots = chord_knots(&pts);
        for (k, w) in knots.iter().zip([0.0, 1.0 / 6.0, 0.5, 4.0 / 6.0, 1.0]) {
            assert!((k - w).abs() < 1e-12, "{knots:?}");
        }
        for (i, p) in pts.iter().enumerate() {
            catmull_rom(&pts, &knots, knots[i], &mut o);
            assert!((o[0] - p[0]).abs() < 1e-9, "{i}: {} vs {}", o[0], p[0]);
        }
    }

    #[test]
    fn too_few_and_empty_grid_are_errors() {
        let (r, s) = (Robot::ur3(), Scene::table_and_barrier());
        let tiny = GenerateConfig {
            min_radius: 0.40,
            max_radius: 0.42,
            trajectories: Some(1000),
            ..Default::default()
        };
        assert!(matches!(
            generate(&tiny, &r, &s),
            Err(GenerateError::TooFew {
                requested: 1000,
                ..
            })
        ));
        let none = GenerateConfig {
            min_abs_y: 5.0,
            ..Default::default()
        };
        assert!(matches!(
            generate(&none, &r, &s),
            Err(GenerateError::EmptyGrid { .. })
        ));
    }

    #[test]
    fn bad_config_is_refused() {
        let cfg = GenerateConfig {
            dt: 0.0,
            ..Default::default()
        };
        assert!(matches!(
            generate(&cfg, &Robot::ur3(), &Scene::table_and_barrier()),
            Err(GenerateError::BadConfig { key: "dt", .. })
        ));
    }
}

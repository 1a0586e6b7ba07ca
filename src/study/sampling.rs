//! Path quality against a sampling planner: the study's queries solved by the service's
//! own RRT-Connect ([`crate::plan::bridge::Bridge`], the bridge the planner grows for
//! off-roadmap ends) from start to goal, with the service's collision checks
//! ([`SceneCheck`] on the table + barrier scene), without the roadmap and without
//! simplification. The report puts each model's served paths beside it on the same
//! queries.

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::data::Dataset;
use crate::metrics::Query;
use crate::plan::bridge::Bridge;
use crate::plan::check::{MotionCheck, SceneCheck};
use crate::robot::Robot;
use crate::scene::Scene;
use crate::sonn::distance::{chebyshev, dist2};

/// Nodes per tree (roots included): far beyond the service's bridge budget, so that a
/// failure says the query is hard, not that the budget was small.
pub const NODES: usize = 2048;

/// One solved query.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SampledPath {
    /// Waypoints, both ends included.
    pub waypoints: usize,
    /// `Σ ‖q_{k+1} − q_k‖` (rad).
    pub length: f64,
    /// Largest Chebyshev step between waypoints (rad).
    pub max_step: f64,
}

/// RRT-Connect on the queries of one data set.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SamplingBaseline {
    /// The data set's name.
    pub data: String,
    /// Its data seed index.
    pub replicate: u32,
    /// [`NODES`].
    pub nodes: usize,
    /// Per query: the path, or `None` (an end in collision, or no meeting within
    /// [`NODES`]).
    pub paths: Vec<Option<SampledPath>>,
    /// Queries whose start or goal the checker finds in collision.
    pub ends_in_collision: usize,
    /// Median planning time per query, solved or not (µs).
    pub plan_us_median: f64,
}

/// Solves `queries` from `data` (as [`Query::from_trajectories`] with `seed` draws them
/// for every model) with RRT-Connect under the UR3 and the table + barrier scene.
pub fn baseline(
    data: &Dataset,
    name: &str,
    replicate: u32,
    n: usize,
    seed: u64,
) -> SamplingBaseline {
    let robot = Robot::ur3();
    let limits: Vec<[f32; 2]> = robot
        .limits()
        .iter()
        .map(|l| [l.lower as f32, l.upper as f32])
        .collect();
    let dof = robot.dof();
    let mut check = SceneCheck::new(robot, Scene::table_and_barrier());
    let mut bridge = Bridge::new(&limits, NODES);
    let queries = Query::from_trajectories(data, n, seed);
    let mut times = Vec::with_capacity(queries.len());
    let mut ends_in_collision = 0;
    let paths = queries
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let t0 = Instant::now();
            let path = if q.start.len() != dof
                || check.config_free(&q.start).is_err()
                || check.config_free(&q.goal).is_err()
            {
                ends_in_collision += 1;
                None
            } else {
                bridge.clear();
                bridge.add_root(false, &q.start, crate::plan::bridge::NO_NEURON);
                bridge.add_root(true, &q.goal, crate::plan::bridge::NO_NEURON);
                // The node budget bounds the run; no deadline, so that load does not change it.
                let until = Instant::now() + Duration::from_secs(3600);
                bridge
                    .run(&mut check, None, seed ^ i as u64, until)
                    .ok()
                    .map(|_| measure(bridge.path(), dof))
            };
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            path
        })
        .collect();
    SamplingBaseline {
        data: name.to_string(),
        replicate,
        nodes: NODES,
        paths,
        ends_in_collision,
        plan_us_median: crate::metrics::median(times),
    }
}

fn measure(rows: &[[f32; sonnplan_ipc::MAX_DOF]], dof: usize) -> SampledPath {
    let q: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| r[..dof].iter().map(|&v| v as f64).collect())
        .collect();
    SampledPath {
        waypoints: q.len(),
        length: q.windows(2).map(|w| dist2(&w[0], &w[1]).sqrt()).sum(),
        max_step: q
            .windows(2)
            .map(|w| chebyshev(&w[0], &w[1]))
            .fold(0.0, f64::max),
    }
}

//! Path measures (SPEC §10.4) over a seeded set of start/goal queries, planned
//! by the service's request planner ([`PathPlanner`]), so that they describe
//! the paths the service serves.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sonnplan_ipc::{PlanRequest, PlanResponse, Status};

use crate::data::Dataset;
use crate::plan::check::NoChecks;
use crate::plan::planner::{PlannerError, MAX_SEARCHES};
use crate::plan::{labelled_graph_image, IndexedGraph, Planner};
use crate::sonn::distance::{chebyshev, dist2};

/// Steps longer than this (Chebyshev) count as joint-angle jumps: 10°.
pub const JUMP_THRESHOLD: f64 = std::f64::consts::PI / 18.0;

/// One planning query in joint space.
#[derive(Debug, Clone, PartialEq)]
pub struct Query {
    /// Start configuration.
    pub start: Vec<f64>,
    /// Goal configuration.
    pub goal: Vec<f64>,
}

impl Query {
    /// `n` seeded queries: the first sample of a random trajectory to the last sample
    /// of another (when there are at least two trajectories).
    pub fn from_trajectories(data: &Dataset, n: usize, seed: u64) -> Vec<Query> {
        let m = data.n_trajectories();
        if m == 0 {
            return Vec::new();
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let dof = data.dof();
        (0..n)
            .map(|_| {
                let a = rng.random_range(0..m);
                let mut b = rng.random_range(0..m);
                if m > 1 {
                    while b == a {
                        b = rng.random_range(0..m);
                    }
                }
                let tb = data.trajectory(b);
                Query {
                    start: data.trajectory(a)[..dof].to_vec(),
                    goal: tb[tb.len() - dof..].to_vec(),
                }
            })
            .collect()
    }
}

/// Measures of one planned path (neuron weights `b_s … b_g`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PathMetrics {
    /// Neurons on the path ("path resolution").
    pub neurons: usize,
    /// `Σ ‖w_{k+1} − w_k‖` (radians).
    pub length: f64,
    /// Largest Chebyshev step (radians).
    pub max_jump: f64,
    /// Steps with Chebyshev length above 10°.
    pub jumps_over_10deg: usize,
    /// `length / ‖w_g − w_s‖` (1 when start and goal neuron coincide).
    pub detour: f64,
    /// `length` over the shortest weighted path between the same two neurons in the
    /// same graph (Dijkstra on Euclidean edge lengths); 1 = the wavefront's hop-minimal
    /// path is also the shortest in joint space.
    pub detour_best: f64,
}

impl PathMetrics {
    /// Measures the path `path` of neurons in `g`.
    pub fn of(g: &IndexedGraph, path: &[u32]) -> PathMetrics {
        let w = |i: u32| g.graph.weight(i as usize);
        let mut length = 0.0;
        let mut max_jump: f64 = 0.0;
        let mut jumps = 0;
        for p in path.windows(2) {
            length += dist2(w(p[0]), w(p[1])).sqrt();
            let c = chebyshev(w(p[0]), w(p[1]));
            max_jump = max_jump.max(c);
            jumps += usize::from(c > JUMP_THRESHOLD);
        }
        let straight = dist2(w(path[0]), w(*path.last().expect("non-empty path"))).sqrt();
        PathMetrics {
            neurons: path.len(),
            length,
            max_jump,
            jumps_over_10deg: jumps,
            detour: if straight > 0.0 {
                length / straight
            } else {
                1.0
            },
            detour_best: {
                let (a, b) = (path[0] as usize, *path.last().expect("non-empty") as usize);
                match super::shortest_length(&g.graph, &g.csr, a, b) {
                    Some(best) if best > 0.0 => length / best,
                    _ => 1.0,
                }
            },
        }
    }
}

/// Summary over a query set (medians over successful queries).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PathStats {
    /// Queries planned.
    pub queries: usize,
    /// Fraction with a path.
    pub success_rate: f64,
    /// Failures by reason (`no-path`, `start-too-far`, `goal-too-far`,
    /// `path-too-long`, `unplannable` when the graph cannot be planned on, other).
    pub failures: std::collections::BTreeMap<String, usize>,
    /// Median neurons per path.
    pub resolution_median: f64,
    /// Median joint-space length (rad).
    pub length_median: f64,
    /// Median of the largest Chebyshev step, in degrees.
    pub max_jump_deg_median: f64,
    /// Largest Chebyshev step over all paths, in degrees.
    pub max_jump_deg_max: f64,
    /// Mean number of steps above 10° per path.
    pub jumps_over_10deg_mean: f64,
    /// Median detour ratio (path length over the straight line between its ends).
    pub detour_median: f64,
    /// Median of [`PathMetrics::detour_best`] (path length over the graph's shortest).
    pub detour_best_median: f64,
    /// Median planning time per query (µs; the whole request: validation, snap,
    /// search, waypoints).
    pub plan_us_median: f64,
}

/// The median of `v` (the mean of the middle two for an even count; NaN when empty).
pub fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// The planner paths are measured with: the service's request planner
/// ([`Planner`]) on the graph's in-memory `.sonn` image with hub labels, with
/// its default search (labels; breadth-first where labels cannot answer), snap
/// distance and fallback to the next neurons within its reach radius, without
/// collision checks (the service with `scene = "none"`) and without the
/// bridge (with no checks it would join any end to the graph, so the figures
/// would stop describing the roadmap): the path of a query is the one served
/// for it by the roadmap.
pub struct PathPlanner {
    planner: Planner<NoChecks>,
    out: Box<PlanResponse>,
}

impl PathPlanner {
    /// A planner on `g` that snaps start and goal within `snap` (rad).
    pub fn new(g: &IndexedGraph, snap: f64) -> Result<Self, PlannerError> {
        let file = labelled_graph_image(&g.graph, 1).map_err(PlannerError::Image)?;
        // The queries come from the data, which the joint limits admit: no limit here.
        let limits = vec![[-f32::MAX, f32::MAX]; g.graph.dof()];
        let planner =
            Planner::new(file, NoChecks, &limits, snap as f32, MAX_SEARCHES)?.with_bridge_nodes(0);
        Ok(PathPlanner {
            planner,
            out: Box::default(),
        })
    }

    /// Plans `q` as a request; the neuron path (`b_s … b_g`), or the failure's name.
    pub fn plan(&mut self, q: &Query) -> Result<&[u32], &'static str> {
        let start: Vec<f32> = q.start.iter().map(|&v| v as f32).collect();
        let goal: Vec<f32> = q.goal.iter().map(|&v| v as f32).collect();
        let req = PlanRequest::new(1, &start, &goal, u32::MAX);
        *self.out = PlanResponse::default();
        self.planner.plan(&req, Instant::now(), &mut self.out);
        match self.out.status() {
            Status::Ok => Ok(self.planner.last_path()),
            Status::NoPath => Err("no-path"),
            Status::StartUnreachable => Err("start-too-far"),
            Status::GoalUnreachable => Err("goal-too-far"),
            Status::PathTooLong => Err("path-too-long"),
            _ => Err("other"),
        }
    }
}

/// Plans every query on `g` with [`PathPlanner`] (snap distance `snap`) and summarises.
pub fn path_metrics(g: &IndexedGraph, queries: &[Query], snap: f64) -> PathStats {
    let mut planner = PathPlanner::new(g, snap).ok();
    let mut ok = Vec::new();
    let mut times = Vec::new();
    let mut failures = std::collections::BTreeMap::new();
    for q in queries {
        let Some(p) = planner.as_mut() else {
            *failures.entry("unplannable".to_string()).or_insert(0) += 1;
            continue;
        };
        let t0 = Instant::now();
        let r = p.plan(q);
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        match r {
            Ok(path) => ok.push(PathMetrics::of(g, path)),
            Err(key) => *failures.entry(key.to_string()).or_insert(0) += 1,
        }
    }
    let col = |f: fn(&PathMetrics) -> f64| ok.iter().map(f).collect::<Vec<f64>>();
    PathStats {
        queries: queries.len(),
        success_rate: if queries.is_empty() {
            f64::NAN
        } else {
            ok.len() as f64 / queries.len() as f64
        },
        failures,
        resolution_median: median(col(|p| p.neurons as f64)),
        length_median: median(col(|p| p.length)),
        max_jump_deg_median: median(col(|p| p.max_jump.to_degrees())),
        max_jump_deg_max: ok
            .iter()
            .map(|p| p.max_jump.to_degrees())
            .fold(f64::NAN, f64::max),
        jumps_over_10deg_mean: if ok.is_empty() {
            f64::NAN
        } else {
            ok.iter().map(|p| p.jumps_over_10deg as f64).sum::<f64>() / ok.len() as f64
        },
        detour_median: median(col(|p| p.detour)),
        detour_best_median: median(col(|p| p.detour_best)),
        plan_us_median: median(times),
    }
}

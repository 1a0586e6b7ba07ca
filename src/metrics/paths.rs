//! Path measures (SPEC §10.4) over a seeded set of start/goal queries.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::data::Dataset;
use crate::plan::{IndexedGraph, Wavefront, WavefrontPlanner};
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
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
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
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PathStats {
    /// Queries planned.
    pub queries: usize,
    /// Fraction with a path.
    pub success_rate: f64,
    /// Failures by reason (`no-path`, `start-too-far`, `goal-too-far`, other).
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
    /// Median planning time per query (µs; snap + wave + descent).
    pub plan_us_median: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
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

/// Plans every query with `wf` on `g` and summarises.
pub fn path_metrics(g: &IndexedGraph, queries: &[Query], wf: &mut Wavefront) -> PathStats {
    let mut out = Vec::with_capacity(g.graph.n_neurons());
    let mut ok = Vec::new();
    let mut times = Vec::new();
    let mut failures = std::collections::BTreeMap::new();
    for q in queries {
        let t0 = std::time::Instant::now();
        let r = wf.plan(g, &q.start, &q.goal, &[], &mut out);
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        match r {
            Ok(_) => ok.push(PathMetrics::of(g, &out)),
            Err(e) => {
                let key = match e {
                    crate::plan::PlanError::NoPath { .. } => "no-path",
                    crate::plan::PlanError::StartTooFar { .. } => "start-too-far",
                    crate::plan::PlanError::GoalTooFar { .. } => "goal-too-far",
                    _ => "other",
                };
                *failures.entry(key.to_string()).or_insert(0) += 1;
            }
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

//! What the latency client sends: start/goal [`Pair`]s read from a pairs
//! file or a trajectory CSV or drawn near a graph's neurons, the request
//! obstacles put on them, and a synthetic graph to benchmark on.

use std::path::Path;

use rand::{Rng, SeedableRng};
use sonnplan_ipc::{Obstacle, PlanRequest, MAX_DOF, MAX_OBSTACLES};
use thiserror::Error;

use super::{BenchError, BenchSetup};
use crate::graph::Graph;

/// A start/goal pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    /// Joints used.
    pub dof: usize,
    /// Start (rad).
    pub start: [f32; MAX_DOF],
    /// Goal (rad).
    pub goal: [f32; MAX_DOF],
    /// Request obstacles sent with this pair (`obstacles[..n_obstacles]`).
    pub obstacles: [Obstacle; MAX_OBSTACLES],
    /// Obstacles in use (0 = a request without `FLAG_OBSTACLES`).
    pub n_obstacles: usize,
}

impl Pair {
    /// A `dof`-joint pair at zero, without obstacles.
    pub fn empty(dof: usize) -> Pair {
        Pair {
            dof,
            start: [0.0; MAX_DOF],
            goal: [0.0; MAX_DOF],
            obstacles: [Obstacle::default(); MAX_OBSTACLES],
            n_obstacles: 0,
        }
    }

    /// The plan request of this pair, with `flags`.
    pub fn request(&self, id: u64, deadline_us: u32, flags: u32) -> PlanRequest {
        let mut r = PlanRequest::new(
            id,
            &self.start[..self.dof],
            &self.goal[..self.dof],
            deadline_us,
        );
        r.flags = flags;
        if self.n_obstacles == 0 {
            r
        } else {
            r.with_obstacles(&self.obstacles[..self.n_obstacles])
        }
    }

    /// With these obstacles (at most `MAX_OBSTACLES` kept).
    pub fn with_obstacles(mut self, obstacles: &[Obstacle]) -> Pair {
        let n = obstacles.len().min(MAX_OBSTACLES);
        self.obstacles = [Obstacle::default(); MAX_OBSTACLES];
        self.obstacles[..n].copy_from_slice(&obstacles[..n]);
        self.n_obstacles = n;
        self
    }
}

/// Why pairs could not be read.
#[derive(Debug, Error)]
pub enum PairsError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A field is not a number.
    #[error("{path}:{line}: not a number: {source}")]
    Number {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// The parser's reason.
        source: std::num::ParseFloatError,
    },
    /// A line is malformed.
    #[error("{path}:{line}: {reason}")]
    Parse {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// The trajectory CSV is invalid.
    #[error(transparent)]
    Csv(#[from] crate::data::CsvError),
    /// Nothing usable was found.
    #[error("{0}: no pairs found; give at least one (pairs file) or two trajectories (CSV)")]
    Empty(String),
}

/// Reads a pairs file: one pair per line, `2 × dof` numbers separated by
/// commas or spaces (start then goal); `#` starts a comment.
pub fn pairs_from_file(path: &Path) -> Result<Vec<Pair>, PairsError> {
    let p = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| PairsError::Read {
        path: p.clone(),
        source,
    })?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let nums: Result<Vec<f32>, _> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .map(str::parse::<f32>)
            .collect();
        let nums = nums.map_err(|source| PairsError::Number {
            path: p.clone(),
            line: i + 1,
            source,
        })?;
        if nums.len() % 2 != 0 || nums.is_empty() || nums.len() > 2 * MAX_DOF {
            return Err(PairsError::Parse {
                path: p.clone(),
                line: i + 1,
                reason: format!(
                    "{} numbers; need 2 × dof (start then goal), dof <= {MAX_DOF}",
                    nums.len()
                ),
            });
        }
        let dof = nums.len() / 2;
        let mut pair = Pair::empty(dof);
        pair.start[..dof].copy_from_slice(&nums[..dof]);
        pair.goal[..dof].copy_from_slice(&nums[dof..]);
        out.push(pair);
    }
    if out.is_empty() {
        return Err(PairsError::Empty(p));
    }
    Ok(out)
}

/// Reads a trajectory CSV (the `trajectory,step,q0,...` format of
/// [`crate::data::read_csv`], fully validated) and pairs the first sample of
/// trajectory `k` with the last sample of trajectory `k + 1`.
pub fn pairs_from_csv(path: &Path, dof: usize) -> Result<Vec<Pair>, PairsError> {
    let data = crate::data::read_csv(path, None)?;
    if data.dof() != dof {
        return Err(PairsError::Parse {
            path: path.display().to_string(),
            line: 1,
            reason: format!(
                "{} joints per sample, the served graph has {dof}",
                data.dof()
            ),
        });
    }
    let mut out = Vec::new();
    for k in 0..data.n_trajectories().saturating_sub(1) {
        let first = &data.trajectory(k)[..dof];
        let next = data.trajectory(k + 1);
        let last = &next[next.len() - dof..];
        let mut pair = Pair::empty(dof);
        for j in 0..dof {
            pair.start[j] = first[j] as f32;
            pair.goal[j] = last[j] as f32;
        }
        out.push(pair);
    }
    if out.is_empty() {
        return Err(PairsError::Empty(path.display().to_string()));
    }
    Ok(out)
}

/// `count` random pairs near the graph's neurons (each joint jittered by
/// ±`jitter` rad), seeded so runs are comparable.
pub fn pairs_from_graph(graph: &Graph, count: usize, jitter: f32, seed: u64) -> Vec<Pair> {
    let w: Vec<f32> = graph.weights().iter().map(|&x| x as f32).collect();
    pairs_from_weights(&w, graph.dof(), count, jitter, seed)
}

/// Like [`pairs_from_graph`], from flat `n × dof` weights.
pub fn pairs_from_weights(
    w: &[f32],
    dof: usize,
    count: usize,
    jitter: f32,
    seed: u64,
) -> Vec<Pair> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let n = w.len() / dof.max(1);
    let dof = dof.min(MAX_DOF);
    let weight = |i: usize| &w[i * dof..(i + 1) * dof];
    (0..count)
        .map(|_| {
            let mut pair = Pair::empty(dof);
            let (a, b) = (rng.random_range(0..n), rng.random_range(0..n));
            for j in 0..dof {
                pair.start[j] = weight(a)[j] + rng.random_range(-jitter..=jitter);
                pair.goal[j] = weight(b)[j] + rng.random_range(-jitter..=jitter);
            }
            pair
        })
        .collect()
}

/// A random pair generator that the tests and tools share.
pub fn random_pair(rng: &mut impl Rng, dof: usize, lo: f32, hi: f32) -> Pair {
    let mut p = Pair::empty(dof);
    for j in 0..dof {
        p.start[j] = rng.random_range(lo..hi);
        p.goal[j] = rng.random_range(lo..hi);
    }
    p
}

/// The region `sonnplan bench --obstacles random N` draws box centres from: the
/// scene's obstacle named `barrier` grown by 15 cm, above the table top (z ≥ 0).
pub fn barrier_region(scene: &crate::scene::Scene) -> ([f64; 3], [f64; 3]) {
    let (lo, hi) = scene
        .obstacles()
        .iter()
        .find(|o| o.name == "barrier")
        .map(|o| o.aabb())
        .unwrap_or(([0.22, -0.015, 0.0], [0.46, 0.015, 0.12]));
    (
        [lo[0] - 0.15, lo[1] - 0.15, lo[2].max(0.0)],
        [hi[0] + 0.15, hi[1] + 0.15, hi[2] + 0.15],
    )
}

/// Puts obstacles on the pairs as `a` asks: its `obstacle` specs, `obstacles`
/// random boxes, or (`obstacle_on_path`) one box on the path `plan_once` returns
/// for the pair without obstacles (`None` = no OK path).
pub fn add_obstacles(
    a: &BenchSetup,
    pairs: &mut [Pair],
    mut plan_once: impl FnMut(&Pair) -> Option<Vec<Vec<f64>>>,
) -> Result<(), BenchError> {
    use crate::scene::obstacle_spec::parse_obstacle;
    let fixed: Vec<Obstacle> = a
        .obstacle
        .iter()
        .map(|s| parse_obstacle(s))
        .collect::<Result<_, _>>()
        .map_err(|source| BenchError::Obstacle { source })?;
    if fixed.len() + a.obstacles.max(a.obstacle_on_path as usize) > MAX_OBSTACLES {
        return Err(BenchError::Args(format!(
            "at most {MAX_OBSTACLES} obstacles per request (--obstacle and --obstacles together)"
        )));
    }
    let scene = crate::scene::Scene::table_and_barrier();
    let region = barrier_region(&scene);
    let robot = crate::robot::Robot::ur3();
    let mut check = crate::plan::check::SceneCheck::new(robot.clone(), scene);
    for (i, p) in pairs.iter_mut().enumerate() {
        let mut list = fixed.clone();
        if a.obstacles > 0 && p.dof == robot.dof() {
            let seed = a.seed.wrapping_mul(1_000_003).wrapping_add(i as u64);
            list.extend(super::obstacles::free_boxes(
                &mut check,
                p,
                a.obstacles,
                seed,
                region.0,
                region.1,
            ));
        }
        if a.obstacle_on_path && p.dof == robot.dof() {
            if let Some(path) = plan_once(p) {
                list.push(super::obstacles::on_path_box(&robot, &path));
            }
        }
        *p = p.with_obstacles(&list);
    }
    Ok(())
}

/// A synthetic `dof`-joint graph for benchmarks and tests: `n` random
/// neurons in `[lo, hi]^dof`, each joined to its `k` nearest neighbours.
pub fn synthetic_graph(n: usize, dof: usize, k: usize, lo: f64, hi: f64, seed: u64) -> Graph {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let w: Vec<f64> = (0..n * dof).map(|_| rng.random_range(lo..hi)).collect();
    let mut edges = Vec::with_capacity(n * k);
    let mut d: Vec<(f64, u32)> = Vec::with_capacity(n);
    for i in 0..n {
        d.clear();
        for j in 0..n {
            if i != j {
                let s: f64 = (0..dof)
                    .map(|q| (w[i * dof + q] - w[j * dof + q]).powi(2))
                    .sum();
                d.push((s, j as u32));
            }
        }
        let kk = k.min(d.len());
        if kk == 0 {
            continue;
        }
        d.select_nth_unstable_by(kk - 1, |a, b| a.0.total_cmp(&b.0));
        for &(_, j) in &d[..kk] {
            edges.push([i as u32, j]);
        }
    }
    Graph::new(dof, w, edges).expect("indices are in range")
}

//! The latency client: N requests closed loop or at a fixed rate, over IPC or
//! in process; exact percentiles of round trip and server compute time.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use serde::Serialize;
use sonnplan_ipc::{Client, Obstacle, PlanRequest, PlanResponse, Status, MAX_DOF, MAX_OBSTACLES};
use thiserror::Error;

use crate::graph::Graph;

use super::planner::Planner;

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
        let nums = nums.map_err(|e| PairsError::Parse {
            path: p.clone(),
            line: i + 1,
            reason: format!("not a number: {e}"),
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

/// The `f` quantile of sorted, non-empty `v` (nearest rank).
fn quantile(v: &[u64], f: f64) -> u64 {
    v[((v.len() as f64 * f).ceil() as usize).clamp(1, v.len()) - 1]
}

/// Percentiles in µs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Percentiles {
    /// Median.
    pub p50: f64,
    /// 90th.
    pub p90: f64,
    /// 99th.
    pub p99: f64,
    /// 99.9th.
    pub p999: f64,
    /// Maximum.
    pub max: f64,
}

impl Percentiles {
    /// From samples in ns (sorted in place).
    pub fn from_ns(v: &mut [u64]) -> Percentiles {
        if v.is_empty() {
            return Percentiles::default();
        }
        v.sort_unstable();
        let q = |f: f64| quantile(v, f) as f64 / 1e3;
        Percentiles {
            p50: q(0.5),
            p90: q(0.9),
            p99: q(0.99),
            p999: q(0.999),
            max: *v.last().expect("non-empty") as f64 / 1e3,
        }
    }

    /// One line: `p50 … p90 … p99 … p99.9 … max … µs`.
    pub fn summary(&self) -> String {
        format!(
            "p50 {:.1}  p90 {:.1}  p99 {:.1}  p99.9 {:.1}  max {:.1} µs",
            self.p50, self.p90, self.p99, self.p999, self.max
        )
    }
}

/// A benchmark's result (`--json` prints exactly this object).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchReport {
    /// Requests sent.
    pub requests: u64,
    /// Responses per status name.
    pub statuses: BTreeMap<String, u64>,
    /// Client-measured round trip (µs).
    pub round_trip_us: Percentiles,
    /// Server-reported compute time (µs).
    pub server_compute_us: Percentiles,
    /// Requests without a response (timeout, transport error).
    pub errors: u64,
    /// Graph versions in responses, in the order first seen (hot swap).
    pub graph_versions_seen: Vec<u64>,
    /// Responses whose graph version was lower than the one before (0 = monotone).
    pub graph_version_regressions: u64,
    /// Largest round trip (µs) of a response that was the first with a new
    /// version: that request waited for the swap itself.
    pub max_round_trip_at_swap_us: f64,
    /// Searches per answered request (lazy invalidation: more than 1 when a
    /// path's edges failed their checks).
    pub searches: Counts,
    /// Edges excluded per answered request (by checks and the obstacle broad phase).
    pub excluded_edges: Counts,
    /// With `--exhaustive`: the answers against an unbounded search.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exhaustive: Option<Exhaustive>,
}

/// The planner's answers against an offline exhaustive check of the same
/// pairs: the same checks, no search budget and no deadline, so it finds a
/// free path whenever the graph holds one (each round excludes at least one
/// failing edge).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Exhaustive {
    /// Pairs checked.
    pub pairs: u64,
    /// Pairs with a free path in the graph.
    pub free_path: u64,
    /// Of those, answered `OK` by the benchmarked planner.
    pub answered_ok: u64,
    /// Answered `OK` although the exhaustive check found no free path (must be 0).
    pub ok_without_free_path: u64,
}

/// Quantiles of a per-request count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Counts {
    /// Median.
    pub p50: u64,
    /// 99th.
    pub p99: u64,
    /// Maximum.
    pub max: u64,
}

impl Counts {
    fn of(v: &mut [u64]) -> Counts {
        if v.is_empty() {
            return Counts::default();
        }
        v.sort_unstable();
        let q = |f: f64| quantile(v, f);
        Counts {
            p50: q(0.5),
            p99: q(0.99),
            max: v[v.len() - 1],
        }
    }
}

impl BenchReport {
    /// Requests that failed: no response (timeout, transport error) or an
    /// answer that says the service could not plan at all (NOT_READY,
    /// INTERNAL, an unknown status). Planned refusals (NO_PATH, …) are answers.
    pub fn failures(&self) -> u64 {
        let bad = [Status::NotReady, Status::Internal, Status::Unknown];
        self.errors
            + bad
                .iter()
                .map(|s| self.statuses.get(s.name()).copied().unwrap_or(0))
                .sum::<u64>()
    }

    /// Why the run counts as failed (for a non-zero exit), if it does.
    pub fn failure(&self) -> Option<String> {
        let failed = self.failures();
        (failed > 0).then(|| {
            format!(
                "{failed} of {} requests failed (no response within the timeout, or NOT_READY/INTERNAL); is the service running and serving a graph?",
                self.requests
            )
        })
    }

    /// A readable summary.
    pub fn summary(&self) -> String {
        let st: Vec<String> = self
            .statuses
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect();
        let f = Percentiles::summary;
        format!(
            "{} requests, {} errors; statuses: {}\nround trip:     {}\nserver compute: {}\nsearches: p50 {} p99 {} max {}; excluded edges: p50 {} p99 {} max {}\ngraph versions seen: {:?} ({} regressions; max round trip at a swap {:.1} µs)",
            self.requests,
            self.errors,
            st.join(", "),
            f(&self.round_trip_us),
            f(&self.server_compute_us),
            self.searches.p50,
            self.searches.p99,
            self.searches.max,
            self.excluded_edges.p50,
            self.excluded_edges.p99,
            self.excluded_edges.max,
            self.graph_versions_seen,
            self.graph_version_regressions,
            self.max_round_trip_at_swap_us
        ) + &self.exhaustive.map_or(String::new(), |x| {
            format!(
                "\nexhaustive check: {} of {} pairs have a free path in the graph; {} of them answered OK ({:.1} %); {} OK without one",
                x.free_path,
                x.pairs,
                x.answered_ok,
                100.0 * x.answered_ok as f64 / x.free_path.max(1) as f64,
                x.ok_without_free_path
            )
        })
    }
}

/// Settings of a run.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Requests to send.
    pub requests: u64,
    /// Fixed rate (Hz); `None` = closed loop (next request after each response).
    pub rate_hz: Option<f64>,
    /// Per-request deadline (µs).
    pub deadline_us: u32,
    /// `FLAG_*` bits of every request.
    pub flags: u32,
    /// Per-request timeout.
    pub timeout: Duration,
    /// Resend after a timeout until this much time passed for one request
    /// (survives a restarted server); `None` = a timeout is an error.
    pub retry_total: Option<Duration>,
}

struct Acc {
    rt: Vec<u64>,
    compute: Vec<u64>,
    searches: Vec<u64>,
    excluded: Vec<u64>,
    statuses: BTreeMap<String, u64>,
    errors: u64,
    versions: Vec<u64>,
    last_version: Option<u64>,
    regressions: u64,
    swap_rt_max: u64,
}

impl Acc {
    fn new(n: u64) -> Self {
        Self {
            rt: Vec::with_capacity(n as usize),
            compute: Vec::with_capacity(n as usize),
            searches: Vec::with_capacity(n as usize),
            excluded: Vec::with_capacity(n as usize),
            statuses: BTreeMap::new(),
            errors: 0,
            versions: Vec::new(),
            last_version: None,
            regressions: 0,
            swap_rt_max: 0,
        }
    }

    fn add(&mut self, rt_ns: u64, a: Answer) {
        let Answer {
            status,
            compute_ns,
            version,
            searches,
            excluded,
        } = a;
        self.searches.push(searches as u64);
        self.excluded.push(excluded as u64);
        if self.last_version != Some(version) {
            if let Some(last) = self.last_version {
                if version < last {
                    self.regressions += 1;
                }
                self.swap_rt_max = self.swap_rt_max.max(rt_ns);
            }
            if !self.versions.contains(&version) {
                self.versions.push(version);
            }
            self.last_version = Some(version);
        }
        self.rt.push(rt_ns);
        self.compute.push(compute_ns as u64);
        *self.statuses.entry(status.name().to_string()).or_insert(0) += 1;
    }

    fn report(mut self, requests: u64) -> BenchReport {
        BenchReport {
            requests,
            statuses: self.statuses,
            round_trip_us: Percentiles::from_ns(&mut self.rt),
            server_compute_us: Percentiles::from_ns(&mut self.compute),
            errors: self.errors,
            graph_versions_seen: self.versions,
            graph_version_regressions: self.regressions,
            max_round_trip_at_swap_us: self.swap_rt_max as f64 / 1e3,
            searches: Counts::of(&mut self.searches),
            excluded_edges: Counts::of(&mut self.excluded),
            exhaustive: None,
        }
    }
}

/// What the benchmark keeps of one response.
#[derive(Clone, Copy)]
struct Answer {
    status: Status,
    compute_ns: u32,
    version: u64,
    searches: u32,
    excluded: u32,
}

impl Answer {
    fn of(r: &PlanResponse) -> Answer {
        Answer {
            status: r.status(),
            compute_ns: r.compute_ns,
            version: r.graph_version,
            searches: r.searches,
            excluded: r.excluded_edges,
        }
    }
}

fn pace(t0: Instant, i: u64, rate: Option<f64>) {
    if let Some(hz) = rate {
        let due = t0 + Duration::from_secs_f64(i as f64 / hz);
        while Instant::now() < due {
            let left = due - Instant::now();
            if left > Duration::from_micros(200) {
                std::thread::sleep(left - Duration::from_micros(100));
            } else {
                std::hint::spin_loop();
            }
        }
    }
}

/// Runs the benchmark against a running service.
pub fn run_ipc(client: &mut Client, pairs: &[Pair], opts: &BenchOptions) -> BenchReport {
    let mut acc = Acc::new(opts.requests);
    let t0 = Instant::now();
    for i in 0..opts.requests {
        pace(t0, i, opts.rate_hz);
        let pair = &pairs[i as usize % pairs.len()];
        let id = client.next_id();
        let req = pair.request(id, opts.deadline_us, opts.flags);
        let ts = Instant::now();
        let f = Answer::of;
        let res = match opts.retry_total {
            Some(total) => client.request_retry(&req, opts.timeout, total, f),
            None => client.request_with(&req, opts.timeout, f),
        };
        match res {
            Ok(a) => acc.add(ts.elapsed().as_nanos() as u64, a),
            Err(e) => {
                acc.errors += 1;
                tracing::debug!(error = %e, "request failed");
            }
        }
    }
    acc.report(opts.requests)
}

/// Runs the same planner without IPC (compute only; round trip = call time).
pub fn run_in_process(
    planner: &mut dyn Planner,
    pairs: &[Pair],
    opts: &BenchOptions,
) -> BenchReport {
    let mut acc = Acc::new(opts.requests);
    let mut out = Box::<PlanResponse>::default();
    let t0 = Instant::now();
    for i in 0..opts.requests {
        pace(t0, i, opts.rate_hz);
        let pair = &pairs[i as usize % pairs.len()];
        let req = pair.request(i + 1, opts.deadline_us, opts.flags);
        let ts = Instant::now();
        *out = PlanResponse::default();
        planner.plan(&req, ts, &mut out);
        let ns = ts.elapsed().as_nanos() as u64;
        let a = Answer {
            compute_ns: ns.min(u32::MAX as u64) as u32,
            version: planner.info().version,
            ..Answer::of(&out)
        };
        acc.add(ns, a);
    }
    acc.report(opts.requests)
}

/// Plans each pair with `planner` (deadline `deadline_us`) and with
/// `unbounded` (no deadline, a search budget of every edge) and counts how
/// often the first answers `OK` where the second finds a free path.
pub fn exhaustive_check(
    planner: &mut dyn Planner,
    unbounded: &mut dyn Planner,
    pairs: &[Pair],
    deadline_us: u32,
    flags: u32,
) -> Exhaustive {
    let mut x = Exhaustive::default();
    let mut out = Box::<PlanResponse>::default();
    for (i, pair) in pairs.iter().enumerate() {
        *out = PlanResponse::default();
        let req = pair.request(i as u64 + 1, deadline_us, flags);
        planner.plan(&req, Instant::now(), &mut out);
        let ok = out.status() == Status::Ok;
        *out = PlanResponse::default();
        unbounded.plan(
            &pair.request(i as u64 + 1, u32::MAX, flags),
            Instant::now(),
            &mut out,
        );
        let free = out.status() == Status::Ok;
        x.pairs += 1;
        x.free_path += free as u64;
        x.answered_ok += (ok && free) as u64;
        x.ok_without_free_path += (ok && !free) as u64;
    }
    x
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

/// Command-line settings shared by `sonnplan bench` and `tools/latency-client`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Requests to send.
    #[arg(long, default_value_t = 10_000)]
    pub requests: u64,
    /// Fixed request rate (Hz); default closed loop.
    #[arg(long)]
    pub rate: Option<f64>,
    /// Pairs file: one `start… goal…` per line.
    #[arg(long)]
    pub pairs: Option<std::path::PathBuf>,
    /// Trajectory CSV: first sample of one trajectory to the last of the next.
    #[arg(long)]
    pub data: Option<std::path::PathBuf>,
    /// Print exactly one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Run the planner in this process, without IPC.
    #[arg(long)]
    pub in_process: bool,
    /// Graph for pairs / in-process planning (default: the running service's).
    #[arg(long)]
    pub graph: Option<std::path::PathBuf>,
    /// Service settings (prefix, iceoryx2 config, planner settings).
    #[arg(long)]
    pub config: Option<std::path::PathBuf>,
    /// Override the service-name prefix.
    #[arg(long)]
    pub prefix: Option<String>,
    /// Client wait: `spin` (busy-poll) or `event` (block on response event).
    #[arg(long, default_value = "spin")]
    pub wait: String,
    /// Do not notify the request event (for a busy-polling server).
    #[arg(long)]
    pub no_notify: bool,
    /// Per-request deadline (µs).
    #[arg(long, default_value_t = 10_000)]
    pub deadline_us: u32,
    /// Per-request timeout (ms).
    #[arg(long, default_value_t = 1000)]
    pub timeout_ms: u64,
    /// Resend a timed-out request until this many ms passed (survives a
    /// restarted server); default: a timeout counts as an error.
    #[arg(long)]
    pub retry_ms: Option<u64>,
    /// Seed of the pairs drawn from the graph.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Ask for smoothed paths (`FLAG_SMOOTH`).
    #[arg(long)]
    pub smooth: bool,
    /// Ask for timed paths (`FLAG_TIMED`).
    #[arg(long)]
    pub timed: bool,
    /// Send N random boxes (1–4 cm half extents, turned about z) within 15 cm of
    /// the scene's barrier with every request, seeded per pair by `--seed`.
    #[arg(long, default_value_t = 0)]
    pub obstacles: usize,
    /// Send one 2 cm box on each pair's unobstructed path instead: at the tool
    /// of the path's middle waypoint, found by planning the pair without it first
    /// (pairs without an OK path are sent without obstacles).
    #[arg(long, conflicts_with = "obstacles")]
    pub obstacle_on_path: bool,
    /// Also send these obstacles with every request (`box:…` / `sphere:…`, see `sonnplan plan`).
    #[arg(long = "obstacle")]
    pub obstacle: Vec<String>,
    /// With `--in-process`: also plan every pair without a deadline or search
    /// budget and report how often a pair with a free path in the graph was
    /// answered `OK` (slow: an offline check).
    #[arg(long, requires = "in_process")]
    pub exhaustive: bool,
}

/// The region `sonnplan bench --obstacles N` draws box centres from: the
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

/// Puts obstacles on the pairs as `a` asks: `--obstacle` specs, `--obstacles N`
/// random boxes, or (`--obstacle-on-path`) one box on the path `plan_once` returns
/// for the pair without obstacles (`None` = no OK path).
pub fn add_obstacles(
    a: &BenchArgs,
    pairs: &mut [Pair],
    mut plan_once: impl FnMut(&Pair) -> Option<Vec<Vec<f64>>>,
) -> Result<(), BenchError> {
    use crate::scene::obstacle_spec::{parse_obstacle, random_boxes};
    let fixed: Vec<Obstacle> = a
        .obstacle
        .iter()
        .map(|s| parse_obstacle(s))
        .collect::<Result<_, _>>()
        .map_err(|e| BenchError::Args(e.to_string()))?;
    if fixed.len() + a.obstacles.max(a.obstacle_on_path as usize) > MAX_OBSTACLES {
        return Err(BenchError::Args(format!(
            "at most {MAX_OBSTACLES} obstacles per request (--obstacle and --obstacles together)"
        )));
    }
    let region = barrier_region(&crate::scene::Scene::table_and_barrier());
    let robot = crate::robot::Robot::ur3();
    for (i, p) in pairs.iter_mut().enumerate() {
        let mut list = fixed.clone();
        if a.obstacles > 0 {
            let seed = a.seed.wrapping_mul(1_000_003).wrapping_add(i as u64);
            list.extend(random_boxes(a.obstacles, seed, region.0, region.1));
        }
        if a.obstacle_on_path && p.dof == robot.dof() {
            if let Some(path) = plan_once(p) {
                let mid = &path[path.len() / 2];
                let c = robot.tool_pose(mid).translation.vector;
                list.push(Obstacle::new_box(
                    [c.x as f32, c.y as f32, c.z as f32],
                    [0.02; 3],
                    [0.0; 4],
                ));
            }
        }
        *p = p.with_obstacles(&list);
    }
    Ok(())
}

/// Why a benchmark could not run.
#[derive(Debug, Error)]
pub enum BenchError {
    /// Config could not be loaded.
    #[error(transparent)]
    Config(#[from] super::config::ConfigError),
    /// The service could not be reached.
    #[error(transparent)]
    Client(#[from] sonnplan_ipc::ClientError),
    /// Pairs could not be read.
    #[error(transparent)]
    Pairs(#[from] PairsError),
    /// The graph could not be loaded.
    #[error(transparent)]
    Serve(#[from] super::ServeError),
    /// A bad argument.
    #[error("{0}")]
    Args(String),
}

/// Runs a benchmark as `sonnplan bench` does.
pub fn run_args(a: &BenchArgs) -> Result<BenchReport, BenchError> {
    let cfg = match &a.config {
        Some(p) => super::ServiceConfig::from_file(p)?,
        None => super::ServiceConfig::default(),
    };
    let wait = match a.wait.as_str() {
        "spin" => sonnplan_ipc::ClientWait::Spin,
        "event" => sonnplan_ipc::ClientWait::Event,
        w => return Err(BenchError::Args(format!("--wait {w:?}: use spin or event"))),
    };
    let opts = sonnplan_ipc::ClientOptions {
        prefix: a.prefix.clone().unwrap_or(cfg.prefix.clone()),
        wait,
        notify_server: !a.no_notify,
        iceoryx2_config: cfg.iceoryx2_config_path(),
    };
    let timeout = Duration::from_millis(a.timeout_ms);
    let mut client = if a.in_process && a.graph.is_some() {
        None
    } else {
        Some(Client::connect_wait(opts, timeout)?)
    };
    // The graph: given, or the one the running service serves.
    let mut served_dof = None;
    let graph_path = match (&a.graph, &mut client) {
        (Some(p), _) => Some(p.clone()),
        (None, Some(c)) => {
            let s = c.status(timeout)?;
            served_dof = (s.ready != 0).then_some(s.dof as usize);
            (!s.graph_path().is_empty()).then(|| std::path::PathBuf::from(s.graph_path()))
        }
        (None, None) => None,
    };
    let opened = match &graph_path {
        Some(p) if a.in_process || (a.pairs.is_none() && a.data.is_none()) => {
            Some(super::open_planner(p, &cfg)?)
        }
        _ => None,
    };
    let pairs = if let Some(p) = &a.pairs {
        pairs_from_file(p)?
    } else if let Some(d) = &a.data {
        let dof = opened.as_ref().map(|o| o.dof).or(served_dof).unwrap_or(6);
        pairs_from_csv(d, dof)?
    } else if let Some(o) = &opened {
        pairs_from_weights(&o.weights, o.dof, 1000, 0.02, a.seed)
    } else {
        return Err(BenchError::Args(
            "no pairs: the service serves no graph; give --pairs, --data or --graph".into(),
        ));
    };
    let mut pairs = pairs;
    let mut opened = opened;
    if a.obstacles > 0 || a.obstacle_on_path || !a.obstacle.is_empty() {
        let path_of = |r: &PlanResponse| {
            (r.status() == Status::Ok).then(|| {
                (0..r.n_waypoints as usize)
                    .map(|i| r.waypoint(i).iter().map(|&x| x as f64).collect())
                    .collect::<Vec<Vec<f64>>>()
            })
        };
        match (&mut opened, &mut client) {
            (Some(o), _) if a.in_process => add_obstacles(a, &mut pairs, |p| {
                let mut out = Box::<PlanResponse>::default();
                o.planner
                    .plan(&p.request(0, a.deadline_us, 0), Instant::now(), &mut out);
                path_of(&out)
            })?,
            (_, Some(c)) => add_obstacles(a, &mut pairs, |p| {
                let req = p.request(c.next_id(), a.deadline_us, 0);
                c.request_with(&req, timeout, path_of).ok().flatten()
            })?,
            _ => add_obstacles(a, &mut pairs, |_| None)?,
        }
    }
    let bopts = BenchOptions {
        requests: a.requests,
        rate_hz: a.rate,
        deadline_us: a.deadline_us,
        flags: if a.smooth {
            sonnplan_ipc::FLAG_SMOOTH
        } else {
            0
        } | if a.timed { sonnplan_ipc::FLAG_TIMED } else { 0 },
        timeout,
        retry_total: a.retry_ms.map(Duration::from_millis),
    };
    if a.in_process {
        let mut o = opened
            .ok_or_else(|| BenchError::Args("--in-process needs a graph: give --graph".into()))?;
        let mut report = run_in_process(o.planner.as_mut(), &pairs, &bopts);
        if a.exhaustive {
            let path = graph_path.as_ref().expect("opened from it");
            let full = super::ServiceConfig {
                max_searches: u32::MAX,
                ..cfg.clone()
            };
            let mut u = super::open_planner(path, &full)?;
            let n = pairs.len().min(a.requests as usize);
            report.exhaustive = Some(exhaustive_check(
                o.planner.as_mut(),
                u.planner.as_mut(),
                &pairs[..n],
                a.deadline_us,
                bopts.flags,
            ));
        }
        Ok(report)
    } else {
        let c = client.as_mut().expect("connected above");
        Ok(run_ipc(c, &pairs, &bopts))
    }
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

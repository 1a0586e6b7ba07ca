//! The latency client (`sonnplan bench`, `tools/latency-client`): plan
//! requests against a running service over IPC, or against the same planner
//! in process, with exact percentiles of round trip and server compute time.
//!
//! - [`pairs`]: what is sent (start/goal pairs, request obstacles, a synthetic graph).
//! - [`runner`]: the request loop (closed loop or fixed rate) and the exhaustive check.
//! - [`report`]: percentiles, counts and the [`BenchReport`].
//! - [`obstacles`]: the request obstacles of `--obstacles on-path|random N`.
//! - [`checks`]: the collision checker alone (`--checks`), vectorized against the capsule check.
//!
//! [`run`] does what `sonnplan bench` does with a [`BenchSetup`] (the
//! command-line arguments are `src/cli/bench.rs`).

pub mod checks;
pub mod obstacles;
pub mod offdata;
pub mod pairs;
pub mod report;
pub mod runner;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use sonnplan_ipc::{Client, ClientWait, PlanResponse, Status};
use thiserror::Error;

pub use pairs::{
    add_obstacles, barrier_region, pairs_from_csv, pairs_from_file, pairs_from_graph,
    pairs_from_weights, random_pair, synthetic_graph, Pair, PairsError,
};
pub use report::{BenchReport, Counts, Exhaustive, Percentiles};
pub use runner::{exhaustive_check, run_in_process, run_ipc, BenchOptions};

use crate::service::ServiceConfig;

/// What a benchmark run does ([`run`]).
#[derive(Debug, Clone)]
pub struct BenchSetup {
    /// Requests to send.
    pub requests: u64,
    /// Fixed rate (Hz); `None` = closed loop.
    pub rate_hz: Option<f64>,
    /// A pairs file ([`pairs_from_file`]).
    pub pairs: Option<PathBuf>,
    /// A trajectory CSV ([`pairs_from_csv`]).
    pub data: Option<PathBuf>,
    /// Plan in this process instead of over IPC (needs `graph`).
    pub in_process: bool,
    /// The graph for pairs and in-process planning; `None` = the one the service serves.
    pub graph: Option<PathBuf>,
    /// Service config file; `None` = the defaults.
    pub config: Option<PathBuf>,
    /// Service-name prefix instead of the config's.
    pub prefix: Option<String>,
    /// How the client waits for responses.
    pub wait: ClientWait,
    /// Whether the client notifies the request event (an event-driven server needs it).
    pub notify_server: bool,
    /// Per-request deadline (µs).
    pub deadline_us: u32,
    /// Per-request timeout (also for connecting).
    pub timeout: Duration,
    /// Resend a timed-out request until this much time passed; `None` = a timeout is an error.
    pub retry_total: Option<Duration>,
    /// Seed of the pairs drawn from the graph and of the random obstacles.
    pub seed: u64,
    /// `FLAG_*` bits of every request (`FLAG_SMOOTH`, `FLAG_TIMED`).
    pub flags: u32,
    /// Random boxes near the barrier per request ([`obstacles::free_boxes`]).
    pub obstacles: usize,
    /// One box on each pair's unobstructed path instead.
    pub obstacle_on_path: bool,
    /// Obstacle specs sent with every request (`box:…` / `sphere:…`).
    pub obstacle: Vec<String>,
    /// In process: also check every answer against an unbounded search.
    pub exhaustive: bool,
    /// Off-data pairs: ends drawn with this σ (rad per joint) around the
    /// samples of `data`, inside the URDF limits and free ([`offdata`]).
    pub off_data: Option<f64>,
    /// In process: also give every pair not answered `OK` to an offline
    /// RRT-Connect with a large budget ([`offdata::reference_check`]).
    pub rrt_reference: bool,
    /// In process: plan each request this many times, keep the least compute.
    pub best_of: u32,
}

/// Why a benchmark could not run.
#[derive(Debug, Error)]
pub enum BenchError {
    /// Config could not be loaded.
    #[error(transparent)]
    Config(#[from] crate::service::config::ConfigError),
    /// The service could not be reached.
    #[error(transparent)]
    Client(#[from] sonnplan_ipc::ClientError),
    /// Pairs could not be read.
    #[error(transparent)]
    Pairs(#[from] PairsError),
    /// The graph could not be loaded.
    #[error(transparent)]
    Serve(#[from] crate::service::ServeError),
    /// An obstacle spec is malformed.
    #[error("obstacle: {source}")]
    Obstacle {
        /// Why.
        source: crate::scene::obstacle_spec::ObstacleSpecError,
    },
    /// The settings do not fit together (what is missing and what to give).
    #[error("{0}")]
    Args(String),
}

/// Runs a benchmark as `sonnplan bench` does: connects (unless in process
/// on a given graph), finds the graph and the pairs, puts the obstacles on
/// them, runs, and with `exhaustive` checks the answers.
pub fn run(a: &BenchSetup) -> Result<BenchReport, BenchError> {
    let cfg = ServiceConfig::load(a.config.as_deref())?;
    let opts = sonnplan_ipc::ClientOptions {
        prefix: a.prefix.clone().unwrap_or(cfg.prefix.clone()),
        wait: a.wait,
        notify_server: a.notify_server,
        iceoryx2_config: cfg.iceoryx2_config_path(),
    };
    let timeout = a.timeout;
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
            Some(crate::service::open_planner(p, &cfg)?)
        }
        _ => None,
    };
    let pairs = if let Some(p) = &a.pairs {
        pairs_from_file(p)?
    } else if let Some(sigma) = a.off_data {
        let d = a.data.as_ref().ok_or_else(|| {
            BenchError::Args("--off-data draws around the training samples: give --data".into())
        })?;
        let robot = crate::robot::Robot::ur3();
        let data = crate::data::read_csv(d, Some(&robot)).map_err(PairsError::Csv)?;
        let scene = crate::service::scene_of(&cfg)?;
        let n = (a.requests as usize).clamp(1, 1000);
        offdata::off_data_pairs(&data, &robot, scene.as_ref(), n, sigma, a.seed)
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
        rate_hz: a.rate_hz,
        deadline_us: a.deadline_us,
        flags: a.flags,
        timeout,
        retry_total: a.retry_total,
        best_of: a.best_of,
    };
    if a.in_process {
        let mut o = opened
            .ok_or_else(|| BenchError::Args("--in-process needs a graph: give --graph".into()))?;
        let mut report = run_in_process(o.planner.as_mut(), &pairs, &bopts);
        if a.rrt_reference {
            let scene = crate::service::scene_of(&cfg)?.ok_or_else(|| {
                BenchError::Args("--rrt-reference needs a scene (not scene = \"none\")".into())
            })?;
            let robot = crate::robot::Robot::ur3();
            let mut check = crate::plan::check::SceneCheck::new(robot, scene);
            let n = pairs.len().min(a.requests as usize);
            report.reference = Some(offdata::reference_check(
                o.planner.as_mut(),
                &mut check,
                &cfg.joint_limits,
                &pairs[..n],
                a.deadline_us,
                bopts.flags,
            ));
        }
        if a.exhaustive {
            let path = graph_path.as_ref().expect("opened from it");
            let full = ServiceConfig {
                max_searches: u32::MAX,
                ..cfg.clone()
            };
            let mut u = crate::service::open_planner(path, &full)?;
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

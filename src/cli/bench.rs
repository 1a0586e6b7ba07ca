//! `sonnplan bench`: the latency client over `sonnplan::client::bench`.
//! `tools/latency-client` is this file too (it includes it by path), so it
//! names only `sonnplan`, `clap`, `anyhow` and `serde_json`.

use std::time::Duration;

use sonnplan::client::bench::{self, BenchSetup};
use sonnplan_ipc::ClientWait;

/// Arguments of `sonnplan bench` and `latency-client`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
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
    /// Override the service-name prefix (default: `prefix` of --config, else `sonnplan/`).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Client wait: `spin` (busy-poll) or `event` (block on response event).
    #[arg(long, default_value = "spin", value_parser = parse_wait)]
    pub wait: ClientWait,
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
    /// Request obstacles with every pair: `on-path` (one 6 cm box at the tool
    /// of the middle waypoint of the pair's unobstructed path, found by
    /// planning the pair without it first; pairs without an OK path are sent
    /// without obstacles) or `random N` (N boxes with 4–8 cm edges, turned
    /// about z, within 15 cm of the scene's barrier, none touching the arm at
    /// the pair's start or goal, seeded per pair by `--seed`; `N` alone is
    /// the same).
    #[arg(long, num_args = 1..=2, value_names = ["on-path|random", "N"], value_parser = parse_obstacles_word)]
    pub obstacles: Vec<String>,
    /// The same as `--obstacles on-path`.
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
    /// Benchmark the collision checker alone (no service): state and 0.3-rad
    /// motion checks with 0, 1 and 8 random boxes, vectorized against the
    /// capsule check it replaced; `--requests` motions per box count.
    #[arg(long)]
    pub checks: bool,
    /// Off-data pairs: starts and goals drawn with σ = SIGMA rad per joint
    /// around the samples of --data (the training CSV), inside the URDF
    /// limits and free for the whole arm (the static scene), seeded by --seed.
    #[arg(long, value_name = "SIGMA", requires = "data")]
    pub off_data: Option<f64>,
    /// With `--in-process`: give every pair not answered `OK` to an offline
    /// RRT-Connect (20,000 nodes per tree, 3 s) over the same checks and
    /// report the share of solvable pairs answered.
    #[arg(long, requires = "in_process")]
    pub rrt_reference: bool,
    /// With `--in-process`: plan every request R times and record the least
    /// compute of the R (the planner's own cost without the machine's
    /// preemptions; answers are deterministic, so all R are the same).
    #[arg(long, value_name = "R", default_value_t = 1, requires = "in_process")]
    pub best_of: u32,
}

fn parse_obstacles_word(s: &str) -> Result<String, String> {
    match s {
        "on-path" | "random" => Ok(s.into()),
        n if n.parse::<usize>().is_ok() => Ok(s.into()),
        _ => Err("use on-path, random N, or N".into()),
    }
}

impl Args {
    /// `--obstacles` as (random boxes, a box on the path).
    fn obstacle_mode(&self) -> (usize, bool) {
        let words: Vec<&str> = self.obstacles.iter().map(String::as_str).collect();
        match words.as_slice() {
            ["on-path"] => (0, true),
            ["random", n] | [n] => (n.parse().unwrap_or(0), self.obstacle_on_path),
            _ => (0, self.obstacle_on_path),
        }
    }
}

fn parse_wait(s: &str) -> Result<ClientWait, String> {
    match s {
        "spin" => Ok(ClientWait::Spin),
        "event" => Ok(ClientWait::Event),
        _ => Err("use spin or event".into()),
    }
}

impl Args {
    /// The library's settings of these arguments.
    pub fn setup(&self) -> BenchSetup {
        let flag = |on: bool, f: u32| if on { f } else { 0 };
        BenchSetup {
            requests: self.requests,
            rate_hz: self.rate,
            pairs: self.pairs.clone(),
            data: self.data.clone(),
            in_process: self.in_process,
            graph: self.graph.clone(),
            config: self.config.clone(),
            prefix: self.prefix.clone(),
            wait: self.wait,
            notify_server: !self.no_notify,
            deadline_us: self.deadline_us,
            timeout: Duration::from_millis(self.timeout_ms),
            retry_total: self.retry_ms.map(Duration::from_millis),
            seed: self.seed,
            flags: flag(self.smooth, sonnplan_ipc::FLAG_SMOOTH)
                | flag(self.timed, sonnplan_ipc::FLAG_TIMED),
            obstacles: self.obstacle_mode().0,
            obstacle_on_path: self.obstacle_mode().1,
            obstacle: self.obstacle.clone(),
            exhaustive: self.exhaustive,
            off_data: self.off_data,
            rrt_reference: self.rrt_reference,
            best_of: self.best_of,
        }
    }
}

/// Runs the benchmark, prints its report (`--json`: one JSON object), and
/// fails when requests failed.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.checks {
        let r = bench::checks::run(args.requests as usize, args.seed);
        if args.json {
            println!("{}", serde_json::to_string(&r)?);
        } else {
            print!("{}", r.summary());
        }
        return Ok(());
    }
    let r = bench::run(&args.setup())?;
    if args.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!("{}", r.summary());
    }
    match r.failure() {
        Some(why) => anyhow::bail!(why),
        None => Ok(()),
    }
}

//! `sonnplan plan`: one query, in process on a `.sonn` file or against the
//! running service. What a user types first to try the planner.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use sonnplan::service::ServiceConfig;
use sonnplan_ipc::{
    ClientWait, Detail, PlanRequest, PlanResponse, Status, FLAG_LENGTH_METRIC, FLAG_SMOOTH,
    FLAG_TIMED,
};

/// Arguments of `sonnplan plan`.
#[derive(clap::Args)]
pub struct Args {
    /// The `.sonn` graph to plan on in this process (or `--service`).
    #[arg(long, required_unless_present = "service")]
    pub graph: Option<PathBuf>,
    /// Ask the running service instead of planning in this process.
    #[arg(long, conflicts_with = "graph")]
    pub service: bool,
    /// Service-name prefix (with `--service`) (default: `prefix` of --config, else `sonnplan/`).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Service settings (scene, limits, snap distance; prefix with `--service`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Start configuration, comma-separated radians (`q0,..,q5`).
    #[arg(long, allow_hyphen_values = true)]
    pub start: String,
    /// Goal configuration, comma-separated radians.
    #[arg(long, allow_hyphen_values = true)]
    pub goal: String,
    /// Shortest in joint-space length instead of hops.
    #[arg(long)]
    pub length: bool,
    /// Shortcut-smooth the path (within the deadline; every shortcut passes
    /// the path's own checks).
    #[arg(long)]
    pub smooth: bool,
    /// Time the path: seconds from the start per waypoint, within the URDF
    /// velocity and `[dynamics]` acceleration limits.
    #[arg(long)]
    pub timed: bool,
    /// A request obstacle (repeatable, at most 8), robot base frame, metres:
    /// `box:cx,cy,cz,hx,hy,hz[,qx,qy,qz,qw]` or `sphere:cx,cy,cz,r`.
    #[arg(long = "obstacle", value_name = "SPEC", allow_hyphen_values = true)]
    pub obstacles: Vec<String>,
    /// Deadline: the service's time budget for this plan (µs).
    #[arg(long, default_value_t = sonnplan_ipc::DEFAULT_DEADLINE_US)]
    pub deadline_us: u32,
    /// Print one JSON object (`status`, `detail`, `waypoints`, ...).
    #[arg(long, conflicts_with = "csv")]
    pub json: bool,
    /// Print the waypoints as CSV (the trajectory format: id, step, joints).
    #[arg(long)]
    pub csv: bool,
}

pub(super) fn parse_q(s: &str, what: &str) -> anyhow::Result<Vec<f32>> {
    let q: Result<Vec<f32>, _> = s.split(',').map(|x| x.trim().parse::<f32>()).collect();
    let q = q.with_context(|| format!("--{what} `{s}`: give comma-separated numbers (radians)"))?;
    if q.is_empty() || q.len() > sonnplan_ipc::MAX_DOF {
        bail!(
            "--{what} has {} values; give one per joint (at most {})",
            q.len(),
            sonnplan_ipc::MAX_DOF
        );
    }
    Ok(q)
}

/// The request for `--start`, `--goal` and `--obstacle` texts (flags 0).
pub(super) fn request(
    start: &str,
    goal: &str,
    obstacles: &[String],
    deadline_us: u32,
) -> anyhow::Result<PlanRequest> {
    let start = parse_q(start, "start")?;
    let goal = parse_q(goal, "goal")?;
    if start.len() != goal.len() {
        bail!("--start has {} joints, --goal {}", start.len(), goal.len());
    }
    let mut req = PlanRequest::new(1, &start, &goal, deadline_us);
    if !obstacles.is_empty() {
        let list = obstacles
            .iter()
            .map(|s| sonnplan::scene::obstacle_spec::parse_obstacle(s))
            .collect::<Result<Vec<_>, _>>()?;
        req = req.with_obstacles(&list);
    }
    Ok(req)
}

/// Plans `req` in this process on `path` with the service's planner.
pub(super) fn plan_in_process(
    path: &std::path::Path,
    cfg: &ServiceConfig,
    req: &PlanRequest,
    out: &mut PlanResponse,
) -> anyhow::Result<()> {
    let mut o = sonnplan::service::open_planner(path, cfg)
        .with_context(|| format!("opening {}", path.display()))?;
    let t0 = Instant::now();
    o.planner.plan(req, t0, out);
    out.compute_ns = t0.elapsed().as_nanos().min(u32::MAX as u128) as u32;
    Ok(())
}

/// Runs `sonnplan plan`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut req = request(&args.start, &args.goal, &args.obstacles, args.deadline_us)?;
    for (on, flag) in [
        (args.length, FLAG_LENGTH_METRIC),
        (args.smooth, FLAG_SMOOTH),
        (args.timed, FLAG_TIMED),
    ] {
        if on {
            req.flags |= flag;
        }
    }
    let mut out = Box::<PlanResponse>::default();
    if args.service {
        let opts =
            super::status::client_options(args.config.as_ref(), args.prefix, ClientWait::Event)?;
        let mut c = sonnplan_ipc::Client::connect_wait(opts, Duration::from_secs(2)).context(
            "no planning service answered; start one with `sonnplan serve --graph FILE.sonn`",
        )?;
        c.request_with(&req, Duration::from_secs(2), |r| *out = *r)
            .context("the service did not answer")?;
    } else {
        let cfg = ServiceConfig::load(args.config.as_deref())?;
        let path = args.graph.expect("clap requires --graph without --service");
        plan_in_process(&path, &cfg, &req, &mut out)?;
    }
    print_response(&out, args.json, args.csv);
    Ok(())
}

fn print_response(r: &PlanResponse, json: bool, csv: bool) {
    let dof = r.dof as usize;
    let rows: Vec<Vec<f32>> = (0..r.n_waypoints as usize)
        .map(|i| r.waypoints[i][..dof].to_vec())
        .collect();
    let detail = Detail::name_of(r.detail);
    let status = r.status();
    let smoothed = r.done_flags & FLAG_SMOOTH != 0;
    let times = (r.done_flags & FLAG_TIMED != 0).then(|| &r.times[..rows.len()]);
    if json {
        let v = serde_json::json!({
            "status": status.name(),
            "detail": detail,
            "detail_index": r.detail_index,
            "searches": r.searches,
            "excluded_edges": r.excluded_edges,
            "path_length": r.path_length,
            "compute_us": r.compute_ns as f64 / 1e3,
            "done_flags": r.done_flags,
            "raw_waypoints": r.raw_waypoints,
            "duration_s": r.duration_s,
            "waypoints": rows,
            "times": times,
            "blends": times.map(|_| &r.blends[..rows.len()]),
        });
        println!("{v}");
    } else if csv {
        let names: Vec<String> = (0..dof).map(|j| format!("q{j}")).collect();
        println!("trajectory,step,{}", names.join(","));
        for (k, w) in rows.iter().enumerate() {
            let q: Vec<String> = w.iter().map(|x| format!("{x}")).collect();
            println!("0,{k},{}", q.join(","));
        }
    } else if status != Status::Ok {
        // A refusal has no path: say why and what it cost, nothing else.
        println!(
            "{} (detail {detail}, index {}; {:.1} µs)",
            status.name(),
            r.detail_index,
            r.compute_ns as f64 / 1e3
        );
    } else {
        let mut extra = String::new();
        if r.raw_waypoints != r.n_waypoints || smoothed {
            let done = if smoothed {
                "smoothed"
            } else {
                "smoothing unfinished"
            };
            extra += &format!(", {done} from {} rows", r.raw_waypoints);
        }
        if times.is_some() {
            extra += &format!(", {:.3} s", r.duration_s);
        }
        let plural = |n: u32, one: &str| format!("{n} {one}{}", if n == 1 { "" } else { "s" });
        println!(
            "{}: {}, {:.3} rad, {}, {} excluded, {:.1} µs{extra}",
            status.name(),
            plural(rows.len() as u32, "waypoint"),
            r.path_length,
            plural(r.searches, "search"),
            plural(r.excluded_edges, "edge"),
            r.compute_ns as f64 / 1e3
        );
        let head = if times.is_some() {
            format!("{:>10}    ", "t (s)")
        } else {
            "  ".into()
        };
        let q: Vec<String> = (0..dof).map(|j| format!("q{j}")).collect();
        println!("{head}{} (rad)", q.join(", "));
        for (k, w) in rows.iter().enumerate() {
            let q: Vec<String> = w.iter().map(|x| format!("{x:.4}")).collect();
            match times {
                Some(t) => println!("  {:8.4} s  {}", t[k], q.join(", ")),
                None => println!("  {}", q.join(", ")),
            }
        }
    }
    if status != Status::Ok {
        std::process::exit(2);
    }
}

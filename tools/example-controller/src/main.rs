//! The smallest real controller: connect to the planning service, ask for a
//! path, receive it, validate it (finite, right dof, starts at start, ends at
//! goal, no joint jump above a bound), print it. Then ask for the same motion
//! smoothed and timed, and execute it: sample it at 500 Hz with
//! `sonnplan_ipc::trajectory` and check every sample against the joint limits.
//!
//! With `box` among the arguments (a 6-joint UR3 graph), it puts a 3 cm box
//! where its tool would be halfway along the straight joint-space line from
//! start to goal, sends it as a request obstacle with both requests and plans
//! around it.
//!
//! usage: example-controller [PREFIX] [START,CSV] [GOAL,CSV] [MAX_STEP_RAD] [MAX_VEL,CSV] [MAX_ACC,CSV] [box]
//!
//! The limits default to the UR3's (URDF velocities, `configs/robot.toml`
//! accelerations) for 6 joints; one value stands for every joint. Start and
//! goal default to [`DEFAULT_START`] and [`DEFAULT_GOAL`].

use std::time::Duration;

use anyhow::{bail, Context};
use sonnplan_ipc::trajectory::Trajectory;
use sonnplan_ipc::{
    client::outcome_of, Client, ClientOptions, ClientWait, Detail, Obstacle, PlanOutcome,
    PlanRequest, PlanResponse, Status, DEFAULT_DEADLINE_US, FLAG_SMOOTH, FLAG_TIMED,
};
/// UR3 joint velocity limits (rad/s), from its URDF.
const UR3_VELOCITY: [f32; 6] = [2.16, 2.16, 3.15, 3.2, 3.2, 3.2];
/// UR3 joint acceleration limits (rad/s²), from `configs/robot.toml` `[dynamics]`.
const UR3_ACCELERATION: [f32; 6] = [5.0; 6];
/// The default start and goal (rad): free UR3 poses on either side of the
/// barrier that the demo's graph connects (`sonnplan demo` prints them too).
const DEFAULT_START: &str = "-1.902,-1.380,2.756,-2.947,-1.571,-2.147";
const DEFAULT_GOAL: &str = "-0.041,-1.106,2.183,-2.648,-1.571,-1.934";
/// What `--help` prints.
const USAGE: &str = "usage: example-controller [PREFIX] [START,CSV] [GOAL,CSV] [MAX_STEP_RAD] [MAX_VEL,CSV] [MAX_ACC,CSV] [box]

Connects to `sonnplan serve` on PREFIX (default sonnplan/), plans START -> GOAL
(comma-separated radians), validates the path (no step above MAX_STEP_RAD,
default 0.5), then asks for it smoothed and timed and executes it at 500 Hz
against the joint limits MAX_VEL (rad/s) and MAX_ACC (rad/s^2), UR3's by
default. `box` puts a 3 cm box where the tool would be halfway and plans
around it. Run with e.g.
  cargo run --release -p sonnplan-example-controller -- sonnplan/";
/// Control rate of the execution loop.
const RATE_HZ: f64 = 500.0;

/// The UR3's tool0 position in its base_link frame (m): the standard UR3
/// Denavit–Hartenberg chain, which a controller has from its robot driver
/// (base_link is the DH base turned by π about z).
fn ur3_tool_position(q: &[f32]) -> [f32; 3] {
    const D: [f64; 6] = [0.1519, 0.0, 0.0, 0.11235, 0.08535, 0.0819];
    const A: [f64; 6] = [0.0, -0.24365, -0.21325, 0.0, 0.0, 0.0];
    const H: f64 = std::f64::consts::FRAC_PI_2;
    const ALPHA: [f64; 6] = [H, 0.0, 0.0, H, -H, 0.0];
    let mut t = [[0.0f64; 4]; 4];
    for (i, row) in t.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for i in 0..6 {
        let (st, ct) = (q[i] as f64).sin_cos();
        let (sa, ca) = ALPHA[i].sin_cos();
        let m = [
            [ct, -st * ca, st * sa, A[i] * ct],
            [st, ct * ca, -ct * sa, A[i] * st],
            [0.0, sa, ca, D[i]],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let mut n = [[0.0f64; 4]; 4];
        for r in 0..4 {
            for c in 0..4 {
                n[r][c] = (0..4).map(|k| t[r][k] * m[k][c]).sum();
            }
        }
        t = n;
    }
    [-t[0][3] as f32, -t[1][3] as f32, t[2][3] as f32]
}

fn parse(s: &str) -> anyhow::Result<Vec<f32>> {
    s.split(',')
        .map(|x| {
            x.trim()
                .parse::<f32>()
                .with_context(|| format!("{x:?} is not a number"))
        })
        .collect()
}

fn main() -> anyhow::Result<()> {
    let all: Vec<String> = std::env::args().skip(1).collect();
    if all.iter().any(|s| s == "-h" || s == "--help") {
        println!("{USAGE}");
        return Ok(());
    }
    if let Some(opt) = all.iter().find(|s| s.starts_with("--")) {
        bail!("unknown option {opt}\n\n{USAGE}");
    }
    let with_box = all.iter().any(|s| s == "box");
    let a: Vec<String> = all.into_iter().filter(|s| s != "box").collect();
    let prefix = a.first().cloned().unwrap_or_else(|| "sonnplan/".into());
    let start = parse(a.get(1).map(String::as_str).unwrap_or(DEFAULT_START))?;
    let goal = parse(a.get(2).map(String::as_str).unwrap_or(DEFAULT_GOAL))?;
    let max_step: f32 = a.get(3).map(|s| s.parse()).transpose()?.unwrap_or(0.5);
    if with_box && start.len() != 6 {
        bail!("`box` needs a 6-joint UR3 start and goal");
    }

    let opts = ClientOptions {
        prefix,
        wait: ClientWait::Event,
        ..ClientOptions::default()
    };
    let mut client = Client::connect_wait(opts, Duration::from_secs(5))
        .context("connecting to the planning service")?;
    let mut obstacles = Vec::new();
    if with_box {
        let mid: Vec<f32> = start
            .iter()
            .zip(&goal)
            .map(|(a, b)| 0.5 * (a + b))
            .collect();
        let c = ur3_tool_position(&mid);
        println!("box at ({}, {}, {}), half extents 0.03 m", c[0], c[1], c[2]);
        obstacles.push(Obstacle::new_box(c, [0.03; 3], [0.0; 4]));
    }
    let req = PlanRequest::new(client.next_id(), &start, &goal, DEFAULT_DEADLINE_US)
        .with_obstacles(&obstacles);
    let (r, searches, excluded): (PlanOutcome, u32, u32) =
        client.request_with(&req, Duration::from_secs(2), |r| {
            (outcome_of(r), r.searches, r.excluded_edges)
        })?;
    println!(
        "status {} ({} waypoints, graph version {}, {} ns, {} searches, {} edges excluded)",
        r.status,
        r.waypoints.len(),
        r.graph_version,
        r.compute_ns,
        searches,
        excluded
    );
    if r.status != Status::Ok {
        bail!("no path: {} ({})", r.status, Detail::name_of(r.detail));
    }
    // Validate before moving anything.
    let dof = start.len();
    if r.waypoints.len() < 2
        || r.waypoints
            .iter()
            .any(|q| q.len() != dof || q.iter().any(|x| !x.is_finite()))
    {
        bail!("malformed path");
    }
    if r.waypoints[0] != start || *r.waypoints.last().unwrap() != goal {
        bail!("path does not run from start to goal");
    }
    for (k, w) in r.waypoints.windows(2).enumerate() {
        let step = w[0]
            .iter()
            .zip(&w[1])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        if step > max_step {
            bail!("jump of {step:.3} rad between waypoints {k} and {}", k + 1);
        }
    }
    // Exact (shortest round-trip) values: what the service sent.
    for q in &r.waypoints {
        println!(
            "{}",
            q.iter()
                .map(|x| format!("{x}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    println!("path valid");
    let limit = |i: usize, ur3: &[f32; 6]| -> anyhow::Result<Option<Vec<f32>>> {
        Ok(match a.get(i) {
            Some(s) => {
                let v = parse(s)?;
                Some(if v.len() == 1 { vec![v[0]; dof] } else { v })
            }
            None => (dof == ur3.len()).then(|| ur3.to_vec()),
        })
    };
    let limits = match (limit(4, &UR3_VELOCITY)?, limit(5, &UR3_ACCELERATION)?) {
        (Some(v), Some(acc)) if v.len() == dof && acc.len() == dof => Some((v, acc)),
        (None, _) | (_, None) => None,
        _ => {
            bail!("give one velocity and one acceleration limit per joint ({dof}), or one for all")
        }
    };
    execute_timed(&mut client, &start, &goal, &obstacles, limits.as_ref())
}

/// Asks for the motion smoothed and timed, then runs it at [`RATE_HZ`] as a
/// controller would, checking each sample against the limits (if known).
fn execute_timed(
    client: &mut Client,
    start: &[f32],
    goal: &[f32],
    obstacles: &[Obstacle],
    limits: Option<&(Vec<f32>, Vec<f32>)>,
) -> anyhow::Result<()> {
    let mut req = PlanRequest::new(client.next_id(), start, goal, DEFAULT_DEADLINE_US)
        .with_obstacles(obstacles);
    req.flags |= FLAG_SMOOTH | FLAG_TIMED;
    let r: Box<PlanResponse> =
        client.request_with(&req, Duration::from_secs(2), |r| Box::new(*r))?;
    if r.status() == Status::InvalidRequest && r.detail == Detail::FlagCombination as u32 {
        println!("this service does not time paths for this graph; not executed");
        return Ok(());
    }
    let tr = Trajectory::from_response(&r).with_context(|| {
        format!(
            "smoothed, timed request answered {} ({})",
            r.status(),
            Detail::name_of(r.detail)
        )
    })?;
    println!(
        "smoothed: {} waypoints (from {}, smoothing {}), {:.3} rad, {:.3} s",
        r.n_waypoints,
        r.raw_waypoints,
        if r.done_flags & FLAG_SMOOTH != 0 {
            "finished"
        } else {
            "cut by the deadline"
        },
        r.path_length,
        tr.duration()
    );
    let dof = tr.dof();
    let dt = 1.0 / RATE_HZ;
    let steps = (tr.duration() / dt).ceil() as usize;
    let (mut peak_v, mut peak_a) = (0.0f64, 0.0f64);
    for k in 0..=steps {
        let t = (k as f64 * dt).min(tr.duration());
        let s = tr.sample(t);
        if let Some((v, acc)) = limits {
            for j in 0..dof {
                // The service rounds times up, so a sample may touch a limit, not pass it.
                let (vl, al) = (v[j] as f64 * (1.0 + 1e-6), acc[j] as f64 * (1.0 + 1e-6));
                if s.qd[j].abs() > vl || s.qdd[j].abs() > al {
                    bail!(
                        "t = {t:.3} s, joint {j}: velocity {:.4} rad/s (limit {vl}), acceleration {:.4} rad/s² (limit {al})",
                        s.qd[j],
                        s.qdd[j]
                    );
                }
                peak_v = peak_v.max(s.qd[j].abs() / v[j] as f64);
                peak_a = peak_a.max(s.qdd[j].abs() / acc[j] as f64);
            }
        }
        // Here a real controller sends s.q (and s.qd as feed-forward) to the drives.
    }
    let end = tr.sample(tr.duration());
    if (0..dof).any(|j| (end.q[j] - goal[j] as f64).abs() > 1e-6) {
        bail!("the timed trajectory does not end at the goal");
    }
    match limits {
        Some(_) => println!(
            "executed {} samples at {RATE_HZ} Hz: peak {:.0} % of the velocity limit, {:.0} % of the acceleration limit; trajectory valid",
            steps + 1,
            peak_v * 100.0,
            peak_a * 100.0
        ),
        None => println!(
            "executed {} samples at {RATE_HZ} Hz (no limits known for {dof} joints; pass MAX_VEL and MAX_ACC to check them)",
            steps + 1
        ),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn dh_tool_position_matches_the_planners_urdf_kinematics() {
        let robot = sonnplan::robot::Robot::ur3();
        for q in [
            [0.0f32; 6],
            [0.3, -1.2, 0.9, -0.4, 1.1, 0.2],
            [-2.0, -0.5, 2.1, 1.0, -1.3, 3.0],
        ] {
            let p = super::ur3_tool_position(&q);
            let qd: Vec<f64> = q.iter().map(|&v| v as f64).collect();
            let t = robot.tool_pose(&qd).translation.vector;
            for (a, b) in p.iter().zip([t.x, t.y, t.z]) {
                assert!((*a as f64 - b).abs() < 1e-5, "{p:?} vs {t:?}");
            }
        }
    }
}

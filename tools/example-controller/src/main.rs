//! The smallest real controller: connect to the planning service, ask for a
//! path, receive it, validate it (finite, right dof, starts at start, ends at
//! goal, no joint jump above a bound), print it. Then ask for the same motion
//! smoothed and timed, and execute it: sample it at 500 Hz with
//! `sonnplan_ipc::trajectory` and check every sample against the joint limits.
//!
//! usage: example-controller [PREFIX] [START,CSV] [GOAL,CSV] [MAX_STEP_RAD] [MAX_VEL,CSV] [MAX_ACC,CSV]
//!
//! The limits default to the UR3's (URDF velocities, `configs/robot.toml`
//! accelerations) for 6 joints; one value stands for every joint.

use std::time::Duration;

use anyhow::{bail, Context};
use sonnplan_ipc::trajectory::Trajectory;
use sonnplan_ipc::{
    Client, ClientOptions, ClientWait, Detail, PlanRequest, PlanResponse, Status, FLAG_SMOOTH,
    FLAG_TIMED,
};

/// UR3 joint velocity limits (rad/s), from its URDF.
const UR3_VELOCITY: [f32; 6] = [2.16, 2.16, 3.15, 3.2, 3.2, 3.2];
/// UR3 joint acceleration limits (rad/s²), from `configs/robot.toml` `[dynamics]`.
const UR3_ACCELERATION: [f32; 6] = [5.0; 6];
/// Control rate of the execution loop.
const RATE_HZ: f64 = 500.0;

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
    let a: Vec<String> = std::env::args().skip(1).collect();
    let prefix = a.first().cloned().unwrap_or_else(|| "sonnplan/".into());
    let start = parse(a.get(1).map(String::as_str).unwrap_or("0,0,0,0,0,0"))?;
    let goal = parse(
        a.get(2)
            .map(String::as_str)
            .unwrap_or("0.1,0.1,0.1,0.1,0.1,0.1"),
    )?;
    let max_step: f32 = a.get(3).map(|s| s.parse()).transpose()?.unwrap_or(0.5);

    let opts = ClientOptions {
        prefix,
        wait: ClientWait::Event,
        ..ClientOptions::default()
    };
    let mut client = Client::connect_wait(opts, Duration::from_secs(5))
        .context("connecting to the planning service")?;
    let r = client.plan(&start, &goal, 50_000, Duration::from_secs(2))?;
    println!(
        "status {} ({} waypoints, graph {:#x}, {} ns)",
        r.status,
        r.waypoints.len(),
        r.graph_version,
        r.compute_ns
    );
    if r.status != Status::Ok {
        bail!("no path: {} (detail {})", r.status, r.detail);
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
    for q in &r.waypoints {
        println!(
            "{}",
            q.iter()
                .map(|x| format!("{x:.4}"))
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
    execute_timed(&mut client, &start, &goal, limits.as_ref())
}

/// Asks for the motion smoothed and timed, then runs it at [`RATE_HZ`] as a
/// controller would, checking each sample against the limits (if known).
fn execute_timed(
    client: &mut Client,
    start: &[f32],
    goal: &[f32],
    limits: Option<&(Vec<f32>, Vec<f32>)>,
) -> anyhow::Result<()> {
    let mut req = PlanRequest::new(client.next_id(), start, goal, 50_000);
    req.flags = FLAG_SMOOTH | FLAG_TIMED;
    let r: Box<PlanResponse> =
        client.request_with(&req, Duration::from_secs(2), |r| Box::new(*r))?;
    if r.status() == Status::InvalidRequest && r.detail == Detail::FlagCombination as u32 {
        println!("this service does not time paths for this graph; not executed");
        return Ok(());
    }
    let tr = Trajectory::from_response(&r).with_context(|| {
        format!(
            "smoothed, timed request answered {} (detail {})",
            r.status(),
            r.detail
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

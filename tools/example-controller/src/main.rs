//! The smallest real controller: connect to the planning service, ask for a
//! path, receive it, validate it (finite, right dof, starts at start, ends at
//! goal, no joint jump above a bound), print it.
//!
//! usage: example-controller [PREFIX] [START,CSV] [GOAL,CSV] [MAX_STEP_RAD]

use std::time::Duration;

use anyhow::{bail, Context};
use sonnplan_ipc::{Client, ClientOptions, ClientWait, Status};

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
    Ok(())
}

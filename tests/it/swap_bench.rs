//! Hot-swap figures (run on purpose, not in CI):
//!
//! ```text
//! cargo test --release --test it swap_bench:: -- --ignored --nocapture
//! ```
//!
//! A `sonnplan serve` (spin mode) on a 6-dof UR3 graph of N neurons, a latency
//! client at a fixed rate, and 30 swaps announced by this process (the
//! trainer). Per swap: the request loop's pause on the swap itself and the
//! service-clock time from the notice's send to the swap, both as the service
//! reports them. N from `SONNPLAN_SWAP_BENCH_N` (default 10000).

use std::process::Stdio;
use std::time::{Duration, Instant};

use crate::support::*;
use sonnplan::client::bench::synthetic_graph;
use sonnplan::client::publish::{place_file, Announcer, Outcome};
use sonnplan::graph::file::{GraphMeta, PublishOptions};
use sonnplan::plan::export::{write_graph, WriteOptions};
use sonnplan::robot::Robot;
use sonnplan_ipc::ClientWait;

fn pct(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() as f64 * q).ceil() as usize).clamp(1, v.len()) - 1]
}

#[test]
#[ignore = "measurement; run with --release --ignored --nocapture"]
fn swap_pause_and_publish_to_active() {
    let n: usize = std::env::var("SONNPLAN_SWAP_BENCH_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000);
    let swaps = 30u64;
    let dir = tempfile::tempdir().unwrap();
    let graphs = dir.path().join("graphs");
    std::fs::create_dir(&graphs).unwrap();
    let robot = Robot::ur3();
    // Two graph contents, published alternately under new version names.
    let t0 = Instant::now();
    let src: Vec<_> = (0..2u64)
        .map(|k| {
            let g = synthetic_graph(n, 6, 6, -1.0, 1.0, 7 + k);
            let p = dir.path().join(format!("src{k}.sonn"));
            let meta = GraphMeta {
                model_kind: "synthetic".into(),
                graph_version: 1,
                ..Default::default()
            };
            write_graph(&p, &g, &meta, &robot, &WriteOptions::default()).unwrap();
            p
        })
        .collect();
    let size = std::fs::metadata(&src[0]).unwrap().len();
    println!(
        "graphs: {n} neurons, 6 dof, {size} bytes each (built in {:.1} s)",
        t0.elapsed().as_secs_f64()
    );
    place_file(
        &src[0],
        &graphs,
        Some(1),
        0,
        false,
        &PublishOptions::default(),
    )
    .unwrap();
    let cfg = dir.path().join("service.toml");
    std::fs::write(&cfg, "scene = \"none\"\n").unwrap();
    let prefix = unique_prefix("swapbench");
    let _srv = serve_graph_dir(&prefix, "spin", Some(&cfg), &graphs);
    let mut c = connect(&prefix, ClientWait::Spin);
    let pairs = dir.path().join("pairs.txt");
    std::fs::write(
        &pairs,
        "0.1 0.1 0.1 0.1 0.1 0.1 -0.2 0.3 0.1 0.0 0.2 -0.1\n",
    )
    .unwrap();
    let client = Proc(
        sonnplan()
            .args([
                "bench",
                "--json",
                "--wait",
                "spin",
                "--rate",
                "5000",
                "--requests",
                "1000000000",
            ])
            .args(["--deadline-us", "1000000", "--timeout-ms", "5000"])
            .arg("--pairs")
            .arg(&pairs)
            .args(["--prefix", &prefix])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    wait_status(&mut c, Duration::from_secs(20), "load", |s| {
        s.requests > 1000
    });
    let mut ann = Announcer::new(&prefix, None).unwrap();
    let (mut pause, mut p2a, mut seen) = (Vec::new(), Vec::new(), Vec::new());
    for v in 2..2 + swaps {
        let placed = place_file(
            &src[(v % 2) as usize],
            &graphs,
            Some(v),
            0,
            false,
            &PublishOptions::default(),
        )
        .unwrap();
        let sent = ann.announce(&placed).unwrap();
        match ann.wait_outcome(&placed, sent, Duration::from_secs(30)) {
            Outcome::Active {
                observed_ms,
                swap_pause_us,
                service_publish_to_active_us,
                ..
            } => {
                pause.push(swap_pause_us);
                p2a.push(service_publish_to_active_us / 1e3);
                seen.push(observed_ms);
            }
            o => panic!("v{v}: {o:?}"),
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let st = c.status(Duration::from_secs(5)).unwrap();
    drop(client);
    let ok = st.statuses[0];
    println!(
        "{swaps} swaps under a 5 kHz client; {} requests answered, {} OK",
        st.requests, ok
    );
    println!(
        "swap pause (request loop): p50 {:.2} µs, p90 {:.2} µs, max {:.2} µs",
        pct(&mut pause, 0.5),
        pct(&mut pause, 0.9),
        pct(&mut pause, 1.0)
    );
    println!(
        "publish → active (service clock, includes validation and planner build): p50 {:.2} ms, p90 {:.2} ms, max {:.2} ms",
        pct(&mut p2a, 0.5),
        pct(&mut p2a, 0.9),
        pct(&mut p2a, 1.0)
    );
    println!(
        "publish → status shows it (publisher clock): p50 {:.2} ms, max {:.2} ms",
        pct(&mut seen, 0.5),
        pct(&mut seen, 1.0)
    );
    assert_eq!(st.swap.active_version, 1 + swaps);
}

//! `sonnplan serve` + `sonnplan bench` / `sonnplan status` as real processes.

use crate::support::*;

fn run_json(args: &[&str]) -> serde_json::Value {
    let out = sonnplan().args(args).output().expect("run sonnplan");
    assert!(
        out.status.success(),
        "sonnplan {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = s.lines().collect();
    assert_eq!(lines.len(), 1, "exactly one JSON object: {s}");
    serde_json::from_str(lines[0]).unwrap()
}

fn check_report(j: &serde_json::Value, n: u64) {
    assert_eq!(j["requests"], n);
    assert_eq!(j["errors"], 0);
    let sum: u64 = j["statuses"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(sum, n);
    for k in ["round_trip_us", "server_compute_us"] {
        let qs = ["p50", "p90", "p99", "p999", "p9999", "max"];
        let v: Vec<f64> = qs.iter().map(|q| j[k][q].as_f64().unwrap()).collect();
        assert!(
            v.iter().all(|x| x.is_finite() && *x >= 0.0),
            "{k}: {}",
            j[k]
        );
        if k == "round_trip_us" {
            assert!(v[0] > 0.0, "{k}: {}", j[k]);
        }
        assert!(
            v.windows(2).all(|w| w[0] <= w[1]),
            "{k} not ordered: {}",
            j[k]
        );
    }
    // Each round trip holds its request's compute, so every quantile of the
    // round trips is at least the same quantile of the computes.
    for q in ["p50", "p90", "p99", "p999", "p9999", "max"] {
        let (rt, cp) = (
            j["round_trip_us"][q].as_f64().unwrap(),
            j["server_compute_us"][q].as_f64().unwrap(),
        );
        assert!(rt + 1e-3 >= cp, "{q}: round trip {rt} µs < compute {cp} µs");
    }
    // A path has its start and goal at least.
    let w = &j["waypoints"];
    if j["statuses"]["OK"].as_u64().unwrap_or(0) > 0 {
        let (p50, p99, max) = (
            w["p50"].as_u64().unwrap(),
            w["p99"].as_u64().unwrap(),
            w["max"].as_u64().unwrap(),
        );
        assert!(2 <= p50 && p50 <= p99 && p99 <= max, "waypoints {w}");
    }
}

#[test]
fn bench_against_a_running_service() {
    let dir = tempfile::tempdir().unwrap();
    let (gp, cp) = write_inputs(dir.path(), &status_graph(), STATUS_CONFIG);
    let prefix = unique_prefix("bench");
    let _srv = serve(&prefix, Some(&gp), Some(&cp), "spin");
    drop(connect(&prefix, sonnplan_ipc::ClientWait::Spin));

    // No pairs given: drawn from the graph the service reports it serves.
    let j = run_json(&["bench", "--json", "--requests", "500", "--prefix", &prefix]);
    check_report(&j, 500);
    assert!(j["statuses"]["OK"].as_u64().unwrap() > 0, "{j}");

    // Fixed rate, event-waiting client, pairs file.
    let pairs = dir.path().join("pairs.txt");
    std::fs::write(&pairs, "# start goal\n0.001 0 0.5 0\n3.0,3.0,3.5,3.5\n").unwrap();
    let j = run_json(&[
        "bench",
        "--json",
        "--requests",
        "200",
        "--rate",
        "2000",
        "--wait",
        "event",
        "--prefix",
        &prefix,
        "--pairs",
        pairs.to_str().unwrap(),
    ]);
    check_report(&j, 200);
    assert_eq!(j["statuses"]["OK"], 200);

    // Trajectory CSV: first sample of one to the last of the next.
    let csv = dir.path().join("traj.csv");
    std::fs::write(
        &csv,
        // The same two pairs as the pairs file above, as trajectories.
        "trajectory,step,q0,q1\n0,0,0.001,0\n0,1,0.2,0\n1,0,3.0,3.0\n1,1,0.5,0\n2,0,3.3,3.3\n2,1,3.5,3.5\n",
    )
    .unwrap();
    let j = run_json(&[
        "bench",
        "--json",
        "--requests",
        "20",
        "--prefix",
        &prefix,
        "--data",
        csv.to_str().unwrap(),
    ]);
    check_report(&j, 20);
    assert_eq!(j["statuses"]["OK"], 20, "{j}");

    // In process, same planner, no IPC.
    let j = run_json(&[
        "bench",
        "--json",
        "--in-process",
        "--requests",
        "300",
        "--graph",
        gp.to_str().unwrap(),
        "--config",
        cp.to_str().unwrap(),
    ]);
    check_report(&j, 300);
    // Each request planned 3 times, the least compute kept: still one
    // answer per request.
    let j = run_json(&[
        "bench",
        "--json",
        "--in-process",
        "--best-of",
        "3",
        "--requests",
        "50",
        "--graph",
        gp.to_str().unwrap(),
        "--config",
        cp.to_str().unwrap(),
    ]);
    check_report(&j, 50);

    let s = run_json(&["status", "--json", "--prefix", &prefix]);
    assert_eq!(s["ready"], true);
    assert_eq!(s["wait_mode"], "spin");
    assert_eq!(s["requests"], 720);
    assert!(s["graph_path"].as_str().unwrap().ends_with("graph.json"));
}

//! Soak: graphs published while several clients load the service (plain,
//! smoothed, with request obstacles, smoothed and timed with obstacles).
//! Asserts that no request is lost, that the service's resident memory stays
//! flat, and that every publish's claim is the service's active graph.
//!
//! The suite runs a short form (≈ 12 s). The long form is the same test with
//! its environment set (docs/hot-swap.md, "Soak"):
//! `SONNPLAN_SOAK_SECONDS` (run time), `SONNPLAN_SOAK_CLIENTS` (clients),
//! `SONNPLAN_SOAK_PUBLISH_MS` (period between publishes),
//! `SONNPLAN_SOAK_RATE` (requests per second per client).

use std::io::Write as _;
use std::time::{Duration, Instant};

use crate::support::*;
use sonnplan_ipc::ClientWait;

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Resident memory of `pid` (kB, `VmRSS`).
fn rss_kb(pid: u32) -> u64 {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    s.lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap()
}

#[test]
fn publishes_under_mixed_load_lose_nothing_and_every_claim_holds() {
    let seconds = env_u64("SONNPLAN_SOAK_SECONDS", 12);
    let clients = env_u64("SONNPLAN_SOAK_CLIENTS", 4) as usize;
    let period = Duration::from_millis(env_u64("SONNPLAN_SOAK_PUBLISH_MS", 1000));
    let rate = env_u64("SONNPLAN_SOAK_RATE", 300);

    let dir = tempfile::tempdir().unwrap();
    let graphs = dir.path().join("graphs");
    std::fs::create_dir(&graphs).unwrap();
    // Two UR3 graphs of different sizes, published in turn.
    let sources = [dir.path().join("a.sonn"), dir.path().join("b.sonn")];
    let g = write_sonn(&sources[0], 300);
    write_sonn(&sources[1], 360);
    // Pairs between neurons of the smaller graph (both graphs hold them).
    let pairs = dir.path().join("pairs.txt");
    let mut f = std::fs::File::create(&pairs).unwrap();
    let w = g.weights();
    for k in 0..40 {
        let (a, b) = ((k * 7) % 300, (k * 13 + 150) % 300);
        let row = |i: usize| {
            w[i * 6..i * 6 + 6]
                .iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
        };
        writeln!(f, "{} {}", row(a).join(" "), row(b).join(" ")).unwrap();
    }
    drop(f);
    let prefix = unique_prefix("soak");
    let gd = graphs.to_str().unwrap().to_string();
    let (ok, j, err) = publish_json(&prefix, &gd, &sources[0], &["--wait-ms", "100"]);
    assert!(!ok && j["result"]["outcome"] == "no_service", "{j} {err}");
    let srv = serve_graph_dir(&prefix, "spin", None, &graphs);
    let mut c = connect(&prefix, ClientWait::Spin);
    wait_status(&mut c, Duration::from_secs(30), "ready", |s| s.ready == 1);

    let mixes: [&[&str]; 4] = [
        &[],
        &["--smooth"],
        &["--obstacles", "2"],
        &["--smooth", "--timed", "--obstacles", "1"],
    ];
    let requests = seconds * rate;
    let load: Vec<Proc> = (0..clients)
        .map(|i| {
            let mut extra = vec!["--timeout-ms", "10000"];
            extra.extend_from_slice(mixes[i % mixes.len()]);
            load_client(&prefix, &pairs, requests, rate as u32, &extra)
        })
        .collect();
    wait_status(&mut c, Duration::from_secs(30), "clients sending", |s| {
        s.requests > 100
    });

    // Warm-up publishes (first swaps allocate once), then the baseline.
    let mut claims = 0u64;
    let mut publish_and_check = |c: &mut sonnplan_ipc::Client, n: usize| {
        let (ok, j, err) = publish_json(&prefix, &gd, &sources[n % 2], &[]);
        assert!(ok, "publish {n}: {j} {err}");
        assert_eq!(j["result"]["outcome"], "active", "{j}");
        // The claim against the service's own status, asked afterwards.
        let st = c.status(Duration::from_secs(5)).unwrap().swap;
        assert_eq!(st.active_version, j["published"]["version"], "{j}");
        assert_eq!(st.active_path(), j["published"]["path"], "{j}");
        assert_eq!(st.active_path(), j["result"]["active_path"], "{j}");
        assert_eq!(
            format!("{:08x}", st.active_checksum),
            j["result"]["active_checksum"],
            "{j}"
        );
        claims += 1;
    };
    for n in 0..3 {
        publish_and_check(&mut c, n);
    }
    let rss0 = rss_kb(srv.pid());
    let t0 = Instant::now();
    let mut n = 3;
    while t0.elapsed() < Duration::from_secs(seconds.saturating_sub(4).max(1)) {
        let next = Instant::now() + period;
        publish_and_check(&mut c, n);
        n += 1;
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
    let rss1 = rss_kb(srv.pid());
    let st = c.status(Duration::from_secs(5)).unwrap();
    println!(
        "soak: {n} publishes, {} swaps, {} requests served; VmRSS {rss0} → {rss1} kB",
        st.swap.swaps, st.requests
    );
    assert_eq!(claims, n as u64);
    assert!(st.swap.swaps >= claims, "{:?}", st.swap);
    assert_eq!(st.swap.refusals, 0, "{}", st.swap.reason());
    assert!(
        rss1 <= rss0 + 1024,
        "resident memory grew by {} kB over {n} publishes",
        rss1 as i64 - rss0 as i64
    );
    for (i, p) in load.into_iter().enumerate() {
        let j = finish_json(p, Duration::from_secs(seconds + 120));
        assert_eq!(j["requests"], requests, "client {i}: {j}");
        assert_eq!(j["errors"], 0, "client {i} lost requests: {j}");
        assert_eq!(j["graph_version_regressions"], 0, "client {i}: {j}");
        let served: u64 = j["statuses"]
            .as_object()
            .unwrap()
            .values()
            .map(|v| v.as_u64().unwrap())
            .sum();
        assert_eq!(served, requests, "client {i}: {j}");
        assert!(
            j["graph_versions_seen"].as_array().unwrap().len() > 1,
            "client {i} saw no swap: {j}"
        );
    }
}

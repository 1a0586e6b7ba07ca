//! Hot swap under load, real processes: `sonnplan serve`, a latency client
//! (`sonnplan bench`) sending continuously, and a trainer writing new graph
//! versions and announcing them with `sonnplan publish`. Zero lost or failed
//! requests, monotone versions per client, a corrupted file refused mid-load.

mod swap_common;

use std::process::Stdio;
use std::time::{Duration, Instant};

use sonnplan_ipc::{ClientWait, RefusalCode, Status};
use swap_common::*;

const T: Duration = Duration::from_secs(30);

#[test]
fn ten_plus_swaps_under_load_lose_no_request() {
    let s = setup();
    write_version(&s.graphs, &chain_graph(100, 0), 1);
    let prefix = unique_prefix("load");
    let _srv = serve(&prefix, &s, "spin");
    let mut c = connect(&prefix, ClientWait::Spin);
    let pairs = pairs_file(s.dir.path());
    let requests = 24_000u64;
    let client = Proc(
        sonnplan()
            .args(["bench", "--json", "--wait", "spin", "--timeout-ms", "5000"])
            .args(["--deadline-us", "1000000"])
            .args(["--rate", "3000", "--requests", &requests.to_string()])
            .arg("--pairs")
            .arg(&pairs)
            .args(["--prefix", &prefix])
            .env("RUST_LOG", "warn")
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap(),
    );
    wait_status(&mut c, T, "the client sending", |st| st.requests > 200);

    let gd = s.graphs.display().to_string();
    let mut observed_ms = Vec::new();
    let mut service_us = Vec::new();
    let mut published = Vec::new();
    let t_pub = Instant::now();
    for v in 2..=14u64 {
        if v == 8 {
            // A corrupted file mid-load: one payload byte flipped after writing.
            let p = write_version(&s.graphs, &chain_graph(100, v as usize), v);
            let mut b = std::fs::read(&p).unwrap();
            let k = b.len() / 2;
            b[k] ^= 0x5a;
            std::fs::write(&p, &b).unwrap();
            let (ok, out, _) = run(
                &[
                    "publish",
                    p.to_str().unwrap(),
                    "--unchecked",
                    "--json",
                    "--prefix",
                    &prefix,
                    "--graph-dir",
                    &gd,
                ],
                T,
            );
            assert!(!ok, "corrupt file accepted: {out}");
            let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
            assert_eq!(j["result"]["outcome"], "refused", "{j}");
            assert_eq!(j["result"]["code"], RefusalCode::Invalid.name(), "{j}");
            let st = c.status(T).unwrap();
            assert_eq!(st.swap.last_refusal_version, 8);
            assert!(
                st.swap.reason().contains("checksum"),
                "{}",
                st.swap.reason()
            );
            assert_eq!(st.swap.active_version, 7, "the old graph keeps serving");
            println!("v8 (corrupt) refused: {}", st.swap.reason());
            continue;
        }
        let p = write_version(&s.graphs, &chain_graph(100, v as usize), v);
        let (ok, out, err) = run(
            &[
                "publish",
                p.to_str().unwrap(),
                "--json",
                "--prefix",
                &prefix,
                "--graph-dir",
                &gd,
            ],
            T,
        );
        assert!(ok, "publish v{v} failed: {out} {err}");
        let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        assert_eq!(j["result"]["outcome"], "active", "{j}");
        assert_eq!(j["published"]["copied"], false, "already in place: {j}");
        observed_ms.push(j["result"]["observed_ms"].as_f64().unwrap());
        service_us.push(
            j["result"]["service_publish_to_active_us"]
                .as_f64()
                .unwrap(),
        );
        published.push(v);
        // Let the client see this version before the next one.
        std::thread::sleep(Duration::from_millis(30));
    }
    let publish_secs = t_pub.elapsed().as_secs_f64();
    let st = c.status(T).unwrap();
    assert_eq!(st.swap.active_version, 14);
    assert_eq!(st.swap.swaps, 12);
    assert_eq!(st.swap.refusals, 1);

    let out = wait_child(client, Duration::from_secs(60));
    let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(j["requests"], requests, "{j}");
    assert_eq!(j["errors"], 0, "lost requests: {j}");
    assert_eq!(j["statuses"]["OK"], requests, "failed requests: {j}");
    assert_eq!(j["graph_version_regressions"], 0, "{j}");
    let seen: Vec<u64> = j["graph_versions_seen"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert!(seen.windows(2).all(|w| w[0] < w[1]), "monotone: {seen:?}");
    assert!(
        !seen.contains(&8),
        "the refused version never answered: {seen:?}"
    );
    assert!(seen.len() >= 11, "the client saw ≥ 10 swaps: {seen:?}");
    let sorted = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v
    };
    let o = sorted(observed_ms);
    let sv = sorted(service_us);
    println!(
        "swaps under load: {} published in {publish_secs:.1} s, client saw {seen:?}",
        published.len()
    );
    println!(
        "largest round trip at a swap (client): {:.1} µs; round trip p50 {} µs, p99.9 {} µs, max {} µs",
        j["max_round_trip_at_swap_us"].as_f64().unwrap(),
        j["round_trip_us"]["p50"],
        j["round_trip_us"]["p999"],
        j["round_trip_us"]["max"]
    );
    println!(
        "swap pause in the request loop: last {:.2} µs, max {:.2} µs",
        st.swap.last_swap_pause_ns as f64 / 1e3,
        st.swap.max_swap_pause_ns as f64 / 1e3
    );
    println!(
        "publish → active (service clock): min {:.0} µs, median {:.0} µs, max {:.0} µs; publisher saw it in median {:.1} ms",
        sv[0],
        sv[sv.len() / 2],
        sv[sv.len() - 1],
        o[o.len() / 2]
    );
    assert_eq!(st.statuses[Status::Ok as usize], st.requests);
}

/// Waits for a child's exit (bounded), returns its stdout.
fn wait_child(mut p: Proc, limit: Duration) -> String {
    let t0 = Instant::now();
    loop {
        if p.0.try_wait().unwrap().is_some() {
            break;
        }
        assert!(t0.elapsed() < limit, "client ran over {limit:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut out = String::new();
    use std::io::Read;
    p.0.stdout.take().unwrap().read_to_string(&mut out).unwrap();
    out
}

//! Hot swap under load, real processes: `sonnplan serve`, a latency client
//! (`sonnplan bench`) sending continuously, and a trainer writing new graph
//! versions and announcing them with `sonnplan publish`. Zero lost or failed
//! requests, monotone versions per client, a corrupted file refused mid-load.

use std::time::{Duration, Instant};

use crate::support::*;
use sonnplan_ipc::{RefusalCode, Status};

const T: Duration = Duration::from_secs(30);

/// A load client's report: every one of `requests` answered `OK`, versions
/// never going back; the versions it saw.
fn all_answered(j: &serde_json::Value, requests: u64) -> Vec<u64> {
    assert_eq!(j["requests"], requests, "{j}");
    assert_eq!(j["errors"], 0, "lost requests: {j}");
    assert_eq!(j["statuses"]["OK"], requests, "failed requests: {j}");
    assert_eq!(j["graph_version_regressions"], 0, "{j}");
    versions_seen(j)
}

#[test]
fn ten_plus_swaps_under_load_lose_no_request() {
    let (s, prefix, _srv, mut c) = serve_chain("load", 1, "spin");
    let pairs = pairs_file(s.dir.path());
    let requests = 24_000u64;
    let client = load_client(&prefix, &pairs, requests, 3000, &["--timeout-ms", "5000"]);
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
            let (ok, out, _) = publish(&prefix, &gd, &p, &["--unchecked"], T);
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
        let (ok, out, err) = publish(&prefix, &gd, &p, &[], T);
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

    let j = finish_json(client, Duration::from_secs(60));
    let seen = all_answered(&j, requests);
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

/// Every hostile file and process of the trust boundary, one after the
/// other, while a latency client sends at 3 kHz: a FIFO, a 10 GiB sparse
/// file, a file quoting a secret, a symbolic link out of the graph directory,
/// a group-writable file, a second server on the prefix, a repeated notice,
/// versions at and above the maximum. Each is refused with its reason, the
/// service keeps serving, and not one request fails.
#[test]
fn hostile_files_and_processes_under_load_lose_no_request() {
    use sonnplan_ipc::swap::MAX_GRAPH_VERSION;
    use std::os::unix::fs::PermissionsExt as _;
    let (s, prefix, srv, mut c) = serve_chain("hostile", 1, "spin");
    let pairs = pairs_file(s.dir.path());
    // Clients of 2 s at 3 kHz, one after another, for as long as the sequence takes.
    let load = Load::start(&prefix, &pairs, 6000, 3000, &["--timeout-ms", "5000"]);
    wait_status(&mut c, T, "the client sending", |st| st.requests > 200);
    let gd = s.graphs.display().to_string();
    let refused =
        |c: &mut sonnplan_ipc::Client, j: &serde_json::Value, code: RefusalCode, what: &str| {
            assert_eq!(j["result"]["outcome"], "refused", "{what}: {j}");
            assert_eq!(j["result"]["code"], code.name(), "{what}: {j}");
            let st = c.status(T).unwrap();
            assert!(st.ready == 1, "{what}: still serving");
            println!("{what}: {}", j["result"]["reason"]);
            j["result"]["reason"].as_str().unwrap().to_string()
        };

    // A FIFO: refused at once (the loader used to hang in `open`).
    let fifo = s.graphs.join("graph-v000002.sonn");
    mkfifo(&fifo);
    let (ok, j, _) = publish_json(&prefix, &gd, &fifo, &["--unchecked"]);
    assert!(!ok);
    assert!(refused(&mut c, &j, RefusalCode::Invalid, "FIFO").contains("FIFO"));

    // A 10 GiB sparse file that starts like a valid graph: refused from its
    // header and length, without reading it (bounded memory).
    let good = write_version(s.dir.path(), &chain_graph(100, 3), 3);
    let huge = s.graphs.join("graph-v000003.sonn");
    std::fs::copy(&good, &huge).unwrap();
    std::fs::File::options()
        .write(true)
        .open(&huge)
        .unwrap()
        .set_len(10 << 30)
        .unwrap();
    let (ok, j, _) = publish_json(&prefix, &gd, &huge, &["--unchecked"]);
    assert!(!ok);
    let r = refused(&mut c, &j, RefusalCode::Invalid, "10 GiB sparse file");
    assert!(r.contains("bytes"), "{r}");
    let rss = peak_rss_kb(srv.pid());
    assert!(
        rss < 512 * 1024,
        "the service's peak RSS is {rss} kB: it read the sparse file"
    );

    // A file of secret text: refused without quoting it (and not as a
    // `dof_mismatch` from a garbage header).
    let secret = s.graphs.join("graph-v000004.sonn");
    std::fs::write(&secret, "SECRET-PASSWORD=hunter2\n".repeat(20)).unwrap();
    let (ok, j, _) = publish_json(&prefix, &gd, &secret, &["--unchecked"]);
    assert!(!ok);
    let r = refused(&mut c, &j, RefusalCode::Invalid, "secret text");
    assert!(
        !r.contains("SECRET") && !r.contains("53, 45") && !r.contains("53 45"),
        "{r}"
    );
    assert!(!r.to_lowercase().contains("[53"), "{r}");

    // A symbolic link out of the graph directory: never followed.
    let link = s.graphs.join("graph-v000005.sonn");
    std::os::unix::fs::symlink("/etc/passwd", &link).unwrap();
    let (ok, j, _) = publish_json(&prefix, &gd, &link, &["--unchecked"]);
    assert!(!ok);
    let r = refused(&mut c, &j, RefusalCode::BadPath, "symlink to /etc/passwd");
    assert!(!r.contains("root:"), "{r}");

    // A group-writable graph: anyone in the group could change it.
    let gw = write_version(&s.graphs, &chain_graph(100, 6), 6);
    std::fs::set_permissions(&gw, std::fs::Permissions::from_mode(0o664)).unwrap();
    let (ok, j, _) = publish_json(&prefix, &gd, &gw, &["--unchecked"]);
    assert!(!ok);
    let r = refused(&mut c, &j, RefusalCode::Invalid, "group-writable file");
    assert!(r.contains("writable by its group"), "{r}");

    // A second server on the prefix refuses to start, naming the first.
    let (ok, err) = serve_refused(&prefix, &s);
    assert!(!ok, "a second server started");
    assert!(err.contains(&format!("pid {}", srv.pid())), "{err}");

    // A valid graph still goes in; its repeat is ignored but counted.
    let v7 = write_version(&s.graphs, &chain_graph(100, 7), 7);
    let (ok, j, err) = publish_json(&prefix, &gd, &v7, &[]);
    assert!(ok, "{j} {err}");
    let before = c.status(T).unwrap().swap;
    assert_eq!(before.active_version, 7);
    let (_, j, _) = publish_json(&prefix, &gd, &v7, &["--wait-ms", "300"]);
    assert_eq!(j["result"]["outcome"], "active", "{j}");
    let after = wait_status(&mut c, T, "the repeat counted", |st| {
        st.swap.notices > before.notices
    })
    .swap;
    assert_eq!(after.notices, before.notices + 1);
    assert_eq!(after.refusals, before.refusals, "a repeat is not a refusal");

    // Versions: the maximum is accepted, above it nothing wraps.
    let max = MAX_GRAPH_VERSION.to_string();
    let (ok, j, err) = publish_json(&prefix, &gd, &good, &["--version", &max]);
    assert!(ok, "{j} {err}");
    assert_eq!(c.status(T).unwrap().swap.active_version, MAX_GRAPH_VERSION);
    let above = (MAX_GRAPH_VERSION + 1).to_string();
    let (ok, _, err) = publish_json(&prefix, &gd, &good, &["--version", &above]);
    assert!(!ok && err.contains("out of range"), "{err}");
    let (ok, _, err) = publish_json(&prefix, &gd, &good, &[]);
    assert!(
        !ok && err.contains("out of range"),
        "the next version would pass the maximum: {err}"
    );
    let (ok, _, err) = publish_json(&prefix, &gd, &good, &["--version", "18446744073709551615"]);
    assert!(!ok && err.contains("out of range"), "{err}");
    assert_eq!(c.status(T).unwrap().swap.active_version, MAX_GRAPH_VERSION);

    let reports = load.stop();
    let mut last = 0;
    for j in &reports {
        let seen = all_answered(j, 6000);
        // Versions never go back from one client to the next either.
        assert!(seen[0] >= last, "{last} then {seen:?}");
        last = *seen.last().unwrap();
    }
    assert_eq!(
        last, MAX_GRAPH_VERSION,
        "the last client saw the final graph"
    );
    println!("{} load clients ran during the sequence", reports.len());
}

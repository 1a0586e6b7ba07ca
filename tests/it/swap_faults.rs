//! Hot-swap faults between real processes: a publisher SIGKILLed mid-write
//! leaves no half file visible and the service serving; a service SIGKILLed
//! and restarted mid-load comes back on the newest valid graph and the
//! client (timeout + resend) loses nothing.

use std::process::Stdio;
use std::time::Duration;

use crate::support::*;
use sonnplan::graph::file::GraphFile;
use sonnplan::service::swap::list_versions;
use sonnplan_ipc::{ClientWait, Status};

const T: Duration = Duration::from_secs(30);

fn temps(dir: &std::path::Path) -> usize {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp."))
        .count()
}

#[test]
fn publisher_killed_mid_write_leaves_no_half_file_and_the_service_serving() {
    let s = setup();
    write_version(&s.graphs, &chain_graph(100, 0), 1);
    // A large source file (about 15 MB), so that copying it (write + fsync)
    // takes a while: mostly isolated neurons, whose hub labels are cheap to
    // build (a 40,000-neuron chain did not finish writing in 20 minutes).
    let big = write_version(s.dir.path(), &chain_graph(100, 150_000), 1);
    let big_s = big.display().to_string();
    let prefix = unique_prefix("killpub");
    let _srv = serve_dir(&prefix, &s, "spin");
    let mut c = connect(&prefix, ClientWait::Spin);
    let pairs = pairs_file(s.dir.path());
    let client = load_client(&prefix, &pairs, 16_000, 2000, &["--timeout-ms", "5000"]);
    wait_status(&mut c, T, "the client sending", |st| st.requests > 200);
    let gd = s.graphs.display().to_string();
    // Each publisher is killed once its temporary exists (it is writing) and
    // counts only if the temporary is still there after the kill (it never
    // renamed it); a publisher that finished first is retried.
    let mut mid_write = 0;
    let mut attempts = 0;
    while mid_write < 10 {
        attempts += 1;
        assert!(
            attempts <= 40,
            "only {mid_write} of {attempts} kills landed mid-write"
        );
        let p = Proc(
            sonnplan()
                .args(["publish", &big_s, "--graph-dir", &gd, "--prefix", &prefix])
                .env("RUST_LOG", "error")
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap(),
        );
        let mine = format!(".tmp.{}.", p.pid());
        let own_temp = || {
            std::fs::read_dir(&s.graphs)
                .unwrap()
                .flatten()
                .any(|e| e.file_name().to_string_lossy().contains(&mine))
        };
        let mut p = p;
        let t0 = std::time::Instant::now();
        let mut finished = false;
        while !own_temp() {
            assert!(
                t0.elapsed() < T,
                "publisher {} never wrote a temporary",
                p.pid()
            );
            if p.0.try_wait().unwrap().is_some() {
                finished = true; // done before it was seen writing: try again
                break;
            }
        }
        if finished {
            continue;
        }
        drop(p); // SIGKILL while writing
        if own_temp() {
            mid_write += 1;
        }
        // Every visible version file is complete and valid.
        for (v, path) in list_versions(&s.graphs).unwrap() {
            let f = GraphFile::open(&path)
                .unwrap_or_else(|e| panic!("half file visible after kill {attempts}: {v}: {e}"));
            assert_eq!(f.graph_version(), v);
        }
        let out = c.plan(&[0.001, 0.0], &[0.5, 0.0], 100_000, T).unwrap();
        assert_eq!(
            out.status,
            Status::Ok,
            "service serving after kill {attempts}"
        );
    }
    // The next publisher cleans up the killed ones' temporaries and goes through.
    let small = write_version(s.dir.path(), &chain_graph(100, 9), 1);
    let (ok, out, err) = publish(&prefix, &gd, &small, &[], T);
    assert!(ok, "{out} {err}");
    let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(j["result"]["outcome"], "active", "{j}");
    assert_eq!(temps(&s.graphs), 0, "stale temporaries removed");
    let v = j["published"]["version"].as_u64().unwrap();
    let j = finish_json(client, Duration::from_secs(60));
    assert_eq!(j["errors"], 0, "{j}");
    assert_eq!(j["statuses"]["OK"], 16_000, "{j}");
    assert_eq!(j["graph_version_regressions"], 0, "{j}");
    let seen = versions_seen(&j);
    assert!(seen.windows(2).all(|w| w[0] < w[1]), "{seen:?}");
    assert_eq!(c.status(T).unwrap().swap.active_version, v);
}

#[test]
fn service_killed_and_restarted_mid_load_comes_back_on_newest_valid_graph() {
    let (s, prefix, first, mut c) = serve_chain("killsrv", 1, "spin");
    let pairs = pairs_file(s.dir.path());
    // Client-side timeout + resend: a request in flight when the server dies
    // is sent again to the restarted one.
    let client = load_client(
        &prefix,
        &pairs,
        12_000,
        2000,
        &["--timeout-ms", "200", "--retry-ms", "30000"],
    );
    wait_status(&mut c, T, "the client sending", |st| st.requests > 200);
    let gd = s.graphs.display().to_string();
    let v2 = write_version(&s.graphs, &chain_graph(100, 2), 2);
    let (ok, out, _) = publish(&prefix, &gd, &v2, &[], T);
    assert!(ok, "{out}");
    std::thread::sleep(Duration::from_millis(200));
    drop(first); // SIGKILL mid-load
                 // While it is down: a trainer writes v3 and announces it (nobody hears),
                 // and a half-written v4 appears (as if copied by a non-atomic tool).
    let v3 = write_version(&s.graphs, &chain_graph(100, 3), 3);
    let (ok, out, _) = publish(&prefix, &gd, &v3, &["--wait-ms", "300"], T);
    assert!(
        !ok,
        "nothing serves it yet, so publish must not succeed: {out}"
    );
    let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(j["result"]["outcome"], "no_service", "{j}");
    let v4 = write_version(s.dir.path(), &chain_graph(100, 4), 4);
    let b = std::fs::read(&v4).unwrap();
    std::fs::write(s.graphs.join("graph-v000004.sonn"), &b[..b.len() / 3]).unwrap();
    let second = serve_dir(&prefix, &s, "spin");
    let mut c2 = connect(&prefix, ClientWait::Spin);
    let st = wait_status(&mut c2, T, "the restarted server", |st| {
        st.pid == second.pid()
    });
    assert_eq!(st.swap.active_version, 3, "newest valid graph, v4 skipped");
    let j = finish_json(client, Duration::from_secs(90));
    assert_eq!(j["errors"], 0, "{j}");
    assert_eq!(j["statuses"]["OK"], 12_000, "{j}");
    assert_eq!(versions_seen(&j), vec![1, 2, 3], "{j}");
    assert_eq!(j["graph_version_regressions"], 0, "{j}");
    println!(
        "restart under load: max round trip {} µs (includes the outage)",
        j["round_trip_us"]["max"]
    );
}

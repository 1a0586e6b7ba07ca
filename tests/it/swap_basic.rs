//! Hot swap between real processes: start-up from the graph directory,
//! `sonnplan publish`, refusals with reasons in `sonnplan status --json`.

use std::time::Duration;

use crate::support::*;
use sonnplan_ipc::{ClientWait, RefusalCode, Status};

const T: Duration = Duration::from_secs(20);

fn status_json(prefix: &str) -> serde_json::Value {
    let (ok, out, err) = run(&["status", "--json", "--prefix", prefix], T);
    assert!(ok, "status failed: {err}");
    serde_json::from_str(out.trim()).unwrap()
}

#[test]
fn starts_on_newest_valid_file_and_takes_published_versions() {
    let s = setup();
    write_version(&s.graphs, &chain_graph(100, 0), 1);
    write_version(&s.graphs, &chain_graph(100, 3), 2);
    // A newer but truncated file and a killed writer's temporary: skipped.
    let v3 = write_version(&s.graphs, &chain_graph(100, 5), 3);
    let bytes = std::fs::read(&v3).unwrap();
    std::fs::write(&v3, &bytes[..bytes.len() / 2]).unwrap();
    std::fs::write(
        s.graphs.join(".graph-v000004.sonn.tmp.999999.0"),
        b"partial",
    )
    .unwrap();
    let prefix = unique_prefix("startup");
    let _srv = serve_dir(&prefix, &s, "event");
    let mut c = connect(&prefix, ClientWait::Event);
    let st = c.status(T).unwrap();
    assert_eq!(st.swap.active_version, 2);
    assert_eq!(st.graph_version, 2);
    assert_eq!(st.n_neurons, 103);
    let out = c.plan(&[0.001, 0.0], &[0.5, 0.0], 100_000, T).unwrap();
    assert_eq!(out.status, Status::Ok);
    assert_eq!(out.graph_version, 2);

    // Publish an existing file from elsewhere: copied in as version 4 (above 3).
    let src = s.dir.path().join("new.sonn");
    let tmp = write_version(s.dir.path(), &chain_graph(100, 7), 1);
    std::fs::rename(&tmp, &src).unwrap();
    let (ok, out, err) = publish(&prefix, s.graphs.to_str().unwrap(), &src, &[], T);
    assert!(ok, "publish failed: {out} {err}");
    let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(j["published"]["version"], 4, "{j}");
    assert_eq!(j["result"]["outcome"], "active", "{j}");
    assert!(s.graphs.join("graph-v000004.sonn").exists());
    assert!(
        !s.graphs.join(".graph-v000004.sonn.tmp.999999.0").exists(),
        "stale temp removed"
    );
    let out = c.plan(&[0.001, 0.0], &[0.5, 0.0], 100_000, T).unwrap();
    assert_eq!(out.graph_version, 4);
    let j = status_json(&prefix);
    assert_eq!(j["active_version"], 4, "{j}");
    assert!(
        j["active_path"]
            .as_str()
            .unwrap()
            .ends_with("graph-v000004.sonn"),
        "{j}"
    );
    assert_eq!(j["graph_version"], 4, "h/ipc's fields are kept: {j}");
    assert!(j["last_refusal"].is_null(), "{j}");
    assert_eq!(j["swaps"], 1, "{j}");
}

#[test]
fn refuses_corrupt_older_and_wrong_dof_files_and_keeps_serving() {
    let (s, prefix, _srv, mut c) = serve_chain("refuse", 5, "event");
    let gd = s.graphs.to_str().unwrap().to_string();

    // Corrupted payload byte (CRC no longer matches), published unchecked.
    let bad = s.dir.path().join("bad.sonn");
    let p = write_version(s.dir.path(), &chain_graph(100, 1), 6);
    let mut b = std::fs::read(&p).unwrap();
    let k = b.len() - 10;
    b[k] ^= 0xff;
    std::fs::write(&bad, &b).unwrap();
    let (ok, out, _) = publish(&prefix, &gd, &bad, &["--unchecked"], T);
    assert!(!ok, "a refused publish exits non-zero: {out}");
    let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(j["result"]["outcome"], "refused", "{j}");
    assert_eq!(j["result"]["code"], RefusalCode::Invalid.name(), "{j}");
    let st = status_json(&prefix);
    assert_eq!(st["active_version"], 5, "{st}");
    assert_eq!(st["last_refusal"]["version"], 6, "{st}");
    assert!(
        st["last_refusal"]["reason"]
            .as_str()
            .unwrap()
            .contains("checksum"),
        "{st}"
    );
    let out = c.plan(&[0.001, 0.0], &[0.5, 0.0], 100_000, T).unwrap();
    assert_eq!((out.status, out.graph_version), (Status::Ok, 5));

    // An older version (checked file, explicit version 3).
    let old = s.dir.path().join("old.sonn");
    let p = write_version(s.dir.path(), &chain_graph(100, 2), 3);
    std::fs::rename(&p, &old).unwrap();
    let (ok, out, _) = publish(&prefix, &gd, &old, &["--version", "3"], T);
    assert!(!ok);
    let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(j["result"]["code"], RefusalCode::NotNewer.name(), "{j}");

    // Another dof.
    let g3 = sonnplan::graph::Graph::new(1, vec![0.0, 0.01, 0.02], vec![[0, 1], [1, 2]]).unwrap();
    struct Arm1;
    impl sonnplan::plan::export::ToolFk for Arm1 {
        fn dof(&self) -> usize {
            1
        }
        fn tool_ball(&self, q: &[f64]) -> ([f64; 3], f64) {
            ([q[0].cos(), q[0].sin(), 0.0], 0.01)
        }
        fn max_point_displacement(&self, a: &[f64], b: &[f64]) -> f64 {
            (a[0] - b[0]).abs()
        }
    }
    let d1 = s.dir.path().join("dof1.sonn");
    sonnplan::plan::export::write_graph(
        &d1,
        &g3,
        &sonnplan::graph::file::GraphMeta {
            graph_version: 9,
            ..Default::default()
        },
        &Arm1,
        &Default::default(),
    )
    .unwrap();
    let (ok, out, _) = publish(&prefix, &gd, &d1, &[], T);
    assert!(!ok);
    let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(j["result"]["code"], RefusalCode::DofMismatch.name(), "{j}");

    let st = c.status(T).unwrap();
    assert_eq!(st.swap.active_version, 5);
    assert_eq!(st.swap.refusals, 3);
    assert_eq!(
        st.statuses[Status::Ok as usize],
        st.requests,
        "no request failed"
    );
}

#[test]
fn the_swap_state_is_published_on_the_status_name() {
    use iceoryx2::prelude::*;
    let (s, prefix, _srv, mut c) = serve_chain("statepub", 1, "event");
    // An observer subscribes to <prefix>status (publish-subscribe SwapState).
    let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
    let name = ServiceName::new(&sonnplan_ipc::ServiceNames::new(&prefix).status()).unwrap();
    let svc = sonnplan_ipc::swap::state_service(&node, &name).unwrap();
    let sub = svc.subscriber_builder().create().unwrap();
    let p = write_version(&s.graphs, &chain_graph(100, 4), 2);
    let (ok, out, _) = publish(&prefix, s.graphs.to_str().unwrap(), &p, &[], T);
    assert!(ok, "{out}");
    wait_status(&mut c, T, "v2 active", |st| st.swap.active_version == 2);
    // Bounded wait for the loader's publication of the new state.
    let t0 = std::time::Instant::now();
    let mut last = 0;
    while last != 2 {
        assert!(
            t0.elapsed() < T,
            "no SwapState with version 2 published (last {last})"
        );
        while let Some(sample) = sub.receive().unwrap() {
            last = sample.payload().active_version;
            if last == 2 {
                assert!(sample
                    .payload()
                    .active_path()
                    .ends_with("graph-v000002.sonn"));
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn a_graph_built_for_another_robot_is_refused() {
    let s = setup();
    std::fs::write(&s.config, format!("{CONFIG}\n[swap]\nrobot = \"ur3\"\n")).unwrap();
    write_version(&s.graphs, &chain_graph(100, 0), 1);
    let prefix = unique_prefix("robot");
    let _srv = serve_dir(&prefix, &s, "event");
    let mut c = connect(&prefix, ClientWait::Event);
    let p = s.graphs.join("graph-v000002.sonn");
    let meta = sonnplan::graph::file::GraphMeta {
        graph_version: 2,
        meta_json: Some(r#"{"robot":"ur5e"}"#.into()),
        ..Default::default()
    };
    sonnplan::plan::export::write_graph(
        &p,
        &chain_graph(100, 2),
        &meta,
        &Arm2,
        &Default::default(),
    )
    .unwrap();
    let (ok, out, _) = publish(&prefix, s.graphs.to_str().unwrap(), &p, &[], T);
    assert!(!ok, "{out}");
    let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(
        j["result"]["code"],
        RefusalCode::RobotMismatch.name(),
        "{j}"
    );
    assert!(
        j["result"]["reason"].as_str().unwrap().contains("ur5e"),
        "{j}"
    );
    assert_eq!(c.status(T).unwrap().swap.active_version, 1);
}

//! The retraining tool end to end: `sonnplan retrain` trains a GNG on new
//! trajectories (CSV), reduces, exports a new version into the graph
//! directory, announces it and reports the service's verdict; a second run
//! continues from the saved checkpoint on other trajectories.

use std::time::Duration;

use crate::support::*;
use sonnplan_ipc::ClientWait;

const T: Duration = Duration::from_secs(120);

/// `n` straight joint-space trajectories of 30 samples for the UR3 (6 joints).
fn csv(n: usize, seed: f64) -> String {
    let mut s = String::from("trajectory,step,q0,q1,q2,q3,q4,q5\n");
    for t in 0..n {
        let a: Vec<f64> = (0..6)
            .map(|j| ((t * 7 + j * 3) as f64 * 0.37 + seed).sin() * 0.8)
            .collect();
        let b: Vec<f64> = (0..6)
            .map(|j| ((t * 5 + j * 11) as f64 * 0.23 + seed).cos() * 0.8)
            .collect();
        for k in 0..30 {
            let f = k as f64 / 29.0;
            s.push_str(&format!("{t},{k}"));
            for j in 0..6 {
                s.push_str(&format!(",{:.6}", a[j] + f * (b[j] - a[j])));
            }
            s.push('\n');
        }
    }
    s
}

#[test]
fn retrain_publishes_and_the_service_takes_it_then_continues_from_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let graphs = dir.path().join("graphs");
    std::fs::create_dir(&graphs).unwrap();
    let prefix = unique_prefix("retrain");
    // Default config (UR3, 6 joints); empty graph directory: NOT_READY first.
    let _srv = serve_graph_dir(&prefix, "event", None, &graphs);
    let mut c = connect(&prefix, ClientWait::Event);
    assert_eq!(c.status(T).unwrap().ready, 0);
    let d1 = dir.path().join("new1.csv");
    std::fs::write(&d1, csv(12, 0.0)).unwrap();
    let ck = dir.path().join("model.ckpt");
    let gd = graphs.display().to_string();
    // `retrain --data DATA --runs RUNS CK_FLAG CK` into the served graph
    // directory: its JSON report.
    let retrain = |data: &std::path::Path, runs: &str, ck_flag: &str| {
        let (ok, out, err) = run(
            &[
                "retrain",
                "--json",
                "--quiet",
                "--data",
                data.to_str().unwrap(),
                "--runs",
                runs,
                ck_flag,
                ck.to_str().unwrap(),
                "--graph-dir",
                &gd,
                "--prefix",
                &prefix,
            ],
            T,
        );
        assert!(ok, "retrain failed: {out} {err}");
        serde_json::from_str::<serde_json::Value>(out.trim()).unwrap()
    };
    let j = retrain(&d1, "3", "--checkpoint-out");
    println!("first retrain: {j}");
    assert_eq!(j["version"], 1, "{j}");
    assert_eq!(j["result"]["outcome"], "active", "{j}");
    assert!(j["neurons"].as_u64().unwrap() > 4, "{j}");
    let st = c.status(T).unwrap();
    assert_eq!((st.ready, st.swap.active_version, st.dof), (1, 1, 6));

    // New trajectories, continuing the checkpoint.
    let d2 = dir.path().join("new2.csv");
    std::fs::write(&d2, csv(12, 1.3)).unwrap();
    let j2 = retrain(&d2, "2", "--resume");
    println!("second retrain: {j2}");
    assert_eq!(j2["version"], 2, "{j2}");
    assert_eq!(j2["result"]["outcome"], "active", "{j2}");
    assert!(j2["resumed_from"].is_string(), "{j2}");
    // The published meta names its sources by file name: no path of this machine.
    let f = sonnplan::graph::file::GraphFile::open(j2["path"].as_str().unwrap()).unwrap();
    let meta: serde_json::Value = serde_json::from_str(f.meta_json().unwrap()).unwrap();
    assert_eq!(meta["data"], "new2.csv", "{meta}");
    assert_eq!(meta["resumed_from"], "model.ckpt", "{meta}");
    assert!(
        !meta.to_string().contains(dir.path().to_str().unwrap()),
        "{meta}"
    );
    assert!(
        j2["steps"].as_u64() > j["steps"].as_u64(),
        "steps continue: {j2}"
    );
    let st = c.status(T).unwrap();
    assert_eq!(st.swap.active_version, 2);
    assert_eq!(st.swap.swaps, 2);
}

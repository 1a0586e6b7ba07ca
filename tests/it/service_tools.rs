//! The tools as real processes: `example-controller` and `latency-client`
//! against a spawned `sonnplan serve`.

use std::path::PathBuf;
use std::process::Command;

use crate::support::*;

/// A workspace tool binary beside `sonnplan`, built (with the cargo that builds
/// these tests) every time: `cargo test` does not build other packages'
/// binaries, so one left from an earlier build may be stale.
fn tool(name: &str, package: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_BIN_EXE_sonnplan"))
        .parent()
        .unwrap()
        .to_path_buf();
    let exe = dir.join(name);
    {
        // Same profile as this test binary, so the tool lands beside `sonnplan`.
        let mut args = vec!["build", "-p", package];
        if dir.ends_with("release") {
            args.push("--release");
        }
        let st = Command::new(env!("CARGO"))
            .args(&args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .status()
            .unwrap();
        assert!(st.success(), "building {package} failed");
    }
    exe
}

#[test]
fn example_controller_and_latency_client() {
    let controller = tool("example-controller", "sonnplan-example-controller");
    let latency = tool("latency-client", "sonnplan-latency-client");
    let (_dir, _srv, prefix) = serve_status("tools", "event");
    drop(connect(&prefix, sonnplan_ipc::ClientWait::Spin));

    let out = Command::new(&controller)
        .args([&prefix, "0.001,0", "0.5,0.001", "0.05"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("status OK (53 waypoints"), "{text}");
    assert!(text.contains("\npath valid\n"), "{text}");
    // The smoothed, timed request on this 2-joint test graph: answered and
    // executed, or refused as a flag combination (no timing limits for it).
    assert!(
        text.contains("at 500 Hz") || text.contains("does not time paths"),
        "{text}"
    );

    // A goal in another component: the controller reports NO_PATH and fails.
    let out = Command::new(&controller)
        .args([&prefix, "0,0", "0,2"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("NO_PATH"));

    let out = Command::new(&latency)
        .args(["--json", "--requests", "300", "--prefix", &prefix])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["requests"], 300);
    assert_eq!(j["errors"], 0);
}

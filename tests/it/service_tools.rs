//! The tools as real processes: `example-controller` and `latency-client`
//! against a spawned `sonnplan serve`.

use std::path::PathBuf;
use std::process::Command;

use crate::support::*;

/// A workspace tool binary beside `sonnplan`, built (with the cargo that builds
/// these tests) every time: `cargo test` does not build other packages'
/// binaries, so one left from an earlier build may be stale.
pub(crate) fn tool(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_BIN_EXE_sonnplan"))
        .parent()
        .unwrap()
        .to_path_buf();
    let exe = dir.join(name);
    {
        // Same profile as this test binary, so the tool lands beside
        // `sonnplan`; the whole workspace with its tests, so the features
        // unify as in `cargo test --workspace` and nothing is rebuilt there
        // (`-p` alone rebuilt the library for its own feature set).
        let mut args = vec!["build", "--workspace", "--bins", "--tests"];
        if dir.ends_with("release") {
            args.push("--release");
        }
        let st = Command::new(env!("CARGO"))
            .args(&args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .status()
            .unwrap();
        assert!(st.success(), "building the workspace's {name} failed");
    }
    exe
}

/// Runs `exe ARGS`, asserts that it succeeds, returns its standard output.
fn run_ok(exe: &std::path::Path, args: &[&str]) -> String {
    let out = Command::new(exe).args(args).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    text
}

#[test]
fn example_controller_and_latency_client() {
    let controller = tool("example-controller");
    let latency = tool("latency-client");
    let (_dir, _srv, prefix) = serve_status("tools", "event");
    drop(connect(&prefix, sonnplan_ipc::ClientWait::Spin));

    let text = run_ok(&controller, &[&prefix, "0.001,0", "0.5,0.001", "0.05"]);
    assert!(text.contains("status OK (53 waypoints"), "{text}");
    assert!(text.contains("\npath valid\n"), "{text}");
    // The smoothed, timed request on this 2-joint graph without a robot:
    // refused as a flag combination (no timing limits). On the UR3 it is
    // executed: example_controller_plans_around_the_box_it_places below.
    assert!(text.contains("does not time paths"), "{text}");

    // A goal in another component: the controller reports NO_PATH and fails.
    let out = Command::new(&controller)
        .args([&prefix, "0,0", "0,2"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("NO_PATH"));

    let j =
        json_ok(Command::new(&latency).args(["--json", "--requests", "300", "--prefix", &prefix]));
    assert_eq!(j["requests"], 300);
    assert_eq!(j["errors"], 0);
}

/// The numbers of a `box at (x, y, z), …` line and of the path rows the
/// controller prints (between the status line and `path valid`).
fn controller_box_and_path(text: &str) -> ([f32; 3], Vec<Vec<f64>>) {
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix("box at ("))
        .unwrap_or_else(|| panic!("no box line: {text}"));
    let c: Vec<f32> = line
        .split(')')
        .next()
        .unwrap()
        .split(", ")
        .map(|x| x.parse().unwrap())
        .collect();
    let path = text
        .lines()
        .skip_while(|l| !l.starts_with("status "))
        .skip(1)
        .take_while(|l| *l != "path valid")
        .map(|l| {
            l.split(" ")
                .map(|x| x.parse::<f32>().unwrap() as f64)
                .collect()
        })
        .collect();
    ([c[0], c[1], c[2]], path)
}

#[test]
fn example_controller_plans_around_the_box_it_places() {
    use sonnplan::robot::Robot;
    use sonnplan::scene::Scene;
    use sonnplan_ipc::{Obstacle, PlanRequest, Status, FLAG_SMOOTH, FLAG_TIMED};

    let controller = tool("example-controller");
    let mut s = serve_trajectories("controller-box");
    let (robot, scene) = (Robot::ur3(), Scene::table_and_barrier());
    // The controller's box: 3 cm around tool0 at the middle of the straight
    // joint-space line from start to goal (computed as it does, in f32).
    let found = find_detours(&mut s, 1, |a, b, _| {
        let mid: Vec<f64> = a
            .iter()
            .zip(b)
            .map(|(x, y)| (0.5 * (x + y)) as f64)
            .collect();
        let t = robot.tool_pose(&mid).translation.vector;
        Obstacle::new_box([t.x as f32, t.y as f32, t.z as f32], [0.03; 3], [0.0; 4])
    });
    let d = found
        .first()
        .expect("a pair whose midpoint box blocks the direct path but not every path");
    let csv = |q: &[f32]| {
        q.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    let text = run_ok(
        &controller,
        &[&s.prefix, &csv(&d.start), &csv(&d.goal), "box"],
    );
    assert!(text.contains("status OK ("), "{text}");
    assert!(text.contains("\npath valid\n"), "{text}");
    assert!(text.contains("trajectory valid"), "{text}");
    let (center, path) = controller_box_and_path(&text);
    for (a, b) in center.iter().zip(d.obstacle.center) {
        assert!((a - b).abs() < 1e-4, "box at {center:?}, expected {d:?}");
    }
    let boxed = Obstacle::new_box(center, [0.03; 3], [0.0; 4]);
    // What the controller got is the service's detour around its box; the
    // direct path runs through the box, the detour clears it and the scene
    // for the whole arm (dense re-checks).
    assert_eq!(path, d.detour, "{text}");
    assert_ne!(path, d.plain);
    let through = obstacle_clearance(&robot, &boxed, &d.plain);
    assert!(
        through <= 0.0,
        "the direct path misses the box by {through} m"
    );
    assert_free(&robot, &scene, &boxed, &path);
    // Its second request, smoothed and timed with the same box (which it
    // executed): the shortcuts clear the box too.
    let mut req = PlanRequest::new(1, &d.start, &d.goal, 50_000).with_obstacles(&[boxed]);
    req.flags |= FLAG_SMOOTH | FLAG_TIMED;
    let r = ask(&mut s.client, &req);
    assert_eq!(r.status(), Status::Ok, "detail {}", r.detail);
    assert_free(&robot, &scene, &boxed, &rows(&r));
}

//! Scene: hand-built configurations and segments against the table and barrier.

use sonnplan::robot::{ik::tool_down_pose, Robot};
use sonnplan::scene::{ConfigCheck, Scene};

/// A typical elbow-up, tool-down reference configuration.
const REF: [f64; 6] = [0.5, -1.3, 1.6, -1.9, -1.57, 0.0];

fn tool_down(r: &Robot, x: f64, y: f64, z: f64) -> Vec<f64> {
    r.ik_nearest(&tool_down_pose([x, y, z], 0.0), &REF)
        .expect("pose is reachable")
}

#[test]
fn arm_folded_into_the_table_is_colliding_with_the_table() {
    let (r, s) = (Robot::ur3(), Scene::table_and_barrier());
    // shoulder_lift = +1.5 rad swings the upper arm down through the table top.
    let q = [0.0, 1.5, 0.0, 0.0, 0.0, 0.0];
    match s.check(&r, &q) {
        ConfigCheck::Colliding {
            obstacle, depth, ..
        } => {
            assert_eq!(obstacle, "table");
            assert!(depth > 0.05, "depth {depth}");
        }
        other => panic!("expected a table collision, got {other:?}"),
    }
}

#[test]
fn tool_inside_the_barrier_is_colliding_with_the_barrier() {
    let (r, s) = (Robot::ur3(), Scene::table_and_barrier());
    let q = tool_down(&r, 0.3, 0.0, 0.14);
    match s.check(&r, &q) {
        ConfigCheck::Colliding { obstacle, link, .. } => {
            assert_eq!(obstacle, "barrier");
            assert!(link == "tool0" || link.starts_with("wrist"), "{link}");
        }
        other => panic!("expected a barrier collision, got {other:?}"),
    }
}

#[test]
fn tool_down_beside_the_barrier_is_free() {
    let (r, s) = (Robot::ur3(), Scene::table_and_barrier());
    for (x, y) in [(0.3, 0.15), (0.25, -0.2), (0.35, 0.1)] {
        let q = tool_down(&r, x, y, 0.10);
        match s.check(&r, &q) {
            ConfigCheck::Free { clearance, .. } => assert!(clearance > 0.01, "{clearance}"),
            other => panic!("({x}, {y}) should be free: {other:?}"),
        }
    }
    // The base stands on the table: exempt, so the arm pointing straight up is free
    // although the base capsule touches the table top.
    let up = crate::support::UPRIGHT;
    assert!(!s.check(&r, &up).is_colliding(), "{:?}", s.check(&r, &up));
}

#[test]
fn segment_through_the_barrier_is_caught_although_both_ends_are_free() {
    let (r, s) = (Robot::ur3(), Scene::table_and_barrier());
    let qa = tool_down(&r, 0.3, 0.12, 0.10);
    let qb = tool_down(&r, 0.3, -0.12, 0.10);
    assert!(!s.check(&r, &qa).is_colliding());
    assert!(!s.check(&r, &qb).is_colliding());
    let hit = s
        .segment_free(&r, &qa, &qb, 0.005)
        .expect_err("the straight segment sweeps the tool through the barrier");
    assert_eq!(hit.obstacle, "barrier");
    assert!(hit.fraction > 0.0 && hit.fraction < 1.0);
    // The same start and end lifted well above the barrier: free.
    let qa = tool_down(&r, 0.3, 0.12, 0.30);
    let qb = tool_down(&r, 0.3, -0.12, 0.30);
    s.segment_free(&r, &qa, &qb, 0.005).unwrap();
}

#[test]
fn scene_file_round_trip_and_bad_file() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/scene.toml");
    let s = Scene::from_toml_file(&path).unwrap();
    let names: Vec<&str> = s.obstacles().iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["table", "barrier"]);
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[[obstacle]]\nname = 'x'\ncentre = [0, 0, 0]\n").unwrap();
    let e = Scene::from_toml_file(&bad).unwrap_err().to_string();
    assert!(e.contains("centre"), "{e}");
}

#[test]
fn without_the_exemption_the_base_touches_the_table() {
    let r = Robot::ur3();
    let text = sonnplan::scene::DEFAULT_SCENE_TOML;
    let cut = text.find("[[exempt]]").unwrap();
    let s = Scene::from_toml_str(&text[..cut], "no-exempt").unwrap();
    let up = crate::support::UPRIGHT;
    match s.check(&r, &up) {
        ConfigCheck::Colliding { link, obstacle, .. } => {
            assert_eq!((link.as_str(), obstacle.as_str()), ("base_link", "table"))
        }
        other => panic!("{other:?}"),
    }
}

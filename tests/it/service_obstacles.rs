//! Request-time obstacles end to end: a `.sonn` graph of generated UR3
//! trajectories (they cross the barrier), served by a real `sonnplan serve`
//! and asked over iceoryx2 with the Rust client; in process with the
//! production checks for the random-box sweep. Every `OK` path is re-checked
//! densely for the whole arm by the independent re-check
//! (`scene::independent`: its own kinematics, capsules and distances, 1 mrad
//! joint steps; nothing shared with the planner).

use std::time::Instant;

use crate::support::recheck::clearance;
use crate::support::{ask, q32, rows, serve_trajectories, tool_tip};
use crate::support::{scene_planner, tally, trajectory_graph};
use sonnplan::client::bench::barrier_region;
use sonnplan::robot::Robot;
use sonnplan::scene::obstacle_spec::random_boxes;
use sonnplan::scene::Scene;
use sonnplan_ipc::{
    Detail, Obstacle, PlanRequest, PlanResponse, Status, FLAG_OBSTACLES, MAX_OBSTACLES,
};

#[test]
fn obstacle_faults_get_their_detail_and_index_and_the_service_keeps_serving() {
    let mut s = serve_trajectories("obstacle-faults");
    let r = s.trajectories[0].clone();
    let (a, b) = (s.graph.weight(r.start), s.graph.weight(r.end - 1));
    let base = PlanRequest::new(1, &q32(a), &q32(b), 1_000_000);
    let far = Obstacle::new_sphere([2.0, 2.0, 2.0], 0.1);
    let with = |list: &[Obstacle]| base.with_obstacles(list);
    let mut nan = far;
    nan.center[1] = f32::NAN;
    let mut neg = Obstacle::new_box([1.0, 1.0, 1.0], [0.1, 0.1, 0.1], [0.0; 4]);
    neg.half_extents[2] = -0.1;
    let mut kind = far;
    kind.kind = 7;
    let mut turned_sphere = far;
    turned_sphere.rotation[3] = 1.0;
    let mut inf_rot = Obstacle::new_box([1.0, 1.0, 1.0], [0.1, 0.1, 0.1], [0.0; 4]);
    inf_rot.rotation[0] = f32::INFINITY;
    let mut stray = with(&[far]);
    stray.obstacles[5] = far;
    let mut unflagged = base;
    unflagged.n_obstacles = 1;
    unflagged.obstacles[0] = far;
    let cases = [
        (with(&[far, far, nan]), Detail::ObstacleNonFinite, 2),
        (with(&[far, inf_rot]), Detail::ObstacleNonFinite, 1),
        (with(&[far, neg]), Detail::ObstacleBadSize, 1),
        (with(&[kind]), Detail::ObstacleUnknownKind, 0),
        (with(&[far; 9]), Detail::TooManyObstacles, 9),
        (
            with(&[far, far, far, turned_sphere]),
            Detail::ObstacleUnusedNotZero,
            3,
        ),
        (stray, Detail::ObstacleUnusedNotZero, 5),
        (unflagged, Detail::ObstaclesNotZero, 0),
    ];
    for (req, detail, index) in cases {
        let out = ask(&mut s.client, &req);
        assert_eq!(
            (out.status(), out.detail, out.detail_index, out.n_waypoints),
            (Status::InvalidRequest, detail as u32, index, 0),
            "{detail:?}"
        );
    }
    // Still serving; obstacles far from the arm change nothing.
    let plain = ask(&mut s.client, &base);
    assert_eq!(plain.status(), Status::Ok);
    let far8 = ask(&mut s.client, &with(&[far; MAX_OBSTACLES]));
    assert_eq!(far8.status(), Status::Ok);
    assert_eq!(rows(&far8), rows(&plain));
    assert_eq!((far8.searches, far8.excluded_edges), (1, 0));
}

#[test]
fn a_start_or_goal_inside_an_obstacle_is_in_collision_with_its_index() {
    let mut s = serve_trajectories("obstacle-ends");
    let robot = Robot::ur3();
    let r = s.trajectories[1].clone();
    let (a, b) = (s.graph.weight(r.start), s.graph.weight(r.end - 1));
    let far = Obstacle::new_sphere([2.0, 2.0, 2.0], 0.1);
    let on_start = Obstacle::new_box(tool_tip(&robot, a), [0.03; 3], [0.0; 4]);
    let on_goal = Obstacle::new_sphere(tool_tip(&robot, b), 0.03);
    let req = PlanRequest::new(2, &q32(a), &q32(b), 1_000_000);
    let out = ask(&mut s.client, &req.with_obstacles(&[far, on_start]));
    assert_eq!(
        (out.status(), out.detail, out.detail_index),
        (Status::InCollision, Detail::StartInCollision as u32, 2)
    );
    let out = ask(&mut s.client, &req.with_obstacles(&[on_goal]));
    assert_eq!(
        (out.status(), out.detail, out.detail_index),
        (Status::InCollision, Detail::GoalInCollision as u32, 1)
    );
    // A wall over the whole cell: both ends inside it, the start is named.
    let wall = Obstacle::new_box([0.0, 0.0, 0.3], [1.0, 1.0, 0.3], [0.0; 4]);
    let out = ask(&mut s.client, &req.with_obstacles(&[wall]));
    assert_eq!(
        (out.status(), out.detail),
        (Status::InCollision, Detail::StartInCollision as u32)
    );
}

#[test]
fn a_box_across_the_path_forces_a_detour_free_for_the_whole_arm() {
    let mut s = serve_trajectories("obstacle-detour");
    let robot = Robot::ur3();
    let scene = Scene::table_and_barrier();
    let (mut detours, mut refused, mut tried) = (0, 0, 0);
    let n = s.trajectories.len();
    for i in 0..n {
        // Start of one trajectory, end of another: the graph's joins give alternatives.
        let (ra, rb) = (
            s.trajectories[i].clone(),
            s.trajectories[(i + 7) % n].clone(),
        );
        let (a, b) = (
            s.graph.weight(ra.start).to_vec(),
            s.graph.weight(rb.end - 1).to_vec(),
        );
        let req = PlanRequest::new(10 + i as u64, &q32(&a), &q32(&b), 1_000_000);
        let plain = ask(&mut s.client, &req);
        if plain.status() != Status::Ok || plain.n_waypoints < 5 {
            continue;
        }
        tried += 1;
        // A 3 cm box around the tool at the middle of the unobstructed path.
        let p = rows(&plain);
        let boxed = Obstacle::new_box(tool_tip(&robot, &p[p.len() / 2]), [0.03; 3], [0.0; 4]);
        let out = ask(&mut s.client, &req.with_obstacles(&[boxed]));
        match out.status() {
            Status::Ok => {
                let q = rows(&out);
                assert_ne!(q, p, "the path through the box came back");
                assert!(out.excluded_edges >= 1 && out.searches >= 2);
                assert!(out.excluded_edges + 1 >= out.searches);
                let c = clearance(&[boxed], Some(&scene), &q);
                assert!(c.distance > 0.0, "detour touches {c:?}");
                detours += 1;
            }
            // No free path left, or the box blocks a connecting segment.
            Status::InCollision | Status::NoPath => {
                assert_eq!(out.n_waypoints, 0);
                refused += 1
            }
            st => panic!("unexpected {st:?} detail {}", out.detail),
        }
    }
    assert!(
        tried >= 10 && detours >= 3,
        "tried {tried}, detours {detours}, refused {refused}"
    );
}

#[test]
fn random_boxes_near_the_barrier_never_give_a_colliding_path() {
    let robot = Robot::ur3();
    let scene = Scene::table_and_barrier();
    let (g, trajectories) = trajectory_graph(&robot, &scene, 30);
    let (_, mut p) = scene_planner(&robot, &scene, &g, 0.6);
    let (lo, hi) = barrier_region(&scene);
    let n = trajectories.len();
    let mut out = Box::<PlanResponse>::default();
    let (mut oks, mut detours) = (0, 0);
    let mut statuses = std::collections::BTreeMap::new();
    for k in 0..200u64 {
        let ra = trajectories[k as usize % n].clone();
        let rb = trajectories[(k as usize * 7 + 3) % n].clone();
        let (a, b) = (g.weight(ra.start), g.weight(rb.end - 1));
        let boxes = random_boxes(1 + (k % 8) as usize, k, lo, hi);
        let req = PlanRequest::new(k, &q32(a), &q32(b), 1_000_000).with_obstacles(&boxes);
        assert_ne!(req.flags & FLAG_OBSTACLES, 0);
        *out = PlanResponse::default();
        p.plan(&req, Instant::now(), &mut out);
        if !tally(&mut statuses, &out) {
            continue;
        }
        oks += 1;
        detours += (out.excluded_edges > 0) as usize;
        let c = clearance(&boxes, Some(&scene), &rows(&out));
        assert!(c.distance > 0.0, "request {k}: {c:?}");
    }
    assert!(
        oks >= 50 && detours >= 3,
        "{oks} OK, {detours} detours: {statuses:?}"
    );
}

#[test]
fn the_command_line_plans_and_benches_with_obstacles() {
    use crate::support::{assert_free, find_detours, output};
    let mut s = serve_trajectories("obstacle-cli");
    let (robot, scene) = (Robot::ur3(), Scene::table_and_barrier());
    let d = find_detours(&mut s, 1, |_, _, p| {
        Obstacle::new_box(tool_tip(&robot, &p[p.len() / 2]), [0.03; 3], [0.0; 4])
    })
    .pop()
    .expect("a detour around a box");
    let csv = |q: &[f32]| q.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let c = d.obstacle.center;
    let plan = |specs: &[String]| {
        let (start, goal) = (csv(&d.start).join(","), csv(&d.goal).join(","));
        let mut args = vec!["plan", "--service", "--prefix", &s.prefix, "--json"];
        args.extend([
            "--deadline-us",
            "1000000",
            "--start",
            &start,
            "--goal",
            &goal,
        ]);
        for o in specs {
            args.extend(["--obstacle", o.as_str()]);
        }
        let (ok, out, err) = output(&args);
        let j: serde_json::Value =
            serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("{e}: {out}{err}"));
        (ok, j)
    };
    let path = |j: &serde_json::Value| -> Vec<Vec<f64>> {
        let rows = j["waypoints"].as_array().unwrap();
        rows.iter()
            .map(|r| {
                let r = r.as_array().unwrap();
                r.iter()
                    .map(|x| x.as_f64().unwrap() as f32 as f64)
                    .collect()
            })
            .collect()
    };
    // `--obstacle box:…`: the service's detour, free of the box.
    let (ok, j) = plan(&[format!("box:{},{},{},0.03,0.03,0.03", c[0], c[1], c[2])]);
    assert!(ok && j["status"] == "OK", "{j}");
    assert!(j["excluded_edges"].as_u64().unwrap() > 0, "{j}");
    assert_eq!(path(&j), d.detour);
    // `--obstacle sphere:…` at the same place: a path free of the sphere.
    let sphere = Obstacle::new_sphere(c, 0.03);
    let (ok, j) = plan(&[format!("sphere:{},{},{},0.03", c[0], c[1], c[2])]);
    assert!(ok && j["status"] == "OK", "{j}");
    assert_ne!(path(&j), d.plain);
    assert_free(&robot, &scene, &sphere, &path(&j));
    // A hostile second obstacle: refused with its index.
    let (ok, j) = plan(&[
        "sphere:2,2,2,0.1".into(),
        "box:0.3,0,0.2,0.05,-0.05,0.1".into(),
    ]);
    assert!(!ok);
    assert_eq!(
        (&j["status"], &j["detail"], &j["detail_index"]),
        (
            &serde_json::json!("INVALID_REQUEST"),
            &serde_json::json!("OBSTACLE_BAD_SIZE"),
            &serde_json::json!(1)
        ),
        "{j}"
    );

    // `bench --obstacles random N` (random boxes near the barrier) and
    // `--obstacles on-path` against the service: every request answered, never
    // refused as invalid, some planned around their obstacles.
    for extra in [
        &["--obstacles", "random", "4"][..],
        &["--obstacles", "on-path"][..],
    ] {
        let mut args = vec![
            "bench",
            "--json",
            "--prefix",
            &s.prefix,
            "--requests",
            "200",
        ];
        args.extend(["--deadline-us", "1000000", "--wait", "event"]);
        args.extend_from_slice(extra);
        let (ok, out, err) = output(&args);
        let j: serde_json::Value = serde_json::from_str(out.trim())
            .unwrap_or_else(|e| panic!("{extra:?}: {e}: {out}{err}"));
        assert!(ok, "{extra:?}: {j}{err}");
        assert_eq!(j["errors"], 0, "{extra:?}: {j}");
        assert!(
            j["statuses"].get("INVALID_REQUEST").is_none(),
            "{extra:?}: {j}"
        );
        assert!(j["statuses"]["OK"].as_u64().unwrap() > 0, "{extra:?}: {j}");
        assert!(
            j["excluded_edges"]["max"].as_u64().unwrap() > 0,
            "{extra:?}: {j}"
        );
        assert!(
            j["edges_checked"]["max"].as_u64().unwrap() > 0,
            "{extra:?}: {j}"
        );
    }
    let (ok, _, err) = output(&["bench", "--prefix", &s.prefix, "--obstacles", "9"]);
    assert!(!ok && err.contains("at most 8 obstacles"), "{err}");
}

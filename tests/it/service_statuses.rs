//! Every status code, produced by a real request to a real `sonnplan serve`
//! process over iceoryx2.

use std::time::Duration;

use crate::support::*;
use sonnplan_ipc::{ClientWait, Detail, PlanRequest, Status, FLAG_OBSTACLES};

const T: Duration = Duration::from_secs(5);

fn ask(c: &mut sonnplan_ipc::Client, req: PlanRequest) -> (Status, u32, u32) {
    c.request_with(&req, T, |r| {
        assert_eq!(r.id, req.id, "response id echoes the request");
        (r.status(), r.detail, r.n_waypoints)
    })
    .expect("response")
}

fn inv(c: &mut sonnplan_ipc::Client, q: PlanRequest) -> u32 {
    let (st, d, _) = ask(c, q);
    assert_eq!(st, Status::InvalidRequest);
    d
}

#[test]
fn every_status_code_from_a_real_request() {
    let (_dir, _srv, prefix) = serve_status("statuses", "event");
    let mut c = connect(&prefix, ClientWait::Event);
    let r = |id, s: [f32; 2], g: [f32; 2], d| PlanRequest::new(id, &s, &g, d);

    // OK: start, 51 chain neurons, goal; waypoints are the path, in order.
    let req = r(1, [0.001, 0.0], [0.5, 0.001], 100_000);
    let path = c
        .request_with(&req, T, |resp| {
            assert_eq!(resp.status(), Status::Ok);
            assert_eq!(resp.dof, 2);
            assert_ne!(resp.graph_version, 0);
            (0..resp.n_waypoints as usize)
                .map(|i| resp.waypoint(i).to_vec())
                .collect::<Vec<_>>()
        })
        .unwrap();
    assert_eq!(path.len(), 53);
    assert_eq!(path[0], vec![0.001, 0.0]);
    assert_eq!(path[52], vec![0.5, 0.001]);
    for k in 1..path.len() - 2 {
        assert!(
            (path[k + 1][0] - path[k][0] - 0.01).abs() < 1e-4,
            "{path:?}"
        );
    }

    // INVALID_REQUEST, each reason.
    let mut q = r(2, [f32::NAN, 0.0], [0.5, 0.0], 1000);
    assert_eq!(ask(&mut c, q).0, Status::InvalidRequest);
    q = r(3, [0.0, 0.0], [0.5, f32::INFINITY], 1000);
    assert_eq!(ask(&mut c, q).1, Detail::NonFiniteGoal as u32);
    q = r(4, [0.0, 0.0], [0.5, 0.0], 1000);
    q.dof = 6;
    assert_eq!(inv(&mut c, q), Detail::DofMismatch as u32);
    q = r(5, [0.0, 0.0], [0.5, 0.0], 0);
    assert_eq!(inv(&mut c, q), Detail::ZeroDeadline as u32);
    q = r(6, [0.0, 0.0], [0.5, 0.0], 1000);
    q.flags = 1 << 30;
    assert_eq!(inv(&mut c, q), Detail::UnknownFlags as u32);
    // Obstacles on a service without a robot model: validated (each fault its
    // detail), then refused as unsupported; the flag with none plans as usual.
    q = r(7, [0.0, 0.0], [0.5, 0.0], 1000);
    q.flags = FLAG_OBSTACLES;
    assert_eq!(ask(&mut c, q).0, Status::Ok);
    let sphere = sonnplan_ipc::Obstacle::new_sphere([0.2, 0.0, 0.3], 0.1);
    q = r(7, [0.0, 0.0], [0.5, 0.0], 1000).with_obstacles(&[sphere]);
    assert_eq!(inv(&mut c, q), Detail::ObstaclesUnsupported as u32);
    q = r(7, [0.0, 0.0], [0.5, 0.0], 1000)
        .with_obstacles(&[sphere, sonnplan_ipc::Obstacle::new_sphere([0.0; 3], -0.1)]);
    assert_eq!(ask(&mut c, q).1, Detail::ObstacleBadSize as u32);
    q = r(8, [0.0, 0.0], [0.5, 0.0], 1000);
    q.obstacles[3].kind = sonnplan_ipc::OBSTACLE_SPHERE;
    assert_eq!(ask(&mut c, q).1, Detail::ObstaclesNotZero as u32);

    let cases = [
        (r(10, [6.0, 0.0], [0.5, 0.0], 1000), Status::OutOfLimits),
        // Beyond the reach radius (1.2 rad) that a missed snap falls back to.
        (
            r(11, [0.0, -1.5], [0.5, 0.0], 1000),
            Status::StartUnreachable,
        ),
        (
            r(12, [0.0, 0.0], [0.5, -1.5], 1000),
            Status::GoalUnreachable,
        ),
        (r(13, [0.0, 0.0], [0.0, 2.0], 100_000), Status::NoPath),
        (r(14, [0.0, 0.0], [2.0, 0.0], 100_000), Status::InCollision),
        (r(15, [0.0, 0.0], [2.99, 0.0], 100_000), Status::PathTooLong),
        (r(16, [3.0, 3.0], [3.5, 3.5], 1), Status::DeadlineExceeded),
    ];
    for (req, want) in cases {
        let (st, _, n) = ask(&mut c, req);
        assert_eq!(st, want, "request {}", req.id);
        assert_eq!(n, 0, "no partial path with {want}");
    }
    // The service kept serving through all of that.
    assert_eq!(
        ask(&mut c, r(20, [3.0, 3.0], [3.5, 3.5], 1_000_000)).0,
        Status::Ok
    );

    // The status service counted them.
    let s = c.status(T).unwrap();
    assert_eq!(s.ready, 1);
    assert_eq!(s.n_neurons, 10_301);
    assert!(s.graph_path().ends_with("graph.json"), "{}", s.graph_path());
    assert_eq!(s.requests, 18);
    assert_eq!(s.statuses[Status::InvalidRequest as usize], 8);
    assert_eq!(s.statuses[Status::Ok as usize], 3);
}

#[test]
fn not_ready_without_a_graph() {
    let prefix = unique_prefix("notready");
    let _srv = serve(&prefix, None, None, "event");
    let mut c = connect(&prefix, ClientWait::Event);
    let out = c.plan(&[0.0; 6], &[0.1; 6], 1000, T).unwrap();
    assert_eq!(out.status, Status::NotReady);
    assert!(out.waypoints.is_empty());
    assert_eq!(out.graph_version, 0);
    assert_eq!(c.status(T).unwrap().ready, 0);
}

#[test]
fn busy_poll_server_with_a_spinning_client() {
    let (_dir, _srv, prefix) = serve_status("busy", "busy");
    let mut o = opts(&prefix, ClientWait::Spin);
    o.notify_server = false; // a busy server polls; no wake-up needed
    let mut c = sonnplan_ipc::Client::connect_wait(o, Duration::from_secs(20)).unwrap();
    for id in 1..=200 {
        let req = PlanRequest::new(id, &[0.001, 0.0], &[0.5, 0.0], 100_000);
        assert_eq!(ask(&mut c, req).0, Status::Ok);
    }
    assert_eq!(c.status(T).unwrap().wait_mode, sonnplan_ipc::WAIT_BUSY);
}

//! The request loop does not allocate: a counting global allocator watches
//! the server thread while it answers N requests after warm-up.
//!
//! Finding: iceoryx2 0.10's request-response itself heap-allocates twice per
//! request (an `Arc` in `Server::receive`, an `Rc` in
//! `ActiveRequest::loan_uninit`). So the transport test compares the planning
//! server with a bare iceoryx2 echo server making the same calls: ours must
//! add nothing. The planner alone must allocate nothing at all.

// Its own binary: the counting global allocator would otherwise be installed
// under every integration test. It shares the support module of `tests/it`, of
// which it uses only a few helpers (hence the allowances).
#[path = "it/support/mod.rs"]
#[allow(dead_code, unused_imports)]
mod support;

use std::time::{Duration, Instant};

use sonnplan::service::{build_planner, Server, ServiceConfig};
use sonnplan::testing::{allocs, CountingAlloc};
use sonnplan_ipc::{ClientWait, Obstacle, PlanRequest, Status, FLAG_SMOOTH, FLAG_TIMED};
use support::*;

// Counts per thread: tests running in parallel do not count each other.
#[global_allocator]
static A: CountingAlloc = CountingAlloc;

const WARM: u64 = 200;
const N: u64 = 5_000;

fn reqs() -> [PlanRequest; 5] {
    let mut smooth = PlanRequest::new(0, &[0.001, 0.0], &[0.5, 0.0], 100_000);
    smooth.flags = FLAG_SMOOTH;
    [
        smooth,                                                  // OK, smoothed
        PlanRequest::new(0, &[0.0, 0.0], &[2.0, 0.0], 100_000),  // IN_COLLISION
        PlanRequest::new(0, &[0.0, 0.0], &[0.0, 2.0], 100_000),  // NO_PATH
        PlanRequest::new(0, &[f32::NAN, 0.0], &[0.0, 2.0], 100), // INVALID
        PlanRequest::new(0, &[3.0, 3.0], &[3.9, 3.9], 100_000),  // OK, long BFS
    ]
}

#[test]
fn planner_does_not_allocate() {
    let cfg: ServiceConfig = toml::from_str(STATUS_CONFIG).unwrap();
    let mut planner = build_planner(&status_graph(), 7, &cfg).unwrap();
    let mut out = Box::<sonnplan_ipc::PlanResponse>::default();
    let rs = reqs();
    for r in &rs {
        sonnplan::service::Planner::plan(&mut planner, r, Instant::now(), &mut out);
    }
    let before = allocs();
    let mut oks = 0;
    for i in 0..N as usize {
        let r = &rs[i % rs.len()];
        *out = Default::default();
        sonnplan::service::Planner::plan(&mut planner, r, Instant::now(), &mut out);
        oks += (out.status() == Status::Ok) as u64;
    }
    let n = allocs() - before;
    assert_eq!(oks, N * 2 / 5);
    assert_eq!(n, 0, "planner heap allocations over {N} requests");
}

#[test]
fn file_planner_does_not_allocate() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.sonn");
    let g = write_sonn(&path, 400);
    let q = |i: usize| g.weight(i).iter().map(|&x| x as f32).collect::<Vec<f32>>();
    for search in [
        sonnplan::plan::Search::Bidirectional,
        sonnplan::plan::Search::Wavefront,
    ] {
        let cfg = ServiceConfig {
            search,
            ..ServiceConfig::default()
        };
        let mut opened = sonnplan::service::open_planner(&path, &cfg).unwrap();
        // Plain, and smoothed and timed (the scene check of every shortcut).
        let rs: Vec<PlanRequest> = (0..20)
            .map(|k| PlanRequest::new(0, &q(k), &q(399 - k), 100_000))
            .chain((0..10).map(|k| {
                let mut r = PlanRequest::new(0, &q(k), &q(399 - k), 100_000);
                r.flags = FLAG_SMOOTH | FLAG_TIMED;
                r
            }))
            .chain([PlanRequest::new(
                0,
                &[0.0, 1.5, 0.0, 0.0, 0.0, 0.0],
                &q(0),
                1000,
            )])
            .collect();
        let mut out = Box::<sonnplan_ipc::PlanResponse>::default();
        for r in &rs {
            opened.planner.plan(r, Instant::now(), &mut out);
        }
        // With a request obstacle on each unobstructed path: the lazy
        // re-searches, the broad phase over the edges and the exact checks.
        let robot = sonnplan::robot::Robot::ur3();
        let obs: Vec<PlanRequest> = rs[..20]
            .iter()
            .filter_map(|r| {
                opened.planner.plan(r, Instant::now(), &mut out);
                (out.status() == Status::Ok).then(|| {
                    let mid = out.waypoint(out.n_waypoints as usize / 2);
                    let q: Vec<f64> = mid.iter().map(|&x| x as f64).collect();
                    let c = robot.tool_pose(&q).translation.vector;
                    let b = Obstacle::new_box(
                        [c.x as f32, c.y as f32, c.z as f32],
                        [0.05; 3],
                        [0.0; 4],
                    );
                    r.with_obstacles(&[b])
                })
            })
            .collect();
        assert!(obs.len() >= 10, "{} OK paths to put a box on", obs.len());
        for r in &obs {
            opened.planner.plan(r, Instant::now(), &mut out);
        }
        let before = allocs();
        let mut smoothed = 0u64;
        for i in 0..2_000 {
            *out = Default::default();
            opened
                .planner
                .plan(&rs[i % rs.len()], Instant::now(), &mut out);
            let both = FLAG_SMOOTH | FLAG_TIMED;
            smoothed += (out.status() == Status::Ok && out.done_flags & both == both) as u64;
        }
        let mut researched = 0;
        for r in obs.iter().cycle().take(200) {
            *out = Default::default();
            opened.planner.plan(r, Instant::now(), &mut out);
            researched += (out.searches > 1) as u32;
        }
        let n = allocs() - before;
        assert_eq!(
            smoothed,
            2_000 / rs.len() as u64 * 10,
            "smoothed, timed OK answers"
        );
        assert!(researched > 0, "no obstacle request searched twice");
        assert_eq!(
            n, 0,
            "file planner ({search:?}) heap allocations over 2200 requests"
        );
    }
}

/// A bare iceoryx2 echo server making the same calls as `Server::poll_once`.
fn echo_allocations(prefix: &str) -> u64 {
    use iceoryx2::prelude::*;
    // The root and prefix every sonnplan party uses (the client connects there).
    let mut cfg = Config::default();
    sonnplan_ipc::runtime::apply_defaults(&mut cfg).unwrap();
    let node = NodeBuilder::new()
        .config(&cfg)
        .create::<ipc::Service>()
        .unwrap();
    let names = sonnplan_ipc::ServiceNames::new(prefix);
    let svc = node
        .service_builder(&ServiceName::new(&names.plan()).unwrap())
        .request_response::<PlanRequest, sonnplan_ipc::PlanResponse>()
        .open_or_create()
        .unwrap();
    let server = svc.server_builder().create().unwrap();
    let ev = node
        .service_builder(&ServiceName::new(&names.request_event()).unwrap())
        .event()
        .open_or_create()
        .unwrap();
    let _l = ev.listener_builder().create().unwrap();
    let client = spawn_client(prefix.to_string(), ClientWait::Spin);
    let mut answered = 0u64;
    let mut before = None;
    let t0 = Instant::now();
    while answered < WARM + N {
        if answered == WARM && before.is_none() {
            before = Some(allocs());
        }
        if let Some(a) = server.receive().unwrap() {
            let mut r = a.loan_uninit().unwrap();
            let p = r.payload_mut().as_mut_ptr();
            unsafe {
                std::ptr::write_bytes(p, 0, 1);
                (*p).id = a.payload().id;
                (*p).status = Status::Ok as u32;
                r.assume_init().send().unwrap();
            }
            answered += 1;
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "echo stalled");
    }
    client.join().unwrap();
    allocs() - before.unwrap()
}

fn spawn_client(p: String, wait: ClientWait) -> std::thread::JoinHandle<u64> {
    std::thread::spawn(move || {
        let mut c = connect(&p, wait);
        let reqs = reqs();
        let mut oks = 0;
        for i in 0..WARM + N {
            let mut r = reqs[i as usize % reqs.len()];
            r.id = i + 1;
            let st = c
                .request_with(&r, Duration::from_secs(10), |x| x.status())
                .unwrap();
            oks += (st == Status::Ok) as u64;
        }
        oks
    })
}

#[test]
fn server_adds_no_allocations_to_iceoryx2s() {
    let baseline = echo_allocations(&unique_prefix("echo"));
    let prefix = unique_prefix("noalloc");
    let mut cfg: ServiceConfig = toml::from_str(STATUS_CONFIG).unwrap();
    cfg.prefix = prefix.clone();
    let planner = build_planner(&status_graph(), 7, &cfg).unwrap();
    let mut server = Server::new(cfg, Box::new(planner), "in-memory").unwrap();
    let client = spawn_client(prefix.clone(), ClientWait::Event);
    let mut answered = 0;
    let t0 = Instant::now();
    while answered < WARM {
        answered += server.poll_once() as u64;
        assert!(t0.elapsed() < Duration::from_secs(60), "warm-up stalled");
    }
    let before = allocs();
    while answered < WARM + N {
        answered += server.poll_once() as u64;
        if t0.elapsed() > Duration::from_secs(120) {
            panic!("stalled at {answered}");
        }
    }
    let oks = client.join().unwrap();
    assert_eq!(oks, (WARM + N) * 2 / 5);
    let ours = allocs() - before;
    eprintln!(
        "allocations over {N} requests: bare iceoryx2 echo {baseline}, planning server {ours}"
    );
    assert!(
        baseline <= 3 * N,
        "iceoryx2 itself allocates more than measured before"
    );
    assert!(
        ours <= baseline + N / 100,
        "the planning server allocates beyond iceoryx2: {ours} vs {baseline} over {N} requests"
    );
    assert_eq!(server.stats().requests, WARM + N);
}

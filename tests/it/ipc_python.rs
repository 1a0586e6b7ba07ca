//! The Python package (`ipc/python`, installed with pip into a venv) on the
//! official iceoryx2 package: same layouts, type names and request bytes as
//! Rust, the timing model, and real plans against a spawned `sonnplan serve`.

use std::process::Command;

use crate::support::python::venv_python;
use crate::support::*;
use std::time::Duration;

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/ipc/examples/python/plan.py");

/// Runs `python ARGS` from a directory outside the source tree (so the
/// installed package is imported); returns (exit code, stdout).
fn py_run(args: &[&str]) -> (i32, String) {
    let out = Command::new(venv_python())
        .args(args)
        .current_dir(env!("CARGO_TARGET_TMPDIR"))
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        out.status.code().is_some_and(|c| c <= 1),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code().unwrap(), text)
}

fn py(code: &str) -> String {
    let (rc, text) = py_run(&["-c", code]);
    assert_eq!(rc, 0, "{text}");
    text
}

#[test]
fn python_layouts_match_rust() {
    use sonnplan_ipc::*;
    let got = py(r#"import ctypes, sonnplan_ipc as s
for t in [s.Obstacle, s.PlanRequest, s.PlanResponse, s.StatusRequest, s.StatusResponse, s.GraphNotice]:
    print(t.type_name(), ctypes.sizeof(t), ctypes.alignment(t), ' '.join(f'{n}:{getattr(t, n).offset}' for n, _ in t._fields_))
print(' '.join(f'{x.name}={x.value}' for x in s.Status))
print(' '.join(f'{x.name}={x.value}' for x in s.Detail))
print(s.FLAG_OBSTACLES, s.FLAG_SMOOTH, s.FLAG_TIMED, s.FLAG_LENGTH_METRIC, s.KNOWN_FLAGS)
"#);
    let l: Vec<&str> = got.lines().collect();
    let expect = [
        ("sonnplan::Obstacle", size_of::<Obstacle>(), align_of::<Obstacle>(), "kind:0 _pad:4 center:8 half_extents:20 rotation:32".to_string()),
        ("sonnplan::PlanRequest", size_of::<PlanRequest>(), align_of::<PlanRequest>(), format!(
            "id:0 reply_token:8 dof:16 flags:20 deadline_us:24 n_obstacles:28 start:32 goal:64 obstacles:{}",
            std::mem::offset_of!(PlanRequest, obstacles))),
        ("sonnplan::PlanResponse", size_of::<PlanResponse>(), align_of::<PlanResponse>(), format!(
            "id:0 graph_version:8 status:16 dof:20 n_waypoints:24 compute_ns:28 detail:32 detail_index:36 searches:40 excluded_edges:44 done_flags:48 raw_waypoints:52 path_length:56 duration_s:60 waypoints:{} times:{} blends:{} edges_checked:{} bridge_nodes:{}",
            std::mem::offset_of!(PlanResponse, waypoints), std::mem::offset_of!(PlanResponse, times), std::mem::offset_of!(PlanResponse, blends), std::mem::offset_of!(PlanResponse, edges_checked), std::mem::offset_of!(PlanResponse, bridge_nodes))),
    ];
    for (line, (name, size, align, fields)) in l.iter().zip(expect) {
        assert_eq!(*line, format!("{name} {size} {align} {fields}"));
    }
    for (line, size) in l[3..6].iter().zip([
        size_of::<StatusRequest>(),
        size_of::<StatusResponse>(),
        size_of::<GraphNotice>(),
    ]) {
        assert_eq!(line.split(' ').nth(1).unwrap(), size.to_string(), "{line}");
    }
    let names: Vec<String> = Status::ALL
        .iter()
        .map(|s| format!("{}={}", s.name(), *s as u32))
        .collect();
    assert_eq!(l[6], names.join(" "));
    let details: Vec<String> = Detail::ALL
        .iter()
        .map(|(d, n)| format!("{n}={}", *d as u32))
        .collect();
    assert_eq!(
        l[7],
        details.join(" "),
        "Python Detail values differ from Rust"
    );
    assert_eq!(
        l[8],
        format!("{FLAG_OBSTACLES} {FLAG_SMOOTH} {FLAG_TIMED} {FLAG_LENGTH_METRIC} {KNOWN_FLAGS}"),
        "Python flags differ from Rust"
    );
}

#[test]
fn python_packs_requests_like_rust() {
    use sonnplan_ipc::*;
    let got = py(r#"import sonnplan_ipc as s
r = s.build_request(7, [0.5, -1.25, 2.0], [0.0, 0.125, -3.5], deadline_us=1234, flags=s.FLAG_TIMED,
    obstacles=[s.Box(center=(0.3, -0.2, 0.1), half_extents=(0.05, 0.1, 0.2), rotation=(0.0, 0.0, 0.38268343, 0.9238795)),
               s.Box(center=(0.1, 0.2, 0.3), half_extents=(0.4, 0.5, 0.6)),
               s.Sphere(center=(-0.3, 0.25, 0.5), radius=0.07)])
print(bytes(r).hex())
for bad in [lambda: s.build_request(1, [0.0] * 2, [0.0] * 2, obstacles=[s.Sphere((0, 0, 0), 1.0)] * 9),
            lambda: s.build_request(1, [0.0] * 2, [0.0] * 3)]:
    try:
        bad(); print("accepted")
    except ValueError as e:
        print("ValueError", str(e).split(";")[0])
"#);
    let mut want = PlanRequest::new(7, &[0.5, -1.25, 2.0], &[0.0, 0.125, -3.5], 1234);
    want.flags = FLAG_TIMED | FLAG_OBSTACLES;
    want.n_obstacles = 3;
    want.obstacles[0] = Obstacle::new_box(
        [0.3, -0.2, 0.1],
        [0.05, 0.1, 0.2],
        [0.0, 0.0, 0.382_683_43, 0.923_879_5],
    );
    want.obstacles[1] = Obstacle::new_box([0.1, 0.2, 0.3], [0.4, 0.5, 0.6], [0.0; 4]);
    want.obstacles[2] = Obstacle::new_sphere([-0.3, 0.25, 0.5], 0.07);
    let hex: String = bytemuck::bytes_of(&want)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    let l: Vec<&str> = got.lines().collect();
    assert_eq!(l[0], hex, "Python and Rust pack the request differently");
    assert_eq!(l[1], "ValueError 9 obstacles");
    assert_eq!(l[2], "ValueError start has 2 joints, goal 3");
}

#[test]
fn python_sample_follows_the_timing_model() {
    // A right-angle corner: (0,0) -> (1,0) -> (1,1), each segment at 1 rad/s,
    // blends of 0.5 s at the ends and 0.4 s at the corner. Expected values
    // from the model's closed form (constant acceleration in each blend).
    let got = py(r#"from sonnplan_ipc.trajectory import sample, duration
w, t, b = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], [0.25, 1.25, 2.25], [0.5, 0.4, 0.5]
print(duration(t, b))
for x in [-1.0, 0.0, 0.25, 0.75, 1.25, 1.75, 2.25, 2.5, 9.0]:
    q, qd, qdd = sample(w, t, b, x)
    print(' '.join(f'{v:.12f}' for v in q + qd + qdd))
"#);
    let mut lines = got.lines();
    assert_eq!(lines.next().unwrap(), "2.5");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(' ').map(|x| x.parse().unwrap()).collect())
        .collect();
    let rest = |q: [f64; 2]| vec![q[0], q[1], 0.0, 0.0, 0.0, 0.0];
    let want = [
        rest([0.0, 0.0]),                       // before the start: at rest
        rest([0.0, 0.0]),                       // the start
        vec![0.0625, 0.0, 0.5, 0.0, 2.0, 0.0],  // accelerating: ½·2·0.25²
        vec![0.5, 0.0, 1.0, 0.0, 0.0, 0.0],     // cruising on the first segment
        vec![0.95, 0.05, 0.5, 0.5, -2.5, 2.5],  // the corner cut, not stopped at
        vec![1.0, 0.5, 0.0, 1.0, 0.0, 0.0],     // cruising on the second
        vec![1.0, 0.9375, 0.0, 0.5, 0.0, -2.0], // braking
        rest([1.0, 1.0]),                       // the end
        rest([1.0, 1.0]),                       // after the end: at the goal
    ];
    for (k, (g, w)) in rows.iter().zip(&want).enumerate() {
        assert!(
            g.iter().zip(w).all(|(x, y)| (x - y).abs() < 1e-9),
            "sample {k}: {g:?} vs {w:?}"
        );
    }
    assert_eq!(rows.len(), want.len());
}

#[test]
fn python_client_gets_a_smoothed_timed_trajectory() {
    let mut sv = serve_sonn("pytimed", 400);
    let (g, rust) = (&sv.graph, &mut sv.client);
    let q = |i: usize| g.weight(i).iter().map(|&x| x as f32).collect::<Vec<f32>>();
    let (s, t) = (q(2), q(397));
    let mut req = sonnplan_ipc::PlanRequest::new(1, &s, &t, 1_000_000);
    req.flags = sonnplan_ipc::FLAG_SMOOTH | sonnplan_ipc::FLAG_TIMED;
    let mut want = Box::<sonnplan_ipc::PlanResponse>::default();
    rust.request_with(&req, Duration::from_secs(10), |r| *want = *r)
        .unwrap();
    assert_eq!(want.status(), sonnplan_ipc::Status::Ok);
    let n = want.n_waypoints as usize;
    let list = |v: &[f32]| {
        let s: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
        format!("[{}]", s.join(", "))
    };
    let got = py(&format!(
        r#"from sonnplan_ipc import Client, FLAG_SMOOTH, FLAG_TIMED
c = Client(prefix={prefix:?})
r = c.plan({s}, {t}, deadline_us=1_000_000, flags=FLAG_SMOOTH | FLAG_TIMED)
print(r.status.name, r.done_flags & (FLAG_SMOOTH | FLAG_TIMED), r.n_waypoints, r.raw_waypoints)
print(' '.join(repr(x) for x in r.times))
print(' '.join(repr(x) for x in r.blends))
q, qd, qdd = r.sample(r.duration)
print(' '.join(repr(x) for x in q), max(abs(x) for x in qd + qdd))
for k in range(int(r.duration * 1000) + 1):
    q, qd, qdd = r.sample(k / 1000)
    print(k / 1000, ' '.join(repr(x) for x in q + qd + qdd))
"#,
        prefix = sv.prefix,
        s = list(&s),
        t = list(&t),
    ));
    let l: Vec<&str> = got.lines().collect();
    assert_eq!(
        l[0],
        format!(
            "OK {} {n} {}",
            want.done_flags & req.flags,
            want.raw_waypoints
        ),
        "{got}"
    );
    assert!(want.done_flags & sonnplan_ipc::FLAG_TIMED != 0);
    let times: Vec<f32> = l[1].split(' ').map(|x| x.parse().unwrap()).collect();
    let blends: Vec<f32> = l[2].split(' ').map(|x| x.parse().unwrap()).collect();
    assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
    assert_eq!(times[0] * 2.0, blends[0]);
    // At the end: at the goal, at rest.
    let end: Vec<f64> = l[3].split(' ').map(|x| x.parse().unwrap()).collect();
    for j in 0..6 {
        assert!((end[j] - t[j] as f64).abs() < 1e-5, "joint {j}: {}", end[j]);
    }
    assert!(end[6] < 1e-9, "moving at the end: {}", end[6]);
    if want.done_flags & sonnplan_ipc::FLAG_SMOOTH != 0 {
        // Both smoothings finished: the same deterministic answer, and the
        // Python sampler gives what the Rust one gives at every millisecond.
        assert_eq!(
            times,
            want.times[..n],
            "Python and Rust got different times"
        );
        assert_eq!(
            blends,
            want.blends[..n],
            "Python and Rust got different blends"
        );
        let tr = sonnplan_ipc::trajectory::Trajectory::from_response(&want).unwrap();
        for line in &l[4..] {
            let v: Vec<f64> = line.split(' ').map(|x| x.parse().unwrap()).collect();
            let s = tr.sample(v[0]);
            let rust = s.q[..6].iter().chain(&s.qd[..6]).chain(&s.qdd[..6]);
            for (k, (p, r)) in v[1..].iter().zip(rust).enumerate() {
                assert!(
                    (p - r).abs() <= 1e-9 * r.abs().max(1.0),
                    "t {}: {k}: {p} vs {r}",
                    v[0]
                );
            }
        }
        assert_eq!(l.len() - 4, (tr.duration() * 1000.0) as usize + 1);
    }
}

#[test]
fn python_client_plans_against_a_real_server() {
    let (_dir, _srv, prefix) = serve_status("python", "event");
    let mut rust = connect(&prefix, sonnplan_ipc::ClientWait::Event);
    let want = rust
        .plan(&[0.001, 0.0], &[0.5, 0.0], 10_000, Duration::from_secs(5))
        .unwrap();
    let (rc, text) = py_run(&[EXAMPLE, &prefix, "0.001,0", "0.5,0"]);
    assert_eq!(rc, 0, "{text}");
    let first = text.lines().next().unwrap();
    assert!(first.starts_with("OK 53 0x"), "{first}");
    assert_eq!(text.lines().nth(1).unwrap(), "0.0010 0.0000");
    // A negative joint is a value, not an option, for the example too.
    let (rc, text) = py_run(&[EXAMPLE, &prefix, "0.001,-0.001", "0.5,0"]);
    assert_eq!(rc, 0, "{text}");
    assert_eq!(text.lines().nth(1).unwrap(), "0.0010 -0.0010");

    // The result's fields, the numpy view (no copy), statuses as IntEnums,
    // obstacles and flags reaching the service.
    let got = py(&format!(
        r#"import numpy as np
from sonnplan_ipc import Client, Status, Box, Sphere, FLAG_TIMED
c = Client(prefix={prefix:?})
r = c.plan([0.001, 0.0], [0.5, 0.0])
a = r.array
print(r.status.name, r.detail.name, r.n_waypoints, r.dof, r.searches, r.done_flags, r.times, a.shape, a.dtype)
print(np.shares_memory(a, np.ctypeslib.as_array(r.response.waypoints)), bool((a == np.array(r.waypoints, dtype=np.float32)).all()))
print(' '.join(' '.join(repr(x) for x in q) for q in r.waypoints))
print(c.plan([0.0, 0.0], [0.0, 2.0]).status.name, c.plan([float('nan'), 0.0], [0.0, 0.0]).status.name, c.plan([0.0]*6, [0.0]*6).detail.name)
o = c.plan([0.001, 0.0], [0.5, 0.0], obstacles=[Box(center=(0, 0, 0.3), half_extents=(0.1, 0.1, 0.1)), Sphere(center=(0.2, 0, 0.3), radius=-0.1)])
print(o.status.name, o.detail.name, o.detail_index, o.n_waypoints)
t = c.plan([0.001, 0.0], [0.5, 0.0], flags=FLAG_TIMED)
print(t.status.name, t.detail.name, bool(t.done_flags & FLAG_TIMED), t.times is not None and t.times[0] == t.blends[0] / 2 and all(b > a for a, b in zip(t.times, t.times[1:])))
s = c.status()
print(s.ready, s.dof, s.requests >= 6)
"#
    ));
    let l: Vec<&str> = got.lines().collect();
    assert_eq!(l[0], "OK NONE 53 2 1 0 None (53, 2) float32", "{got}");
    assert_eq!(
        l[1], "True True",
        "the array is a view of the response, equal to the rows"
    );
    let rows: Vec<f32> = l[2].split(' ').map(|x| x.parse().unwrap()).collect();
    let want_rows: Vec<f32> = want.waypoints.concat();
    assert_eq!(rows, want_rows, "Python and Rust got different paths");
    assert_eq!(l[3], "NO_PATH INVALID_REQUEST DOF_MISMATCH");
    // This graph has no robot: obstacles are validated (the second one has a
    // negative radius) and then refused, timing is refused. The UR3 cases,
    // where both succeed, are python_client_plans_around_a_box_and_a_sphere_it_sends
    // and python_client_gets_a_smoothed_timed_trajectory.
    assert_eq!(l[4], "INVALID_REQUEST OBSTACLE_BAD_SIZE 1 0");
    assert_eq!(l[5], "INVALID_REQUEST FLAG_COMBINATION False False");
    assert_eq!(l[6], "1 2 True");

    // The command line: plan and bench.
    let cli = |args: &[&str]| {
        let mut all = vec!["-m", "sonnplan_ipc"];
        all.extend_from_slice(&args[..1]);
        all.extend(["--prefix", prefix.as_str()]);
        all.extend_from_slice(&args[1..]);
        py_run(&all)
    };
    let (rc, text) = cli(&[
        "plan",
        "0.001,-0.001", // a negative joint is not an option
        "0.5,0",
    ]);
    assert_eq!(rc, 0, "{text}");
    assert!(
        text.starts_with("status OK  detail NONE (index 0)  waypoints 53  graph version "),
        "{text}"
    );
    assert_eq!(
        text.lines()
            .nth(1)
            .unwrap()
            .split_whitespace()
            .collect::<Vec<_>>(),
        ["q0", "(rad)", "q1", "(rad)"],
        "a header names the columns: {text}"
    );
    let (rc, text) = cli(&["plan", "0.001,0", "0.5,0", "--flags", "0x80"]);
    assert_eq!(rc, 1);
    assert!(
        text.starts_with("status INVALID_REQUEST  detail UNKNOWN_FLAGS (index 0)  graph version "),
        "{text}"
    );
    let (rc, text) = cli(&["bench", "--requests", "50", "0.001,0", "0.5,0"]);
    assert_eq!(rc, 0, "{text}");
    assert!(
        text.starts_with("50 requests; statuses: OK 50\nround trip:     p50 "),
        "{text}"
    );
    let (rc, text) = cli(&["bench", "--requests", "20"]);
    assert_eq!(rc, 0, "{text}");
    assert!(
        text.starts_with("20 requests; statuses: "),
        "zeros of the served dof: {text}"
    );

    // The example with --timed on this robot-less graph reports the refusal.
    let (rc, text) = py_run(&[EXAMPLE, &prefix, "0.001,0", "0.5,0", "--timed"]);
    assert_eq!(rc, 1, "{text}");
    assert!(
        text.contains("refused: INVALID_REQUEST, detail FLAG_COMBINATION"),
        "{text}"
    );
}

#[test]
fn python_example_executes_a_timed_ur3_trajectory() {
    let sv = serve_sonn("pyexample-timed", 400);
    let csv = |i: usize| {
        sv.graph
            .weight(i)
            .iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    // `--` so that argparse does not take a negative first joint for an option.
    let (rc, text) = py_run(&[EXAMPLE, &sv.prefix, "--timed", "--", &csv(2), &csv(397)]);
    assert_eq!(rc, 0, "{text}");
    assert!(text.contains("trajectory: "), "{text}");
}

#[test]
fn python_client_plans_around_a_box_and_a_sphere_it_sends() {
    use sonnplan::robot::Robot;
    use sonnplan::scene::Scene;
    use sonnplan_ipc::Obstacle;

    let mut s = serve_trajectories("pyobstacles");
    let (robot, scene) = (Robot::ur3(), Scene::table_and_barrier());
    // Around the tool at the middle of the unobstructed path: a 3 cm box
    // turned 45° about z, and (for another pair) a 3 cm sphere.
    let turn = [0.0, 0.0, 0.382_683_43, 0.923_879_5];
    let mid = |p: &[Vec<f64>]| tool_tip(&robot, &p[p.len() / 2]);
    let boxed = find_detours(&mut s, 1, |_, _, p| {
        Obstacle::new_box(mid(p), [0.03; 3], turn)
    });
    let sphered = find_detours(&mut s, 1, |_, _, p| Obstacle::new_sphere(mid(p), 0.03));
    let b = boxed.first().expect("a detour around a box");
    let sp = sphered.first().expect("a detour around a sphere");
    let list = |v: &[f32]| {
        let s: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
        format!("[{}]", s.join(", "))
    };
    let o = |d: &Detour| list(&d.obstacle.center);
    let got = py(&format!(
        r#"from sonnplan_ipc import Box, Client, Sphere
c = Client(prefix={prefix:?})
def show(r):
    print(r.status.name, r.detail.name, r.detail_index, r.searches > 1, r.excluded_edges > 0)
    print(' '.join(','.join(repr(x) for x in q) for q in r.waypoints))
show(c.plan({bs}, {bg}, deadline_us=1_000_000,
            obstacles=[Box(center={bc}, half_extents=(0.03, 0.03, 0.03), rotation={turn})]))
show(c.plan({ss}, {sg}, deadline_us=1_000_000, obstacles=[Sphere(center={sc}, radius=0.03)]))
far = Sphere(center=(2.0, 2.0, 2.0), radius=0.1)
for bad in [[far, Box(center={bc}, half_extents=(0.03, -0.03, 0.03))],
            [far, far, Sphere(center=(0.3, float('nan'), 0.2), radius=0.05)],
            [Sphere(center={sc}, radius=-0.03)],
            [far, Box(center=(0.3, 0.0, 0.2), half_extents=(0.05, 0.05, float('inf')))]]:
    r = c.plan({bs}, {bg}, deadline_us=1_000_000, obstacles=bad)
    print(r.status.name, r.detail.name, r.detail_index, r.n_waypoints)
print(c.plan({bs}, {bg}, deadline_us=1_000_000).status.name)
"#,
        prefix = s.prefix,
        bs = list(&b.start),
        bg = list(&b.goal),
        bc = o(b),
        turn = list(&turn),
        ss = list(&sp.start),
        sg = list(&sp.goal),
        sc = o(sp),
    ));
    let l: Vec<&str> = got.lines().collect();
    let path = |line: &str| -> Vec<Vec<f64>> {
        line.split(' ')
            .map(|q| q.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    for (k, d) in [b, sp].into_iter().enumerate() {
        assert_eq!(l[2 * k], "OK NONE 0 True True", "{got}");
        let p = path(l[2 * k + 1]);
        // The service's detour (the same one Rust got), not the direct path
        // through the obstacle; free of it and of the scene for the whole arm.
        assert_eq!(p, d.detour, "case {k}: Python and Rust got different paths");
        assert_ne!(p, d.plain);
        let through = obstacle_clearance(&robot, &d.obstacle, &d.plain);
        assert!(
            through <= 0.0,
            "case {k}: the direct path misses it by {through} m"
        );
        assert_free(&robot, &scene, &d.obstacle, &p);
    }
    assert_eq!(
        &l[4..9],
        [
            "INVALID_REQUEST OBSTACLE_BAD_SIZE 1 0",
            "INVALID_REQUEST OBSTACLE_NON_FINITE 2 0",
            "INVALID_REQUEST OBSTACLE_BAD_SIZE 0 0",
            "INVALID_REQUEST OBSTACLE_NON_FINITE 1 0",
            "OK",
        ],
        "{got}"
    );
}

#[test]
fn python_client_without_a_service_raises_its_own_error_in_time() {
    let prefix = unique_prefix("pynoservice");
    let got = py(&format!(
        r#"import time, sonnplan_ipc as s
t0 = time.monotonic()
try:
    s.Client(prefix={prefix:?}, connect_timeout_s=0.5)
    print("connected")
except s.NoService as e:
    print(round(time.monotonic() - t0, 1))
    print(e)
"#
    ));
    let mut l = got.lines();
    let waited: f64 = l
        .next()
        .unwrap()
        .parse()
        .unwrap_or_else(|_| panic!("{got}"));
    assert!(
        (0.5..5.0).contains(&waited),
        "waited {waited} s for a 0.5 s timeout: {got}"
    );
    let msg = l.next().unwrap();
    assert!(msg.contains(&prefix), "names the prefix: {msg}");
    assert!(msg.contains("sonnplan serve"), "says what to do: {msg}");

    // The command line says the same on stderr and exits with 2, and neither
    // prints iceoryx2's config-file notice.
    let out = Command::new(venv_python())
        .args([
            "-m",
            "sonnplan_ipc",
            "plan",
            "0,0",
            "0,0",
            "--prefix",
            &prefix,
        ])
        .current_dir(env!("CARGO_TARGET_TMPDIR"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.starts_with("error: no planning service on prefix"),
        "{err}"
    );
    assert!(!err.contains("Traceback"), "{err}");
    assert!(!err.contains("No config file"), "{err}");
}

/// Every distribution the machine's `python3` sees, as `name==version` lines.
fn system_python_packages() -> String {
    let out = Command::new("python3")
        .args([
            "-c",
            "import importlib.metadata as m\n\
for d in sorted(f\"{x.metadata['Name']}=={x.version}\" for x in m.distributions()): print(d)",
        ])
        .output()
        .expect("python3 on PATH");
    assert!(out.status.success());
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn python_packages_go_only_into_the_venv_under_target() {
    use crate::support::python::{ensure_package, install_prefix, python, run, target_dir};
    let before = system_python_packages();
    ensure_package("networkx", "3.5");
    assert_eq!(
        run("import networkx; print(networkx.__version__)", None).trim(),
        "3.5"
    );
    assert_eq!(
        before,
        system_python_packages(),
        "installing for the tests changed the machine's Python"
    );
    let prefix = install_prefix(python()).unwrap();
    assert!(
        prefix.starts_with(target_dir().canonicalize().unwrap()),
        "{}",
        prefix.display()
    );
    let refused = install_prefix(std::path::Path::new("python3")).unwrap_err();
    assert!(refused.contains("refusing to pip install"), "{refused}");
}

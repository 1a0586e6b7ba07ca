//! The C API (`ipc/capi`) against a real `sonnplan serve`: the C and C++
//! examples, built here with the system `cc`/`c++` and linked to the built
//! library (C to the `.so`, C++ to the `.a`), plan the same path as the Rust
//! client; refusals come back with their detail; the API's own errors
//! (arguments, wrong thread, missing service) are codes with messages.

use std::ffi::CStr;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use crate::support::*;
use sonnplan_capi::*;
use sonnplan_ipc::{ClientWait, Detail, Obstacle, PlanResponse, StatusResponse, FLAG_TIMED};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The directory with `libsonnplan_capi.{so,a}`: Cargo builds the
/// dev-dependency's library beside the test binaries.
pub(crate) fn lib_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    for d in [deps, deps.parent().unwrap()] {
        if d.join("libsonnplan_capi.so").exists() && d.join("libsonnplan_capi.a").exists() {
            return d.to_path_buf();
        }
    }
    panic!(
        "libsonnplan_capi.{{so,a}} not found beside {}",
        exe.display()
    );
}

/// Compiles the C example (linked to the shared library) or the C++ one
/// (linked to the static library) into `dir`.
fn build_example(dir: &Path, cpp: bool) -> PathBuf {
    let lib = lib_dir();
    let inc = format!("{ROOT}/ipc/include");
    let mut c = if cpp {
        let mut c = Command::new("c++");
        c.args([
            "-std=c++17",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-O2",
            "-I",
            &inc,
        ])
        .arg(format!("{ROOT}/ipc/examples/cpp/plan.cpp"))
        .arg(lib.join("libsonnplan_capi.a"))
        .args(["-lpthread", "-ldl", "-lm", "-lrt"]);
        c
    } else {
        let mut c = Command::new("cc");
        c.args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-O2", "-I", &inc])
            .arg(format!("{ROOT}/ipc/examples/c/plan.c"))
            .arg("-L")
            .arg(&lib)
            .arg("-lsonnplan_capi")
            .arg("-lm")
            .arg(format!("-Wl,-rpath,{}", lib.display()));
        c
    };
    let exe = dir.join(if cpp { "plan_cpp" } else { "plan_c" });
    let st = c.arg("-o").arg(&exe).status().expect("cc / c++ on PATH");
    assert!(
        st.success(),
        "building the {} example failed",
        if cpp { "C++" } else { "C" }
    );
    exe
}

/// Runs an example; returns (exit code, stdout lines).
fn run(exe: &Path, args: &[&str]) -> (i32, Vec<String>) {
    // Cargo's LD_LIBRARY_PATH names target/<profile> before deps/ and would win
    // over the example's rpath: a library left there by an older build loads.
    let out = Command::new(exe)
        .args(args)
        .env_remove("LD_LIBRARY_PATH")
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    (
        out.status.code().unwrap_or(-1),
        text.lines()
            .map(String::from)
            .chain(
                String::from_utf8_lossy(&out.stderr)
                    .lines()
                    .map(|l| format!("stderr: {l}")),
            )
            .collect(),
    )
}

fn parse_rows(lines: &[String]) -> Vec<Vec<f32>> {
    lines
        .iter()
        .take_while(|l| {
            !l.starts_with("times") && !l.starts_with("bench") && !l.starts_with("stderr")
        })
        .map(|l| l.split(' ').map(|x| x.parse::<f32>().unwrap()).collect())
        .collect()
}

#[test]
fn c_and_cpp_examples_plan_the_same_path_as_rust() {
    let dir = tempfile::tempdir().unwrap();
    let c_exe = build_example(dir.path(), false);
    let cpp_exe = build_example(dir.path(), true);
    let (gp, cp) = write_inputs(dir.path(), &status_graph(), STATUS_CONFIG);
    let prefix = unique_prefix("capi");
    let _srv = serve(&prefix, Some(&gp), Some(&cp), "event");
    let mut rust = connect(&prefix, ClientWait::Event);
    let want = rust
        .plan(&[0.001, 0.0], &[0.5, 0.0], 10_000, Duration::from_secs(5))
        .unwrap();
    assert_eq!(want.status, sonnplan_ipc::Status::Ok);
    assert!(want.waypoints.len() > 10, "a real path through the chain");
    for exe in [&c_exe, &cpp_exe] {
        let (rc, l) = run(exe, &[&prefix, "0.001,0", "0.5,0", "--bench", "50"]);
        assert_eq!(rc, 0, "{l:?}");
        let head: Vec<&str> = l[0].split(' ').collect();
        assert_eq!(head[..2], ["OK", "NONE"], "{}", l[0]);
        assert_eq!(head[3], want.waypoints.len().to_string());
        assert_eq!(head[4], format!("{:#x}", want.graph_version));
        let rows = parse_rows(&l[1..]);
        assert_eq!(
            rows,
            want.waypoints,
            "{} and Rust plan different paths",
            exe.display()
        );
        let bench = l.last().unwrap();
        assert!(bench.starts_with("bench 50 p50 "), "{bench}");
    }
    // A refused request: the service's status and detail come through.
    let (rc, l) = run(&c_exe, &[&prefix, "0.001,0", "0.5,0", "--flags", "0x80"]);
    assert_eq!(rc, 1, "{l:?}");
    assert!(
        l[0].starts_with("INVALID_REQUEST UNKNOWN_FLAGS 0 0 "),
        "{l:?}"
    );
    let (rc, l) = run(&cpp_exe, &[&prefix, "0.0,0", "0.0,2.0"]);
    assert_eq!(rc, 1);
    assert!(l[0].starts_with("NO_PATH NONE 0 0 "), "{l:?}");
    // The API's own error: no service under a prefix (exit 2, message on stderr).
    let (rc, l) = run(&c_exe, &[&unique_prefix("capi-none"), "0,0", "1,1"]);
    assert_eq!(rc, 2);
    assert!(l.iter().any(|x| x.contains("sonnplan serve")), "{l:?}");
}

#[test]
fn c_api_samples_the_timed_trajectory_as_rust_does() {
    let dir = tempfile::tempdir().unwrap();
    let c_exe = build_example(dir.path(), false);
    let mut sv = serve_sonn("capitimed", 400);
    let q = |i: usize| -> Vec<f32> { sv.graph.weight(i).iter().map(|&x| x as f32).collect() };
    let (s, t) = (q(2), q(397));
    let flags = sonnplan_ipc::FLAG_SMOOTH | FLAG_TIMED;
    let mut req = sonnplan_ipc::PlanRequest::new(1, &s, &t, 1_000_000);
    req.flags = flags;
    let want = ask(&mut sv.client, &req);
    assert_eq!(want.status(), sonnplan_ipc::Status::Ok);
    let tr = sonnplan_ipc::trajectory::Trajectory::from_response(&want).unwrap();
    let csv = |v: &[f32]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let (rc, l) = run(
        &c_exe,
        &[
            &sv.prefix,
            &csv(&s),
            &csv(&t),
            "--flags",
            &flags.to_string(),
            "--deadline-us",
            "1000000",
        ],
    );
    assert_eq!(rc, 0, "{l:?}");
    let line = l
        .iter()
        .find(|x| x.starts_with("trajectory "))
        .expect("a timed answer");
    let v: Vec<f64> = line[11..].split(' ').map(|x| x.parse().unwrap()).collect();
    // Peaks over 500 Hz samples: within the UR3's limits (3.2 rad/s, 5 rad/s²);
    // the end: the goal.
    assert!(v[1] <= 3.2 && v[2] <= 5.0, "{line}");
    for (j, &g) in t.iter().enumerate() {
        assert_eq!(v[3 + j] as f32, g, "joint {j}: {line}"); // printed with %.9g
    }
    let done: u32 = l[0].split(' ').nth(5).unwrap().parse().unwrap();
    if done & want.done_flags & sonnplan_ipc::FLAG_SMOOTH != 0 {
        // The same deterministic answer: the same duration, the same peaks.
        assert!((v[0] - tr.duration()).abs() < 1e-8 * v[0], "{line}");
        let (mut pv, mut pa) = (0.0f64, 0.0f64);
        for k in 0..=(tr.duration() * 500.0) as usize + 1 {
            let st = tr.sample((k as f64 / 500.0).min(tr.duration()));
            pv = st.qd[..6].iter().fold(pv, |m, x| m.max(x.abs()));
            pa = st.qdd[..6].iter().fold(pa, |m, x| m.max(x.abs()));
        }
        assert!(
            (v[1] - pv).abs() < 1e-6 && (v[2] - pa).abs() < 1e-6,
            "{line}: {pv} {pa}"
        );
    }
    // Not a timed response: a clear refusal.
    let mut r = PlanResponse::default();
    let mut qq = [0f64; 6];
    let e = unsafe {
        sonnplan_trajectory_sample(
            &r,
            0.0,
            qq.as_mut_ptr(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
        )
    };
    assert_eq!(e, SONNPLAN_E_BAD_ARGUMENT);
    assert!(last_error().contains("FLAG_TIMED"), "{}", last_error());
    r = *want;
    let e = unsafe {
        sonnplan_trajectory_sample(
            &r,
            1e9,
            qq.as_mut_ptr(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
        )
    };
    assert_eq!(e, SONNPLAN_E_OK);
    assert_eq!(qq, std::array::from_fn(|j| t[j] as f64));
}

/// The first line of a refusal, truncated after the detail.
fn status_detail(l: &[String]) -> String {
    l[0].split(' ').take(2).collect::<Vec<_>>().join(" ")
}

#[test]
fn c_api_carries_flags_and_obstacles_to_the_service() {
    let dir = tempfile::tempdir().unwrap();
    let c_exe = build_example(dir.path(), false);
    let (gp, cp) = write_inputs(dir.path(), &status_graph(), STATUS_CONFIG);
    let prefix = unique_prefix("capi-flags");
    let _srv = serve(&prefix, Some(&gp), Some(&cp), "event");
    drop(connect(&prefix, ClientWait::Spin));
    // FLAG_TIMED on this graph without a robot: refused as a flag combination
    // (the UR3 case, where it is done: c_api_plans_around_a_box_and_times_the_path_on_the_ur3).
    let (rc, l) = run(
        &c_exe,
        &[
            &prefix,
            "0.001,0",
            "0.5,0",
            "--flags",
            &FLAG_TIMED.to_string(),
        ],
    );
    assert_eq!(rc, 1, "{l:?}");
    assert_eq!(
        status_detail(&l),
        "INVALID_REQUEST FLAG_COMBINATION",
        "{l:?}"
    );
    // An obstacle of negative size: validated before the robot-less service
    // refuses obstacles (FLAG_OBSTACLES is set by the API).
    let (rc, l) = run(
        &c_exe,
        &[&prefix, "0.001,0", "0.5,0", "--sphere", "0.2,0,0.3,-0.1"],
    );
    assert_eq!(rc, 1);
    assert_eq!(
        status_detail(&l),
        "INVALID_REQUEST OBSTACLE_BAD_SIZE",
        "{l:?}"
    );
}

struct SendPtr(*mut SonnplanClient);
// SAFETY: only used to show that the API refuses calls from another thread.
unsafe impl Send for SendPtr {}

fn last_error() -> String {
    unsafe { CStr::from_ptr(sonnplan_last_error()) }
        .to_string_lossy()
        .into_owned()
}

#[test]
fn c_api_errors_are_codes_with_messages() {
    let (_dir, _srv, prefix) = serve_status("capi-errors", "event");
    drop(connect(&prefix, ClientWait::Spin));
    let cprefix = std::ffi::CString::new(prefix.clone()).unwrap();
    unsafe {
        let c = sonnplan_client_open(cprefix.as_ptr(), std::ptr::null());
        assert!(!c.is_null(), "{}", last_error());
        let mut r: Box<PlanResponse> = Box::default();
        let (s, g) = ([0.001f32, 0.0], [0.5f32, 0.0]);
        let plan = |c, dof, obs: *const Obstacle, n, timeout_us, r: &mut PlanResponse| {
            sonnplan_plan(
                c,
                s.as_ptr(),
                g.as_ptr(),
                dof,
                obs,
                n,
                0,
                10_000,
                timeout_us,
                r,
            )
        };
        assert_eq!(
            plan(c, 2, std::ptr::null(), 0, 1_000_000, &mut r),
            SONNPLAN_E_OK
        );
        assert_eq!((r.status, r.n_waypoints), (0, 53));
        assert_eq!(r.waypoint(0), &s);
        let nine = [Obstacle::default(); 9];
        // (dof, obstacles, n, timeout_us) -> (code, message start)
        for (dof, obs, n, timeout_us, want_code, msg) in [
            (
                0,
                std::ptr::null(),
                0,
                1_000_000,
                SONNPLAN_E_BAD_ARGUMENT,
                "dof = 0",
            ),
            (
                9,
                std::ptr::null(),
                0,
                1_000_000,
                SONNPLAN_E_BAD_ARGUMENT,
                "dof = 9",
            ),
            (
                2,
                std::ptr::null(),
                0,
                0,
                SONNPLAN_E_BAD_ARGUMENT,
                "timeout_us is 0",
            ),
            (
                2,
                std::ptr::null(),
                1,
                1_000_000,
                SONNPLAN_E_NULL_ARGUMENT,
                "obstacles is NULL",
            ),
            (
                2,
                nine.as_ptr(),
                9,
                1_000_000,
                SONNPLAN_E_BAD_ARGUMENT,
                "9 obstacles",
            ),
        ] {
            assert_eq!(plan(c, dof, obs, n, timeout_us, &mut r), want_code, "{msg}");
            assert_eq!(sonnplan_last_error_code(), want_code);
            assert!(last_error().starts_with(msg), "{} vs {msg}", last_error());
        }
        // The service's refusal is not an API error.
        assert_eq!(
            plan(c, 1, std::ptr::null(), 0, 1_000_000, &mut r),
            SONNPLAN_E_OK
        );
        assert_eq!(r.detail, Detail::DofMismatch as u32);
        let mut st: Box<StatusResponse> = Box::new(bytemuck::Zeroable::zeroed());
        assert_eq!(sonnplan_status(c, 1_000_000, &mut *st), SONNPLAN_E_OK);
        assert_eq!((st.ready, st.dof), (1, 2));
        assert!(st.requests >= 2, "{}", st.requests);

        // Another thread: refused, and the client still works on its own thread.
        let p = SendPtr(c);
        let (code, msg) = std::thread::spawn(move || {
            let p = p;
            let mut r2: Box<PlanResponse> = Box::default();
            let code = sonnplan_plan(
                p.0,
                s.as_ptr(),
                g.as_ptr(),
                2,
                std::ptr::null(),
                0,
                0,
                10_000,
                1_000_000,
                &mut *r2,
            );
            assert_eq!(sonnplan_client_close(p.0), SONNPLAN_E_WRONG_THREAD);
            (code, last_error())
        })
        .join()
        .unwrap();
        assert_eq!(code, SONNPLAN_E_WRONG_THREAD);
        assert!(msg.contains("another thread"), "{msg}");
        assert!(
            last_error().starts_with("9 obstacles"),
            "last error is per thread"
        );
        assert_eq!(
            plan(c, 2, std::ptr::null(), 0, 1_000_000, &mut r),
            SONNPLAN_E_OK
        );
        assert_eq!(r.status, 0);
        assert_eq!(sonnplan_client_close(c), SONNPLAN_E_OK);

        // No service under a prefix.
        let none = std::ffi::CString::new(unique_prefix("capi-none")).unwrap();
        assert!(sonnplan_client_open(none.as_ptr(), std::ptr::null()).is_null());
        assert_eq!(sonnplan_last_error_code(), SONNPLAN_E_NOT_FOUND);
        assert!(last_error().contains("sonnplan serve"), "{}", last_error());
    }
}

/// A joint vector as the examples' CSV argument.
fn csv(q: &[f32]) -> String {
    q.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

#[test]
fn c_api_plans_around_a_box_and_times_the_path_on_the_ur3() {
    use crate::support::recheck::{clearance, executed_states};
    use sonnplan::robot::Robot;
    use sonnplan::scene::Scene;
    use sonnplan_ipc::FLAG_SMOOTH;

    let dir = tempfile::tempdir().unwrap();
    let c_exe = build_example(dir.path(), false);
    let mut s = serve_trajectories("capi-ur3");
    let (robot, scene) = (Robot::ur3(), Scene::table_and_barrier());
    // An axis-aligned 3 cm box around the tool at the middle of the direct path.
    let mid = |p: &[Vec<f64>]| tool_tip(&robot, &p[p.len() / 2]);
    let found = find_detours(&mut s, 1, |_, _, p| {
        Obstacle::new_box(mid(p), [0.03; 3], [0.0; 4])
    });
    let d = found.first().expect("a detour around a box");
    let c = d.obstacle.center;
    let boxed = format!("{},{},{},0.03,0.03,0.03", c[0], c[1], c[2]);
    let (start, goal) = (csv(&d.start), csv(&d.goal));
    let (rc, l) = run(
        &c_exe,
        &[
            &s.prefix,
            &start,
            &goal,
            "--box",
            &boxed,
            "--deadline-us",
            "1000000",
        ],
    );
    assert_eq!(rc, 0, "{l:?}");
    assert!(l[0].starts_with("OK NONE 0 "), "{l:?}");
    let path: Vec<Vec<f64>> = parse_rows(&l[1..])
        .iter()
        .map(|r| r.iter().map(|&x| x as f64).collect())
        .collect();
    assert_eq!(path, d.detour, "C and Rust got different detours");
    assert_ne!(path, d.plain);
    assert_free(&robot, &scene, &d.obstacle, &path);

    // Smoothed and timed around the same box: times from 0 rising, and the
    // executed curve free of the box and the scene.
    let flags = (FLAG_SMOOTH | FLAG_TIMED).to_string();
    let (rc, l) = run(
        &c_exe,
        &[
            &s.prefix,
            &start,
            &goal,
            "--box",
            &boxed,
            "--deadline-us",
            "1000000",
            "--flags",
            &flags,
        ],
    );
    assert_eq!(rc, 0, "{l:?}");
    let done: u32 = l[0].split(' ').nth(5).unwrap().parse().unwrap();
    assert_ne!(done & FLAG_TIMED, 0, "{l:?}");
    let rows = parse_rows(&l[1..]);
    let times: Vec<f32> = l.iter().find(|x| x.starts_with("times")).unwrap()[6..]
        .split(' ')
        .map(|x| x.parse().unwrap())
        .collect();
    let blends: Vec<f32> = l.iter().find(|x| x.starts_with("blends")).unwrap()[7..]
        .split(' ')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(times.len(), rows.len());
    assert_eq!(blends.len(), rows.len());
    // Times are blend centres: the first blend starts at rest at t = 0.
    assert_eq!(times[0], blends[0] / 2.0);
    assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
    let mut r = Box::<PlanResponse>::default();
    r.dof = 6;
    r.n_waypoints = rows.len() as u32;
    r.done_flags = done;
    for (k, row) in rows.iter().enumerate() {
        r.waypoints[k][..6].copy_from_slice(row);
        r.times[k] = times[k];
        r.blends[k] = blends[k];
    }
    assert_eq!(rows[0].len(), 6);
    let c = clearance(&[d.obstacle], Some(&scene), &executed_states(&r));
    assert!(c.distance > 0.0, "the executed timed path touches: {c:?}");
}

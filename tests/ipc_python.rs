//! The Python mirror (`ipc/python/sonnplan_ipc.py`) on the official iceoryx2
//! package: same layouts and type names as Rust, and a real plan against a
//! spawned `sonnplan serve`.

mod python_common;
mod service_common;

use std::process::Command;

use service_common::*;

const PY_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/ipc/python");
const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/ipc/examples/python/plan.py");

fn py(code: &str) -> String {
    python_common::run(code, Some(std::path::Path::new(PY_DIR)))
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
            "id:0 graph_version:8 status:16 dof:20 n_waypoints:24 compute_ns:28 detail:32 detail_index:36 searches:40 excluded_edges:44 done_flags:48 raw_waypoints:52 path_length:56 duration_s:60 waypoints:{} times:{}",
            std::mem::offset_of!(PlanResponse, waypoints), std::mem::offset_of!(PlanResponse, times))),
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
fn python_client_plans_against_a_real_server() {
    python_common::ensure_package("iceoryx2", "0.10.0");
    let dir = tempfile::tempdir().unwrap();
    let (gp, cp) = write_inputs(dir.path(), &status_graph(), STATUS_CONFIG);
    let prefix = unique_prefix("python");
    let _srv = serve(&prefix, Some(&gp), Some(&cp), "event");
    drop(connect(&prefix, sonnplan_ipc::ClientWait::Spin)); // wait until up
    let out = Command::new("python3")
        .args([EXAMPLE, &prefix, "0.001,0", "0.5,0"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let first = text.lines().next().unwrap();
    assert!(first.starts_with("OK 53 0x"), "{first}");
    assert_eq!(text.lines().nth(1).unwrap(), "0.0010 0.0000");
    // Statuses come through as the IntEnum.
    let got = py(&format!(
        "from sonnplan_ipc import Client, Status\n\
c = Client(prefix={prefix:?})\n\
print(c.plan([0.0, 0.0], [0.0, 2.0]).status.name, c.plan([float('nan'), 0.0], [0.0, 0.0]).status.name, c.plan([0.0]*6, [0.0]*6).detail.name)\n"
    ));
    assert_eq!(got.trim(), "NO_PATH INVALID_REQUEST DOF_MISMATCH");
}

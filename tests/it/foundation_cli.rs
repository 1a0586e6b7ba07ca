//! The `sonnplan` binary: fk output, and `check` exit codes on bad and colliding data.

fn sonnplan(args: &[&str]) -> std::process::Output {
    crate::support::sonnplan()
        .args(args)
        .output()
        .expect("the binary runs")
}

#[test]
fn fk_json_prints_the_check_value() {
    let out = sonnplan(&["fk", "--q", "0,0,0,0,0,0", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
    assert_eq!(keys.len(), 3, "{v}");
    assert_eq!(v["frame"], "tool0");
    let p: Vec<f64> = serde_json::from_value(v["position"].clone()).unwrap();
    for (a, b) in p.iter().zip([0.4569, 0.19425, 0.06655]) {
        assert!((a - b).abs() < 1e-6, "{p:?}");
    }
    let q: Vec<f64> = serde_json::from_value(v["quaternion_xyzw"].clone()).unwrap();
    assert_eq!(q.len(), 4);
    assert!(
        (q[1].abs() - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-6
            && (q[2].abs() - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-6
    );
}

#[test]
fn fk_refuses_bad_q() {
    for q in ["0,0,0", "0,0,x,0,0,0", "0,0,9,0,0,0", "0,0,NaN,0,0,0"] {
        let out = sonnplan(&["fk", "--q", q]);
        assert!(!out.status.success(), "--q {q} accepted");
        assert!(!out.stderr.is_empty());
    }
}

const H: &str = "trajectory,step,q0,q1,q2,q3,q4,q5\n";

fn check_text(text: &str) -> std::process::Output {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("d.csv");
    std::fs::write(&p, text).unwrap();
    sonnplan(&["check", "--data", p.to_str().unwrap()])
}

#[test]
fn check_exits_non_zero_on_each_kind_of_bad_csv() {
    let cases: [(&str, String); 10] = [
        ("empty file", String::new()),
        ("bad header", "traj,step,a\n".into()),
        ("header joints", "trajectory,step,q0\n0,0,1\n".into()),
        ("empty data set", H.into()),
        ("column count", format!("{H}0,0,1,2\n")),
        ("not a number", format!("{H}0,0,1,2,zwei,0,0,0\n")),
        ("NaN", format!("{H}0,0,1,2,NaN,0,0,0\n")),
        ("outside limits", format!("{H}0,0,0,0,4,0,0,0\n")),
        ("steps out of order", format!("{H}0,1,0,0,0,0,0,0\n")),
        (
            "not contiguous",
            format!("{H}0,0,0,-1.5,0,0,0,0\n1,0,0,-1.5,0,0,0,0\n0,1,0,-1.5,0,0,0,0\n"),
        ),
    ];
    for (what, text) in cases {
        let out = check_text(&text);
        assert!(!out.status.success(), "{what}: accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("error"), "{what}: {err}");
    }
    let out = sonnplan(&["check", "--data", "/nonexistent/file.csv"]);
    assert!(!out.status.success());
}

#[test]
fn check_exits_non_zero_on_a_colliding_trajectory_and_zero_on_generated_data() {
    use sonnplan::robot::{ik::tool_down_pose, Robot};
    let r = Robot::ur3();
    let reference = [0.5, -1.3, 1.6, -1.9, -1.57, 0.0];
    let qa = r
        .ik_nearest(&tool_down_pose([0.3, 0.12, 0.10], 0.0), &reference)
        .unwrap();
    let qb = r
        .ik_nearest(&tool_down_pose([0.3, -0.12, 0.10], 0.0), &reference)
        .unwrap();
    let row = |k: usize, q: &[f64]| {
        let v: Vec<String> = q.iter().map(|x| x.to_string()).collect();
        format!("0,{k},{}\n", v.join(","))
    };
    let out = check_text(&format!("{H}{}{}", row(0, &qa), row(1, &qb)));
    assert!(!out.status.success(), "a swing through the barrier passed");
    assert!(String::from_utf8_lossy(&out.stdout).contains("barrier"));

    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("g.csv");
    let p = p.to_str().unwrap();
    let out = sonnplan(&["generate", "--trajectories", "5", "--seed", "3", "--out", p]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = sonnplan(&["check", "--data", p]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn plot_data_writes_a_png_and_refuses_bad_joints() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("g.csv");
    let png = dir.path().join("g.png");
    let (csv, png) = (csv.to_str().unwrap(), png.to_str().unwrap());
    let out = sonnplan(&["generate", "--trajectories", "4", "--out", csv]);
    assert!(out.status.success());
    let out = sonnplan(&["plot", "data", "--data", csv, "--out", png]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let out = sonnplan(&[
        "plot", "data", "--data", csv, "--out", png, "--joints", "0,1,9",
    ]);
    assert!(!out.status.success());
}

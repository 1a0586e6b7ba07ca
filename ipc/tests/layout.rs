//! The C header mirrors the Rust layouts: compile a program against
//! `include/sonnplan.h` with the system `cc`, print every sizeof/offsetof,
//! compare with the Rust types.

use std::fmt::Write as _;
use std::process::Command;

use iceoryx2::prelude::ZeroCopySend;
use sonnplan_ipc::*;

macro_rules! layout {
    ($out:ident, $t:ident, [$($f:ident),* $(,)?]) => {{
        let z: $t = bytemuck::Zeroable::zeroed();
        $out.push((stringify!($t).to_string(), String::new(), 0usize, std::mem::size_of::<$t>()));
        $(
            $out.push((
                stringify!($t).to_string(),
                stringify!($f).to_string(),
                std::mem::offset_of!($t, $f),
                std::mem::size_of_val(&z.$f),
            ));
        )*
        let _ = z;
    }};
}

fn rust_layouts() -> Vec<(String, String, usize, usize)> {
    let mut v = Vec::new();
    layout!(v, Obstacle, [kind, _pad, center, half_extents, rotation]);
    layout!(
        v,
        PlanRequest,
        [
            id,
            reply_token,
            dof,
            flags,
            deadline_us,
            n_obstacles,
            start,
            goal,
            obstacles
        ]
    );
    layout!(
        v,
        PlanResponse,
        [
            id,
            graph_version,
            status,
            dof,
            n_waypoints,
            compute_ns,
            detail,
            detail_index,
            searches,
            excluded_edges,
            done_flags,
            raw_waypoints,
            path_length,
            duration_s,
            waypoints,
            times,
            blends,
            edges_checked,
            bridge_nodes
        ]
    );
    layout!(v, StatusRequest, [reserved]);
    layout!(
        v,
        StatusResponse,
        [
            pid,
            wait_mode,
            uptime_ms,
            graph_version,
            ready,
            dof,
            n_neurons,
            n_edges,
            requests,
            statuses,
            compute_hist,
            graph_path_len,
            _pad,
            graph_path,
            swap,
            bridged
        ]
    );
    layout!(
        v,
        GraphNotice,
        [
            version,
            size,
            checksum,
            path_len,
            dof,
            published_unix_ns,
            publisher_pid,
            _pad,
            path
        ]
    );
    layout!(
        v,
        SwapState,
        [
            active_version,
            active_checksum,
            swaps,
            refusals,
            last_swap_pause_ns,
            max_swap_pause_ns,
            last_publish_to_active_ns,
            last_refusal_version,
            notices,
            loading_version,
            refusal_code,
            reason_len,
            active_path_len,
            _pad,
            active_path,
            reason
        ]
    );
    v
}

#[test]
fn c_header_matches_rust_layout() {
    let rust = rust_layouts();
    let mut c = String::from(
        "#include <stdio.h>\n#include <stddef.h>\n#include \"sonnplan.h\"\nint main(void) {\n",
    );
    for (t, f, _, _) in &rust {
        let ct = format!("Sonnplan{t}");
        if f.is_empty() {
            writeln!(c, "  printf(\"{t}  0 %zu\\n\", sizeof({ct}));").unwrap();
        } else {
            writeln!(
                c,
                "  printf(\"{t} {f} %zu %zu\\n\", offsetof({ct}, {f}), sizeof((({ct}*)0)->{f}));"
            )
            .unwrap();
        }
    }
    c.push_str("  return 0;\n}\n");
    let dir = tempfile_dir("layout");
    let src = dir.join("layout.c");
    let exe = dir.join("layout");
    std::fs::write(&src, c).unwrap();
    let inc = concat!(env!("CARGO_MANIFEST_DIR"), "/include");
    let st = Command::new("cc")
        .args(["-std=c11", "-Wall", "-Werror", "-I", inc, "-o"])
        .arg(&exe)
        .arg(&src)
        .status()
        .expect("a C compiler `cc` on PATH");
    assert!(st.success(), "C layout program did not compile");
    let out = Command::new(&exe).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let c_lines: Vec<&str> = text.lines().collect();
    assert_eq!(c_lines.len(), rust.len());
    for ((t, f, off, size), line) in rust.iter().zip(c_lines) {
        let want = if f.is_empty() {
            format!("{t}  0 {size}")
        } else {
            format!("{t} {f} {off} {size}")
        };
        assert_eq!(line, want, "C and Rust disagree");
    }
    let _ = std::fs::remove_dir_all(dir);
}

fn tempfile_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("sonnplan-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn status_values_match_the_header() {
    let h = include_str!("../include/sonnplan.h");
    for s in Status::ALL {
        let line = format!("SONNPLAN_{} = {}", s.name(), s as u32);
        assert!(h.contains(&line), "header lacks `{line}`");
    }
    for (d, name) in Detail::ALL {
        let line = format!("SONNPLAN_DETAIL_{name} = {}", d as u32);
        assert!(h.contains(&line), "header lacks `{line}`");
    }
    for (name, v) in [
        ("OBSTACLES", FLAG_OBSTACLES),
        ("SMOOTH", FLAG_SMOOTH),
        ("TIMED", FLAG_TIMED),
        ("LENGTH_METRIC", FLAG_LENGTH_METRIC),
    ] {
        let line = format!(
            "#define SONNPLAN_FLAG_{name} (1u << {})",
            v.trailing_zeros()
        );
        assert!(h.contains(&line), "header lacks `{line}`");
    }
    let line = format!("#define SONNPLAN_DEFAULT_DEADLINE_US {DEFAULT_DEADLINE_US}u");
    assert!(h.contains(&line), "header lacks `{line}`");
    let py = include_str!("../python/sonnplan_ipc/__init__.py");
    let line = format!(
        "DEFAULT_DEADLINE_US = {}_{:03}",
        DEFAULT_DEADLINE_US / 1000,
        DEFAULT_DEADLINE_US % 1000
    );
    assert!(py.contains(&line), "the Python package lacks `{line}`");
    for (name, v) in [
        ("BRIDGED_START", DONE_BRIDGED_START),
        ("BRIDGED_GOAL", DONE_BRIDGED_GOAL),
        ("BRIDGED_CUT", DONE_BRIDGED_CUT),
    ] {
        let line = format!(
            "#define SONNPLAN_DONE_{name} (1u << {})",
            v.trailing_zeros()
        );
        assert!(h.contains(&line), "header lacks `{line}`");
    }
    for (name, tn) in [
        ("PLAN_REQUEST", unsafe { PlanRequest::type_name() }),
        ("PLAN_RESPONSE", unsafe { PlanResponse::type_name() }),
        ("STATUS_RESPONSE", unsafe { StatusResponse::type_name() }),
        ("GRAPH_NOTICE", unsafe { GraphNotice::type_name() }),
        ("SWAP_STATE", unsafe { SwapState::type_name() }),
    ] {
        assert!(
            h.contains(&format!("SONNPLAN_TYPE_NAME_{name} \"{tn}\"")),
            "{name}"
        );
    }
}

#[test]
fn c_example_compiles_and_runs() {
    let dir = tempfile_dir("c-example");
    std::fs::create_dir_all(&dir).unwrap();
    let exe = dir.join("request");
    let root = env!("CARGO_MANIFEST_DIR");
    let st = Command::new("cc")
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(format!("{root}/include"))
        .arg("-o")
        .arg(&exe)
        .arg(format!("{root}/examples/c/request.c"))
        .arg("-lm")
        .status()
        .expect("cc");
    assert!(st.success());
    let out = Command::new(&exe).output().unwrap();
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8(out.stdout).unwrap().trim(),
        format!(
            "sonnplan::PlanRequest {} sonnplan::PlanResponse {} check 0",
            size_of::<PlanRequest>(),
            size_of::<PlanResponse>()
        )
    );
}

//! `include/sonnplan_client.h` declares exactly the functions this crate
//! exports, with the same signatures: a C program assigns each one to a
//! pointer of the declared type (any mismatch is a compile error under
//! `-Werror`), links the built library and calls the side-effect-free ones.

use std::ffi::c_char;
use std::process::Command;

use sonnplan_capi::*;
use sonnplan_ipc::{Obstacle, PlanResponse, StatusResponse};

/// (C return type, name, C parameters); each checked against the Rust
/// signature in `rust_signatures_match` below.
const FUNCTIONS: &[(&str, &str, &str)] = &[
    ("void", "sonnplan_client_options_default", "SonnplanClientOptions *"),
    ("SonnplanClient *", "sonnplan_client_open", "const char *, const SonnplanClientOptions *"),
    (
        "int32_t",
        "sonnplan_plan",
        "SonnplanClient *, const float *, const float *, uint32_t, const SonnplanObstacle *, uint32_t, uint32_t, uint32_t, uint64_t, SonnplanPlanResponse *",
    ),
    ("int32_t", "sonnplan_status", "SonnplanClient *, uint64_t, SonnplanStatusResponse *"),
    ("int32_t", "sonnplan_client_close", "SonnplanClient *"),
    ("const char *", "sonnplan_last_error", "void"),
    ("int32_t", "sonnplan_last_error_code", "void"),
    ("const char *", "sonnplan_status_name", "uint32_t"),
    ("const char *", "sonnplan_detail_name", "uint32_t"),
    (
        "int32_t",
        "sonnplan_trajectory_sample",
        "const SonnplanPlanResponse *, double, double *, double *, double *",
    ),
    ("int32_t", "sonnplan_trajectory_duration", "const SonnplanPlanResponse *, double *"),
];

#[test]
fn rust_signatures_match() {
    // The same table in Rust types: a change of a Rust signature fails to compile here.
    let _: unsafe extern "C" fn(*mut SonnplanClientOptions) = sonnplan_client_options_default;
    let _: unsafe extern "C" fn(
        *const c_char,
        *const SonnplanClientOptions,
    ) -> *mut SonnplanClient = sonnplan_client_open;
    let _: unsafe extern "C" fn(
        *mut SonnplanClient,
        *const f32,
        *const f32,
        u32,
        *const Obstacle,
        u32,
        u32,
        u32,
        u64,
        *mut PlanResponse,
    ) -> i32 = sonnplan_plan;
    let _: unsafe extern "C" fn(*mut SonnplanClient, u64, *mut StatusResponse) -> i32 =
        sonnplan_status;
    let _: unsafe extern "C" fn(*mut SonnplanClient) -> i32 = sonnplan_client_close;
    let _: extern "C" fn() -> *const c_char = sonnplan_last_error;
    let _: extern "C" fn() -> i32 = sonnplan_last_error_code;
    let _: extern "C" fn(u32) -> *const c_char = sonnplan_status_name;
    let _: extern "C" fn(u32) -> *const c_char = sonnplan_detail_name;
    let _: unsafe extern "C" fn(*const PlanResponse, f64, *mut f64, *mut f64, *mut f64) -> i32 =
        sonnplan_trajectory_sample;
    let _: unsafe extern "C" fn(*const PlanResponse, *mut f64) -> i32 =
        sonnplan_trajectory_duration;

    // Every exported function is in the table, and every header declaration.
    let src = include_str!("../src/lib.rs");
    let mut exported: Vec<&str> = src
        .split("extern \"C\" fn ")
        .skip(1)
        .map(|s| s.split('(').next().unwrap().trim())
        .collect();
    let header = include_str!("../../include/sonnplan_client.h");
    let mut declared: Vec<&str> = header
        .lines()
        .filter(|l| !l.starts_with(' ') && !l.starts_with('/') && !l.starts_with('#'))
        .filter_map(|l| {
            let (head, _) = l.split_once('(')?;
            head.rsplit([' ', '*'])
                .next()
                .filter(|n| n.starts_with("sonnplan_"))
        })
        .collect();
    let mut table: Vec<&str> = FUNCTIONS.iter().map(|f| f.1).collect();
    exported.sort();
    declared.sort();
    table.sort();
    assert_eq!(exported, table, "exported functions vs the test's table");
    assert_eq!(declared, table, "header declarations vs the test's table");
}

/// The directory holding the built `libsonnplan_capi.so` (Cargo puts the
/// test's dependencies, this crate's cdylib among them, beside the test).
pub fn lib_dir() -> std::path::PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    for d in [deps, deps.parent().unwrap()] {
        if d.join("libsonnplan_capi.so").exists() {
            return d.to_path_buf();
        }
    }
    panic!("libsonnplan_capi.so not found beside {}", exe.display());
}

#[test]
fn c_header_declarations_compile_link_and_match() {
    let inc = concat!(env!("CARGO_MANIFEST_DIR"), "/../include");
    let mut c = String::from(
        "#include <stdio.h>\n#include <stddef.h>\n#include <string.h>\n#include \"sonnplan_client.h\"\nint main(void) {\n",
    );
    for (ret, name, args) in FUNCTIONS {
        c.push_str(&format!(
            "  {ret} (*p_{name})({args}) = {name};\n  (void)p_{name};\n"
        ));
    }
    c.push_str(
        r#"  printf("%zu %zu %zu %zu %zu %zu\n", sizeof(SonnplanClientOptions),
         offsetof(SonnplanClientOptions, wait), offsetof(SonnplanClientOptions, notify_server),
         offsetof(SonnplanClientOptions, connect_timeout_ms), offsetof(SonnplanClientOptions, reserved),
         offsetof(SonnplanClientOptions, iceoryx2_config));
  printf("%d %d %d %d %d %d %d %d %d %u %u\n", SONNPLAN_E_OK, SONNPLAN_E_NULL_ARGUMENT,
         SONNPLAN_E_BAD_ARGUMENT, SONNPLAN_E_NOT_FOUND, SONNPLAN_E_TIMEOUT, SONNPLAN_E_IPC,
         SONNPLAN_E_CONFIG, SONNPLAN_E_WRONG_THREAD, SONNPLAN_E_PANIC,
         SONNPLAN_CLIENT_WAIT_EVENT, SONNPLAN_CLIENT_WAIT_SPIN);
  printf("%s %s %s %s\n", sonnplan_status_name(SONNPLAN_NO_PATH), sonnplan_status_name(999),
         sonnplan_detail_name(SONNPLAN_DETAIL_FLAG_COMBINATION), sonnplan_detail_name(999));
  SonnplanClientOptions o;
  memset(&o, 0xff, sizeof o);
  sonnplan_client_options_default(&o);
  printf("%u %u %u %d\n", o.wait, o.notify_server, o.connect_timeout_ms, o.iceoryx2_config == NULL);
  printf("%d %d [%s]\n", sonnplan_client_close(NULL), sonnplan_last_error_code(), sonnplan_last_error());
  SonnplanPlanResponse r;
  int32_t e = sonnplan_plan(NULL, NULL, NULL, 6, NULL, 0, 0, 1000, 1000, &r);
  printf("%d %d %s\n", e, sonnplan_last_error_code(), sonnplan_last_error());
  return 0;
}
"#,
    );
    let dir = std::env::temp_dir().join(format!("sonnplan-capi-header-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = dir.join("decl.c");
    let exe = dir.join("decl");
    std::fs::write(&src, c).unwrap();
    let lib = lib_dir();
    let st = Command::new("cc")
        .args([
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-pedantic-errors",
            "-Werror",
            "-I",
            inc,
            "-o",
        ])
        .arg(&exe)
        .arg(&src)
        .arg("-L")
        .arg(&lib)
        .arg("-lsonnplan_capi")
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .status()
        .expect("a C compiler `cc` on PATH");
    assert!(
        st.success(),
        "the header's declarations do not compile or link"
    );
    let out = Command::new(&exe).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let l: Vec<&str> = text.lines().collect();
    use std::mem::{offset_of, size_of};
    assert_eq!(
        l[0],
        format!(
            "{} {} {} {} {} {}",
            size_of::<SonnplanClientOptions>(),
            offset_of!(SonnplanClientOptions, wait),
            offset_of!(SonnplanClientOptions, notify_server),
            offset_of!(SonnplanClientOptions, connect_timeout_ms),
            offset_of!(SonnplanClientOptions, reserved),
            offset_of!(SonnplanClientOptions, iceoryx2_config)
        ),
        "SonnplanClientOptions layout"
    );
    assert_eq!(
        l[1],
        format!(
            "{SONNPLAN_E_OK} {SONNPLAN_E_NULL_ARGUMENT} {SONNPLAN_E_BAD_ARGUMENT} {SONNPLAN_E_NOT_FOUND} {SONNPLAN_E_TIMEOUT} {SONNPLAN_E_IPC} {SONNPLAN_E_CONFIG} {SONNPLAN_E_WRONG_THREAD} {SONNPLAN_E_PANIC} {SONNPLAN_CLIENT_WAIT_EVENT} {SONNPLAN_CLIENT_WAIT_SPIN}"
        ),
        "error codes / wait modes"
    );
    assert_eq!(l[2], "NO_PATH UNKNOWN FLAG_COMBINATION UNKNOWN");
    assert_eq!(l[3], "0 1 0 1");
    assert_eq!(l[4], "0 0 []", "close(NULL) is a no-op and no error");
    assert_eq!(
        l[5],
        format!("{SONNPLAN_E_NULL_ARGUMENT} {SONNPLAN_E_NULL_ARGUMENT} client is NULL")
    );
    let _ = std::fs::remove_dir_all(dir);
}

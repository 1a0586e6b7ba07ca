//! The hot-swap wire types in the Python mirror: same size, alignment, field
//! offsets and type names as Rust (the C header is checked in ipc/tests/layout.rs).

use std::mem::{align_of, offset_of, size_of};
use std::process::Command;

use iceoryx2::prelude::ZeroCopySend;
use sonnplan_ipc::{GraphNotice, RefusalCode, StatusResponse, SwapState};

use crate::support::python::PY_DIR;

#[test]
fn python_swap_layouts_match_rust() {
    let out = Command::new("python3")
        .arg("-c")
        .arg(
            r#"import ctypes, sonnplan_ipc as s
for t in [s.GraphNotice, s.SwapState]:
    print(t.type_name(), ctypes.sizeof(t), ctypes.alignment(t), ' '.join(f'{n}:{getattr(t, n).offset}' for n, _ in t._fields_))
print(s.StatusResponse.swap.offset, ctypes.sizeof(s.StatusResponse))
print(' '.join(f'{x.value}' for x in s.RefusalCode))
"#,
        )
        .env("PYTHONPATH", PY_DIR)
        .output()
        .expect("python3 on PATH");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let l: Vec<&str> = text.lines().collect();
    let gn = format!(
        "{} {} {} version:0 size:8 checksum:16 path_len:24 dof:28 published_unix_ns:32 publisher_pid:40 _pad:44 path:{}",
        unsafe { GraphNotice::type_name() },
        size_of::<GraphNotice>(),
        align_of::<GraphNotice>(),
        offset_of!(GraphNotice, path)
    );
    assert_eq!(l[0], gn);
    let ss = format!(
        "{} {} {} active_version:0 active_checksum:8 swaps:16 refusals:24 last_swap_pause_ns:32 max_swap_pause_ns:40 last_publish_to_active_ns:48 last_refusal_version:56 notices:64 loading_version:72 refusal_code:{} reason_len:{} active_path_len:{} _pad:{} active_path:{} reason:{}",
        unsafe { SwapState::type_name() },
        size_of::<SwapState>(),
        align_of::<SwapState>(),
        offset_of!(SwapState, refusal_code),
        offset_of!(SwapState, reason_len),
        offset_of!(SwapState, active_path_len),
        offset_of!(SwapState, _pad),
        offset_of!(SwapState, active_path),
        offset_of!(SwapState, reason),
    );
    assert_eq!(l[1], ss);
    assert_eq!(
        l[2],
        format!(
            "{} {}",
            offset_of!(StatusResponse, swap),
            size_of::<StatusResponse>()
        )
    );
    let codes: Vec<String> = RefusalCode::ALL
        .iter()
        .map(|c| (*c as u32).to_string())
        .collect();
    assert_eq!(l[3], codes.join(" "));
}

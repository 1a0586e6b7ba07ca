//! The trust boundary at start-up and shutdown, real processes: a FIFO as the
//! start-up graph fails fast; SIGTERM stops a service whose loader is busy
//! with a huge file (after a FIFO notice, which used to hang it); a squatted
//! runtime directory (wrong mode, wrong owner) is refused; a second user gets
//! "permission denied, ask the owner". The hostile files under load are in
//! `swap_load`.

mod swap_common;

use std::os::unix::fs::PermissionsExt as _;
use std::os::unix::process::CommandExt as _;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use sonnplan::graph::file::format::{header_crc, Header, HEADER_LEN};
use sonnplan_ipc::ClientWait;
use swap_common::*;

const T: Duration = Duration::from_secs(30);

fn mkfifo(p: &Path) {
    let c = std::ffi::CString::new(p.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
}

fn is_root() -> bool {
    unsafe { libc::geteuid() == 0 }
}

#[test]
fn a_fifo_as_start_up_graph_fails_fast_with_a_clear_message() {
    let s = setup();
    let fifo = s.dir.path().join("fifo.sonn");
    mkfifo(&fifo);
    let prefix = unique_prefix("fifo");
    let (ok, _, err) = run(
        &[
            "serve",
            "--prefix",
            &prefix,
            "--graph",
            fifo.to_str().unwrap(),
        ],
        T,
    );
    assert!(!ok);
    assert!(err.contains("FIFO, not a regular file"), "{err}");
    // A FIFO without the `.sonn` extension (the JSON path) too.
    let fifo2 = s.dir.path().join("fifo.json");
    mkfifo(&fifo2);
    let (ok, _, err) = run(
        &[
            "serve",
            "--prefix",
            &prefix,
            "--graph",
            fifo2.to_str().unwrap(),
        ],
        T,
    );
    assert!(!ok);
    assert!(err.contains("not a regular file"), "{err}");
}

#[test]
fn sigterm_stops_the_service_during_a_long_load() {
    let s = setup();
    // A generous bound, so the big file is still loading when SIGTERM comes.
    std::fs::write(
        &s.config,
        format!("{CONFIG}\n[swap]\nload_timeout_ms = 600000\nmax_graph_bytes = 2147483648\n"),
    )
    .unwrap();
    write_version(&s.graphs, &chain_graph(100, 0), 1);
    let prefix = unique_prefix("sigterm");
    let mut srv = serve(&prefix, &s, "event");
    let mut c = connect(&prefix, ClientWait::Spin);
    let gd = s.graphs.display().to_string();
    // A FIFO notice first: it used to leave the loader stuck in `open`.
    let fifo = s.graphs.join("graph-v000002.sonn");
    mkfifo(&fifo);
    let (ok, out, _) = run(
        &["publish", fifo.to_str().unwrap(), "--unchecked", "--json"]
            .into_iter()
            .chain(["--prefix", &prefix, "--graph-dir", &gd])
            .collect::<Vec<_>>(),
        T,
    );
    assert!(!ok && out.contains("FIFO"), "{out}");
    // A 1 GiB file with a valid header (sparse, payload CRC wrong): the
    // loader copies and checks all of it, which takes a while.
    let good = write_version(s.dir.path(), &chain_graph(100, 3), 3);
    let big = s.graphs.join("graph-v000003.sonn");
    let mut b = std::fs::read(&good).unwrap();
    let mut h: Header = bytemuck::pod_read_unaligned(&b[..HEADER_LEN]);
    h.file_len = 1 << 30;
    h.header_crc32 = header_crc(&h);
    b[..HEADER_LEN].copy_from_slice(bytemuck::bytes_of(&h));
    std::fs::write(&big, &b).unwrap();
    std::fs::File::options()
        .write(true)
        .open(&big)
        .unwrap()
        .set_len(1 << 30)
        .unwrap();
    let publisher = Proc(
        sonnplan()
            .args(["publish", big.to_str().unwrap(), "--unchecked", "--json"])
            .args(["--prefix", &prefix, "--graph-dir", &gd])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    wait_status(&mut c, T, "the loader busy with v3", |st| {
        st.swap.loading_version == 3
    });
    unsafe { libc::kill(srv.pid() as i32, libc::SIGTERM) };
    let t0 = Instant::now();
    let status = loop {
        if let Some(st) = srv.0.try_wait().unwrap() {
            break st;
        }
        assert!(
            t0.elapsed() < T,
            "SIGTERM did not stop the service within {T:?}"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    assert!(status.success(), "{status:?}");
    drop(publisher);
}

/// `sonnplan serve` with `SONNPLAN_RUNTIME_DIR=dir`: (success, stderr).
fn serve_in(dir: &Path, prefix: &str, limit: Duration) -> (bool, String) {
    let mut child = sonnplan()
        .args(["serve", "--prefix", prefix, "--max-requests", "0"])
        .env(sonnplan_ipc::runtime::RUNTIME_DIR_ENV, dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > limit {
            let _ = child.kill();
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn a_squatted_runtime_directory_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("squat");
    // Open to others: someone else could plant services in it.
    let open = t.path().join("open");
    std::fs::create_dir(&open).unwrap();
    std::fs::set_permissions(&open, std::fs::Permissions::from_mode(0o755)).unwrap();
    let (ok, err) = serve_in(&open, &prefix, T);
    assert!(!ok);
    assert!(err.contains("mode 0755") && err.contains("0700"), "{err}");
    // Created if missing, 0700.
    let fresh = t.path().join("fresh");
    let (_, _) = serve_in(&fresh, &prefix, Duration::from_millis(1500));
    let mode = std::fs::metadata(&fresh).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o700);
    if !is_root() {
        println!("skipped the wrong-owner case: it needs root to chown a directory");
        return;
    }
    // Another user's directory (0700, but not ours).
    let theirs = t.path().join("theirs");
    std::fs::create_dir(&theirs).unwrap();
    std::fs::set_permissions(&theirs, std::fs::Permissions::from_mode(0o700)).unwrap();
    std::os::unix::fs::chown(&theirs, Some(65534), Some(65534)).unwrap();
    let (ok, err) = serve_in(&theirs, &prefix, T);
    assert!(!ok);
    assert!(
        err.contains("belongs to uid 65534") && err.contains("permission denied"),
        "{err}"
    );
}

#[test]
fn a_second_user_gets_permission_denied_ask_the_owner() {
    if !is_root() {
        println!("skipped: running a command as another user needs root");
        return;
    }
    let t = tempfile::tempdir().unwrap();
    // The other user must be able to reach the runtime directory's name.
    std::fs::set_permissions(t.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
    let rt = t.path().join("rt");
    let prefix = unique_prefix("seconduser");
    let _srv = Proc(
        sonnplan()
            .args(["serve", "--prefix", &prefix])
            .env(sonnplan_ipc::runtime::RUNTIME_DIR_ENV, &rt)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let t0 = Instant::now();
    while !rt.join("iceoryx2").exists() {
        assert!(t0.elapsed() < T, "the service did not start");
        std::thread::sleep(Duration::from_millis(10));
    }
    // `nobody` (65534) asks the service for its status.
    let out = sonnplan()
        .args(["status", "--prefix", &prefix])
        .env(sonnplan_ipc::runtime::RUNTIME_DIR_ENV, &rt)
        .uid(65534)
        .gid(65534)
        .output();
    let out = match out {
        Ok(o) => o,
        Err(e) => {
            println!("skipped: cannot run the binary as uid 65534 ({e})");
            return;
        }
    };
    let err = String::from_utf8_lossy(&out.stderr);
    if err.contains("Permission denied (os error 13)") && !err.contains("belongs to") {
        println!("skipped: uid 65534 cannot execute the test binary here: {err}");
        return;
    }
    assert!(!out.status.success());
    assert!(
        err.contains("permission denied") && err.contains("ask its owner"),
        "{err}"
    );
}

//! The trust boundary at start-up and shutdown, real processes: a FIFO as the
//! start-up graph fails fast; SIGTERM stops a service whose loader is busy
//! with a huge file (after a FIFO notice, which used to hang it); a squatted
//! runtime directory (wrong mode, wrong owner) is refused; a second user gets
//! "permission denied, ask the owner". The hostile files under load are in
//! `swap_load`.

use std::os::unix::fs::{MetadataExt as _, PermissionsExt as _};
use std::os::unix::process::CommandExt as _;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use crate::support::*;
use sonnplan::graph::file::format::{header_crc, Header, HEADER_LEN};
use sonnplan_ipc::ClientWait;

const T: Duration = Duration::from_secs(30);

/// The tests marked `needs root` fail, not pass, when run without it.
fn needs_root() {
    assert!(
        unsafe { libc::geteuid() == 0 },
        "this test acts as another user and needs root: run it as root (`.ci/run` does)"
    );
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

/// A file in `s.graphs` named version `v` whose header (valid, resealed)
/// declares `len` bytes, extended to `len` with a hole: the loader copies
/// and checksums all of it (the payload CRC is then wrong).
fn big_graph(s: &Setup, v: u64, len: u64) -> std::path::PathBuf {
    let good = write_version(s.dir.path(), &chain_graph(100, v as usize), v);
    let big = s.graphs.join(sonnplan_ipc::swap::version_file_name(v));
    let mut b = std::fs::read(&good).unwrap();
    let mut h: Header = bytemuck::pod_read_unaligned(&b[..HEADER_LEN]);
    h.file_len = len;
    h.header_crc32 = header_crc(&h);
    b[..HEADER_LEN].copy_from_slice(bytemuck::bytes_of(&h));
    std::fs::write(&big, &b).unwrap();
    sparse_extend(&big, len);
    big
}

/// Extends `p` to `len` bytes with a hole (no disk, no memory).
fn sparse_extend(p: &Path, len: u64) {
    std::fs::File::options()
        .write(true)
        .open(p)
        .unwrap()
        .set_len(len)
        .unwrap();
}

/// Rewrites the test config with extra `[swap]` settings.
fn swap_config(s: &Setup, swap: &str) {
    std::fs::write(&s.config, format!("{CONFIG}\n[swap]\n{swap}\n")).unwrap();
}

#[test]
fn sigterm_stops_the_service_during_a_long_load() {
    let s = setup();
    // A generous bound, so the big file is still loading when SIGTERM comes.
    swap_config(&s, "load_timeout_ms = 600000\nmax_graph_bytes = 2147483648");
    write_version(&s.graphs, &chain_graph(100, 0), 1);
    let prefix = unique_prefix("sigterm");
    let mut srv = serve_dir(&prefix, &s, "event");
    let mut c = connect(&prefix, ClientWait::Spin);
    let gd = s.graphs.display().to_string();
    // A FIFO notice first: it used to leave the loader stuck in `open`.
    let fifo = s.graphs.join("graph-v000002.sonn");
    mkfifo(&fifo);
    let (ok, j, _) = publish_json(&prefix, &gd, &fifo, &["--unchecked"]);
    assert!(!ok, "{j}");
    assert!(
        j["result"]["reason"].as_str().unwrap().contains("FIFO"),
        "{j}"
    );
    // 1 GiB declared in a valid header: the loader copies and checks all of it.
    let big = big_graph(&s, 3, 1 << 30);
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

#[test]
fn a_load_over_its_time_bound_is_refused_and_the_loader_goes_on() {
    let s = setup();
    // The bound is a tenth of what 2 GiB take to load here (copy and
    // checksum, timed on 256 MiB read the way the loader reads, by `inspect`
    // in a child: not in this process, whose size every fork copies), so the
    // big file overruns it on any machine; a 4 KiB file does not.
    let probe = s.dir.path().join("probe.sonn");
    std::fs::rename(big_graph(&s, 9, 256 << 20), &probe).unwrap();
    let t0 = Instant::now();
    let (ok, _, err) = output(&["inspect", probe.to_str().unwrap()]);
    assert!(
        !ok && err.contains("checksum"),
        "the probe's payload checksum is wrong: {err}"
    );
    let bound_ms = (t0.elapsed().as_millis() as u64 * 8 / 10).max(1);
    std::fs::remove_file(&probe).unwrap();
    swap_config(
        &s,
        &format!("load_timeout_ms = {bound_ms}\nmax_graph_bytes = 4294967296"),
    );
    write_version(&s.graphs, &chain_graph(100, 0), 1);
    let prefix = unique_prefix("timebound");
    let _srv = serve_dir(&prefix, &s, "event");
    let mut c = connect(&prefix, ClientWait::Spin);
    let gd = s.graphs.display().to_string();
    let big = big_graph(&s, 2, 2 << 30);
    let (ok, j, _) = publish_json(&prefix, &gd, &big, &["--unchecked"]);
    assert!(!ok, "{j}");
    let r = j["result"]["reason"].as_str().unwrap();
    assert!(
        r.contains(&format!("not loaded within {bound_ms} ms")),
        "{j}"
    );
    // The worker may still be copying; the next notice is not queued behind it.
    let v3 = write_version(&s.graphs, &chain_graph(100, 3), 3);
    let (ok, j, err) = publish_json(&prefix, &gd, &v3, &[]);
    assert!(ok, "{j} {err}");
    assert_eq!(c.status(T).unwrap().swap.active_version, 3);
}

/// Runs `sonnplan <args>` to its end; (success, stderr, peak RSS in kB of
/// that process alone, from `wait4`, which also reaps it).
#[allow(clippy::zombie_processes)]
fn run_peak_rss(args: &[&str]) -> (bool, String, i64) {
    use std::io::Read as _;
    let mut child = spawn_piped(args);
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let mut status = 0;
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut ru) };
    assert_eq!(pid, child.id() as i32);
    (
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        err,
        ru.ru_maxrss,
    )
}

#[test]
fn huge_sparse_files_are_refused_from_their_header_without_being_read() {
    let s = setup();
    // No size bound in the way: the header alone must refuse them.
    swap_config(&s, "max_graph_bytes = 17179869184");
    write_version(&s.graphs, &chain_graph(100, 0), 1);
    let prefix = unique_prefix("sparse");
    let srv = serve_dir(&prefix, &s, "event");
    let mut c = connect(&prefix, ClientWait::Spin);
    let gd = s.graphs.display().to_string();
    // A valid 4 KiB graph followed by a 10 GiB hole.
    let good = write_version(s.dir.path(), &chain_graph(100, 2), 2);
    let huge = s.graphs.join("graph-v000002.sonn");
    std::fs::copy(&good, &huge).unwrap();
    sparse_extend(&huge, 10 << 30);
    // `publish` (checked) maps it and reads the header only.
    let (ok, err, rss) = run_peak_rss(&[
        "publish",
        huge.to_str().unwrap(),
        "--prefix",
        &prefix,
        "--graph-dir",
        &gd,
    ]);
    assert!(!ok);
    assert!(
        err.contains("10737418240 bytes but its header says"),
        "{err}"
    );
    assert!(rss < 256 * 1024, "publish peaked at {rss} kB");
    // The service, told of it, refuses it the same way.
    let (ok, j, _) = publish_json(&prefix, &gd, &huge, &["--unchecked"]);
    assert!(!ok);
    assert_eq!(j["result"]["code"], "invalid_file", "{j}");
    let r = j["result"]["reason"].as_str().unwrap();
    assert!(r.contains("10737418240 bytes but its header says"), "{r}");
    let st = c.status(T).unwrap();
    assert_eq!(st.swap.active_version, 1);
    let rss = peak_rss_kb(srv.pid());
    assert!(rss < 256 * 1024, "the service peaked at {rss} kB");
}

/// `sonnplan serve` with `SONNPLAN_RUNTIME_DIR=dir`: (success, stderr).
fn serve_in(dir: &Path, prefix: &str, limit: Duration) -> (bool, String) {
    wait_for(serve_cmd(dir, prefix), limit)
}

fn serve_cmd(dir: &Path, prefix: &str) -> std::process::Command {
    let mut cmd = sonnplan();
    cmd.args(["serve", "--prefix", prefix, "--max-requests", "0"])
        .env(sonnplan_ipc::runtime::RUNTIME_DIR_ENV, dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    cmd
}

/// Runs `cmd`, killed after `limit`: (success, stderr).
fn wait_for(mut cmd: std::process::Command, limit: Duration) -> (bool, String) {
    let mut child = cmd.spawn().unwrap();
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
    // Created if missing, 0700 with its missing parent, even under a umask
    // that clears the owner's search bit.
    let fresh = t.path().join("fresh").join("rt");
    let mut cmd = serve_cmd(&fresh, &prefix);
    // SAFETY: umask is async-signal-safe and touches no memory.
    unsafe {
        cmd.pre_exec(|| {
            libc::umask(0o177);
            Ok(())
        });
    }
    let (ok, err) = wait_for(cmd, Duration::from_millis(1500));
    for d in [fresh.parent().unwrap(), &fresh] {
        let mode = std::fs::metadata(d).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o700, "{}: {ok} {err}", d.display());
    }
}

#[test]
#[ignore = "needs root: starts a service as another user (.ci/run runs these as root)"]
fn a_runtime_directory_another_user_made_is_refused() {
    needs_root();
    let t = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("squat-other");
    // Another user (nobody, 65534) starts a service first and so creates the
    // runtime directory (0700, theirs), as after a reboot in a shared folder.
    let home = t.path().join("home");
    std::fs::create_dir(&home).unwrap();
    std::fs::set_permissions(t.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
    std::os::unix::fs::chown(&home, Some(NOBODY), Some(NOBODY)).unwrap();
    let theirs = home.join("rt");
    let _squatter = Proc(
        sonnplan()
            .args(["serve", "--prefix", &prefix])
            .env(sonnplan_ipc::runtime::RUNTIME_DIR_ENV, &theirs)
            .uid(NOBODY)
            .gid(NOBODY)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let t0 = Instant::now();
    while !theirs.join("iceoryx2").exists() {
        assert!(t0.elapsed() < T, "the other user's service did not start");
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(std::fs::metadata(&theirs).unwrap().uid(), NOBODY);
    // Our service does not attach to theirs: it refuses to start.
    let (ok, err) = serve_in(&theirs, &prefix, T);
    assert!(!ok);
    assert!(
        err.contains("belongs to uid 65534") && err.contains("permission denied"),
        "{err}"
    );
}

/// The other local user of these tests (`nobody`): used through
/// `setuid` in the child, so no account is created on the machine.
const NOBODY: u32 = 65534;

#[test]
#[ignore = "needs root: runs a command as another user (.ci/run runs these as root)"]
fn a_second_user_gets_permission_denied_ask_the_owner() {
    needs_root();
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
        .uid(NOBODY)
        .gid(NOBODY)
        .output();
    let out = out.expect("running the binary as uid 65534");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("permission denied") && err.contains("ask its owner"),
        "{err}"
    );
}

#[test]
#[ignore = "needs root: plants a file as another user (.ci/run runs these as root)"]
fn shared_memory_another_user_planted_is_refused() {
    use iceoryx2::prelude::SemanticString as _;
    needs_root();
    let s = setup();
    // An iceoryx2 config of our own (root in the test's private directory,
    // a prefix of its own), so the planted file bothers no other service.
    let iox_prefix = format!("sonnplantest{}_", std::process::id());
    let mut cfg = iceoryx2::prelude::Config::default();
    let root = format!("{}/iox2/", s.dir.path().display());
    cfg.global
        .set_root_path(&iceoryx2::prelude::Path::new(root.as_bytes()).unwrap());
    cfg.global.prefix = iceoryx2::prelude::FileName::new(iox_prefix.as_bytes()).unwrap();
    let iox = s.dir.path().join("iceoryx2.toml");
    std::fs::write(&iox, toml::to_string(&cfg).unwrap()).unwrap();
    std::fs::write(
        &s.config,
        format!(
            "iceoryx2_config = {:?}\n{CONFIG}",
            iox.display().to_string()
        ),
    )
    .unwrap();
    // Nobody creates shared memory under that prefix (`/dev/shm` is open to all).
    let planted = format!("/dev/shm/{iox_prefix}planted");
    let made = std::process::Command::new("touch")
        .arg(&planted)
        .uid(NOBODY)
        .gid(NOBODY)
        .status()
        .unwrap();
    assert!(made.success());
    struct Remove(String);
    impl Drop for Remove {
        fn drop(&mut self) {
            let _ = std::fs::remove_file(&self.0);
        }
    }
    let _rm = Remove(planted.clone());
    let prefix = unique_prefix("shm");
    let (ok, err) = serve_refused(&prefix, &s);
    assert!(!ok, "served next to another user's shared memory");
    assert!(
        err.contains(&planted) && err.contains("belongs to uid 65534"),
        "{err}"
    );
}

#[test]
fn hostile_files_in_the_graph_directory_are_skipped_at_start_up_and_left_in_place() {
    let s = setup();
    write_version(&s.graphs, &chain_graph(100, 0), 1);
    mkfifo(&s.graphs.join("graph-v000002.sonn"));
    std::os::unix::fs::symlink("/etc/shadow", s.graphs.join("graph-v000003.sonn")).unwrap();
    std::fs::write(
        s.graphs.join("graph-v000004.sonn"),
        "SECRET-PASSWORD=hunter2\n".repeat(20),
    )
    .unwrap();
    let gw = write_version(&s.graphs, &chain_graph(100, 5), 5);
    std::fs::set_permissions(&gw, std::fs::Permissions::from_mode(0o666)).unwrap();
    let before: Vec<_> = std::fs::read_dir(&s.graphs)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    let log = s.dir.path().join("serve.log");
    let prefix = unique_prefix("scan");
    let _srv = serve_dir_logging(&prefix, &s, "event", std::fs::File::create(&log).unwrap());
    let mut c = connect(&prefix, ClientWait::Spin);
    let st = wait_status(&mut c, T, "serving", |st| st.ready == 1);
    assert_eq!(st.swap.active_version, 1, "the newest valid graph");
    let log = std::fs::read_to_string(&log).unwrap();
    for (v, why) in [
        (2, "FIFO"),
        (3, "is not a file of the graph directory"),
        (4, "not a .sonn graph file"),
        (5, "writable by others"),
    ] {
        let line = log
            .lines()
            .find(|l| l.contains(&format!("graph-v{v:06}.sonn")))
            .unwrap_or_else(|| panic!("v{v} not reported: {log}"));
        assert!(line.contains(why), "v{v}: {line}");
    }
    assert!(!log.contains("SECRET") && !log.contains("root:"), "{log}");
    // Refused files are left where they are (see docs/security.md).
    let after: Vec<_> = std::fs::read_dir(&s.graphs)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(before.len(), after.len());
    assert!(before.iter().all(|n| after.contains(n)));
}

#[test]
fn bench_exits_non_zero_when_requests_fail() {
    let s = setup();
    // No graph yet: every request is answered NOT_READY.
    let prefix = unique_prefix("benchfail");
    let _srv = serve_dir(&prefix, &s, "event");
    let mut c = connect(&prefix, ClientWait::Spin);
    wait_status(&mut c, T, "the service up", |st| st.ready == 0);
    let pairs = pairs_file(s.dir.path());
    // `finish_json` checks the exit status against the failures: non-zero here.
    let j = finish_json(load_client(&prefix, &pairs, 50, 1000, &[]), T);
    assert_eq!(j["statuses"]["NOT_READY"], 50, "{j}");
    // And with no service at all.
    let (ok, _, err) = run(
        &[
            "bench",
            "--requests",
            "5",
            "--timeout-ms",
            "50",
            "--pairs",
            pairs.to_str().unwrap(),
            "--prefix",
            &unique_prefix("nobody-home"),
        ],
        T,
    );
    assert!(!ok, "{err}");
}

#[test]
fn versions_above_the_maximum_never_reach_the_service_and_unchecked_takes_no_header_version() {
    use sonnplan::client::publish::{Announcer, Outcome, Placed};
    use sonnplan_ipc::swap::MAX_GRAPH_VERSION;
    let s = setup();
    let v1 = write_version(&s.graphs, &chain_graph(100, 0), 1);
    let prefix = unique_prefix("versions");
    let _srv = serve_dir(&prefix, &s, "event");
    let mut c = connect(&prefix, ClientWait::Spin);
    let gd = s.graphs.display().to_string();
    // A notice from a publisher that skips the range check (not `sonnplan
    // publish`): the service refuses it and keeps its floor.
    let mut ann = Announcer::new(&prefix, None).unwrap();
    for version in [MAX_GRAPH_VERSION + 1, u64::MAX] {
        let placed = Placed {
            version,
            path: v1.clone(),
            size: std::fs::metadata(&v1).unwrap().len(),
            checksum: 0,
            dof: 2,
            copied: false,
        };
        let sent = ann.announce(&placed).unwrap();
        match ann.wait_outcome(&placed, sent, T) {
            Outcome::Refused { code, reason } => {
                assert_eq!(code, "notice_mismatch", "{reason}");
                assert!(reason.contains("above the largest accepted"), "{reason}");
            }
            o => panic!("version {version}: {o:?}"),
        }
    }
    // The floor did not move: the next version is still taken.
    let v2 = write_version(&s.graphs, &chain_graph(100, 2), 2);
    let (ok, j, err) = publish_json(&prefix, &gd, &v2, &[]);
    assert!(ok, "{j} {err}");
    assert_eq!(c.status(T).unwrap().swap.active_version, 2);
    // `--unchecked` names the next free version, not the header's 999.
    let v999 = write_version(s.dir.path(), &chain_graph(100, 9), 999);
    let (_, j, _) = publish_json(&prefix, &gd, &v999, &["--unchecked"]);
    assert_eq!(j["published"]["version"], 3, "{j}");
    assert_eq!(j["result"]["code"], "notice_mismatch", "{j}");
}

#[test]
fn a_graph_truncated_under_the_service_does_not_crash_it() {
    let s = setup();
    let v1 = write_version(&s.graphs, &chain_graph(100, 0), 1);
    let prefix = unique_prefix("truncate");
    let srv = serve_dir(&prefix, &s, "event");
    let mut c = connect(&prefix, ClientWait::Spin);
    let pairs = pairs_file(s.dir.path());
    assert_eq!(
        wait_status(&mut c, T, "serving", |st| st.ready == 1).pid,
        srv.pid()
    );
    // Cut the served file to nothing in place (a mapped file would SIGBUS).
    std::fs::set_permissions(&v1, std::fs::Permissions::from_mode(0o644)).unwrap();
    std::fs::File::options()
        .write(true)
        .open(&v1)
        .unwrap()
        .set_len(0)
        .unwrap();
    let j = finish_json(load_client(&prefix, &pairs, 300, 1000, &[]), T);
    assert_eq!(j["statuses"]["OK"], 300, "{j}");
    let st = c.status(T).unwrap();
    assert_eq!((st.pid, st.swap.active_version), (srv.pid(), 1));
}

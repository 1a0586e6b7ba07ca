//! Helpers of the hot-swap integration tests: small dof-2 graphs written as
//! real `.sonn` files, spawned `sonnplan serve` / `bench` / `publish`
//! processes (killed on drop), bounded waits on the service's status.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use sonnplan::graph::file::{write_graph, GraphMeta, ToolFk, WriteOptions};
use sonnplan::graph::Graph;
use sonnplan::service::swap::version_file_name;
use sonnplan_ipc::{Client, ClientOptions, ClientWait, StatusResponse};

/// A prefix no other test (or engineer) uses.
pub fn unique_prefix(name: &str) -> String {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    format!("sonnplan-test/{}-{t}-{name}/", std::process::id())
}

/// A planar two-link arm (links 0.3 m, 0.2 m) as the writer's tool FK.
pub struct Arm2;

impl ToolFk for Arm2 {
    fn dof(&self) -> usize {
        2
    }
    fn tool_ball(&self, q: &[f64]) -> ([f64; 3], f64) {
        let (a, b) = (q[0], q[0] + q[1]);
        (
            [
                0.3 * a.cos() + 0.2 * b.cos(),
                0.3 * a.sin() + 0.2 * b.sin(),
                0.1,
            ],
            0.03,
        )
    }
    fn max_point_displacement(&self, qa: &[f64], qb: &[f64]) -> f64 {
        // Joint 0 moves every point by at most 0.5 m/rad, joint 1 by 0.2 m/rad.
        0.5 * (qa[0] - qb[0]).abs() + 0.2 * (qa[1] - qb[1]).abs()
    }
}

/// Service config for the dof-2 test graphs.
pub const CONFIG: &str = r#"
snap_distance = 0.05
joint_limits = [[-5.0, 5.0], [-5.0, 5.0]]
scene = "none"
"#;

/// A dof-2 test graph: a chain of `chain` neurons (0,0) → (0.01·(chain-1), 0)
/// plus `extra` isolated neurons at y = 1 (so versions differ in size).
pub fn chain_graph(chain: usize, extra: usize) -> Graph {
    let mut w = Vec::new();
    let mut e = Vec::new();
    for i in 0..chain {
        w.extend([i as f64 * 0.01, 0.0]);
        if i > 0 {
            e.push([i as u32 - 1, i as u32]);
        }
    }
    for k in 0..extra {
        w.extend([k as f64 * 0.01, 1.0]);
    }
    Graph::new(2, w, e).unwrap()
}

/// Writes `g` as version `v` into `dir` (atomically, as a trainer does).
pub fn write_version(dir: &Path, g: &Graph, v: u64) -> PathBuf {
    let p = dir.join(version_file_name(v));
    let meta = GraphMeta {
        model_kind: "test".into(),
        graph_version: v,
        ..GraphMeta::default()
    };
    write_graph(&p, g, &meta, &Arm2, &WriteOptions::default()).unwrap();
    p
}

/// A temp directory with `service.toml` and a `graphs/` directory.
pub struct Setup {
    pub dir: tempfile::TempDir,
    pub config: PathBuf,
    pub graphs: PathBuf,
}

pub fn setup() -> Setup {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("service.toml");
    std::fs::write(&config, CONFIG).unwrap();
    let graphs = dir.path().join("graphs");
    std::fs::create_dir(&graphs).unwrap();
    Setup {
        dir,
        config,
        graphs,
    }
}

/// A spawned process, SIGKILLed and reaped on drop.
pub struct Proc(pub Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Proc {
    pub fn pid(&self) -> u32 {
        self.0.id()
    }
}

pub fn sonnplan() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sonnplan"))
}

/// Spawns `sonnplan serve --graph-dir` with the test config.
pub fn serve(prefix: &str, s: &Setup, mode: &str) -> Proc {
    serve_logging(prefix, s, mode, Stdio::inherit())
}

/// [`serve`] with its log (stderr, `RUST_LOG=warn`) sent to `log`.
pub fn serve_logging(prefix: &str, s: &Setup, mode: &str, log: impl Into<Stdio>) -> Proc {
    let mut c = sonnplan();
    c.args(["serve", "--mode", mode, "--prefix", prefix])
        .arg("--config")
        .arg(&s.config)
        .arg("--graph-dir")
        .arg(&s.graphs)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(log);
    Proc(c.spawn().expect("spawn sonnplan serve"))
}

pub fn opts(prefix: &str, wait: ClientWait) -> ClientOptions {
    ClientOptions {
        prefix: prefix.into(),
        wait,
        notify_server: true,
        iceoryx2_config: None,
    }
}

/// Connects, waiting up to 20 s for the server.
pub fn connect(prefix: &str, wait: ClientWait) -> Client {
    Client::connect_wait(opts(prefix, wait), Duration::from_secs(20))
        .unwrap_or_else(|e| panic!("no service: {e}"))
}

/// Polls the status (≤ `limit`) until `f` holds; panics with the last status.
pub fn wait_status(
    c: &mut Client,
    limit: Duration,
    what: &str,
    f: impl Fn(&StatusResponse) -> bool,
) -> StatusResponse {
    let t0 = Instant::now();
    let mut last = None;
    while t0.elapsed() < limit {
        if let Ok(s) = c.status(Duration::from_secs(2)) {
            if f(&s) {
                return s;
            }
            last = Some(s);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!(
        "timed out after {limit:?} waiting for {what}; last swap state: {:?}",
        last.map(|s| (
            s.swap.active_version,
            s.swap.refusal_code,
            s.swap.reason().to_string()
        ))
    );
}

/// `sonnplan <args>` spawned with stdout and stderr piped.
pub fn spawn_piped(args: &[&str]) -> Child {
    sonnplan()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// `sonnplan serve` on `prefix` with the test config and graph directory,
/// expected to refuse to start: (success, stderr).
pub fn serve_refused(prefix: &str, s: &Setup) -> (bool, String) {
    let (ok, _, err) = run(
        &[
            "serve",
            "--prefix",
            prefix,
            "--config",
            s.config.to_str().unwrap(),
            "--graph-dir",
            s.graphs.to_str().unwrap(),
            "--max-requests",
            "0",
        ],
        Duration::from_secs(30),
    );
    (ok, err)
}

/// Runs `sonnplan <args>` to completion (bounded by `limit`), returns (success, stdout, stderr).
pub fn run(args: &[&str], limit: Duration) -> (bool, String, String) {
    let mut child = spawn_piped(args);
    let t0 = Instant::now();
    loop {
        if let Some(_st) = child.try_wait().unwrap() {
            let out = child.wait_with_output().unwrap();
            return (
                out.status.success(),
                String::from_utf8_lossy(&out.stdout).into(),
                String::from_utf8_lossy(&out.stderr).into(),
            );
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!(
                "sonnplan {args:?} ran over {limit:?}; stderr: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// `sonnplan publish FILE --json --prefix P --graph-dir GD [extra]`:
/// (success, its JSON or `Null`, stderr).
pub fn publish_json(
    prefix: &str,
    gd: &str,
    file: &std::path::Path,
    extra: &[&str],
) -> (bool, serde_json::Value, String) {
    let mut args = vec![
        "publish",
        file.to_str().unwrap(),
        "--json",
        "--prefix",
        prefix,
        "--graph-dir",
        gd,
    ];
    args.extend_from_slice(extra);
    let (ok, out, err) = run(&args, Duration::from_secs(30));
    let j = serde_json::from_str(out.trim()).unwrap_or(serde_json::Value::Null);
    (ok, j, err)
}

/// Makes a FIFO at `p` (a hostile "graph").
pub fn mkfifo(p: &Path) {
    let c = std::ffi::CString::new(p.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
}

/// A pairs file for the chain graphs: (0.001,0) → (0.5,0).
pub fn pairs_file(dir: &Path) -> PathBuf {
    let p = dir.join("pairs.txt");
    std::fs::write(&p, "0.001 0 0.5 0\n0.2 0 0.01 0\n0.1 0 0.9 0\n").unwrap();
    p
}

/// A latency client (`sonnplan bench --json`, spinning, 1 s deadline: this
/// measures loss, not a loaded VM's latency) at `rate` Hz.
pub fn load_client(prefix: &str, pairs: &Path, requests: u64, rate: u32, extra: &[&str]) -> Proc {
    Proc(
        sonnplan()
            .args(["bench", "--json", "--wait", "spin"])
            .args(["--rate", &rate.to_string()])
            .args(["--deadline-us", "1000000"])
            .args(["--requests", &requests.to_string()])
            .arg("--pairs")
            .arg(pairs)
            .args(["--prefix", prefix])
            .args(extra)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap(),
    )
}

/// Waits (≤ `limit`) for a [`load_client`] to exit; its JSON report.
pub fn finish_json(mut p: Proc, limit: Duration) -> serde_json::Value {
    let t0 = Instant::now();
    while p.0.try_wait().unwrap().is_none() {
        assert!(t0.elapsed() < limit, "client ran over {limit:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut out = String::new();
    use std::io::Read;
    p.0.stdout.take().unwrap().read_to_string(&mut out).unwrap();
    let j: serde_json::Value =
        serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("{e}: {out}"));
    // `bench` fails (non-zero exit) exactly when a request got no answer or
    // a NOT_READY/INTERNAL one.
    let failed = j["errors"].as_u64().unwrap()
        + ["NOT_READY", "INTERNAL", "UNKNOWN"]
            .iter()
            .map(|s| j["statuses"][s].as_u64().unwrap_or(0))
            .sum::<u64>();
    let ok = p.0.wait().unwrap().success();
    assert_eq!(
        ok,
        failed == 0,
        "bench exit status {ok} for {failed} failures: {j}"
    );
    j
}

/// The peak resident memory of a process (kB, `VmHWM`).
pub fn peak_rss_kb(pid: u32) -> u64 {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    s.lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap()
}

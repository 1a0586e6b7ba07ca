//! The built `sonnplan` binary as a child process: spawned services, clients
//! and one-shot commands, killed on drop or bounded in time.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use super::service::Setup;

/// A spawned process, SIGKILLed and reaped on drop.
pub struct Proc(pub Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Proc {
    /// Process id.
    pub fn pid(&self) -> u32 {
        self.0.id()
    }
}

/// The `sonnplan` binary Cargo built for these tests.
pub fn sonnplan() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sonnplan"))
}

/// `sonnplan serve --prefix P --mode M`, logging warnings to our stderr.
fn serve_command(prefix: &str, mode: &str) -> Command {
    let mut c = sonnplan();
    c.args(["serve", "--mode", mode, "--prefix", prefix])
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::inherit());
    c
}

/// Spawns `sonnplan serve` of one graph file (or the built-in demo) and config.
pub fn serve(prefix: &str, graph: Option<&Path>, config: Option<&Path>, mode: &str) -> Proc {
    let mut c = serve_command(prefix, mode);
    if let Some(g) = graph {
        c.arg("--graph").arg(g);
    }
    if let Some(cf) = config {
        c.arg("--config").arg(cf);
    }
    Proc(c.spawn().expect("spawn sonnplan serve"))
}

/// Spawns `sonnplan serve --prefix P --mode M <args>` (any other options).
pub fn serve_args(prefix: &str, mode: &str, args: &[&std::ffi::OsStr]) -> Proc {
    let mut c = serve_command(prefix, mode);
    c.args(args);
    Proc(c.spawn().expect("spawn sonnplan serve"))
}

/// Spawns `sonnplan serve --graph-dir` with the hot-swap test config.
pub fn serve_dir(prefix: &str, s: &Setup, mode: &str) -> Proc {
    serve_dir_logging(prefix, s, mode, Stdio::inherit())
}

/// [`serve_dir`] with its log (stderr, `RUST_LOG=warn`) sent to `log`.
pub fn serve_dir_logging(prefix: &str, s: &Setup, mode: &str, log: impl Into<Stdio>) -> Proc {
    let mut c = serve_command(prefix, mode);
    c.arg("--config").arg(&s.config);
    c.arg("--graph-dir").arg(&s.graphs).stderr(log);
    Proc(c.spawn().expect("spawn sonnplan serve"))
}

/// Spawns `sonnplan serve --graph-dir GRAPHS` with `config` (or the default
/// one: the UR3 against the table and barrier).
pub fn serve_graph_dir(prefix: &str, mode: &str, config: Option<&Path>, graphs: &Path) -> Proc {
    let mut c = serve_command(prefix, mode);
    if let Some(cf) = config {
        c.arg("--config").arg(cf);
    }
    c.arg("--graph-dir").arg(graphs);
    Proc(c.spawn().expect("spawn sonnplan serve"))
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

/// `sonnplan <args>` spawned with stdout and stderr piped.
pub fn spawn_piped(args: &[&str]) -> Child {
    sonnplan()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Runs `sonnplan <args>` to completion: (success, stdout, stderr).
pub fn output(args: &[&str]) -> (bool, String, String) {
    let o = sonnplan().args(args).output().unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `sonnplan eval --model-file CK --data CSV --queries N --max-snap 100
/// --json`: its report (panics if it fails).
pub fn eval_json(ck: &str, csv: &str, queries: &str) -> serde_json::Value {
    let (ok, out, err) = output(&[
        "eval",
        "--model-file",
        ck,
        "--data",
        csv,
        "--queries",
        queries,
        "--max-snap",
        "100",
        "--json",
    ]);
    assert!(ok, "{out}{err}");
    serde_json::from_str(out.trim()).unwrap()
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

/// `sonnplan publish FILE --json --prefix P --graph-dir GD [extra]` to
/// completion (bounded by `limit`): (success, stdout, stderr).
pub fn publish(
    prefix: &str,
    gd: &str,
    file: &Path,
    extra: &[&str],
    limit: Duration,
) -> (bool, String, String) {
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
    run(&args, limit)
}

/// [`publish`] within 30 s: (success, its JSON or `Null`, stderr).
pub fn publish_json(
    prefix: &str,
    gd: &str,
    file: &Path,
    extra: &[&str],
) -> (bool, serde_json::Value, String) {
    let (ok, out, err) = publish(prefix, gd, file, extra, Duration::from_secs(30));
    let j = serde_json::from_str(out.trim()).unwrap_or(serde_json::Value::Null);
    (ok, j, err)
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

/// The graph versions a [`load_client`]'s report saw, in order.
pub fn versions_seen(j: &serde_json::Value) -> Vec<u64> {
    j["graph_versions_seen"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect()
}

/// Runs `c` to its end; asserts it succeeded (its stderr as the message) and
/// returns its stdout parsed as JSON.
pub fn json_ok(c: &mut Command) -> serde_json::Value {
    let out = c.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The peak resident memory of a process (kB, `VmHWM`).
pub fn peak_rss_kb(pid: u32) -> u64 {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    s.lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap()
}

/// Load that lasts exactly as long as a test's sequence, whatever the
/// machine's speed: back-to-back [`load_client`]s of `batch` requests on a
/// thread until [`Load::stop`], each checked by [`finish_json`].
pub struct Load {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: std::thread::JoinHandle<Vec<serde_json::Value>>,
}

impl Load {
    /// Starts sending `batch` requests at `rate` Hz per client, client after client.
    pub fn start(prefix: &str, pairs: &Path, batch: u64, rate: u32, extra: &[&str]) -> Load {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let (prefix, pairs) = (prefix.to_string(), pairs.to_path_buf());
        let extra: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
        let flag = stop.clone();
        let thread = std::thread::spawn(move || {
            let extra: Vec<&str> = extra.iter().map(|s| s.as_str()).collect();
            let mut reports = Vec::new();
            while !flag.load(std::sync::atomic::Ordering::Relaxed) {
                let p = load_client(&prefix, &pairs, batch, rate, &extra);
                reports.push(finish_json(p, Duration::from_secs(90)));
            }
            reports
        });
        Load { stop, thread }
    }

    /// Lets the running client finish; every client's report.
    pub fn stop(self) -> Vec<serde_json::Value> {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        self.thread.join().expect("a load client failed")
    }
}

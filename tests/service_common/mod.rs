//! Helpers shared by the service integration tests: unique prefixes, test
//! graphs, spawned `sonnplan serve` processes that are killed on drop.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use sonnplan::graph::Graph;
use sonnplan_ipc::{Client, ClientOptions, ClientWait};

/// A prefix no other test (or engineer) uses.
pub fn unique_prefix(name: &str) -> String {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    format!("sonnplan-test/{}-{t}-{name}/", std::process::id())
}

/// The status test graph (dof 2):
/// - a chain of 300 neurons (0,0) → (2.99,0), step 0.01 (OK, PATH_TOO_LONG,
///   IN_COLLISION with a joint box across x = 1.0);
/// - an isolated neuron at (0,2) (NO_PATH);
/// - a 100 × 100 grid in [3,4) × [3,4) (makes nearest-neuron search take
///   several µs, so a 1 µs deadline expires: DEADLINE_EXCEEDED).
pub fn status_graph() -> Graph {
    let mut w = Vec::new();
    let mut e = Vec::new();
    for i in 0..300 {
        w.extend([i as f64 * 0.01, 0.0]);
        if i > 0 {
            e.push([i - 1, i]);
        }
    }
    w.extend([0.0, 2.0]);
    let base = 301u32;
    for r in 0..100u32 {
        for c in 0..100u32 {
            w.extend([3.0 + c as f64 * 0.01, 3.0 + r as f64 * 0.01]);
            let i = base + r * 100 + c;
            if c > 0 {
                e.push([i - 1, i]);
            }
            if r > 0 {
                e.push([i - 100, i]);
            }
        }
    }
    Graph::new(2, w, e).unwrap()
}

/// Config for [`status_graph`]: small snap distance, limits ±5, a joint box
/// across the chain at x ∈ [1.0, 1.05].
pub const STATUS_CONFIG: &str = r#"
snap_distance = 0.05
joint_limits = [[-5.0, 5.0], [-5.0, 5.0]]
[[joint_boxes]]
lo = [1.0, -0.1]
hi = [1.05, 0.1]
"#;

/// Writes `g` as a JSON graph and `cfg` as a service config into `dir`.
pub fn write_inputs(dir: &Path, g: &Graph, cfg: &str) -> (PathBuf, PathBuf) {
    let gp = dir.join("graph.json");
    std::fs::write(&gp, serde_json::to_vec(g).unwrap()).unwrap();
    let cp = dir.join("service.toml");
    std::fs::write(&cp, cfg).unwrap();
    (gp, cp)
}

/// A spawned process killed (SIGKILL) and reaped on drop.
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

/// Spawns `sonnplan serve`.
pub fn serve(prefix: &str, graph: Option<&Path>, config: Option<&Path>, mode: &str) -> Proc {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sonnplan"));
    c.arg("serve")
        .arg("--prefix")
        .arg(prefix)
        .arg("--mode")
        .arg(mode);
    if let Some(g) = graph {
        c.arg("--graph").arg(g);
    }
    if let Some(cf) = config {
        c.arg("--config").arg(cf);
    }
    c.env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::inherit());
    Proc(c.spawn().expect("spawn sonnplan serve"))
}

/// Client options for `prefix`.
pub fn opts(prefix: &str, wait: ClientWait) -> ClientOptions {
    ClientOptions {
        prefix: prefix.into(),
        wait,
        notify_server: true,
        iceoryx2_config: None,
    }
}

/// Connects, waiting up to 20 s for the server to come up.
pub fn connect(prefix: &str, wait: ClientWait) -> Client {
    let t0 = Instant::now();
    let c = Client::connect_wait(opts(prefix, wait), Duration::from_secs(20))
        .unwrap_or_else(|e| panic!("no service after {:?}: {e}", t0.elapsed()));
    c
}

/// A small `.sonn` graph near the UR3's upright pose (clear of the table),
/// written with the UR3's tool-sweep bounds.
pub fn write_sonn(path: &Path, n: usize) -> Graph {
    use sonnplan::graph::file::{write_graph, GraphMeta, WriteOptions};
    let g = sonnplan::service::bench::synthetic_graph(n, 6, 8, -0.4, 0.4, 3);
    let h = std::f64::consts::FRAC_PI_2;
    let up = [0.0, -h, 0.0, -h, 0.0, 0.0];
    let w: Vec<f64> = g
        .weights()
        .iter()
        .enumerate()
        .map(|(i, x)| x + up[i % 6])
        .collect();
    let g = Graph::new(6, w, g.edges().to_vec()).unwrap();
    let meta = GraphMeta {
        model_kind: "synthetic".into(),
        graph_version: 42,
        ..Default::default()
    };
    write_graph(
        path,
        &g,
        &meta,
        &sonnplan::robot::Robot::ur3(),
        &WriteOptions::default(),
    )
    .unwrap();
    g
}

/// A `sonnplan serve` of a [`write_sonn`] graph and a client connected to it.
pub struct ServedSonn {
    /// Holds the `.sonn` file.
    pub dir: tempfile::TempDir,
    /// The served graph.
    pub graph: Graph,
    /// The server (killed on drop).
    pub server: Proc,
    /// Its service prefix.
    pub prefix: String,
    /// A connected client.
    pub client: Client,
}

/// [`write_sonn`] with `n` neurons into a temporary directory, served
/// (event mode, default config: the UR3 against the table and barrier)
/// under a prefix made from `name`.
pub fn serve_sonn(name: &str, n: usize) -> ServedSonn {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.sonn");
    let graph = write_sonn(&path, n);
    let prefix = unique_prefix(name);
    let server = serve(&prefix, Some(&path), None, "event");
    let client = connect(&prefix, ClientWait::Event);
    ServedSonn {
        dir,
        graph,
        server,
        prefix,
        client,
    }
}

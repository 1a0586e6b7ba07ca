//! Service fixtures: configs, temporary directories with graphs, and served
//! graphs with a connected client.

use std::path::{Path, PathBuf};

use sonnplan::graph::Graph;
use sonnplan_ipc::{Client, ClientWait};

use super::{
    chain_graph, connect, serve, serve_dir, status_graph, unique_prefix, write_sonn, write_version,
    Proc,
};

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

/// Service config for the dof-2 test graphs.
pub const CONFIG: &str = r#"
snap_distance = 0.05
joint_limits = [[-5.0, 5.0], [-5.0, 5.0]]
scene = "none"
"#;

/// A temp directory with `service.toml` and a `graphs/` directory.
pub struct Setup {
    pub dir: tempfile::TempDir,
    pub config: PathBuf,
    pub graphs: PathBuf,
}

/// A fresh [`Setup`] with [`CONFIG`] and an empty `graphs/`.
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

/// A `sonnplan serve` of a [`write_sonn`] graph and a client connected to it.
pub struct ServedSonn {
    /// Holds the `.sonn` file (kept for the server's lifetime).
    pub _dir: tempfile::TempDir,
    /// The served graph.
    pub graph: Graph,
    /// The server (killed on drop).
    pub _server: Proc,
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
        _dir: dir,
        graph,
        _server: server,
        prefix,
        client,
    }
}

/// `sonnplan serve` (in `mode`) of [`status_graph`] with [`STATUS_CONFIG`]
/// under a prefix made from `name`: (the directory holding its inputs, the
/// server, the prefix).
pub fn serve_status(name: &str, mode: &str) -> (tempfile::TempDir, Proc, String) {
    let dir = tempfile::tempdir().unwrap();
    let (gp, cp) = write_inputs(dir.path(), &status_graph(), STATUS_CONFIG);
    let prefix = unique_prefix(name);
    let server = serve(&prefix, Some(&gp), Some(&cp), mode);
    (dir, server, prefix)
}

/// A [`setup`] with [`chain_graph`]`(100, 0)` as version `v`, served in
/// `mode` (`spin` or `event`, the client waiting alike) under a prefix made
/// from `name`: (setup, prefix, server, connected client).
pub fn serve_chain(name: &str, v: u64, mode: &str) -> (Setup, String, Proc, Client) {
    let s = setup();
    write_version(&s.graphs, &chain_graph(100, 0), v);
    let prefix = unique_prefix(name);
    let server = serve_dir(&prefix, &s, mode);
    let wait = match mode {
        "spin" => ClientWait::Spin,
        _ => ClientWait::Event,
    };
    let client = connect(&prefix, wait);
    (s, prefix, server, client)
}

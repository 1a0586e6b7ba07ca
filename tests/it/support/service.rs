//! Service fixtures: configs, temporary directories with graphs, and served
//! graphs with a connected client.

use std::path::{Path, PathBuf};

use sonnplan::graph::file::GraphMeta;
use sonnplan::graph::Graph;
use sonnplan::plan::export::{write_graph, WriteOptions};
use sonnplan::robot::Robot;
use sonnplan::scene::Scene;
use sonnplan_ipc::{Client, ClientWait, Obstacle, PlanRequest, Status};

use super::{
    ask, chain_graph, connect, q32, rows, serve, serve_dir, status_graph, trajectory_graph,
    unique_prefix, write_sonn, write_version, Proc,
};

/// Config for [`status_graph`]: small snap distance, limits ±5, a joint box
/// across the chain at x ∈ [1.0, 1.05].
pub const STATUS_CONFIG: &str = r#"
# No bridge: far ends are refused as unreachable instead of being bridged.
bridge_nodes = 0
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

/// A `sonnplan serve` (event mode, default config: the UR3 against the table
/// and barrier) of [`trajectory_graph`]`(30)` as a `.sonn` file, with a
/// connected client: generated trajectories across the barrier, joined where
/// their samples come within 0.05 rad, so a path blocked by a small obstacle
/// often has a detour over another trajectory.
pub struct ServedTrajectories {
    /// Holds the `.sonn` file (kept for the server's lifetime).
    pub _dir: tempfile::TempDir,
    /// The server (killed on drop).
    pub _server: Proc,
    /// Its service prefix.
    pub prefix: String,
    /// A connected client.
    pub client: Client,
    /// The served graph.
    pub graph: Graph,
    /// Each training trajectory's neuron range.
    pub trajectories: Vec<std::ops::Range<usize>>,
}

/// [`ServedTrajectories`] under a prefix made from `name`.
pub fn serve_trajectories(name: &str) -> ServedTrajectories {
    let robot = Robot::ur3();
    let (graph, trajectories) = trajectory_graph(&robot, &Scene::table_and_barrier(), 30);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("graph.sonn");
    let opts = WriteOptions {
        durable: false,
        ..Default::default()
    };
    write_graph(&path, &graph, &GraphMeta::default(), &robot, &opts).unwrap();
    let prefix = unique_prefix(name);
    let server = serve(&prefix, Some(&path), None, "event");
    let client = connect(&prefix, ClientWait::Event);
    ServedTrajectories {
        _dir: dir,
        _server: server,
        prefix,
        client,
        graph,
        trajectories,
    }
}

/// Asserts that `path` is free for the whole arm of `o` and the static scene
/// (the independent re-check, [`super::recheck`]; `robot` must be the UR3).
pub fn assert_free(robot: &Robot, scene: &Scene, o: &Obstacle, path: &[Vec<f64>]) {
    assert_eq!(
        robot.name(),
        Robot::ur3().name(),
        "the re-check is the UR3's"
    );
    let c = super::recheck::clearance(&[*o], Some(scene), path);
    assert!(
        c.distance > 0.0,
        "the path touches {o:?} or the scene: {c:?}"
    );
}

/// The whole arm's clearance (m; 0 = touching) to `o` along `path`.
pub fn obstacle_clearance(robot: &Robot, o: &Obstacle, path: &[Vec<f64>]) -> f64 {
    assert_eq!(
        robot.name(),
        Robot::ur3().name(),
        "the re-check is the UR3's"
    );
    super::recheck::clearance(&[*o], None, path).distance
}

/// A request whose unobstructed path runs through an obstacle that the
/// service plans around.
#[derive(Debug, Clone)]
pub struct Detour {
    pub start: Vec<f32>,
    pub goal: Vec<f32>,
    pub obstacle: Obstacle,
    /// The path without the obstacle: it touches the obstacle.
    pub plain: Vec<Vec<f64>>,
    /// The path with the obstacle: free of it and of the scene.
    pub detour: Vec<Vec<f64>>,
}

/// Up to `want` [`Detour`]s served by `s`: two samples of one trajectory 16
/// apart (the first at every 5th sample), an obstacle `place(start, goal,
/// plain path)` that the unobstructed path touches for the whole arm, and an
/// `OK` detour around it (over other trajectories joined to this one). Both
/// findings by dense re-checks ([`assert_free`]), not the service's word.
pub fn find_detours(
    s: &mut ServedTrajectories,
    want: usize,
    mut place: impl FnMut(&[f32], &[f32], &[Vec<f64>]) -> Obstacle,
) -> Vec<Detour> {
    const SPAN: usize = 16;
    let (robot, scene) = (Robot::ur3(), Scene::table_and_barrier());
    let pairs: Vec<(usize, usize)> = s
        .trajectories
        .iter()
        .flat_map(|r| (r.start..r.end.saturating_sub(SPAN)).step_by(5))
        .map(|a| (a, a + SPAN))
        .collect();
    let mut found = Vec::new();
    for (id, (a, b)) in pairs.into_iter().enumerate() {
        if found.len() >= want {
            break;
        }
        let start = q32(s.graph.weight(a));
        let goal = q32(s.graph.weight(b));
        let req = PlanRequest::new(id as u64, &start, &goal, 1_000_000);
        let plain = ask(&mut s.client, &req);
        if plain.status() != Status::Ok || plain.n_waypoints < 3 {
            continue;
        }
        let plain = rows(&plain);
        let obstacle = place(&start, &goal, &plain);
        let out = ask(&mut s.client, &req.with_obstacles(&[obstacle]));
        if out.status() != Status::Ok || out.excluded_edges == 0 {
            continue;
        }
        if obstacle_clearance(&robot, &obstacle, &plain) > 0.0 {
            continue;
        }
        let detour = rows(&out);
        assert_free(&robot, &scene, &obstacle, &detour);
        found.push(Detour {
            start,
            goal,
            obstacle,
            plain,
            detour,
        });
    }
    found
}

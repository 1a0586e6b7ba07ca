//! The real-time planning service over iceoryx2 request-response. This
//! module only serves: what talks to a service from outside (publishing a
//! graph, retraining, the latency client) is `crate::client`.
//!
//! - [`config`]: `configs/service.toml` settings (prefix, wait mode, limits,
//!   `[swap]`), plain data at the bottom of the module.
//! - [`planner`]: the object-safe [`planner::Planner`] trait the server holds,
//!   its implementation for [`crate::plan::Planner`] (built here by
//!   [`sonn_planner`] / [`build_planner`]), and [`NotReady`].
//! - [`realtime`]: the serving thread's CPU, locked memory and `SCHED_FIFO`
//!   priority (`[realtime]`, docs/service.md "Real-time deployment").
//! - [`server`]: the iceoryx2 [`server::Server`] and its wait modes.
//! - [`bridgelog`]: the opt-in log of bridged requests' paths for retraining.
//! - [`swap`]: hot swap, service side: the lock-free graph slot swapped
//!   between requests, the loader thread, the graph directory and start-up.
//!   See `docs/hot-swap.md`.
//!
//! Dependencies run one way: `server` and `swap` use `planner` and `config`;
//! `config` uses neither; nothing in `crate::plan` uses this module.
//! The wire contract and the Rust client live in the `sonnplan-ipc` crate.

pub mod bridgelog;
pub mod config;
pub mod planner;
pub mod realtime;
pub mod server;
pub mod swap;

use std::path::{Path, PathBuf};

use sonnplan_ipc::IpcError;
use thiserror::Error;

use crate::plan::check::{JointBoxes, NoChecks, SceneCheck};

pub use config::{ServiceConfig, WaitMode};
pub use planner::{NotReady, Planner, PlannerInfo};
pub use server::{Server, Stats};

use crate::graph::Graph;
use crate::plan::planner::PlannerError;

/// Why the service could not start or stopped.
#[derive(Debug, Error)]
pub enum ServeError {
    /// The service config is unusable.
    #[error(transparent)]
    Config(#[from] config::ConfigError),
    /// An iceoryx2 call failed.
    #[error("{source}; is /dev/shm full, or did an incompatible sonnplan build leave services under this prefix?")]
    Ipc {
        /// The call and iceoryx2's error.
        #[from]
        source: IpcError,
    },
    /// The iceoryx2 config could not be loaded.
    #[error("{source}")]
    Iceoryx2Config {
        /// Why.
        #[source]
        source: sonnplan_ipc::ClientError,
    },
    /// The runtime directory, its shared memory or the prefix cannot be used
    /// (another user's, squatted, or another server serves the prefix).
    #[error(transparent)]
    Runtime(#[from] sonnplan_ipc::runtime::RuntimeError),
    /// The graph file could not be read.
    #[error("cannot read graph {path}: {source}")]
    GraphRead {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The graph path names no regular file.
    #[error("cannot read graph {0}: not a regular file (a FIFO, device or directory?); pass a graph file")]
    NotAFile(PathBuf),
    /// The graph file is neither `.sonn` nor `.json`.
    #[error("cannot read graph {path}: `.{ext}` is not a JSON graph; give a `.sonn` file or a JSON graph (`.json`)")]
    NotJson {
        /// The file.
        path: PathBuf,
        /// Its extension.
        ext: String,
    },
    /// The `.json` file is not a serialised graph.
    #[error("cannot read graph {path}: not a JSON graph: {source}")]
    GraphJson {
        /// The file.
        path: PathBuf,
        /// The parser's reason.
        source: serde_json::Error,
    },
    /// The graph is not servable.
    #[error("graph {path} cannot be served: {source}")]
    Planner {
        /// The file.
        path: String,
        /// Why.
        source: PlannerError,
    },
    /// The `.sonn` file is refused as hot swap refuses it (invalid, not a
    /// trusted regular file, too large, another dof or robot).
    #[error("graph refused: {0}")]
    GraphFile(#[from] swap::GraphRefusal),
    /// The bridged-path log cannot be opened or read.
    #[error("bridged-path log {path}: {source}; fix its permissions, or set bridge_log = 0")]
    BridgeLog {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The scene file could not be loaded.
    #[error("scene {path}: {source}")]
    Scene {
        /// The file.
        path: String,
        /// Why.
        source: crate::scene::SceneError,
    },
}

/// The iceoryx2 config of `cfg`, its root checked ([`sonnplan_ipc::runtime`]).
pub fn iceoryx2_config(cfg: &ServiceConfig) -> Result<iceoryx2::prelude::Config, ServeError> {
    sonnplan_ipc::client::load_iceoryx2_config(cfg.iceoryx2_config_path().as_deref()).map_err(|e| {
        match e {
            sonnplan_ipc::ClientError::Runtime(r) => ServeError::Runtime(r),
            source => ServeError::Iceoryx2Config { source },
        }
    })
}

/// Claims `cfg.prefix` for this process: a second `sonnplan serve` on the
/// same prefix is refused, naming the first one's pid. Hold the lock for as
/// long as the service runs; it dies with the process.
pub fn claim_prefix(cfg: &ServiceConfig) -> Result<sonnplan_ipc::runtime::PrefixLock, ServeError> {
    let config = iceoryx2_config(cfg)?;
    let names = sonnplan_ipc::ServiceNames::new(&cfg.prefix);
    Ok(sonnplan_ipc::runtime::lock_prefix(&config, &names.prefix)?)
}

/// A graph opened for serving: its planner and a copy of its neuron weights
/// (`n × dof`, for drawing benchmark pairs).
pub struct Opened {
    /// The planner.
    pub planner: Box<dyn Planner>,
    /// Joints per neuron.
    pub dof: usize,
    /// Neuron weights, flat.
    pub weights: Vec<f32>,
}

/// Opens `path` for serving: a `.sonn` file passes the checks of hot swap
/// ([`swap::load::open_checked`]: owner, size, dof, robot, validation) and is
/// planned with the scene ([`sonn_planner`]);
/// a `.json` graph (tests, synthetic benchmarks) becomes an in-memory `.sonn`
/// image planned with `cfg.joint_boxes` ([`build_planner`]).
pub fn open_planner(path: &Path, cfg: &ServiceConfig) -> Result<Opened, ServeError> {
    let p = path.display().to_string();
    if path.extension().and_then(|e| e.to_str()) == Some("sonn") {
        let expect = swap::load::Expect::from_config(cfg);
        let (file, _) = swap::load::open_checked(path, &expect, cfg)?;
        let dof = file.dof();
        let weights = file.weights().to_vec();
        let planner = sonn_planner(file, cfg, &p)?;
        return Ok(Opened {
            planner,
            dof,
            weights,
        });
    }
    let (g, version) = load_graph(path)?;
    let planner = build_planner(&g, version, cfg)
        .map_err(|source| ServeError::Planner { path: p, source })?;
    Ok(Opened {
        planner: Box::new(planner),
        dof: g.dof(),
        weights: g.weights().iter().map(|&x| x as f32).collect(),
    })
}

/// The scene of `cfg`: empty = the built-in table and barrier, `none` = no
/// obstacles, else a scene TOML file.
pub fn scene_of(cfg: &ServiceConfig) -> Result<Option<crate::scene::Scene>, ServeError> {
    match cfg.scene.as_str() {
        "" => Ok(Some(crate::scene::Scene::table_and_barrier())),
        "none" => Ok(None),
        f => crate::scene::Scene::from_toml_file(Path::new(f))
            .map(Some)
            .map_err(|source| ServeError::Scene {
                path: f.into(),
                source,
            }),
    }
}

/// The service planner of a mapped `.sonn` file under `cfg`: the UR3's
/// capsules against `cfg`'s scene ([`SceneCheck`]), or no checks with
/// `scene = "none"`. `path` names the file in errors.
pub fn sonn_planner(
    file: crate::graph::GraphFile,
    cfg: &ServiceConfig,
    path: &str,
) -> Result<Box<dyn Planner>, ServeError> {
    let err = |source| ServeError::Planner {
        path: path.into(),
        source,
    };
    let (limits, snap, searches) = (&cfg.joint_limits, cfg.snap_distance, cfg.max_searches);
    let robot = crate::robot::Robot::ur3();
    // FLAG_TIMED under the UR3's URDF velocity and [dynamics] limits (a file
    // of another dof is refused the flag).
    let timing = crate::plan::timing::Limits::from_robot(&robot)
        .expect("the built-in UR3 config has a [dynamics] table");
    Ok(match scene_of(cfg)? {
        Some(scene) => {
            let check = SceneCheck::new(robot, scene);
            Box::new(
                crate::plan::Planner::new(file, check, limits, snap, searches)
                    .map_err(err)?
                    .with_bridge_nodes(cfg.bridge_nodes)
                    .with_search(cfg.search)
                    .with_timing(timing),
            )
        }
        None => Box::new(
            crate::plan::Planner::new(file, NoChecks, limits, snap, searches)
                .map_err(err)?
                .with_bridge_nodes(cfg.bridge_nodes)
                .with_search(cfg.search)
                .with_timing(timing),
        ),
    })
}

/// Loads a JSON-serialised [`Graph`] (`.json`). Returns the graph and its
/// version (CRC-32 of the file, so a changed file gets a new version).
pub fn load_graph(path: &Path) -> Result<(Graph, u64), ServeError> {
    // A FIFO or device would block `read` (or never end): regular files only.
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() => return Err(ServeError::NotAFile(path.into())),
        _ => {}
    }
    let bytes = std::fs::read(path).map_err(|source| ServeError::GraphRead {
        path: path.into(),
        source,
    })?;
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if ext != "json" {
        return Err(ServeError::NotJson {
            path: path.into(),
            ext: ext.into(),
        });
    }
    let g: Graph = serde_json::from_slice(&bytes).map_err(|source| ServeError::GraphJson {
        path: path.into(),
        source,
    })?;
    Ok((g, crc32fast::hash(&bytes) as u64 | 1 << 32))
}

/// The planner `sonnplan serve` uses for a JSON `graph` under `cfg`: its
/// in-memory `.sonn` image with `cfg.joint_boxes` as the scene.
pub fn build_planner(
    graph: &Graph,
    version: u64,
    cfg: &ServiceConfig,
) -> Result<crate::plan::Planner<JointBoxes>, PlannerError> {
    let file = crate::plan::graph_image(graph, version).map_err(PlannerError::Image)?;
    Ok(crate::plan::Planner::new(
        file,
        JointBoxes::new(&cfg.joint_boxes),
        &cfg.joint_limits,
        cfg.snap_distance,
        cfg.max_searches,
    )?
    .with_bridge_nodes(cfg.bridge_nodes)
    .with_search(cfg.search))
}

//! Opening one graph file for serving: validation under the service's
//! policy (owner, size, no links, private copy), the dof and robot the
//! service expects, the planner built on it, all bounded in time.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use sonnplan_ipc::RefusalCode;

use super::GraphRefusal;
use crate::graph::file::{GraphFile, OpenError, OpenPolicy, ReadOptions};
use crate::service::config::ServiceConfig;
use crate::service::planner::Planner;

/// What the service expects of a graph.
#[derive(Debug, Clone)]
pub struct Expect {
    /// Joints per neuron (the config's joint-limit count).
    pub dof: usize,
    /// Robot name (empty = not checked).
    pub robot: String,
}

impl Expect {
    /// From the service config.
    pub fn from_config(cfg: &ServiceConfig) -> Self {
        Self {
            dof: cfg.joint_limits.len(),
            robot: cfg.swap.robot.clone(),
        }
    }
}

/// A validated graph with its planner, ready to be swapped in.
pub struct Loaded {
    /// The planner (all buffers allocated).
    pub planner: Box<dyn Planner>,
    /// Absolute path of the file.
    pub path: String,
    /// Header graph version.
    pub version: u64,
    /// Header payload CRC-32.
    pub checksum: u64,
    /// File length.
    pub size: u64,
}

fn robot_of(meta: Option<&str>) -> Option<String> {
    let v: serde_json::Value = serde_json::from_str(meta?).ok()?;
    v.get("robot")?.as_str().map(str::to_string)
}

/// Opens and validates `path` ([`GraphFile::open_guarded`]: no blocking,
/// regular files of a trusted owner only, header first, size bound, private
/// copy) and checks dof and robot: the checks every graph passes before it is
/// served, hot-swapped or opened by [`crate::service::open_planner`]. Symbolic
/// links are resolved first and the resolved path is opened without following
/// links; returns the file and that path.
pub fn open_checked(
    path: &Path,
    expect: &Expect,
    cfg: &ServiceConfig,
) -> Result<(GraphFile, std::path::PathBuf), GraphRefusal> {
    let shown = path.display().to_string();
    let abs = std::fs::canonicalize(path).map_err(|e| {
        GraphRefusal::new(RefusalCode::Invalid, format!("{shown}: cannot open: {e}"))
    })?;
    let file = GraphFile::open_guarded(
        &abs,
        ReadOptions {
            expect_dof: Some(expect.dof),
        },
        OpenPolicy {
            max_len: Some(cfg.swap.max_graph_bytes),
            no_follow: true,
            map_in_place: false,
        },
    )
    .map_err(|e| match e {
        OpenError::DofMismatch { .. } => GraphRefusal::new(
            RefusalCode::DofMismatch,
            format!("{shown}: {e}; the service plans for dof {}", expect.dof),
        ),
        e => GraphRefusal::new(RefusalCode::Invalid, format!("{shown}: {e}")),
    })?;
    if !expect.robot.is_empty() {
        if let Some(r) = robot_of(file.meta_json()) {
            if r != expect.robot {
                return Err(GraphRefusal::new(
                    RefusalCode::RobotMismatch,
                    format!(
                        "{shown} was built for robot `{r}`, the service plans for `{}`; train on this robot's data",
                        expect.robot
                    ),
                ));
            }
        }
    }
    Ok((file, abs))
}

/// [`open_checked`], then builds the planner.
pub fn load_sonn(
    path: &Path,
    expect: &Expect,
    cfg: &ServiceConfig,
) -> Result<Loaded, GraphRefusal> {
    let shown = path.display().to_string();
    let (file, abs) = open_checked(path, expect, cfg)?;
    let checksum = file.header().payload_crc32 as u64;
    let size = file.file_len() as u64;
    let version = file.graph_version();
    // The planner owns the mapping: it is unmapped when the planner is
    // dropped, which hot swap does on the loader thread.
    let planner = crate::service::sonn_planner(file, cfg, &shown).map_err(|e| {
        GraphRefusal::new(
            RefusalCode::Unservable,
            format!("{shown} cannot be served: {e}"),
        )
    })?;
    Ok(Loaded {
        planner,
        path: abs.display().to_string(),
        version,
        checksum,
        size,
    })
}

/// [`load_sonn`] on a worker thread, bounded by `[swap] load_timeout_ms`
/// and by `stop`: a file that stalls (a hung network or FUSE file system)
/// is refused when the bound passes and its worker is left to finish or hang
/// on its own; the caller goes on (next notice, shutdown) either way.
pub fn load_bounded(
    path: &Path,
    expect: &Expect,
    cfg: &ServiceConfig,
    stop: &AtomicBool,
) -> Result<Loaded, GraphRefusal> {
    let (tx, rx) = std::sync::mpsc::sync_channel(1);
    let (p, e, c) = (path.to_path_buf(), expect.clone(), cfg.clone());
    std::thread::Builder::new()
        .name("sonnplan-load".into())
        .spawn(move || {
            let _ = tx.send(load_sonn(&p, &e, &c));
        })
        .map_err(|e| {
            GraphRefusal::new(
                RefusalCode::Unservable,
                format!(
                    "cannot start a loader worker: {e}; the machine is out of threads or memory"
                ),
            )
        })?;
    let limit = Duration::from_millis(cfg.swap.load_timeout_ms.max(1));
    let t0 = Instant::now();
    loop {
        match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(r) => return r,
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(GraphRefusal::new(
                    RefusalCode::Unservable,
                    format!(
                        "{}: the loader worker failed (a bug); publish again",
                        path.display()
                    ),
                ))
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
        }
        if stop.load(Ordering::Acquire) {
            return Err(GraphRefusal::new(
                RefusalCode::Unservable,
                "the service is stopping",
            ));
        }
        if t0.elapsed() >= limit {
            return Err(GraphRefusal::new(
                RefusalCode::Invalid,
                format!(
                    "{}: not loaded within {} ms (`[swap] load_timeout_ms`): a stalled or very slow file system? Put graphs on local storage",
                    path.display(),
                    limit.as_millis()
                ),
            ));
        }
    }
}

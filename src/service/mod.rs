//! The real-time planning service over iceoryx2 request-response.
//!
//! - [`config`]: `configs/service.toml` settings (prefix, wait mode, limits).
//! - [`planner`]: the [`planner::Planner`] trait, request validation and the
//!   built-in [`planner::GraphPlanner`] (nearest neuron, BFS with edge
//!   exclusion, segment checks, waypoints written in place).
//! - [`server`]: the iceoryx2 [`server::Server`] and its wait modes.
//! - [`bench`]: the latency client (`sonnplan bench`, `tools/latency-client`).
//!
//! The wire contract and the Rust client live in the `sonnplan-ipc` crate.

pub mod bench;
pub mod config;
pub mod planner;
pub mod publish;
pub mod retrain;
pub mod server;
pub mod swap;

use std::path::Path;

use thiserror::Error;

pub use config::{ServiceConfig, WaitMode};
pub use planner::{
    EdgeChecker, GraphPlanner, JointBoxes, NoCollisions, NotReady, Planner, PlannerInfo,
};
pub use server::{Server, Stats};

use crate::graph::Graph;

/// Why the service could not start or stopped.
#[derive(Debug, Error)]
pub enum ServeError {
    /// The service config is unusable.
    #[error(transparent)]
    Config(#[from] config::ConfigError),
    /// An iceoryx2 call failed.
    #[error("iceoryx2 {what} failed: {reason}; is another `sonnplan serve` using this prefix, or is /dev/shm full?")]
    Ipc {
        /// Which call.
        what: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// The graph file could not be read.
    #[error("cannot read graph {path}: {reason}")]
    GraphRead {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// The graph is not servable.
    #[error("graph {path} cannot be served: {source}")]
    Planner {
        /// The file.
        path: String,
        /// Why.
        source: planner::PlannerError,
    },
}

/// Loads a graph for serving. Stand-in until the mapped `.sonn` reader
/// lands: a JSON-serialised [`Graph`] (`.json`). Returns the graph and its
/// version (CRC-32 of the file, so a changed file gets a new version).
pub fn load_graph(path: &Path) -> Result<(Graph, u64), ServeError> {
    let p = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| ServeError::GraphRead {
        path: p.clone(),
        reason: e.to_string(),
    })?;
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if ext != "json" {
        return Err(ServeError::GraphRead {
            path: p,
            reason: format!(
                "`.{ext}` graphs are not readable by this build yet; give a JSON graph (`.json`)"
            ),
        });
    }
    let g: Graph = serde_json::from_slice(&bytes).map_err(|e| ServeError::GraphRead {
        path: p,
        reason: format!("not a JSON graph: {e}"),
    })?;
    Ok((g, crc32fast::hash(&bytes) as u64 | 1 << 32))
}

/// Builds the planner `sonnplan serve` uses for `graph` under `cfg`
/// (stand-in scene: `cfg.joint_boxes`).
pub fn build_planner(
    graph: &Graph,
    version: u64,
    cfg: &ServiceConfig,
) -> Result<GraphPlanner<JointBoxes>, planner::PlannerError> {
    GraphPlanner::new(
        graph,
        version,
        &cfg.joint_limits,
        cfg.snap_distance,
        cfg.max_searches,
        JointBoxes::new(&cfg.joint_boxes),
    )
}

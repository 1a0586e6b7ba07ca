//! The graph `sonnplan serve` starts with: `--graph` (a `.sonn` file
//! validated like a published one, or a JSON graph), else the newest valid
//! file of the graph directory, else none (NOT_READY until a notice).

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use thiserror::Error;
use tracing::{info, warn};

use super::dir::scan_graph_dir;
use super::load::{load_bounded, Expect, Loaded};
use super::{GraphRefusal, SwapError};
use crate::service::config::ServiceConfig;
use crate::service::planner::Planner;
use crate::service::{self as service, ServeError};

/// Why `sonnplan serve` could not pick its start-up graph.
#[derive(Debug, Error)]
pub enum StartupError {
    /// A JSON graph could not be loaded or served.
    #[error(transparent)]
    Serve(#[from] ServeError),
    /// The `.sonn` file given with `--graph` was refused.
    #[error("graph {path} refused: {refusal}")]
    Refused {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        refusal: GraphRefusal,
    },
    /// The graph directory could not be scanned.
    #[error(transparent)]
    Swap(#[from] SwapError),
}

/// The start-up graph: `graph` if given (`.sonn` validated here, `.json` read by
/// [`service::load_graph`] and planned on by [`service::build_planner`]), else the newest valid file of `[swap] graph_dir`,
/// else none (NOT_READY until the first notice).
pub fn startup(
    graph: Option<&Path>,
    cfg: &ServiceConfig,
) -> Result<(Box<dyn Planner>, Initial), StartupError> {
    let expect = Expect::from_config(cfg);
    if let Some(p) = graph {
        if p.extension().and_then(|e| e.to_str()) == Some("sonn") {
            let never = AtomicBool::new(false);
            let l =
                load_bounded(p, &expect, cfg, &never).map_err(|refusal| StartupError::Refused {
                    path: p.into(),
                    refusal,
                })?;
            return Ok(loaded_initial(l));
        }
        let (g, version) = service::load_graph(p)?;
        let abs = std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
        let path = abs.display().to_string();
        let planner =
            service::build_planner(&g, version, cfg).map_err(|source| ServeError::Planner {
                path: path.clone(),
                source,
            })?;
        // A JSON graph has no trainer version: any published version is newer.
        return Ok((
            Box::new(planner),
            Initial {
                version: 0,
                checksum: 0,
                path,
            },
        ));
    }
    if !cfg.swap.graph_dir.is_empty() {
        let dir = Path::new(&cfg.swap.graph_dir);
        let scan = scan_graph_dir(dir, &expect, cfg)?;
        for (p, r) in &scan.skipped {
            warn!(file = %p.display(), reason = %r.reason, "skipped an invalid graph");
        }
        if let Some(l) = scan.loaded {
            info!(version = l.version, path = %l.path, "serving the newest valid graph of the graph directory");
            return Ok(loaded_initial(l));
        }
        warn!(dir = %dir.display(), "no valid graph in the graph directory yet: answering NOT_READY until one is published");
    }
    Ok((Box::new(service::NotReady), Initial::default()))
}

fn loaded_initial(l: Loaded) -> (Box<dyn Planner>, Initial) {
    (
        l.planner,
        Initial {
            version: l.version,
            checksum: l.checksum,
            path: l.path,
        },
    )
}

/// The graph the service starts with (for the loader's version floor).
#[derive(Debug, Clone, Default)]
pub struct Initial {
    /// Its version (0 = none or not a `.sonn`).
    pub version: u64,
    /// Its checksum (0 = unknown).
    pub checksum: u64,
    /// Its path.
    pub path: String,
}

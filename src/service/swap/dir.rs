//! The graph directory as the service reads it: listing the versions (their
//! names, `graph-v000042.sonn`, are the wire contract's, `sonnplan_ipc::swap`), resolving a path inside the directory, and the start-up scan
//! for the newest valid graph.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use sonnplan_ipc::RefusalCode;

use super::load::{load_bounded, Expect, Loaded};
use super::{GraphRefusal, SwapError};
use crate::service::config::ServiceConfig;

/// The `graph-v*.sonn` files of `dir`, newest version first
/// ([`sonnplan_ipc::swap::list_versions`], the directory named in the error).
pub fn list_versions(dir: &Path) -> Result<Vec<(u64, PathBuf)>, SwapError> {
    sonnplan_ipc::swap::list_versions(dir).map_err(|source| SwapError::Dir {
        path: dir.into(),
        source,
    })
}

/// `path` resolved (symbolic links followed), refused (`bad_path`) unless it
/// names a file directly inside `dir` (already canonical): a notice or a
/// directory entry cannot make the service open anything outside its graph
/// directory. A name that resolves to nothing is returned as it lies in `dir`
/// (its open fails later), so a missing file is never taken for a path error.
pub fn resolve_in_dir(path: &Path, dir: &Path) -> Result<PathBuf, GraphRefusal> {
    let outside = || {
        GraphRefusal::new(
            RefusalCode::BadPath,
            format!(
                "{} is not a file of the graph directory {} (symbolic links resolved); publish into the graph directory",
                path.display(),
                dir.display()
            ),
        )
    };
    let abs = match std::fs::canonicalize(path) {
        Ok(a) => a,
        // A missing file (or dangling link) is judged by where its name
        // lies; opening it fails later, as `invalid_file`.
        Err(_) => match (path.parent().map(std::fs::canonicalize), path.file_name()) {
            (Some(Ok(parent)), Some(name)) => parent.join(name),
            _ => return Err(outside()),
        },
    };
    if abs.parent() != Some(dir) {
        return Err(outside());
    }
    Ok(abs)
}

/// Result of scanning a graph directory at start-up.
pub struct Scan {
    /// The newest valid graph, if any.
    pub loaded: Option<Loaded>,
    /// Newer files skipped, with the reason.
    pub skipped: Vec<(PathBuf, GraphRefusal)>,
}

/// Finds the newest valid `graph-v*.sonn` in `dir`, skipping invalid or
/// partial files (a killed writer leaves only dot-named temporaries, which
/// are not listed; a file that fails validation is skipped with its reason).
pub fn scan_graph_dir(dir: &Path, expect: &Expect, cfg: &ServiceConfig) -> Result<Scan, SwapError> {
    let mut skipped = Vec::new();
    let canon = std::fs::canonicalize(dir).map_err(|source| SwapError::Dir {
        path: dir.into(),
        source,
    })?;
    let never = AtomicBool::new(false);
    for (ver, p) in list_versions(dir)? {
        let loaded =
            resolve_in_dir(&p, &canon).and_then(|abs| load_bounded(&abs, expect, cfg, &never));
        match loaded {
            Ok(l) if l.version == ver => {
                return Ok(Scan {
                    loaded: Some(l),
                    skipped,
                })
            }
            Ok(l) => skipped.push((
                p,
                GraphRefusal::new(
                    RefusalCode::NoticeMismatch,
                    format!(
                        "name says version {ver}, header says {}; republish it with `sonnplan publish`",
                        l.version
                    ),
                ),
            )),
            Err(r) => skipped.push((p, r)),
        }
    }
    Ok(Scan {
        loaded: None,
        skipped,
    })
}

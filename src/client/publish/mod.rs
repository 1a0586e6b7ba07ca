//! Hot swap, trainer side (`sonnplan publish`, and the last step of
//! retraining): place a graph file in the graph directory under a new version
//! name (atomically), announce it on `<prefix>graph`, and wait for the
//! service to take it or refuse it. The service side is `crate::service::swap`.
//!
//! A published file is never rewritten: every version gets its own name
//! (`graph-v000042.sonn`), so a file the service has mapped never changes
//! under it. Files are written by [`crate::graph::file::publish_bytes`] /
//! [`crate::plan::export::write_graph`] (temporary dot-file, fsync, rename,
//! fsync directory): a writer killed mid-write leaves only a dot-named
//! temporary, which no reader lists and the next publisher removes.

use std::path::{Path, PathBuf};

use serde::Serialize;
use sonnplan_ipc::{ClientError, IpcError};
use thiserror::Error;

use crate::graph::file::format::{header_crc, Header, HEADER_LEN, MAGIC};
use crate::graph::file::{
    publish_with, GraphFile, OpenError, OpenPolicy, PublishOptions, ReadOptions, WriteError,
};
use crate::service::config::{ConfigError, ServiceConfig};
use sonnplan_ipc::swap::{list_versions, parse_version_name, version_file_name, MAX_GRAPH_VERSION};
use std::io::Write as _;

mod announce;

pub use announce::{serves, Announcer, NotTaken, Outcome};

/// Why publishing failed.
#[derive(Debug, Error)]
pub enum PublishError {
    /// The source file cannot be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The source file is not a valid graph (checked before announcing).
    #[error("{path} is not a valid graph: {source}; fix or re-export it (or pass --unchecked to test the service's refusal)")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Why.
        source: OpenError,
    },
    /// The graph directory cannot be listed.
    #[error("graph directory {path}: {source}; create it or name another graph directory")]
    Dir {
        /// The directory.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A file of this version already exists (published files are never replaced).
    #[error(
        "{0} already exists: published versions are never overwritten; publish a higher version"
    )]
    Exists(PathBuf),
    /// Writing the file failed.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// A version outside 1 ..= 2^53 − 1 (`sonnplan_ipc::swap::MAX_GRAPH_VERSION`).
    #[error("version {0} is out of range: versions are 1 ..= {MAX_GRAPH_VERSION} (2^53 - 1); publish a smaller version, or start a new graph directory when it is used up")]
    VersionRange(u64),
    /// The path does not fit the notice.
    #[error("path {0} is longer than {max} bytes; use a shorter graph directory", max = sonnplan_ipc::PATH_BYTES)]
    PathTooLong(String),
    /// An iceoryx2 call failed.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// The iceoryx2 config could not be loaded.
    #[error(transparent)]
    Iceoryx2Config(ClientError),
}

/// Where a graph is published and which service hears of it: the graph
/// directory and the service config (its prefix, iceoryx2 config and
/// `[swap] graph_dir`), each optional.
#[derive(Debug, Clone, Default)]
pub struct Target {
    /// The graph directory; `None` = the config's `[swap] graph_dir`.
    pub graph_dir: Option<PathBuf>,
    /// The service config file; `None` = the defaults.
    pub config: Option<PathBuf>,
    /// The service-name prefix; `None` = the config's.
    pub prefix: Option<String>,
}

impl Target {
    /// The service config (the file, or the defaults).
    pub fn config(&self) -> Result<ServiceConfig, ConfigError> {
        ServiceConfig::load(self.config.as_deref())
    }

    /// The graph directory: given, else `cfg`'s `[swap] graph_dir`, else `None`.
    pub fn graph_dir(&self, cfg: &ServiceConfig) -> Option<PathBuf> {
        self.graph_dir.clone().or_else(|| {
            (!cfg.swap.graph_dir.is_empty()).then(|| PathBuf::from(&cfg.swap.graph_dir))
        })
    }

    /// The prefix: given, else `cfg`'s.
    pub fn prefix<'a>(&'a self, cfg: &'a ServiceConfig) -> &'a str {
        self.prefix.as_deref().unwrap_or(&cfg.prefix)
    }
}

/// A file placed in the graph directory, ready to announce.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Placed {
    /// Version (in the name and, for checked files, in the header).
    pub version: u64,
    /// Absolute path.
    pub path: PathBuf,
    /// Bytes.
    pub size: u64,
    /// Header payload CRC-32.
    pub checksum: u64,
    /// Header dof.
    pub dof: u32,
    /// Whether the file was copied (false: it already had its version name).
    pub copied: bool,
}

/// The highest version named in `dir` (0 if none).
pub fn max_version(dir: &Path) -> Result<u64, PublishError> {
    let versions = list_versions(dir).map_err(|source| PublishError::Dir {
        path: dir.into(),
        source,
    })?;
    Ok(versions.first().map_or(0, |(v, _)| *v))
}

/// Removes writer temporaries (`.<name>.tmp.<pid>.<n>`) of processes that no
/// longer exist (a trainer killed mid-write). Returns how many were removed.
pub fn clean_stale_temps(dir: &Path) -> usize {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut n = 0;
    for e in rd.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if !name.starts_with('.') {
            continue;
        }
        let Some(rest) = name.split(".tmp.").nth(1) else {
            continue;
        };
        let Some(pid) = rest.split('.').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if !Path::new(&format!("/proc/{pid}")).exists() && std::fs::remove_file(e.path()).is_ok() {
            n += 1;
        }
    }
    n
}

/// `v` if it is a version the service accepts (1 ..= [`MAX_GRAPH_VERSION`]).
pub fn check_version(v: u64) -> Result<u64, PublishError> {
    if (1..=MAX_GRAPH_VERSION).contains(&v) {
        Ok(v)
    } else {
        Err(PublishError::VersionRange(v))
    }
}

/// The version a new graph gets in `dir`: above every version named there and
/// at least `at_least` (callers pass the running service's active version
/// + 1); never above [`MAX_GRAPH_VERSION`] (no wrap-around).
pub fn next_version(dir: &Path, at_least: u64) -> Result<u64, PublishError> {
    // Names above the maximum are not listed, so `+ 1` cannot overflow.
    check_version((max_version(dir)? + 1).max(at_least))
}

/// Places `src` in `dir` as `graph-v<version>.sonn` (atomic; never replacing
/// a file). `version`: explicit, or the next free one (at least the header's).
/// The header's version is set to the chosen one (header CRC resealed).
/// The source is validated where it lies (mapped, not read into memory) and
/// written out once from that mapping; a file already in `dir` under its
/// version name is not copied at all.
/// `floor`: a chosen version is above it (the running service's active
/// version, [`Announcer::active_version`]; 0 if none answers), so the
/// service never refuses a chosen version as not newer.
/// `unchecked`: see [`place_unchecked`].
pub fn place_file(
    src: &Path,
    dir: &Path,
    version: Option<u64>,
    floor: u64,
    unchecked: bool,
    opts: &PublishOptions,
) -> Result<Placed, PublishError> {
    clean_stale_temps(dir);
    if let Some(v) = version {
        check_version(v)?;
    }
    let read_err = |source| PublishError::Read {
        path: src.into(),
        source,
    };
    let dir_abs = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    if unchecked {
        return place_unchecked(src, &dir_abs, version, floor, opts);
    }
    let src_abs = std::fs::canonicalize(src).map_err(read_err)?;
    // A trainer's file already in the directory under its version name.
    let named = (src_abs.parent() == Some(dir_abs.as_path()))
        .then(|| src_abs.file_name()?.to_str().and_then(parse_version_name))
        .flatten();
    let file = GraphFile::open_guarded(
        &src_abs,
        ReadOptions::default(),
        OpenPolicy {
            map_in_place: true,
            ..Default::default()
        },
    )
    .map_err(|source| PublishError::Invalid {
        path: src.into(),
        source,
    })?;
    let mut h = *file.header();
    let version = match (version, named) {
        (Some(v), _) => v,
        (None, Some(v)) if h.graph_version == v => v,
        (None, _) => next_version(dir, h.graph_version.max(floor.saturating_add(1)))?,
    };
    let target = dir_abs.join(version_file_name(version));
    let in_place = src_abs == target && h.graph_version == version;
    if !in_place {
        if target.exists() {
            return Err(PublishError::Exists(target));
        }
        // The version is in the header, covered by the header CRC only.
        h.graph_version = version;
        h.header_crc32 = header_crc(&h);
        let body = &file.image()[HEADER_LEN..];
        publish_with(&target, opts, |out| {
            out.write_all(bytemuck::bytes_of(&h))?;
            out.write_all(body)
        })?;
    }
    Ok(Placed {
        version,
        path: target,
        size: file.file_len() as u64,
        checksum: h.payload_crc32 as u64,
        dof: h.dof,
        copied: !in_place,
    })
}

/// [`place_file`] with `unchecked`: the bytes as they are, to test the
/// service's refusals. A file already in `dir` under a version name is
/// announced as it lies, without following it (a symbolic link, a FIFO stay
/// what they are, for the service to refuse); anything else is copied
/// (kernel-side) from a regular file. The version is explicit or the next
/// free one, never the unvalidated header's; the notice's checksum and dof
/// are the header's claims only when the file starts like a graph.
fn place_unchecked(
    src: &Path,
    dir_abs: &Path,
    version: Option<u64>,
    floor: u64,
    opts: &PublishOptions,
) -> Result<Placed, PublishError> {
    use std::os::unix::fs::OpenOptionsExt as _;
    let read_err = |source| PublishError::Read {
        path: src.into(),
        source,
    };
    // The name as given, its directory resolved: not the link's target.
    let name = src
        .file_name()
        .ok_or_else(|| read_err(std::io::Error::other("no file name; publish a graph file")))?;
    let parent = match src.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(p) => std::fs::canonicalize(p).map_err(read_err)?,
        None => std::env::current_dir().map_err(read_err)?,
    };
    let src_abs = parent.join(name);
    let named = (parent == dir_abs)
        .then(|| name.to_str().and_then(parse_version_name))
        .flatten();
    let version = match (version, named) {
        (Some(v), _) => v,
        (None, Some(v)) => v,
        (None, None) => next_version(dir_abs, floor.saturating_add(1))?,
    };
    let target = dir_abs.join(version_file_name(version));
    let in_place = src_abs == target;
    // Without blocking or following a link: the file may be a FIFO or a
    // link planted to test the service.
    let opened = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK | libc::O_NOFOLLOW | libc::O_CLOEXEC)
        .open(&src_abs);
    let (mut f, md) = match opened {
        Ok(f) => {
            let md = f.metadata().map_err(read_err)?;
            (Some(f), md)
        }
        Err(e) if in_place && e.raw_os_error() == Some(libc::ELOOP) => {
            (None, std::fs::symlink_metadata(&src_abs).map_err(read_err)?)
        }
        Err(e) => return Err(read_err(e)),
    };
    let mut hb = [0u8; HEADER_LEN];
    let claims = md.is_file()
        && f.as_mut()
            .is_some_and(|f| std::io::Read::read_exact(f, &mut hb).is_ok());
    let h: Header = match claims {
        true => bytemuck::pod_read_unaligned(&hb),
        false => bytemuck::Zeroable::zeroed(),
    };
    let h = if h.magic == MAGIC {
        h
    } else {
        bytemuck::Zeroable::zeroed()
    };
    if !in_place {
        let Some(mut f) = f.filter(|_| md.is_file()) else {
            return Err(read_err(std::io::Error::other(
                "not a regular file; publish a graph file",
            )));
        };
        if target.exists() {
            return Err(PublishError::Exists(target));
        }
        std::io::Seek::rewind(&mut f).map_err(read_err)?;
        publish_with(&target, opts, |out| std::io::copy(&mut f, out).map(|_| ()))?;
    }
    Ok(Placed {
        version,
        path: target,
        size: if md.is_file() { md.len() } else { 0 },
        checksum: h.payload_crc32 as u64,
        dof: h.dof,
        copied: !in_place,
    })
}

/// The file a trainer writes for `version` in `dir` (never an existing name).
pub fn versioned_path(dir: &Path, version: u64) -> PathBuf {
    let dir_abs = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    dir_abs.join(version_file_name(version))
}

/// Describes a written file (after [`crate::plan::export::write_graph`]).
pub fn describe(path: &Path) -> Result<Placed, PublishError> {
    let f = GraphFile::open(path).map_err(|source| PublishError::Invalid {
        path: path.into(),
        source,
    })?;
    let version = path
        .file_name()
        .and_then(|n| n.to_str())
        .and_then(parse_version_name)
        .unwrap_or(f.graph_version());
    Ok(Placed {
        version,
        path: path.into(),
        size: f.file_len() as u64,
        checksum: f.header().payload_crc32 as u64,
        dof: f.dof() as u32,
        copied: false,
    })
}

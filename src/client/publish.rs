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
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use serde::Serialize;
use sonnplan_ipc::error::{ipc_err, service_name};
use sonnplan_ipc::swap::{notice_event, notice_service};
use sonnplan_ipc::{
    Client, ClientError, ClientOptions, ClientWait, GraphNotice, IpcError, RefusalCode,
    ServiceNames, SwapState,
};
use thiserror::Error;

use crate::graph::file::format::{header_crc, Header, HEADER_LEN, MAGIC};
use crate::graph::file::{
    publish_with, GraphFile, OpenError, OpenPolicy, PublishOptions, ReadOptions, WriteError,
};
use crate::service::config::{ConfigError, ServiceConfig};
use sonnplan_ipc::swap::{list_versions, parse_version_name, version_file_name, MAX_GRAPH_VERSION};
use std::io::Write as _;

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

/// What the service did with an announced graph.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum Outcome {
    /// The service serves the announced file: its status shows this
    /// version, this path and this payload checksum.
    Active {
        /// The service's active version.
        active_version: u64,
        /// The file it serves (the announced one).
        active_path: String,
        /// Its payload CRC-32, 8 hex digits (the announced one).
        active_checksum: String,
        /// Send → status showed it, measured by the publisher (ms).
        observed_ms: f64,
        /// Send → swapped in, measured by the service (µs; 0 if loaded at start-up).
        service_publish_to_active_us: f64,
        /// The request loop's time on that swap (µs).
        swap_pause_us: f64,
    },
    /// The service refused this version.
    Refused {
        /// [`RefusalCode`] name.
        code: String,
        /// The service's reason.
        reason: String,
    },
    /// No service answered within the wait; the file stays in the graph
    /// directory, where a starting service finds it.
    NoService,
    /// The service answered but neither took nor refused the announced file
    /// in time; what it serves instead.
    Timeout {
        /// The service's active version at the end.
        active_version: u64,
        /// The file it serves.
        active_path: String,
        /// Its payload CRC-32, 8 hex digits.
        active_checksum: String,
    },
}

/// The service does not serve an announced graph.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum NotTaken {
    /// The service refused it.
    #[error("refused ({code}): {reason}")]
    Refused {
        /// [`RefusalCode`] name.
        code: String,
        /// The service's reason.
        reason: String,
    },
    /// The service neither took nor refused it in time.
    #[error("the service did not take version {version} in time: it serves version {active_version} from {active_path}; see `sonnplan status --json`")]
    Timeout {
        /// The announced version.
        version: u64,
        /// What the service serves.
        active_version: u64,
        /// From which file.
        active_path: String,
    },
    /// No service answered: nothing serves the file yet.
    #[error("no service answered, so nothing serves version {0} yet; a starting service loads the newest valid file of the graph directory")]
    NoService(u64),
}

impl Outcome {
    /// `Ok` only when the service serves the announced file; otherwise what
    /// happened instead (refused, not taken in time, no service).
    pub fn verdict(&self, version: u64) -> Result<(), NotTaken> {
        match self {
            Outcome::Active { .. } => Ok(()),
            Outcome::Refused { code, reason } => Err(NotTaken::Refused {
                code: code.clone(),
                reason: reason.clone(),
            }),
            Outcome::Timeout {
                active_version,
                active_path,
                ..
            } => Err(NotTaken::Timeout {
                version,
                active_version: *active_version,
                active_path: active_path.clone(),
            }),
            Outcome::NoService => Err(NotTaken::NoService(version)),
        }
    }

    /// One line for a reader.
    pub fn sentence(&self, dir: &Path) -> String {
        match self {
            Outcome::Active {
                active_version,
                active_path,
                observed_ms,
                ..
            } => format!("the service serves version {active_version} from {active_path} ({observed_ms:.1} ms after the notice)"),
            Outcome::Refused { code, reason } => format!("the service REFUSED it ({code}): {reason}"),
            Outcome::NoService => format!("no service answered; a starting service loads the newest valid file of {}", dir.display()),
            Outcome::Timeout { active_version, active_path, .. } => format!("the service did not take it in time and still serves version {active_version} from {active_path}"),
        }
    }
}

/// Whether the status `sw` shows the announced file `p` served: its version,
/// its path and its payload checksum (a version number alone can belong to
/// another file, e.g. a start-up graph given outside the graph directory).
pub fn serves(sw: &SwapState, p: &Placed) -> bool {
    sw.active_version == p.version
        && Path::new(sw.active_path()) == p.path
        && sw.active_checksum == p.checksum
}

/// Announces graphs and waits for the service's verdict. Not `Send`.
pub struct Announcer {
    names: ServiceNames,
    client_opts: ClientOptions,
    _node: Node<ipc::Service>,
    publisher: iceoryx2::port::publisher::Publisher<ipc::Service, GraphNotice, ()>,
    notifier: iceoryx2::port::notifier::Notifier<ipc::Service>,
    client: Option<Client>,
    /// The service's refusal count just before the last notice (`None`: no
    /// service answered), so an older refusal of the same version number is
    /// not taken for this one's.
    refusals_before: Option<u64>,
}

impl Announcer {
    /// Opens (or creates) the notice service under `prefix`.
    pub fn new(prefix: &str, iceoryx2_config: Option<PathBuf>) -> Result<Self, PublishError> {
        let config = sonnplan_ipc::client::load_iceoryx2_config(iceoryx2_config.as_deref())
            .map_err(PublishError::Iceoryx2Config)?;
        let node = NodeBuilder::new()
            .config(&config)
            .create::<ipc::Service>()
            .map_err(ipc_err("node creation"))?;
        // A previous publisher may have been SIGKILLed: free its ports.
        node.try_cleanup_dead_nodes();
        let names = ServiceNames::new(prefix);
        let gname = service_name(&names.graph())?;
        let svc = notice_service(&node, &gname)?;
        let publisher = svc
            .publisher_builder()
            .create()
            .map_err(ipc_err("notice publisher"))?;
        let ev = notice_event(&node, &gname)?;
        let notifier = ev
            .notifier_builder()
            .create()
            .map_err(ipc_err("notice notifier"))?;
        Ok(Self {
            client_opts: ClientOptions {
                prefix: names.prefix.clone(),
                wait: ClientWait::Spin,
                notify_server: true,
                iceoryx2_config,
            },
            names,
            _node: node,
            publisher,
            notifier,
            client: None,
            refusals_before: None,
        })
    }

    /// The prefix.
    pub fn prefix(&self) -> &str {
        &self.names.prefix
    }

    /// The running service's swap state (`None` if no service answers).
    pub fn swap_state(&mut self) -> Option<SwapState> {
        if self.client.is_none() {
            self.client = Client::connect(self.client_opts.clone()).ok();
        }
        match self.client.as_mut()?.status(Duration::from_secs(1)) {
            Ok(s) => Some(s.swap),
            Err(_) => {
                // Dead or restarting service: reconnect next time.
                self.client = None;
                None
            }
        }
    }

    /// The running service's active version (`None` if no service answers).
    pub fn active_version(&mut self) -> Option<u64> {
        self.swap_state().map(|s| s.active_version)
    }

    /// Sends the notice of `p` and notifies listeners. Returns the send time.
    pub fn announce(&mut self, p: &Placed) -> Result<Instant, PublishError> {
        // Connects the status client first, so waiting measures the service,
        // not our own node set-up (best effort: no service is fine).
        self.refusals_before = self.swap_state().map(|s| s.refusals);
        let mut n = GraphNotice {
            version: p.version,
            size: p.size,
            checksum: p.checksum,
            dof: p.dof,
            publisher_pid: std::process::id(),
            ..Default::default()
        };
        let path = p.path.display().to_string();
        if !n.set_path(&path) {
            return Err(PublishError::PathTooLong(path));
        }
        let _ = self.publisher.update_connections();
        let t0 = Instant::now();
        n.published_unix_ns = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(0);
        self.publisher
            .send_copy(n)
            .map_err(ipc_err("notice send"))?;
        let _ = self.notifier.notify();
        Ok(t0)
    }

    /// Waits up to `timeout` for the service's status to show the announced
    /// file `p` served ([`serves`]: version, path and checksum) or its version
    /// refused after the notice. Keeps the publisher alive and connected
    /// meanwhile, so a service (re)started during the wait still receives
    /// the notice.
    pub fn wait_outcome(&mut self, p: &Placed, sent: Instant, timeout: Duration) -> Outcome {
        let mut last: Option<SwapState> = None;
        while sent.elapsed() < timeout {
            let _ = self.publisher.update_connections();
            if let Some(sw) = self.swap_state() {
                // Exact match only: a newer active version means ours comes
                // too late, and the service refuses it (NotNewer).
                if serves(&sw, p) {
                    return Outcome::Active {
                        active_version: sw.active_version,
                        active_path: sw.active_path().into(),
                        active_checksum: format!("{:08x}", sw.active_checksum),
                        observed_ms: sent.elapsed().as_secs_f64() * 1e3,
                        service_publish_to_active_us: sw.last_publish_to_active_ns as f64 / 1e3,
                        swap_pause_us: sw.last_swap_pause_ns as f64 / 1e3,
                    };
                }
                // A restarted service counts from 0: any refusal is new.
                let fresh = self
                    .refusals_before
                    .is_none_or(|b| sw.refusals > b || sw.refusals < b);
                if fresh && sw.refusal_code != 0 && sw.last_refusal_version == p.version {
                    return Outcome::Refused {
                        code: RefusalCode::from_u32(sw.refusal_code).name().into(),
                        reason: sw.reason().into(),
                    };
                }
                last = Some(sw);
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        match last {
            Some(sw) => Outcome::Timeout {
                active_version: sw.active_version,
                active_path: sw.active_path().into(),
                active_checksum: format!("{:08x}", sw.active_checksum),
            },
            None => Outcome::NoService,
        }
    }
}

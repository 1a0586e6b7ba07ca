//! Hot swap, service side: the graph slot the request loop swaps between two
//! requests, and the loader thread that listens for notices and validates new
//! graphs off the hot path.
//!
//! ```text
//! trainer ──GraphNotice──> loader thread (own iceoryx2 node)
//!                           │ open + validate .sonn, build planner (allocates)
//!                           ▼
//!                 mailbox: AtomicPtr<Ready> ──> request loop: `maybe_swap` between
//!                                               requests swaps two pointers
//!                 graveyard: AtomicPtr<Ready> <── old planner + path handed back,
//!                           │                     dropped (munmap) by the loader
//! ```
//!
//! The request loop never blocks and never allocates or frees for a swap: it
//! only exchanges pointers. No lock is shared with the trainer (another
//! process); the one in-process mutex (refusal text) is only `try_lock`ed by
//! the request loop, for status answers.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use sonnplan_ipc::swap::{
    notice_event, notice_service, state_service, MAX_GRAPH_VERSION, NOTICE_BUFFER,
};
use sonnplan_ipc::{GraphNotice, RefusalCode, ServiceNames, SwapState};
use thiserror::Error;
use tracing::{info, warn};

use super::config::ServiceConfig;
use super::planner::Planner;
#[cfg(test)]
use super::planner::PlannerInfo;
use crate::graph::file::{GraphFile, OpenError, OpenPolicy, ReadOptions};
#[cfg(test)]
use sonnplan_ipc::{PlanRequest, PlanResponse};

/// A refused graph: the code and a sentence saying what was wrong and what to do.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{reason}")]
pub struct Refusal {
    /// The class.
    pub code: RefusalCode,
    /// What was wrong and what to do.
    pub reason: String,
}

impl Refusal {
    fn new(code: RefusalCode, reason: impl Into<String>) -> Self {
        Self {
            code,
            reason: reason.into(),
        }
    }
}

/// Why hot swap could not be set up.
#[derive(Debug, Error)]
pub enum SwapError {
    /// An iceoryx2 call failed.
    #[error("hot swap: iceoryx2 {what} failed: {reason}; is /dev/shm full or the prefix in use by an incompatible build?")]
    Ipc {
        /// Which call.
        what: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// The loader thread could not be started.
    #[error("hot swap: cannot start the loader thread: {0}")]
    Thread(std::io::Error),
    /// The configured graph directory cannot be read.
    #[error("graph directory {path}: {source}; create it or fix `[swap] graph_dir`")]
    Dir {
        /// The directory.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

/// File name of graph version `v` in a graph directory.
pub fn version_file_name(v: u64) -> String {
    format!("graph-v{v:06}.sonn")
}

/// The version in a `graph-v<digits>.sonn` name (`None` for other names,
/// including the writer's `.graph-v….tmp.…` temporaries).
pub fn parse_version_name(name: &str) -> Option<u64> {
    let d = name.strip_prefix("graph-v")?.strip_suffix(".sonn")?;
    if d.is_empty() || !d.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    d.parse().ok().filter(|&v| v <= MAX_GRAPH_VERSION)
}

/// The `graph-v*.sonn` files of `dir`, newest version first.
pub fn list_versions(dir: &Path) -> Result<Vec<(u64, PathBuf)>, SwapError> {
    let rd = std::fs::read_dir(dir).map_err(|source| SwapError::Dir {
        path: dir.into(),
        source,
    })?;
    let mut v: Vec<(u64, PathBuf)> = rd
        .flatten()
        .filter_map(|e| {
            let name = e.file_name();
            parse_version_name(name.to_str()?).map(|ver| (ver, e.path()))
        })
        .collect();
    v.sort_by_key(|e| std::cmp::Reverse(e.0));
    Ok(v)
}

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
/// copy), checks dof and robot, builds the planner. Symbolic links are
/// resolved first and the resolved path is opened without following links.
pub fn load_sonn(path: &Path, expect: &Expect, cfg: &ServiceConfig) -> Result<Loaded, Refusal> {
    let shown = path.display().to_string();
    let abs = std::fs::canonicalize(path)
        .map_err(|e| Refusal::new(RefusalCode::Invalid, format!("{shown}: cannot open: {e}")))?;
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
        OpenError::DofMismatch { .. } => Refusal::new(
            RefusalCode::DofMismatch,
            format!("{shown}: {e}; the service plans for dof {}", expect.dof),
        ),
        e => Refusal::new(RefusalCode::Invalid, format!("{shown}: {e}")),
    })?;
    if !expect.robot.is_empty() {
        if let Some(r) = robot_of(file.meta_json()) {
            if r != expect.robot {
                return Err(Refusal::new(
                    RefusalCode::RobotMismatch,
                    format!(
                        "{shown} was built for robot `{r}`, the service plans for `{}`; train on this robot's data",
                        expect.robot
                    ),
                ));
            }
        }
    }
    let checksum = file.header().payload_crc32 as u64;
    let size = file.file_len() as u64;
    let version = file.graph_version();
    // The planner owns the mapping: it is unmapped when the planner is
    // dropped, which hot swap does on the loader thread.
    let planner = super::sonn_planner(file, cfg, &shown).map_err(|e| {
        Refusal::new(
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
) -> Result<Loaded, Refusal> {
    let (tx, rx) = std::sync::mpsc::sync_channel(1);
    let (p, e, c) = (path.to_path_buf(), expect.clone(), cfg.clone());
    std::thread::Builder::new()
        .name("sonnplan-load".into())
        .spawn(move || {
            let _ = tx.send(load_sonn(&p, &e, &c));
        })
        .map_err(|e| {
            Refusal::new(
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
                return Err(Refusal::new(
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
            return Err(Refusal::new(
                RefusalCode::Unservable,
                "the service is stopping",
            ));
        }
        if t0.elapsed() >= limit {
            return Err(Refusal::new(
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

/// `path` resolved (symbolic links followed), refused unless it names a file
/// directly inside `dir` (already canonical): a notice or a directory entry
/// cannot make the service open anything outside its graph directory.
pub fn resolve_in_dir(path: &Path, dir: &Path) -> Result<PathBuf, Refusal> {
    let outside = || {
        Refusal::new(
            RefusalCode::BadPath,
            format!(
                "{} is not a file of the graph directory {} (symbolic links resolved); publish into the graph directory",
                path.display(),
                dir.display()
            ),
        )
    };
    let abs = std::fs::canonicalize(path).map_err(|e| {
        Refusal::new(
            RefusalCode::Invalid,
            format!("{}: cannot open: {e}", path.display()),
        )
    })?;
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
    pub skipped: Vec<(PathBuf, Refusal)>,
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
                Refusal::new(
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

/// Why `sonnplan serve` could not pick its start-up graph.
#[derive(Debug, Error)]
pub enum StartupError {
    /// A JSON graph could not be loaded or served.
    #[error(transparent)]
    Serve(#[from] super::ServeError),
    /// The `.sonn` file given with `--graph` was refused.
    #[error("graph {path} refused: {refusal}")]
    Refused {
        /// The file.
        path: PathBuf,
        /// Why.
        refusal: Refusal,
    },
    /// The graph directory could not be scanned.
    #[error(transparent)]
    Swap(#[from] SwapError),
}

/// The start-up graph: `graph` if given (`.sonn` validated here, `.json` via
/// [`super::open_planner`]), else the newest valid file of `[swap] graph_dir`,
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
        let (g, version) = super::load_graph(p)?;
        let abs = std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
        let path = abs.display().to_string();
        let planner = super::build_planner(&g, version, cfg).map_err(|source| {
            super::ServeError::Planner {
                path: path.clone(),
                source,
            }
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
    Ok((Box::new(super::NotReady), Initial::default()))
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

/// A planner handed between the loader and the request loop.
struct Ready {
    planner: Box<dyn Planner>,
    path: String,
    version: u64,
    checksum: u64,
    published_unix_ns: u64,
}

/// State shared by the request loop and the loader thread.
struct Shared {
    /// Loader → request loop: the next graph (null = none).
    mailbox: AtomicPtr<Ready>,
    /// Request loop → loader: the replaced graph, to be dropped there.
    graveyard: AtomicPtr<Ready>,
    stop: AtomicBool,
    active_version: AtomicU64,
    active_checksum: AtomicU64,
    swaps: AtomicU64,
    last_pause_ns: AtomicU64,
    max_pause_ns: AtomicU64,
    last_pub_to_active_ns: AtomicU64,
    /// The loader's part of the state (refusals, notices, loading version).
    loader_view: Mutex<SwapState>,
}

// SAFETY of the raw pointers: each non-null pointer in `mailbox`/`graveyard`
// is a `Box<Ready>` owned by the slot; whoever swaps it out owns it. `Ready`
// is `Send` (planners are `Send`), so moving it across threads is sound.
impl Drop for Shared {
    fn drop(&mut self) {
        for slot in [&self.mailbox, &self.graveyard] {
            let p = slot.swap(std::ptr::null_mut(), Ordering::Acquire);
            if !p.is_null() {
                // SAFETY: see above; we are the last owner.
                drop(unsafe { Box::from_raw(p) });
            }
        }
    }
}

fn now_unix_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// The request loop's end of hot swap. Held by the [`super::Server`].
pub struct SwapHandle {
    shared: Arc<Shared>,
    /// A replaced graph not yet taken by the loader (graveyard was full).
    retire: Option<Box<Ready>>,
    /// Last status snapshot of the loader's view (used when its lock is busy).
    cached: SwapState,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl SwapHandle {
    /// Swaps in a ready graph, if one is waiting. Called by the request loop
    /// between two requests. Cost when nothing waits: one atomic load.
    /// When a graph waits: two pointer exchanges, no allocation, no free.
    #[inline]
    pub fn maybe_swap(&mut self, planner: &mut Box<dyn Planner>, path: &mut String) {
        if self.retire.is_some() {
            self.try_retire();
            if self.retire.is_some() {
                // The loader has not taken the last old graph yet: swap later,
                // so the request loop never has to free one itself.
                return;
            }
        }
        if self.shared.mailbox.load(Ordering::Relaxed).is_null() {
            return;
        }
        self.swap_now(planner, path);
    }

    #[cold]
    fn swap_now(&mut self, planner: &mut Box<dyn Planner>, path: &mut String) {
        let t0 = Instant::now();
        let p = self
            .shared
            .mailbox
            .swap(std::ptr::null_mut(), Ordering::Acquire);
        if p.is_null() {
            return;
        }
        // SAFETY: a non-null mailbox pointer is an owned `Box<Ready>` (see `Shared`).
        let mut ready = unsafe { Box::from_raw(p) };
        std::mem::swap(planner, &mut ready.planner);
        std::mem::swap(path, &mut ready.path);
        let published = ready.published_unix_ns;
        self.shared
            .active_version
            .store(ready.version, Ordering::Release);
        self.shared
            .active_checksum
            .store(ready.checksum, Ordering::Relaxed);
        // `ready` now holds the old graph: hand it back to the loader.
        self.retire = Some(ready);
        self.try_retire();
        let s = &self.shared;
        let pause = t0.elapsed().as_nanos() as u64;
        s.swaps.fetch_add(1, Ordering::Relaxed);
        s.last_pause_ns.store(pause, Ordering::Relaxed);
        s.max_pause_ns.fetch_max(pause, Ordering::Relaxed);
        if published != 0 {
            let d = now_unix_ns().saturating_sub(published);
            s.last_pub_to_active_ns.store(d, Ordering::Relaxed);
        }
    }

    fn try_retire(&mut self) {
        if let Some(r) = self.retire.take() {
            let p = Box::into_raw(r);
            // On failure `compare_exchange` returns the slot's occupant, not
            // ours: keep our own `p`.
            if self
                .shared
                .graveyard
                .compare_exchange(
                    std::ptr::null_mut(),
                    p,
                    Ordering::Release,
                    Ordering::Relaxed,
                )
                .is_err()
            {
                // SAFETY: `p` came from `Box::into_raw` just above and was not stored.
                self.retire = Some(unsafe { Box::from_raw(p) });
            }
        }
    }

    /// The swap state for a status answer (`active_path` = the served path).
    pub fn fill(&mut self, out: &mut SwapState, active_path: &str) {
        if let Ok(v) = self.shared.loader_view.try_lock() {
            self.cached = *v;
        }
        *out = self.cached;
        overlay(&self.shared, out);
        out.set_active_path(active_path);
    }
}

fn overlay(s: &Shared, out: &mut SwapState) {
    out.active_version = s.active_version.load(Ordering::Acquire);
    out.active_checksum = s.active_checksum.load(Ordering::Relaxed);
    out.swaps = s.swaps.load(Ordering::Relaxed);
    out.last_swap_pause_ns = s.last_pause_ns.load(Ordering::Relaxed);
    out.max_swap_pause_ns = s.max_pause_ns.load(Ordering::Relaxed);
    out.last_publish_to_active_ns = s.last_pub_to_active_ns.load(Ordering::Relaxed);
}

impl Drop for SwapHandle {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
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

/// Starts the loader thread for a service under `cfg`; returns the request
/// loop's handle. The loader opens its own iceoryx2 node (ports are not `Send`).
pub fn start(cfg: &ServiceConfig, initial: Initial) -> Result<SwapHandle, SwapError> {
    let shared = Arc::new(Shared {
        mailbox: AtomicPtr::new(std::ptr::null_mut()),
        graveyard: AtomicPtr::new(std::ptr::null_mut()),
        stop: AtomicBool::new(false),
        active_version: AtomicU64::new(initial.version),
        active_checksum: AtomicU64::new(initial.checksum),
        swaps: AtomicU64::new(0),
        last_pause_ns: AtomicU64::new(0),
        max_pause_ns: AtomicU64::new(0),
        last_pub_to_active_ns: AtomicU64::new(0),
        loader_view: Mutex::new(SwapState::default()),
    });
    // Ports are created on the loader thread; report set-up errors back here.
    let (tx, rx) = std::sync::mpsc::sync_channel::<Result<(), SwapError>>(1);
    let sh = shared.clone();
    let cfg2 = cfg.clone();
    let thread = std::thread::Builder::new()
        .name("sonnplan-loader".into())
        .spawn(move || match Loader::new(sh, cfg2, initial) {
            Ok(mut l) => {
                let _ = tx.send(Ok(()));
                l.run();
            }
            Err(e) => {
                let _ = tx.send(Err(e));
            }
        })
        .map_err(SwapError::Thread)?;
    rx.recv().map_err(|_| SwapError::Ipc {
        what: "loader start",
        reason: "loader thread ended before reporting".into(),
    })??;
    Ok(SwapHandle {
        shared,
        retire: None,
        cached: SwapState::default(),
        thread: Some(thread),
    })
}

fn ipc_err<E: std::fmt::Debug>(what: &'static str) -> impl FnOnce(E) -> SwapError {
    move |e| SwapError::Ipc {
        what,
        reason: format!("{e:?}"),
    }
}

fn svc_name(s: &str) -> Result<ServiceName, SwapError> {
    ServiceName::new(s).map_err(ipc_err("service name"))
}

struct Loader {
    shared: Arc<Shared>,
    cfg: ServiceConfig,
    expect: Expect,
    _node: Node<ipc::Service>,
    subscriber: iceoryx2::port::subscriber::Subscriber<ipc::Service, GraphNotice, ()>,
    listener: iceoryx2::port::listener::Listener<ipc::Service>,
    state_pub: iceoryx2::port::publisher::Publisher<ipc::Service, SwapState, ()>,
    /// Wakes an event-driven request loop after a graph is ready.
    wake: Option<iceoryx2::port::notifier::Notifier<ipc::Service>>,
    /// Highest version handed to the request loop (or active at start).
    floor: u64,
    /// The graph directory, canonical (`None`: no directory, no notices taken).
    dir: Option<PathBuf>,
    /// (version, path) of graphs handed over, for the published state.
    handed: Vec<(u64, String)>,
    view: SwapState,
    published_active: u64,
}

impl Loader {
    fn new(shared: Arc<Shared>, cfg: ServiceConfig, initial: Initial) -> Result<Self, SwapError> {
        let config =
            sonnplan_ipc::client::load_iceoryx2_config(cfg.iceoryx2_config_path().as_deref())
                .map_err(ipc_err("iceoryx2 config"))?;
        let node = NodeBuilder::new()
            .config(&config)
            // The loader must not swallow SIGTERM meant for the request loop.
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(ipc_err("loader node creation"))?;
        let names = ServiceNames::new(&cfg.prefix);
        let gname = svc_name(&names.graph())?;
        let notices = notice_service(&node, &gname).map_err(ipc_err("notice service"))?;
        let subscriber = notices
            .subscriber_builder()
            .buffer_size(NOTICE_BUFFER)
            .create()
            .map_err(ipc_err("notice subscriber"))?;
        let ev = notice_event(&node, &gname).map_err(ipc_err("notice event"))?;
        let listener = ev
            .listener_builder()
            .create()
            .map_err(ipc_err("notice listener"))?;
        let st =
            state_service(&node, &svc_name(&names.status())?).map_err(ipc_err("state service"))?;
        let state_pub = st
            .publisher_builder()
            .create()
            .map_err(ipc_err("state publisher"))?;
        let wake = match node
            .service_builder(&svc_name(&names.request_event())?)
            .event()
            .open()
        {
            Ok(ev) => ev.notifier_builder().create().ok(),
            Err(e) => {
                warn!(error = ?e, "request event not found: swaps wait for the next request");
                None
            }
        };
        let expect = Expect::from_config(&cfg);
        let dir = if cfg.swap.graph_dir.is_empty() {
            None
        } else {
            Some(
                std::fs::canonicalize(&cfg.swap.graph_dir).map_err(|source| SwapError::Dir {
                    path: PathBuf::from(&cfg.swap.graph_dir),
                    source,
                })?,
            )
        };
        let mut view = SwapState {
            active_version: initial.version,
            active_checksum: initial.checksum,
            ..Default::default()
        };
        view.set_active_path(&initial.path);
        Ok(Self {
            shared,
            cfg,
            expect,
            _node: node,
            subscriber,
            listener,
            state_pub,
            wake,
            floor: initial.version,
            dir,
            handed: vec![(initial.version, initial.path)],
            view,
            published_active: u64::MAX,
        })
    }

    fn run(&mut self) {
        let poll = Duration::from_millis(self.cfg.swap.loader_poll_ms.max(1));
        let mut last_connect = Instant::now();
        self.publish_state();
        while !self.shared.stop.load(Ordering::Acquire) {
            let _ = self.listener.timed_wait(|_| {}, poll);
            self.reclaim();
            loop {
                match self.subscriber.receive() {
                    Ok(Some(s)) => {
                        let n = *s.payload();
                        drop(s);
                        self.consider(&n);
                        // Every notice counts, ignored repeats included.
                        if let Ok(mut g) = self.shared.loader_view.lock() {
                            *g = self.view;
                        }
                    }
                    Ok(None) => break,
                    Err(e) => {
                        warn!(error = ?e, "notice receive failed");
                        break;
                    }
                }
            }
            let active = self.shared.active_version.load(Ordering::Acquire);
            if active != self.published_active {
                self.publish_state();
            }
            // History reaches late subscribers only after this call.
            if last_connect.elapsed() > Duration::from_millis(200) {
                let _ = self.state_pub.update_connections();
                last_connect = Instant::now();
            }
        }
        self.reclaim();
    }

    /// Drops graphs the request loop replaced (releases their mappings).
    fn reclaim(&mut self) {
        let p = self
            .shared
            .graveyard
            .swap(std::ptr::null_mut(), Ordering::Acquire);
        if !p.is_null() {
            // SAFETY: a non-null graveyard pointer is an owned `Box<Ready>`.
            let old = unsafe { Box::from_raw(p) };
            info!(path = %old.path, "released the replaced graph");
            drop(old);
        }
    }

    fn publish_state(&mut self) {
        let mut s = self.view;
        overlay(&self.shared, &mut s);
        let active = s.active_version;
        if let Some((_, p)) = self.handed.iter().rev().find(|(v, _)| *v == active) {
            s.set_active_path(p);
        }
        if let Ok(mut g) = self.shared.loader_view.lock() {
            *g = self.view;
        }
        let _ = self.state_pub.update_connections();
        if self.state_pub.send_copy(s).is_ok() {
            self.published_active = active;
        }
    }

    fn refuse(&mut self, n: &GraphNotice, r: Refusal) {
        warn!(version = n.version, code = r.code.name(), reason = %r.reason, "graph refused");
        self.view.refusals += 1;
        self.view.last_refusal_version = n.version;
        self.view.refusal_code = r.code as u32;
        self.view.set_reason(&r.reason);
        self.view.loading_version = 0;
        self.publish_state();
    }

    fn consider(&mut self, n: &GraphNotice) {
        self.view.notices += 1;
        let Some(path) = n.path().filter(|p| p.starts_with('/')) else {
            return self.refuse(
                n,
                Refusal::new(
                    RefusalCode::BadPath,
                    "the notice's path is empty, not UTF-8 or not absolute; publish an absolute path",
                ),
            );
        };
        if n.version > MAX_GRAPH_VERSION {
            return self.refuse(
                n,
                Refusal::new(
                    RefusalCode::NoticeMismatch,
                    format!(
                        "version {} is above the largest accepted, {MAX_GRAPH_VERSION} (2^53 - 1); publish a smaller version",
                        n.version
                    ),
                ),
            );
        }
        let path = path.to_string();
        if n.version <= self.floor {
            let active = self.shared.active_version.load(Ordering::Acquire);
            let same = self
                .handed
                .iter()
                .any(|(v, p)| *v == n.version && *p == path);
            if same && n.version == active {
                // A repeat of the active graph (e.g. history after a restart
                // that already loaded it from the directory): nothing to do.
                return;
            }
            return self.refuse(
                n,
                Refusal::new(
                    RefusalCode::NotNewer,
                    format!(
                        "version {} is not newer than {} (active {active}); publish a higher version",
                        n.version, self.floor
                    ),
                ),
            );
        }
        let Some(dir) = self.dir.clone() else {
            return self.refuse(
                n,
                Refusal::new(
                    RefusalCode::BadPath,
                    "this service has no graph directory, so it takes no notices; start it with `--graph-dir` (or `[swap] graph_dir`)",
                ),
            );
        };
        let abs = match resolve_in_dir(Path::new(&path), &dir) {
            Ok(a) => a,
            Err(r) => return self.refuse(n, r),
        };
        self.view.loading_version = n.version;
        if let Ok(mut g) = self.shared.loader_view.lock() {
            *g = self.view;
        }
        let t0 = Instant::now();
        // The notice's dof is only compared after the file validated: a
        // garbage notice or header gets the file's own defect, not a
        // `dof_mismatch` with a nonsense dof.
        let loaded = match load_bounded(&abs, &self.expect, &self.cfg, &self.shared.stop) {
            Ok(l) => l,
            Err(r) => return self.refuse(n, r),
        };
        let mismatch = if loaded.version != n.version {
            Some(format!("header version {}", loaded.version))
        } else if n.dof as usize != self.expect.dof {
            Some(format!(
                "the notice announces dof {}, the file has {}",
                n.dof, self.expect.dof
            ))
        } else if loaded.size != n.size {
            Some(format!(
                "file has {} bytes, the notice says {}",
                loaded.size, n.size
            ))
        } else if loaded.checksum != n.checksum {
            Some(format!(
                "payload checksum {:08x}, the notice says {:08x}",
                loaded.checksum, n.checksum
            ))
        } else {
            None
        };
        if let Some(m) = mismatch {
            return self.refuse(
                n,
                Refusal::new(
                    RefusalCode::NoticeMismatch,
                    format!("{path}: {m}; the file changed after the notice or the notice is wrong: publish again"),
                ),
            );
        }
        info!(version = n.version, path = %path, load_ms = t0.elapsed().as_secs_f64() * 1e3, "graph validated, handing over");
        let ready = Box::new(Ready {
            planner: loaded.planner,
            path: loaded.path.clone(),
            version: loaded.version,
            checksum: loaded.checksum,
            published_unix_ns: n.published_unix_ns,
        });
        let old = self
            .shared
            .mailbox
            .swap(Box::into_raw(ready), Ordering::AcqRel);
        if !old.is_null() {
            // Superseded before the request loop took it.
            // SAFETY: an owned `Box<Ready>` from the mailbox.
            drop(unsafe { Box::from_raw(old) });
        }
        self.floor = loaded.version;
        self.handed.push((loaded.version, loaded.path));
        if self.handed.len() > 64 {
            self.handed.remove(0);
        }
        self.view.loading_version = 0;
        if let Ok(mut g) = self.shared.loader_view.lock() {
            *g = self.view;
        }
        if let Some(w) = &self.wake {
            let _ = w.notify();
        }
    }
}

/// The swap state as the JSON fields `sonnplan status --json` adds.
pub fn state_json(s: &SwapState) -> serde_json::Map<String, serde_json::Value> {
    let mut m = serde_json::Map::new();
    let us = |ns: u64| serde_json::Value::from(ns as f64 / 1e3);
    m.insert("active_version".into(), s.active_version.into());
    m.insert("active_path".into(), s.active_path().into());
    m.insert(
        "active_checksum".into(),
        format!("{:08x}", s.active_checksum).into(),
    );
    let refusal = if s.refusal_code == 0 {
        serde_json::Value::Null
    } else {
        serde_json::json!({
            "version": s.last_refusal_version,
            "code": s.refusal().name(),
            "reason": s.reason(),
        })
    };
    m.insert("last_refusal".into(), refusal);
    m.insert("swaps".into(), s.swaps.into());
    m.insert("refusals".into(), s.refusals.into());
    m.insert("notices".into(), s.notices.into());
    m.insert("loading_version".into(), s.loading_version.into());
    m.insert("last_swap_pause_us".into(), us(s.last_swap_pause_ns));
    m.insert("max_swap_pause_us".into(), us(s.max_swap_pause_ns));
    m.insert(
        "last_publish_to_active_us".into(),
        us(s.last_publish_to_active_ns),
    );
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{allocs, frees, CountingAlloc};

    /// Counts allocations and frees of the current thread (other tests run
    /// on other threads and are not counted).
    #[global_allocator]
    static A: CountingAlloc = CountingAlloc;

    fn events() -> u64 {
        allocs() + frees()
    }

    /// A planner that owns heap memory (so a free in the request loop would show).
    struct Fake(#[allow(dead_code)] Vec<u8>, u64);
    impl Planner for Fake {
        fn info(&self) -> PlannerInfo {
            PlannerInfo {
                version: self.1,
                ..Default::default()
            }
        }
        fn plan(&mut self, _: &PlanRequest, _: Instant, _: &mut PlanResponse) {}
    }

    fn detached() -> SwapHandle {
        SwapHandle {
            shared: Arc::new(Shared {
                mailbox: AtomicPtr::new(std::ptr::null_mut()),
                graveyard: AtomicPtr::new(std::ptr::null_mut()),
                stop: AtomicBool::new(false),
                active_version: AtomicU64::new(1),
                active_checksum: AtomicU64::new(0),
                swaps: AtomicU64::new(0),
                last_pause_ns: AtomicU64::new(0),
                max_pause_ns: AtomicU64::new(0),
                last_pub_to_active_ns: AtomicU64::new(0),
                loader_view: Mutex::new(SwapState::default()),
            }),
            retire: None,
            cached: SwapState::default(),
            thread: None,
        }
    }

    fn offer(h: &SwapHandle, v: u64) {
        let r = Box::new(Ready {
            planner: Box::new(Fake(vec![0; 4096], v)),
            path: format!("/g/graph-v{v:06}.sonn"),
            version: v,
            checksum: v,
            published_unix_ns: 0,
        });
        assert!(h
            .shared
            .mailbox
            .swap(Box::into_raw(r), Ordering::AcqRel)
            .is_null());
    }

    fn take_graveyard(h: &SwapHandle) -> Option<Box<Ready>> {
        let p = h
            .shared
            .graveyard
            .swap(std::ptr::null_mut(), Ordering::Acquire);
        (!p.is_null()).then(|| unsafe { Box::from_raw(p) })
    }

    #[test]
    fn swap_neither_allocates_nor_frees_in_the_request_loop() {
        let mut h = detached();
        let mut planner: Box<dyn Planner> = Box::new(Fake(vec![0; 4096], 1));
        let mut path = String::from("/g/graph-v000001.sonn");
        let before = events();
        h.maybe_swap(&mut planner, &mut path); // nothing waiting
        assert_eq!(events(), before);
        offer(&h, 2);
        let before = events();
        h.maybe_swap(&mut planner, &mut path);
        assert_eq!(events(), before, "the swap allocated or freed");
        assert_eq!(planner.info().version, 2);
        assert_eq!(path, "/g/graph-v000002.sonn");
        assert_eq!(h.shared.active_version.load(Ordering::Relaxed), 2);
        assert_eq!(h.shared.swaps.load(Ordering::Relaxed), 1);
        // The old planner went to the loader's side, not dropped here.
        let old = take_graveyard(&h).expect("old graph handed back");
        assert_eq!(old.planner.info().version, 1);
        assert_eq!(old.path, "/g/graph-v000001.sonn");
    }

    #[test]
    fn a_full_graveyard_defers_the_next_swap_instead_of_freeing() {
        let mut h = detached();
        let mut planner: Box<dyn Planner> = Box::new(Fake(vec![], 1));
        let mut path = String::new();
        offer(&h, 2);
        h.maybe_swap(&mut planner, &mut path);
        offer(&h, 3);
        // v2's predecessor still sits in the graveyard (loader busy).
        h.maybe_swap(&mut planner, &mut path);
        assert_eq!(planner.info().version, 3, "swapped, old one kept aside");
        assert!(h.retire.is_some());
        offer(&h, 4);
        h.maybe_swap(&mut planner, &mut path);
        assert_eq!(
            planner.info().version,
            3,
            "deferred while one is kept aside"
        );
        assert_eq!(take_graveyard(&h).unwrap().planner.info().version, 1);
        h.maybe_swap(&mut planner, &mut path);
        assert_eq!(planner.info().version, 4);
        let mut st = SwapState::default();
        h.fill(&mut st, &path);
        assert_eq!((st.active_version, st.swaps), (4, 3));
    }

    #[test]
    fn version_names() {
        assert_eq!(version_file_name(42), "graph-v000042.sonn");
        assert_eq!(parse_version_name("graph-v000042.sonn"), Some(42));
        assert_eq!(parse_version_name("graph-v1234567.sonn"), Some(1234567));
        assert_eq!(parse_version_name(".graph-v000042.sonn.tmp.1.2"), None);
        assert_eq!(parse_version_name("graph-v.sonn"), None);
        assert_eq!(parse_version_name("graph-v12a.sonn"), None);
        assert_eq!(parse_version_name("graph-v12.json"), None);
    }
}

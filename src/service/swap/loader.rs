//! The loader thread: its own iceoryx2 node listens for graph notices,
//! checks each (path inside the graph directory, newer version, the file's
//! size, checksum and dof as announced), loads and validates the file off the
//! hot path ([`super::load`]), hands the planner to the request loop through
//! the slot ([`super::slot`]), drops the replaced ones, and publishes the
//! swap state.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use sonnplan_ipc::error::{ipc_err, service_name};
use sonnplan_ipc::swap::{
    notice_event, notice_service, state_service, MAX_GRAPH_VERSION, NOTICE_BUFFER,
};
use sonnplan_ipc::{GraphNotice, RefusalCode, ServiceNames, SwapState};
use tracing::{info, warn};

use super::dir::resolve_in_dir;
use super::load::{load_bounded, Expect};
use super::slot::{overlay, Ready, Shared, SwapHandle};
use super::startup::Initial;
use super::{GraphRefusal, SwapError};
use crate::service::config::ServiceConfig;

/// Starts the loader thread for a service under `cfg`; returns the request
/// loop's handle. The loader opens its own iceoryx2 node (ports are not `Send`).
pub fn start(cfg: &ServiceConfig, initial: Initial) -> Result<SwapHandle, SwapError> {
    let shared = Arc::new(Shared::new(initial.version, initial.checksum));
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
    rx.recv().map_err(|_| SwapError::LoaderGone)??;
    Ok(SwapHandle::new(shared, Some(thread)))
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
        let config = crate::service::iceoryx2_config(&cfg)
            .map_err(|source| SwapError::Iceoryx2Config { source })?;
        let node = NodeBuilder::new()
            .config(&config)
            // The loader must not swallow SIGTERM meant for the request loop.
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(ipc_err("loader node creation"))?;
        let names = ServiceNames::new(&cfg.prefix);
        let gname = service_name(&names.graph())?;
        let notices = notice_service(&node, &gname)?;
        let subscriber = notices
            .subscriber_builder()
            .buffer_size(NOTICE_BUFFER)
            .create()
            .map_err(ipc_err("notice subscriber"))?;
        let ev = notice_event(&node, &gname)?;
        let listener = ev
            .listener_builder()
            .create()
            .map_err(ipc_err("notice listener"))?;
        let st = state_service(&node, &service_name(&names.status())?)?;
        let state_pub = st
            .publisher_builder()
            .create()
            .map_err(ipc_err("state publisher"))?;
        let wake = match node
            .service_builder(&service_name(&names.request_event())?)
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

    fn refuse(&mut self, n: &GraphNotice, r: GraphRefusal) {
        warn!(version = n.version, code = r.code.name(), reason = %r.reason, "graph refused");
        self.view.refusals += 1;
        self.view.last_refusal_version = n.version;
        self.view.refusal_code = r.code as u32;
        self.view.set_reason(&r.reason);
        self.view.loading_version = 0;
        self.publish_state();
    }

    /// Decides on one notice. The refusal reasons are decided in this fixed
    /// order (docs/hot-swap.md lists it); the first that applies is the one
    /// reported, so a notice's version never hides a bad path:
    ///
    /// 1. `bad_path`: the notice's path is empty, not UTF-8 or not absolute;
    /// 2. `bad_path`: this service has no graph directory;
    /// 3. `bad_path`: the path (symbolic links resolved) is not a file
    ///    directly inside the graph directory;
    /// 4. `notice_mismatch`: the version is above [`MAX_GRAPH_VERSION`];
    /// 5. `not_newer`: the version is not above the active or handed-over one
    ///    (an exact repeat of the active file is ignored, not refused);
    /// 6. the file itself ([`load_bounded`]): `invalid_file`, `dof_mismatch`,
    ///    `robot_mismatch`, then `unservable`;
    /// 7. `notice_mismatch`: header version, dof, size or checksum differ
    ///    from the notice's.
    fn consider(&mut self, n: &GraphNotice) {
        self.view.notices += 1;
        let Some(path) = n.path().filter(|p| p.starts_with('/')) else {
            return self.refuse(
                n,
                GraphRefusal::new(
                    RefusalCode::BadPath,
                    "the notice's path is empty, not UTF-8 or not absolute; publish an absolute path",
                ),
            );
        };
        let path = path.to_string();
        let Some(dir) = self.dir.clone() else {
            return self.refuse(
                n,
                GraphRefusal::new(
                    RefusalCode::BadPath,
                    "this service has no graph directory, so it takes no notices; start it with `--graph-dir` (or `[swap] graph_dir`)",
                ),
            );
        };
        let abs = match resolve_in_dir(Path::new(&path), &dir) {
            Ok(a) => a,
            Err(r) => return self.refuse(n, r),
        };
        if n.version > MAX_GRAPH_VERSION {
            return self.refuse(
                n,
                GraphRefusal::new(
                    RefusalCode::NoticeMismatch,
                    format!(
                        "version {} is above the largest accepted, {MAX_GRAPH_VERSION} (2^53 - 1); publish a smaller version",
                        n.version
                    ),
                ),
            );
        }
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
                GraphRefusal::new(
                    RefusalCode::NotNewer,
                    format!(
                        "version {} is not newer than {} (active {active}); publish a higher version",
                        n.version, self.floor
                    ),
                ),
            );
        }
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
                GraphRefusal::new(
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

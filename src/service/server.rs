//! The iceoryx2 server: receives plan and status requests, plans straight
//! into the loaned response sample, replies, wakes the client.

use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::server::Server as RrServer;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use sonnplan_ipc::error::{ipc_err, service_name};
use sonnplan_ipc::{
    hist_bucket, PlanRequest, PlanResponse, ServiceNames, Status, StatusRequest, StatusResponse,
    DONE_BRIDGED_GOAL, DONE_BRIDGED_START, HIST_BUCKETS, PATH_BYTES, STATUS_SLOTS,
};
use tracing::{debug, info, warn};

use super::bridgelog::BridgeLog;
use super::config::{ServiceConfig, WaitMode};
use super::planner::Planner;
use super::ServeError;

type PlanServer = RrServer<ipc::Service, PlanRequest, (), PlanResponse, ()>;
type StatusServer = RrServer<ipc::Service, StatusRequest, (), StatusResponse, ()>;

/// Counters of answered requests.
#[derive(Debug, Clone)]
pub struct Stats {
    /// Plan requests answered.
    pub requests: u64,
    /// Per status value.
    pub statuses: [u64; STATUS_SLOTS],
    /// `compute_ns` histogram (see [`sonnplan_ipc::hist_bucket`]).
    pub compute_hist: [u64; HIST_BUCKETS],
    /// `OK` answers with a bridged start or goal.
    pub bridged: u64,
}

impl Default for Stats {
    fn default() -> Self {
        Self {
            requests: 0,
            statuses: [0; STATUS_SLOTS],
            compute_hist: [0; HIST_BUCKETS],
            bridged: 0,
        }
    }
}

impl Stats {
    #[inline]
    fn record(&mut self, status: u32, ns: u32, done_flags: u32) {
        self.requests += 1;
        self.bridged += (status == Status::Ok as u32
            && done_flags & (DONE_BRIDGED_START | DONE_BRIDGED_GOAL) != 0)
            as u64;
        self.statuses[(status as usize).min(STATUS_SLOTS - 1)] += 1;
        self.compute_hist[hist_bucket(ns)] += 1;
    }
}

struct NotifierSlot {
    token: u64,
    last_used: u64,
    /// `None`: the client's response event could not be opened (cached so a
    /// broken client does not cost an open per request).
    notifier: Option<Notifier<ipc::Service>>,
}

/// The planning service: owns its iceoryx2 node, ports and planner. Not `Send`
/// (iceoryx2 `ipc` ports); create it on the thread that runs it.
pub struct Server {
    cfg: ServiceConfig,
    names: ServiceNames,
    node: Node<ipc::Service>,
    plan: PlanServer,
    status: StatusServer,
    req_listener: Option<Listener<ipc::Service>>,
    notifiers: Vec<NotifierSlot>,
    tick: u64,
    planner: Box<dyn Planner>,
    stats: Stats,
    started: Instant,
    graph_path: String,
    /// Hot swap: `None` = the graph never changes.
    swap: Option<super::swap::SwapHandle>,
    /// Bridged paths for retraining (`bridge_log > 0`).
    bridge_log: Option<BridgeLog>,
}

impl Server {
    /// Creates the node (iceoryx2 config loaded explicitly), cleans up dead
    /// nodes left by killed processes, and opens the plan, status and
    /// request-event services.
    pub fn new(
        cfg: ServiceConfig,
        planner: Box<dyn Planner>,
        graph_path: &str,
    ) -> Result<Server, ServeError> {
        let config = super::iceoryx2_config(&cfg)?;
        let node = NodeBuilder::new()
            .config(&config)
            .create::<ipc::Service>()
            .map_err(ipc_err("node creation"))?;
        // Leftovers of processes that ended without closing their iceoryx2
        // nodes; the ones this process may not remove (another process still
        // holds them, or another user's) stay for their owner and do not
        // affect serving, so this is news, not a warning.
        let cleaned = node.try_cleanup_dead_nodes();
        if cleaned.cleanups + cleaned.failed_cleanups > 0 {
            info!(
                removed = cleaned.cleanups,
                left_to_their_owners = cleaned.failed_cleanups,
                "tidied iceoryx2 nodes of ended processes"
            );
        }
        let names = ServiceNames::new(&cfg.prefix);
        let plan_svc = node
            .service_builder(&service_name(&names.plan())?)
            .request_response::<PlanRequest, PlanResponse>()
            .max_clients(cfg.max_clients)
            .open_or_create()
            .map_err(ipc_err("plan service open_or_create"))?;
        let plan = plan_svc
            .server_builder()
            .create()
            .map_err(ipc_err("plan server creation"))?;
        let status_svc = node
            .service_builder(&service_name(&names.status())?)
            .request_response::<StatusRequest, StatusResponse>()
            .max_clients(cfg.max_clients)
            .open_or_create()
            .map_err(ipc_err("status service open_or_create"))?;
        let status = status_svc
            .server_builder()
            .create()
            .map_err(ipc_err("status server creation"))?;
        let ev = node
            .service_builder(&service_name(&names.request_event())?)
            .event()
            .max_notifiers(cfg.max_clients * 2 + 4)
            .open_or_create()
            .map_err(ipc_err("request event open_or_create"))?;
        let req_listener = ev
            .listener_builder()
            .create()
            .map_err(ipc_err("request listener creation"))?;
        let bridge_log = match cfg.bridge_log {
            0 => None,
            max => {
                let dir = if cfg.swap.graph_dir.is_empty() {
                    std::path::Path::new(graph_path)
                        .parent()
                        .unwrap_or(std::path::Path::new("."))
                        .to_path_buf()
                } else {
                    cfg.swap.graph_dir.clone().into()
                };
                let log = BridgeLog::open(&dir, max).map_err(|source| ServeError::BridgeLog {
                    path: dir.join(super::bridgelog::FILE_NAME),
                    source,
                })?;
                info!(path = %log.path().display(), logged = log.count(), max, "logging bridged paths");
                Some(log)
            }
        };
        let info = planner.info();
        info!(
            prefix = %names.prefix,
            mode = ?cfg.wait_mode,
            ready = info.ready,
            neurons = info.n_neurons,
            edges = info.n_edges,
            version = info.version,
            graph = graph_path,
            "serving"
        );
        let notifiers = Vec::with_capacity(cfg.max_clients);
        Ok(Server {
            cfg,
            names,
            node,
            plan,
            status,
            req_listener: Some(req_listener),
            notifiers,
            tick: 0,
            planner,
            stats: Stats::default(),
            started: Instant::now(),
            graph_path: graph_path.to_string(),
            swap: None,
            bridge_log,
        })
    }

    /// Enables hot swap: new graphs from the loader are swapped in between
    /// two requests (see [`super::swap`]).
    pub fn set_swap(&mut self, swap: super::swap::SwapHandle) {
        self.swap = Some(swap);
    }

    /// Counters so far.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// Answers every pending plan and status request; returns how many.
    /// Allocation-free once every client's response notifier is open.
    pub fn poll_once(&mut self) -> usize {
        let mut handled = 0;
        loop {
            // Between two requests: take a ready graph (one atomic load if none).
            if let Some(sw) = self.swap.as_mut() {
                sw.maybe_swap(&mut self.planner, &mut self.graph_path);
            }
            let active = match self.plan.receive() {
                Ok(Some(a)) => a,
                Ok(None) => break,
                Err(e) => {
                    warn!(error = ?e, "plan receive failed");
                    break;
                }
            };
            handled += 1;
            let t0 = Instant::now();
            let req: &PlanRequest = active.payload();
            let mut resp = match active.loan_uninit() {
                Ok(r) => r,
                Err(e) => {
                    // E.g. the client died mid-request: drop it and go on.
                    debug!(error = ?e, "response loan failed");
                    continue;
                }
            };
            let p: *mut PlanResponse = resp.payload_mut().as_mut_ptr();
            // SAFETY: `p` points to the loaned, properly aligned payload; it is
            // zeroed in full before a reference is made, so every byte is
            // initialised (8 KiB memset ≈ 0.2 µs, cheaper than reasoning about
            // stale rows).
            let out = unsafe {
                std::ptr::write_bytes(p, 0, 1);
                &mut *p
            };
            self.planner.plan(req, t0, out);
            let ns = t0.elapsed().as_nanos().min(u32::MAX as u128) as u32;
            out.id = req.id;
            out.graph_version = self.planner.info().version;
            out.compute_ns = ns;
            let (status, done_flags) = (out.status, out.done_flags);
            if let Some(log) = self.bridge_log.as_mut() {
                if let Err(e) = log.record(out) {
                    warn!(error = %e, path = %log.path().display(), "bridged-path log write failed; logging stops");
                    self.bridge_log = None;
                }
            }
            let token = req.reply_token;
            // SAFETY: fully initialised above.
            let resp = unsafe { resp.assume_init() };
            if let Err(e) = resp.send() {
                debug!(error = ?e, "response send failed");
            }
            drop(active);
            if token != 0 {
                self.wake(token);
            }
            self.stats.record(status, ns, done_flags);
        }
        loop {
            let active = match self.status.receive() {
                Ok(Some(a)) => a,
                Ok(None) => break,
                Err(e) => {
                    warn!(error = ?e, "status receive failed");
                    break;
                }
            };
            handled += 1;
            let mut resp = match active.loan_uninit() {
                Ok(r) => r,
                Err(_) => continue,
            };
            let p: *mut StatusResponse = resp.payload_mut().as_mut_ptr();
            // SAFETY: as for plan responses.
            let out = unsafe {
                std::ptr::write_bytes(p, 0, 1);
                &mut *p
            };
            self.fill_status(out);
            if let Some(sw) = self.swap.as_mut() {
                sw.fill(&mut out.swap, &self.graph_path);
            }
            // SAFETY: fully initialised above.
            let _ = unsafe { resp.assume_init() }.send();
        }
        handled
    }

    fn fill_status(&self, out: &mut StatusResponse) {
        let info = self.planner.info();
        out.pid = std::process::id();
        out.wait_mode = self.cfg.wait_mode.wire();
        out.uptime_ms = self.started.elapsed().as_millis() as u64;
        out.graph_version = info.version;
        out.ready = info.ready as u32;
        out.dof = info.dof;
        out.n_neurons = info.n_neurons;
        out.n_edges = info.n_edges;
        out.requests = self.stats.requests;
        out.statuses = self.stats.statuses;
        out.compute_hist = self.stats.compute_hist;
        out.bridged = self.stats.bridged;
        let b = self.graph_path.as_bytes();
        let n = b.len().min(PATH_BYTES);
        out.graph_path[..n].copy_from_slice(&b[..n]);
        out.graph_path_len = n as u32;
    }

    /// Notifies the response event of the client with `token`.
    fn wake(&mut self, token: u64) {
        self.tick += 1;
        let tick = self.tick;
        if let Some(slot) = self.notifiers.iter_mut().find(|s| s.token == token) {
            slot.last_used = tick;
            if let Some(n) = &slot.notifier {
                let _ = n.notify();
            }
            return;
        }
        // First request of this client: open its response event (allocates, once).
        let notifier = self.open_notifier(token);
        if let Some(n) = &notifier {
            let _ = n.notify();
        }
        let slot = NotifierSlot {
            token,
            last_used: tick,
            notifier,
        };
        if self.notifiers.len() < self.cfg.max_clients {
            self.notifiers.push(slot);
        } else if let Some(lru) = self.notifiers.iter_mut().min_by_key(|s| s.last_used) {
            *lru = slot;
        }
    }

    fn open_notifier(&self, token: u64) -> Option<Notifier<ipc::Service>> {
        let name = ServiceName::new(&self.names.response_event(token)).ok()?;
        let ev = match self.node.service_builder(&name).event().open() {
            Ok(ev) => ev,
            Err(e) => {
                debug!(token, error = ?e, "client response event not found");
                return None;
            }
        };
        ev.notifier_builder().create().ok()
    }

    /// Housekeeping between requests: forget notifiers of dead clients.
    fn housekeeping(&mut self) {
        if let Some(log) = self.bridge_log.as_mut() {
            if let Err(e) = log.flush() {
                warn!(error = %e, path = %log.path().display(), "bridged-path log write failed; logging stops");
                self.bridge_log = None;
            }
        }
        let st = self.node.try_cleanup_dead_nodes();
        if st.cleanups > 0 {
            info!(cleaned = st.cleanups, "cleaned up dead client nodes");
        }
    }

    /// Serves until SIGTERM/SIGINT, or until `max_requests` plan/status
    /// requests were answered (for tests and benchmarks).
    pub fn run(&mut self, max_requests: Option<u64>) -> Result<(), ServeError> {
        let listener = self.req_listener.take().expect("run is not re-entered");
        let r = self.run_with(&listener, max_requests);
        self.req_listener = Some(listener);
        r
    }

    fn run_with(
        &mut self,
        listener: &Listener<ipc::Service>,
        max_requests: Option<u64>,
    ) -> Result<(), ServeError> {
        let ws = WaitSetBuilder::new()
            .create::<ipc::Service>()
            .map_err(ipc_err("waitset creation"))?;
        let _guard = ws
            .attach_notification(listener)
            .map_err(ipc_err("waitset attach"))?;
        let mut total = 0u64;
        let done = |t: u64| max_requests.is_some_and(|m| t >= m);
        let mut last_house = Instant::now();
        let housekeeping_every = Duration::from_secs(1);
        let spin = Duration::from_micros(self.cfg.spin_us);
        let mut idle: u64 = 0;
        loop {
            match self.cfg.wait_mode {
                WaitMode::Busy => {
                    let n = self.poll_once();
                    total += n as u64;
                    if n == 0 {
                        idle += 1;
                        std::hint::spin_loop();
                        if idle.is_multiple_of(65_536) {
                            // Drain wake-ups from clients that notify anyway.
                            let _ = listener.try_wait(|_| {});
                            if self.node.wait(Duration::ZERO).is_err() {
                                info!("termination requested");
                                return Ok(());
                            }
                            if last_house.elapsed() > housekeeping_every {
                                self.housekeeping();
                                last_house = Instant::now();
                            }
                        }
                    }
                }
                WaitMode::Event | WaitMode::Spin => {
                    // Drain wake-ups first, then poll: a request that lands
                    // after the poll leaves its notification pending, so the
                    // wait below returns at once (no lost wake-up).
                    let _ = listener.try_wait(|_| {});
                    let mut n = self.poll_once();
                    total += n as u64;
                    if self.cfg.wait_mode == WaitMode::Spin && n > 0 {
                        let t = Instant::now();
                        while t.elapsed() < spin && !done(total) {
                            n = self.poll_once();
                            total += n as u64;
                            if n > 0 {
                                // Keep spinning while traffic flows.
                                continue;
                            }
                            std::hint::spin_loop();
                        }
                        continue;
                    }
                    if done(total) {
                        return Ok(());
                    }
                    let r = ws
                        .wait_and_process_once_with_timeout(
                            |_| CallbackProgression::Continue,
                            housekeeping_every,
                        )
                        .map_err(ipc_err("waitset wait"))?;
                    match r {
                        WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt => {
                            info!("termination requested");
                            return Ok(());
                        }
                        _ => {}
                    }
                    if last_house.elapsed() > housekeeping_every {
                        self.housekeeping();
                        last_house = Instant::now();
                    }
                }
            }
            if done(total) {
                return Ok(());
            }
        }
    }
}

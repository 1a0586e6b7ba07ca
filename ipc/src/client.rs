//! The Rust client of the planning service: connect, send a request, wait
//! for the response (spinning or blocking on a per-client response event),
//! resend after a timeout when the server was restarted.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use iceoryx2::port::client::Client as RrClient;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use thiserror::Error;

use crate::error::{ipc_err, IpcError};
use crate::{PlanRequest, PlanResponse, ServiceNames, Status, StatusRequest, StatusResponse};

/// How the client waits for a response.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClientWait {
    /// Poll the pending response in a loop (lowest latency, burns a core).
    Spin,
    /// Block on the client's own response event (the server notifies it).
    Event,
}

/// Client settings.
#[derive(Debug, Clone)]
pub struct ClientOptions {
    /// Service-name prefix (default `sonnplan/`).
    pub prefix: String,
    /// How to wait for responses.
    pub wait: ClientWait,
    /// Notify the request event after sending (needed when the server is
    /// event-driven or spin-then-block; a busy-polling server does not need it).
    pub notify_server: bool,
    /// iceoryx2 config file; `None` = iceoryx2's built-in defaults (never
    /// the `./config/iceoryx2.toml` of whatever directory we run in).
    pub iceoryx2_config: Option<PathBuf>,
}

impl Default for ClientOptions {
    fn default() -> Self {
        Self {
            prefix: crate::names::DEFAULT_PREFIX.into(),
            wait: ClientWait::Event,
            notify_server: true,
            iceoryx2_config: None,
        }
    }
}

/// Why a client operation failed.
#[derive(Debug, Error)]
pub enum ClientError {
    /// The iceoryx2 config file could not be read.
    #[error("cannot load iceoryx2 config {path}: {reason}; check the file or leave it unset for defaults")]
    Config {
        /// The file.
        path: String,
        /// iceoryx2's reason.
        reason: String,
    },
    /// The planning service is not there (no server has created it yet).
    #[error("service {name} not found ({reason}); is `sonnplan serve` running with this prefix?")]
    NotFound {
        /// Service name.
        name: String,
        /// iceoryx2's reason.
        reason: String,
    },
    /// An iceoryx2 call failed.
    #[error(transparent)]
    Ipc {
        /// The call and iceoryx2's error.
        #[from]
        source: IpcError,
    },
    /// The runtime directory or shared memory cannot be trusted or used
    /// (another user's, open to others, squatted).
    #[error(transparent)]
    Runtime(#[from] crate::runtime::RuntimeError),
    /// No response within the timeout.
    #[error("no response within {0:?}; the server may be busy, dead or restarting")]
    Timeout(Duration),
    /// Start and goal have different lengths or exceed `MAX_DOF`.
    #[error("start has {start} joints, goal {goal}; both must be equal and <= {max}")]
    BadInput {
        /// Joints in start.
        start: usize,
        /// Joints in goal.
        goal: usize,
        /// `MAX_DOF`.
        max: usize,
    },
}

/// Loads the iceoryx2 config explicitly: a given file, else the built-in
/// defaults pointed at this user's private root and prefix
/// ([`crate::runtime`]); then checks the root (created 0700 if missing,
/// refused if another user owns it or it is open to others) and the shared
/// memory under its prefix. Also pins iceoryx2's process-global config to the same values:
/// iceoryx2 0.10 falls back to `Config::global_config()` (which searches
/// `./config/iceoryx2.toml` first) when cleaning up a dead node whose details
/// are unreadable.
pub fn load_iceoryx2_config(path: Option<&std::path::Path>) -> Result<Config, ClientError> {
    let cfg_err = |p: &str, e: &dyn std::fmt::Debug| ClientError::Config {
        path: p.to_string(),
        reason: format!("{e:?}"),
    };
    let cfg = match path {
        None => {
            let mut cfg = Config::default();
            crate::runtime::apply_defaults(&mut cfg)?;
            pin_global(&cfg);
            cfg
        }
        Some(p) => {
            let s = p.to_string_lossy();
            let fp = FilePath::new(s.as_bytes()).map_err(|e| cfg_err(&s, &e))?;
            let cfg = Config::from_file(&fp).map_err(|e| cfg_err(&s, &e))?;
            let _ = Config::setup_global_config_from_file(&fp);
            cfg
        }
    };
    crate::runtime::check(&cfg)?;
    Ok(cfg)
}

/// Sets iceoryx2's global config to `cfg` (once per process) through a
/// private temporary file; best effort: on failure the global lookup stays.
fn pin_global(cfg: &Config) {
    use std::io::Write as _;
    use std::os::unix::fs::OpenOptionsExt as _;
    static DONE: std::sync::Once = std::sync::Once::new();
    DONE.call_once(|| {
        let Ok(text) = toml::to_string(cfg) else {
            return;
        };
        let p = std::env::temp_dir().join(format!(
            "sonnplan-iceoryx2-{}-{}.toml",
            std::process::id(),
            make_token()
        ));
        let written = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(0o600)
            .open(&p)
            .and_then(|mut f| f.write_all(text.as_bytes()));
        if written.is_ok() {
            if let Ok(fp) = FilePath::new(p.to_string_lossy().as_bytes()) {
                let _ = Config::setup_global_config_from_file(&fp);
            }
        }
        let _ = std::fs::remove_file(&p);
    });
}

/// A plan's result, copied out of shared memory.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOutcome {
    /// The status.
    pub status: Status,
    /// Start, path, goal; each `dof` long (empty unless OK).
    pub waypoints: Vec<Vec<f32>>,
    /// Graph version that answered.
    pub graph_version: u64,
    /// Server compute time (ns).
    pub compute_ns: u32,
    /// `Detail` value.
    pub detail: u32,
}

struct Ports {
    plan: RrClient<ipc::Service, PlanRequest, (), PlanResponse, ()>,
    status: Option<RrClient<ipc::Service, StatusRequest, (), StatusResponse, ()>>,
    req_event: Notifier<ipc::Service>,
}

/// A connection to the planning service. Not `Send` (iceoryx2 `ipc` ports).
pub struct Client {
    opts: ClientOptions,
    names: ServiceNames,
    node: Node<ipc::Service>,
    ports: Option<Ports>,
    listener: Option<Listener<ipc::Service>>,
    token: u64,
    next_id: u64,
}

fn make_token() -> u64 {
    // Unique per client in a machine: pid, time and a process-local counter.
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0);
    let x = (std::process::id() as u64) << 40 ^ t ^ N.fetch_add(1, Ordering::Relaxed) << 20;
    x.max(1)
}

impl Client {
    /// Connects; fails with [`ClientError::NotFound`] if no server has created the service.
    pub fn connect(opts: ClientOptions) -> Result<Client, ClientError> {
        let config = load_iceoryx2_config(opts.iceoryx2_config.as_deref())?;
        let node = NodeBuilder::new()
            .config(&config)
            .create::<ipc::Service>()
            .map_err(ipc_err("node creation"))?;
        let names = ServiceNames::new(&opts.prefix);
        let token = make_token();
        let listener = if opts.wait == ClientWait::Event {
            let name = names.response_event(token);
            let ev = node
                .service_builder(&svc_name(&name)?)
                .event()
                .open_or_create()
                .map_err(ipc_err("response event open"))?;
            Some(
                ev.listener_builder()
                    .create()
                    .map_err(ipc_err("listener creation"))?,
            )
        } else {
            None
        };
        let mut c = Client {
            opts,
            names,
            node,
            ports: None,
            listener,
            token,
            next_id: 1,
        };
        c.open_ports()?;
        Ok(c)
    }

    /// Connects, retrying until `timeout` while the service does not exist yet.
    pub fn connect_wait(opts: ClientOptions, timeout: Duration) -> Result<Client, ClientError> {
        let t0 = Instant::now();
        loop {
            match Client::connect(opts.clone()) {
                Err(ClientError::NotFound { .. }) if t0.elapsed() < timeout => {
                    std::thread::sleep(Duration::from_millis(10))
                }
                r => return r,
            }
        }
    }

    fn open_ports(&mut self) -> Result<(), ClientError> {
        self.ports = None;
        let name = self.names.plan();
        let svc = self
            .node
            .service_builder(&svc_name(&name)?)
            .request_response::<PlanRequest, PlanResponse>()
            .open()
            .map_err(|e| ClientError::NotFound {
                name: name.clone(),
                reason: format!("{e:?}"),
            })?;
        let plan = svc
            .client_builder()
            .create()
            .map_err(ipc_err("client creation"))?;
        let ev = self
            .node
            .service_builder(&svc_name(&self.names.request_event())?)
            .event()
            .open()
            .map_err(|e| ClientError::NotFound {
                name: self.names.request_event(),
                reason: format!("{e:?}"),
            })?;
        let req_event = ev
            .notifier_builder()
            .create()
            .map_err(ipc_err("notifier creation"))?;
        self.ports = Some(Ports {
            plan,
            status: None,
            req_event,
        });
        Ok(())
    }

    /// The token the server uses to wake this client (0 when spinning).
    pub fn reply_token(&self) -> u64 {
        if self.listener.is_some() {
            self.token
        } else {
            0
        }
    }

    /// Sends `req` (its `reply_token` is set here) and hands the response in
    /// shared memory to `f` without copying it. Waits up to `timeout`.
    pub fn request_with<R>(
        &mut self,
        req: &PlanRequest,
        timeout: Duration,
        f: impl FnOnce(&PlanResponse) -> R,
    ) -> Result<R, ClientError> {
        let token = self.reply_token();
        let ports = match &self.ports {
            Some(p) => p,
            None => {
                self.open_ports()?;
                self.ports.as_ref().expect("opened above")
            }
        };
        let mut sample = ports.plan.loan_uninit().map_err(ipc_err("request loan"))?;
        let mut r = *req;
        r.reply_token = token;
        sample.payload_mut().write(r);
        // SAFETY: the payload was written in full just above.
        let sample = unsafe { sample.assume_init() };
        let pending = sample.send().map_err(ipc_err("request send"))?;
        if self.opts.notify_server {
            // A missing/failed wake-up only costs latency (busy servers poll anyway).
            let _ = ports.req_event.notify();
        }
        let t0 = Instant::now();
        let mut f = Some(f);
        loop {
            if let Some(resp) = pending.receive().map_err(ipc_err("response receive"))? {
                if resp.payload().id == req.id {
                    let f = f.take().expect("called once");
                    return Ok(f(resp.payload()));
                }
            }
            let el = t0.elapsed();
            if el >= timeout {
                return Err(ClientError::Timeout(timeout));
            }
            match &self.listener {
                Some(l) => {
                    let _ = l
                        .timed_wait(|_| {}, (timeout - el).min(Duration::from_millis(50)))
                        .map_err(ipc_err("response wait"))?;
                }
                None => std::hint::spin_loop(),
            }
        }
    }

    /// Like [`Client::request_with`], but on a timeout cleans up dead nodes,
    /// reopens the service (a restarted server is found again) and resends,
    /// until `total` has passed.
    pub fn request_retry<R>(
        &mut self,
        req: &PlanRequest,
        per_try: Duration,
        total: Duration,
        mut f: impl FnMut(&PlanResponse) -> R,
    ) -> Result<R, ClientError> {
        let t0 = Instant::now();
        loop {
            let res = if self.ports.is_some() {
                self.request_with(req, per_try, &mut f)
            } else {
                self.open_ports()
                    .and_then(|_| self.request_with(req, per_try, &mut f))
            };
            match res {
                Ok(r) => return Ok(r),
                Err(e) => {
                    if t0.elapsed() >= total {
                        return Err(e);
                    }
                    // A dead server is only noticed after dead-node cleanup.
                    self.node.try_cleanup_dead_nodes();
                    self.ports = None;
                    std::thread::sleep(Duration::from_millis(5));
                }
            }
        }
    }

    /// Plans `start` → `goal` and copies the result out (allocates; for
    /// convenience, not for the hot loop).
    pub fn plan(
        &mut self,
        start: &[f32],
        goal: &[f32],
        deadline_us: u32,
        timeout: Duration,
    ) -> Result<PlanOutcome, ClientError> {
        if start.len() != goal.len() || start.len() > crate::MAX_DOF {
            return Err(ClientError::BadInput {
                start: start.len(),
                goal: goal.len(),
                max: crate::MAX_DOF,
            });
        }
        let id = self.next_id();
        let req = PlanRequest::new(id, start, goal, deadline_us);
        self.request_with(&req, timeout, outcome_of)
    }

    /// A fresh request id.
    pub fn next_id(&mut self) -> u64 {
        let id = self.next_id;
        self.next_id += 1;
        id
    }

    /// Asks the status service for the server's state and counters.
    pub fn status(&mut self, timeout: Duration) -> Result<StatusResponse, ClientError> {
        if self.ports.is_none() {
            self.open_ports()?;
        }
        let ports = self.ports.as_mut().expect("opened above");
        if ports.status.is_none() {
            let name = self.names.status();
            let svc = self
                .node
                .service_builder(&svc_name(&name)?)
                .request_response::<StatusRequest, StatusResponse>()
                .open()
                .map_err(|e| ClientError::NotFound {
                    name: name.clone(),
                    reason: format!("{e:?}"),
                })?;
            ports.status = Some(
                svc.client_builder()
                    .create()
                    .map_err(ipc_err("status client creation"))?,
            );
        }
        let sc = ports.status.as_ref().expect("set above");
        let pending = sc
            .send_copy(StatusRequest::default())
            .map_err(ipc_err("status send"))?;
        let _ = ports.req_event.notify();
        let t0 = Instant::now();
        loop {
            if let Some(r) = pending.receive().map_err(ipc_err("status receive"))? {
                return Ok(*r.payload());
            }
            if t0.elapsed() >= timeout {
                return Err(ClientError::Timeout(timeout));
            }
            std::thread::sleep(Duration::from_micros(200));
        }
    }
}

/// Copies a response into a [`PlanOutcome`].
pub fn outcome_of(r: &PlanResponse) -> PlanOutcome {
    let n = (r.n_waypoints as usize).min(crate::MAX_WAYPOINTS);
    PlanOutcome {
        status: r.status(),
        waypoints: (0..n).map(|i| r.waypoint(i).to_vec()).collect(),
        graph_version: r.graph_version,
        compute_ns: r.compute_ns,
        detail: r.detail,
    }
}

fn svc_name(s: &str) -> Result<ServiceName, ClientError> {
    Ok(crate::error::service_name(s)?)
}

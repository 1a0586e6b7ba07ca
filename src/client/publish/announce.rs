//! Announcing a placed graph on `<prefix>graph` and reading what the service
//! did with it ([`Announcer`], [`Outcome`]).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use serde::Serialize;
use sonnplan_ipc::error::{ipc_err, service_name};
use sonnplan_ipc::swap::{notice_event, notice_service};
use sonnplan_ipc::{
    Client, ClientOptions, ClientWait, GraphNotice, RefusalCode, ServiceNames, SwapState,
};
use thiserror::Error;

use super::{Placed, PublishError};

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
                let fresh = self.refusals_before.is_none_or(|b| sw.refusals != b);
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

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
//!
//! - [`slot`]: the lock-free slot ([`SwapHandle`], the request loop's end).
//! - [`loader`]: the loader thread ([`start`]): notices, checks, hand-over.
//! - [`load`]: opening and validating one graph file, time-bounded.
//! - [`dir`]: the graph directory: version names, listing, the start-up scan.
//! - [`startup`]: the graph `sonnplan serve` starts with.
//! - [`status`]: the swap state as `sonnplan status --json` shows it.
//!
//! The trainer side (placing files, notices, waiting for the verdict) is
//! `crate::client::publish`.

pub mod dir;
pub mod load;
pub mod loader;
pub mod slot;
pub mod startup;
pub mod status;

use std::path::PathBuf;

use sonnplan_ipc::{IpcError, RefusalCode};
use thiserror::Error;

pub use dir::list_versions;
pub use loader::start;
pub use slot::SwapHandle;
pub use startup::{startup, Initial, StartupError};
pub use status::SwapStatus;

/// A refused graph: the code and a sentence saying what was wrong and what
/// to do. The sentence is what the service publishes (`SwapState::reason`),
/// so it is text, not an error chain.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{reason}")]
pub struct GraphRefusal {
    /// The class.
    pub code: RefusalCode,
    /// What was wrong and what to do.
    pub reason: String,
}

impl GraphRefusal {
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
    #[error("hot swap: {source}; is /dev/shm full or the prefix in use by an incompatible build?")]
    Ipc {
        /// The call and iceoryx2's error.
        #[from]
        source: IpcError,
    },
    /// The iceoryx2 config could not be loaded (or its runtime directory
    /// cannot be trusted), as [`crate::service::iceoryx2_config`] says.
    #[error("hot swap: {source}")]
    Iceoryx2Config {
        /// Why.
        #[source]
        source: crate::service::ServeError,
    },
    /// The loader thread could not be started.
    #[error(
        "hot swap: cannot start the loader thread: {0}; the machine is out of threads or memory"
    )]
    Thread(#[source] std::io::Error),
    /// The loader thread ended before it reported whether it started (a bug).
    #[error("hot swap: the loader thread ended before reporting its start; see the log above")]
    LoaderGone,
    /// The configured graph directory cannot be read.
    #[error("graph directory {path}: {source}; create it or fix `[swap] graph_dir`")]
    Dir {
        /// The directory.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

//! Hot-swap wire contract: the service's swap state and the iceoryx2 service
//! settings that the trainer, the service and observers must agree on.
//!
//! - `<prefix>graph`, publish-subscribe [`GraphNotice`],
//!   history 1: a trainer announces a new file. Paired with an event service
//!   of the same name that the trainer notifies after sending, so a blocked
//!   listener wakes at once. (iceoryx2 keys services by name *and* pattern,
//!   so both can share the name.)
//! - `<prefix>status`, publish-subscribe [`SwapState`], history 1: the
//!   service publishes its state after every swap and refusal. The same state
//!   is in [`StatusResponse::swap`](crate::StatusResponse) (request-response
//!   on the same name).
//!
//! History only reaches a late subscriber after the publisher calls
//! `update_connections()`, and it vanishes with the publisher: a publisher
//! that wants a notice to reach a service started later keeps running and
//! calls `update_connections()` periodically; a starting service also scans
//! its graph directory, so nothing depends on history alone.

use iceoryx2::prelude::*;

use crate::error::{ipc_err, IpcError};
use crate::{GraphNotice, PATH_BYTES};

/// Largest graph version the service, `publish` and every file accept:
/// 2^53 − 1, so a version is exact in every client's number type (JSON,
/// Python floats, JavaScript) and `version + 1` can never wrap a `u64`.
/// Versions above it are refused wherever they enter (notice, header, file
/// name, `--version`).
pub const MAX_GRAPH_VERSION: u64 = (1 << 53) - 1;

/// Bytes in [`SwapState::reason`].
pub const REASON_BYTES: usize = 256;
/// `size_of::<SwapState>()` (checked by a test and by the C/Python mirrors).
pub const SWAP_STATE_BYTES: usize = 96 + PATH_BYTES + REASON_BYTES;
/// Subscriber buffer of the notice service: notices waiting while one loads.
pub const NOTICE_BUFFER: usize = 16;
/// Publishers admitted on the notice service (trainers, `sonnplan publish`).
pub const NOTICE_MAX_PUBLISHERS: usize = 16;
/// Subscribers admitted on the notice and state services.
pub const SWAP_MAX_SUBSCRIBERS: usize = 16;

/// Why a notice was refused ([`SwapState::refusal_code`]).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RefusalCode {
    /// No refusal yet.
    None = 0,
    /// The file failed validation (missing, truncated, corrupt, hostile).
    Invalid = 1,
    /// The graph has another joint count than the service's robot.
    DofMismatch = 2,
    /// The file says it was built for another robot.
    RobotMismatch = 3,
    /// The version is not newer than the active (or loading) one.
    NotNewer = 4,
    /// The notice's size, checksum or version disagree with the file.
    NoticeMismatch = 5,
    /// The notice's path is empty, not UTF-8 or not absolute.
    BadPath = 6,
    /// The planner could not be built on the graph.
    Unservable = 7,
    /// A value this version does not know.
    Unknown = u32::MAX,
}

impl RefusalCode {
    /// Every known code, in value order.
    pub const ALL: [RefusalCode; 8] = [
        RefusalCode::None,
        RefusalCode::Invalid,
        RefusalCode::DofMismatch,
        RefusalCode::RobotMismatch,
        RefusalCode::NotNewer,
        RefusalCode::NoticeMismatch,
        RefusalCode::BadPath,
        RefusalCode::Unservable,
    ];

    /// Decodes a wire value.
    pub fn from_u32(v: u32) -> RefusalCode {
        Self::ALL
            .get(v as usize)
            .copied()
            .unwrap_or(RefusalCode::Unknown)
    }

    /// Lower-case name used in JSON and logs.
    pub fn name(self) -> &'static str {
        match self {
            RefusalCode::None => "none",
            RefusalCode::Invalid => "invalid_file",
            RefusalCode::DofMismatch => "dof_mismatch",
            RefusalCode::RobotMismatch => "robot_mismatch",
            RefusalCode::NotNewer => "not_newer",
            RefusalCode::NoticeMismatch => "notice_mismatch",
            RefusalCode::BadPath => "bad_path",
            RefusalCode::Unservable => "unservable",
            RefusalCode::Unknown => "unknown",
        }
    }
}

/// The service's hot-swap state. 608 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("sonnplan::SwapState")]
pub struct SwapState {
    /// Version of the graph answering requests now (0 = none / not a `.sonn`).
    pub active_version: u64,
    /// Header payload CRC-32 of the active file (0 = none).
    pub active_checksum: u64,
    /// Graphs swapped in since start (the start-up graph not counted).
    pub swaps: u64,
    /// Notices refused since start.
    pub refusals: u64,
    /// Time the request loop spent on the last swap itself (ns).
    pub last_swap_pause_ns: u64,
    /// Largest such pause since start (ns).
    pub max_swap_pause_ns: u64,
    /// Publisher's send → swapped in, for the last swap (ns, wall clock; 0 if unknown).
    pub last_publish_to_active_ns: u64,
    /// Version of the last refused notice (meaningful if `refusal_code != 0`).
    pub last_refusal_version: u64,
    /// Notices received since start.
    pub notices: u64,
    /// Version being validated by the loader now (0 = idle).
    pub loading_version: u64,
    /// A [`RefusalCode`] value of the last refusal (0 = none yet).
    pub refusal_code: u32,
    /// Bytes used in `reason`.
    pub reason_len: u32,
    /// Bytes used in `active_path`.
    pub active_path_len: u32,
    /// Explicit padding; 0.
    pub _pad: u32,
    /// Path of the active file (UTF-8).
    pub active_path: [u8; PATH_BYTES],
    /// Why the last notice was refused (UTF-8, what was wrong and what to do).
    pub reason: [u8; REASON_BYTES],
}

impl Default for SwapState {
    fn default() -> Self {
        bytemuck::Zeroable::zeroed()
    }
}

fn put(dst: &mut [u8], len: &mut u32, s: &str) {
    // Cut at a char boundary so the stored prefix stays valid UTF-8.
    let mut n = s.len().min(dst.len());
    while !s.is_char_boundary(n) {
        n -= 1;
    }
    dst.fill(0);
    dst[..n].copy_from_slice(&s.as_bytes()[..n]);
    *len = n as u32;
}

fn get(src: &[u8], len: u32) -> &str {
    let n = (len as usize).min(src.len());
    std::str::from_utf8(&src[..n]).unwrap_or("")
}

impl SwapState {
    /// The refusal code as an enum.
    pub fn refusal(&self) -> RefusalCode {
        RefusalCode::from_u32(self.refusal_code)
    }

    /// The last refusal's reason (empty if none).
    pub fn reason(&self) -> &str {
        get(&self.reason, self.reason_len)
    }

    /// Sets the reason (cut to `REASON_BYTES` at a char boundary).
    pub fn set_reason(&mut self, s: &str) {
        put(&mut self.reason, &mut self.reason_len, s);
    }

    /// The active file's path (empty if none).
    pub fn active_path(&self) -> &str {
        get(&self.active_path, self.active_path_len)
    }

    /// Sets the active path (cut to `PATH_BYTES`).
    pub fn set_active_path(&mut self, s: &str) {
        put(&mut self.active_path, &mut self.active_path_len, s);
    }
}

/// The notice service `<prefix>graph` (publish-subscribe, history 1) with the
/// settings every party uses; opened or created.
pub fn notice_service(
    node: &Node<ipc::Service>,
    name: &ServiceName,
) -> Result<
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, GraphNotice, ()>,
    IpcError,
> {
    node.service_builder(name)
        .publish_subscribe::<GraphNotice>()
        .history_size(1)
        .subscriber_max_buffer_size(NOTICE_BUFFER)
        .max_publishers(NOTICE_MAX_PUBLISHERS)
        .max_subscribers(SWAP_MAX_SUBSCRIBERS)
        .open_or_create()
        .map_err(ipc_err("notice service"))
}

/// The state service `<prefix>status` (publish-subscribe, history 1).
pub fn state_service(
    node: &Node<ipc::Service>,
    name: &ServiceName,
) -> Result<
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, SwapState, ()>,
    IpcError,
> {
    node.service_builder(name)
        .publish_subscribe::<SwapState>()
        .history_size(1)
        .subscriber_max_buffer_size(4)
        .max_publishers(2)
        .max_subscribers(SWAP_MAX_SUBSCRIBERS)
        .open_or_create()
        .map_err(ipc_err("state service"))
}

/// The wake-up event `<prefix>graph` (event pattern) notified after a notice.
pub fn notice_event(
    node: &Node<ipc::Service>,
    name: &ServiceName,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, IpcError> {
    node.service_builder(name)
        .event()
        .max_notifiers(NOTICE_MAX_PUBLISHERS + 4)
        .max_listeners(SWAP_MAX_SUBSCRIBERS)
        .open_or_create()
        .map_err(ipc_err("notice event"))
}

/// File name of graph version `v` in a graph directory: what the trainer and
/// `publish` write and the service scans for.
pub fn version_file_name(v: u64) -> String {
    format!("graph-v{v:06}.sonn")
}

/// The version in a `graph-v<digits>.sonn` name (`None` for other names,
/// including the writer's `.graph-v….tmp.…` temporaries, and for versions above
/// [`MAX_GRAPH_VERSION`]).
pub fn parse_version_name(name: &str) -> Option<u64> {
    let d = name.strip_prefix("graph-v")?.strip_suffix(".sonn")?;
    if d.is_empty() || !d.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    d.parse().ok().filter(|&v| v <= MAX_GRAPH_VERSION)
}

/// The `graph-v*.sonn` files of `dir`, newest version first.
pub fn list_versions(dir: &std::path::Path) -> std::io::Result<Vec<(u64, std::path::PathBuf)>> {
    let mut v: Vec<(u64, std::path::PathBuf)> = std::fs::read_dir(dir)?
        .flatten()
        .filter_map(|e| {
            let name = e.file_name();
            parse_version_name(name.to_str()?).map(|ver| (ver, e.path()))
        })
        .collect();
    v.sort_by_key(|e| std::cmp::Reverse(e.0));
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn version_names_round_trip_and_refuse_others() {
        assert_eq!(version_file_name(42), "graph-v000042.sonn");
        assert_eq!(parse_version_name("graph-v000042.sonn"), Some(42));
        assert_eq!(
            parse_version_name(&version_file_name(1234567)),
            Some(1234567)
        );
        for bad in [
            "graph-v.sonn",
            "graph-v12a.sonn",
            ".graph-v000001.sonn.tmp.1.2",
            "graph-v1.json",
        ] {
            assert_eq!(parse_version_name(bad), None, "{bad}");
        }
        let over = format!("graph-v{}.sonn", MAX_GRAPH_VERSION + 1);
        assert_eq!(parse_version_name(&over), None);
    }

    #[test]
    fn strings_are_cut_at_char_boundaries() {
        let mut s = SwapState::default();
        let long = "é".repeat(200); // 400 bytes
        s.set_reason(&long);
        assert!(s.reason().len() <= REASON_BYTES);
        assert!(s.reason().chars().all(|c| c == 'é'));
        s.set_active_path("/x/graph-v000001.sonn");
        assert_eq!(s.active_path(), "/x/graph-v000001.sonn");
    }

    #[test]
    fn refusal_codes_round_trip() {
        for c in RefusalCode::ALL {
            assert_eq!(RefusalCode::from_u32(c as u32), c);
        }
        assert_eq!(RefusalCode::from_u32(77), RefusalCode::Unknown);
    }

    #[test]
    fn notice_path_round_trips() {
        let mut n = GraphNotice::default();
        assert!(n.set_path("/tmp/g.sonn"));
        assert_eq!(n.path(), Some("/tmp/g.sonn"));
        assert!(!n.set_path(&"x".repeat(PATH_BYTES + 1)));
        assert_eq!(n.path(), Some("/tmp/g.sonn"));
    }
}

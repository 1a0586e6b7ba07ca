//! The sonnplan wire contract.
//!
//! Every type here crosses process (and language) boundaries through iceoryx2
//! shared memory, so each one is `#[repr(C)]`, fixed-size, has explicit padding
//! fields (the `Pod` derive refuses implicit padding at compile time) and an
//! explicit `#[type_name("...")]`: iceoryx2 matches types across languages by
//! name + size + alignment. `include/sonnplan.h` (C) and
//! `python/sonnplan_ipc/` (ctypes) mirror these layouts; tests compare them.
//!
//! [`client::Client`] is the small Rust client that controllers use.

pub mod client;
pub mod error;
pub mod names;
pub mod runtime;
pub mod swap;
pub mod trajectory;

pub use client::{Client, ClientError, ClientOptions, ClientWait, PlanOutcome};
pub use error::{ipc_err, IpcError};
pub use names::ServiceNames;
pub use swap::{RefusalCode, SwapState};

use iceoryx2::prelude::ZeroCopySend;

/// Largest number of joints the wire types carry (the UR3 uses 6).
pub const MAX_DOF: usize = 8;
/// Rows in [`PlanResponse::waypoints`]: start, path neurons, goal.
pub const MAX_WAYPOINTS: usize = 256;
/// Request-time obstacle slots in [`PlanRequest::obstacles`].
pub const MAX_OBSTACLES: usize = 8;
/// Bytes in [`GraphNotice::path`] and [`StatusResponse::graph_path`].
pub const PATH_BYTES: usize = 256;
/// Buckets of the compute-time histogram in [`StatusResponse::compute_hist`].
pub const HIST_BUCKETS: usize = 128;
/// Entries of [`StatusResponse::statuses`] (indexed by [`Status`] value).
pub const STATUS_SLOTS: usize = 16;

/// Request flag: `obstacles[..n_obstacles]` are to be honoured: the whole arm
/// is checked against them along every returned segment.
pub const FLAG_OBSTACLES: u32 = 1 << 0;
/// Request flag: shortcut the path by straight joint-space segments that pass
/// the same checks as the path (bounded by the deadline; see
/// [`PlanResponse::done_flags`] for whether it finished).
pub const FLAG_SMOOTH: u32 = 1 << 1;
/// Request flag: fill [`PlanResponse::times`] with a time per waypoint that
/// respects the joint velocity and acceleration limits, at rest at both ends.
pub const FLAG_TIMED: u32 = 1 << 2;
/// Request flag: minimise joint-space length (radians, Euclidean per edge)
/// instead of the number of edges (the paper's wavefront metric).
pub const FLAG_LENGTH_METRIC: u32 = 1 << 3;
/// [`PlanResponse::done_flags`] bit (not a request flag): the start was not
/// reachable from the roadmap by a straight segment and was joined to it by
/// a bridge (a bounded RRT-Connect whose segments are checked like every
/// segment of the path). Report bits start at bit 16, request flags below.
pub const DONE_BRIDGED_START: u32 = 1 << 16;
/// [`PlanResponse::done_flags`] bit: the goal was joined by a bridge.
pub const DONE_BRIDGED_GOAL: u32 = 1 << 17;
/// [`PlanResponse::done_flags`] bit: request obstacles cut every roadmap path
/// between the ends' neurons and a bridge joined the two parts.
pub const DONE_BRIDGED_CUT: u32 = 1 << 18;
/// Every flag bit this version knows; any other bit is refused.
pub const KNOWN_FLAGS: u32 = FLAG_OBSTACLES | FLAG_SMOOTH | FLAG_TIMED | FLAG_LENGTH_METRIC;

/// Kind of a request-time obstacle (`Obstacle::kind`).
/// The service's time budget per request (µs) when a caller gives none: the
/// same in `sonnplan plan`, the Rust, C and Python clients. 100 ms leaves room
/// for request obstacles, smoothing and timing on a loaded machine; a plan
/// returns as soon as it is done, so an unused budget costs nothing.
pub const DEFAULT_DEADLINE_US: u32 = 100_000;
pub const OBSTACLE_NONE: u32 = 0;
/// Axis-aligned-in-its-frame box: `center`, `half_extents`, `rotation` (x, y, z, w).
pub const OBSTACLE_BOX: u32 = 1;
/// Sphere: `center`, radius in `half_extents[0]`.
pub const OBSTACLE_SPHERE: u32 = 2;

/// A request-time obstacle in the robot base frame (metres). Slots at and
/// beyond `n_obstacles` must be zeroed; so must fields a kind does not use
/// (`half_extents[1..]` and `rotation` of a sphere).
#[repr(C)]
#[derive(
    Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable,
)]
#[type_name("sonnplan::Obstacle")]
pub struct Obstacle {
    /// `OBSTACLE_NONE`, `OBSTACLE_BOX` or `OBSTACLE_SPHERE`.
    pub kind: u32,
    /// Explicit padding; must be 0.
    pub _pad: u32,
    /// Centre (m).
    pub center: [f32; 3],
    /// Box half extents (m), or sphere radius in `[0]`.
    pub half_extents: [f32; 3],
    /// Orientation quaternion (x, y, z, w) of a box, normalised by the
    /// service; all zero means no rotation (identity).
    pub rotation: [f32; 4],
}

impl Obstacle {
    /// A box: centre, half extents (m), rotation quaternion (x, y, z, w; all 0 = identity).
    pub fn new_box(center: [f32; 3], half_extents: [f32; 3], rotation: [f32; 4]) -> Self {
        Self {
            kind: OBSTACLE_BOX,
            center,
            half_extents,
            rotation,
            ..Default::default()
        }
    }

    /// A sphere: centre and radius (m).
    pub fn new_sphere(center: [f32; 3], radius: f32) -> Self {
        Self {
            kind: OBSTACLE_SPHERE,
            center,
            half_extents: [radius, 0.0, 0.0],
            ..Default::default()
        }
    }
}

/// A plan request: joint-space start and goal. 480 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("sonnplan::PlanRequest")]
pub struct PlanRequest {
    /// Client-chosen id, echoed in the response.
    pub id: u64,
    /// Token of the client's response event service (`<prefix>plan/resp/<token hex>`)
    /// the server notifies after replying; 0 = the client polls, no wake-up.
    /// Added so blocking clients get a per-client wake-up (iceoryx2 `notify()`
    /// wakes every listener of a service).
    pub reply_token: u64,
    /// Joints used in `start`/`goal`; must equal the served graph's dof.
    pub dof: u32,
    /// `FLAG_*` bits; unknown bits are refused.
    pub flags: u32,
    /// Time budget from receipt to reply (µs); 0 is refused.
    pub deadline_us: u32,
    /// Obstacles in use in `obstacles` (requires `FLAG_OBSTACLES`).
    pub n_obstacles: u32,
    /// Start configuration (rad); entries `>= dof` must be 0.
    pub start: [f32; MAX_DOF],
    /// Goal configuration (rad); entries `>= dof` must be 0.
    pub goal: [f32; MAX_DOF],
    /// Request-time obstacles; `[..n_obstacles]` are used, the rest must be zeroed.
    pub obstacles: [Obstacle; MAX_OBSTACLES],
}

impl Default for PlanRequest {
    fn default() -> Self {
        bytemuck::Zeroable::zeroed()
    }
}

impl PlanRequest {
    /// A request for `start` → `goal` (both `dof` long, `dof <= MAX_DOF`; extra entries are cut).
    pub fn new(id: u64, start: &[f32], goal: &[f32], deadline_us: u32) -> Self {
        let mut r = Self {
            id,
            dof: start.len().min(MAX_DOF) as u32,
            deadline_us,
            ..Default::default()
        };
        for (d, s) in r.start.iter_mut().zip(start) {
            *d = *s;
        }
        for (d, s) in r.goal.iter_mut().zip(goal) {
            *d = *s;
        }
        r
    }

    /// With request-time obstacles: sets `FLAG_OBSTACLES`, `n_obstacles` and the
    /// slots (the rest zeroed). More than `MAX_OBSTACLES` are not stored, but
    /// `n_obstacles` says how many were given, so the service refuses the request
    /// (`TOO_MANY_OBSTACLES`) instead of planning around only some of them.
    pub fn with_obstacles(mut self, obstacles: &[Obstacle]) -> Self {
        self.flags |= FLAG_OBSTACLES;
        self.n_obstacles = obstacles.len().min(u32::MAX as usize) as u32;
        self.obstacles = [Obstacle::default(); MAX_OBSTACLES];
        for (d, s) in self.obstacles.iter_mut().zip(obstacles) {
            *d = *s;
        }
        self
    }
}

/// A plan response. `waypoints[..n_waypoints]` hold start, the path's neuron
/// weights (or, with [`FLAG_SMOOTH`], the shortcut path's corners) and goal,
/// each `dof` long (rest of a row is 0). The motion between two rows is the
/// straight joint-space segment, and every segment was checked. Rows from
/// `n_waypoints` on are unspecified. 10312 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("sonnplan::PlanResponse")]
pub struct PlanResponse {
    /// The request's `id`.
    pub id: u64,
    /// Version of the graph that answered (0 = none loaded).
    pub graph_version: u64,
    /// A [`Status`] value.
    pub status: u32,
    /// Joints per waypoint.
    pub dof: u32,
    /// Rows used in `waypoints` (0 unless `status == OK`).
    pub n_waypoints: u32,
    /// Server time from receipt to reply (ns, saturating).
    pub compute_ns: u32,
    /// A [`Detail`] value: which check failed (added so a client can tell
    /// "NaN in goal" from "unknown flag" without a second status space).
    pub detail: u32,
    /// Joint index the detail refers to (OUT_OF_LIMITS, NaN), else 0.
    pub detail_index: u32,
    /// Graph searches run (1 + re-searches after excluding colliding edges).
    pub searches: u32,
    /// Edges excluded because their sweep collided.
    pub excluded_edges: u32,
    /// The request's `FLAG_*` bits that were carried out to completion:
    /// `FLAG_SMOOTH` only if smoothing finished within the deadline (else the
    /// best path found so far is returned, still fully checked), `FLAG_TIMED`
    /// if `times` holds the timing.
    pub done_flags: u32,
    /// Rows the path had before smoothing (= `n_waypoints` without `FLAG_SMOOTH`).
    pub raw_waypoints: u32,
    /// Joint-space length of the returned path (rad, sum of Euclidean segment lengths).
    pub path_length: f32,
    /// Duration of the timed trajectory (s; 0 unless `FLAG_TIMED` is in `done_flags`).
    pub duration_s: f32,
    /// Waypoints (rad), `MAX_DOF` wide.
    pub waypoints: [[f32; MAX_DOF]; MAX_WAYPOINTS],
    /// With `FLAG_TIMED` done: `times[i]` is the centre of waypoint `i`'s
    /// blend (s from the start; see [`trajectory`] for the model,
    /// `times[0] = blends[0] / 2`); rows from `n_waypoints` on are unspecified.
    pub times: [f32; MAX_WAYPOINTS],
    /// With `FLAG_TIMED` done: `blends[i]` is the duration (s) of the
    /// constant-acceleration blend around waypoint `i` ([`trajectory`]); rows
    /// from `n_waypoints` on are unspecified.
    pub blends: [f32; MAX_WAYPOINTS],
    /// Request-obstacle checks of graph edges the search ran: edges that an
    /// obstacle may block (their stored swept boxes meet its box) and that the
    /// exact check decided; the others needed no geometry.
    pub edges_checked: u32,
    /// Nodes grown by bridges (RRT-Connect) for this request: at its ends
    /// and across a cut of the roadmap (0: no bridge ran).
    pub bridge_nodes: u32,
}

impl Default for PlanResponse {
    fn default() -> Self {
        bytemuck::Zeroable::zeroed()
    }
}

impl PlanResponse {
    /// The status as an enum ([`Status::Unknown`] for a value this version does not know).
    pub fn status(&self) -> Status {
        Status::from_u32(self.status)
    }

    /// Waypoint `i`, `dof` long.
    pub fn waypoint(&self, i: usize) -> &[f32] {
        &self.waypoints[i][..(self.dof as usize).min(MAX_DOF)]
    }
}

/// Outcome of a plan request (`PlanResponse::status`).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    /// A collision-checked path: start, neurons, goal.
    Ok = 0,
    /// Malformed request: NaN/inf, dof mismatch, unknown flags, deadline 0,
    /// non-zero padding/obstacles. `detail` says which.
    InvalidRequest = 1,
    /// A joint of start or goal is outside the joint limits (`detail_index` = joint).
    OutOfLimits = 2,
    /// The start is farther than the snap distance from every neuron.
    StartUnreachable = 3,
    /// The goal is farther than the snap distance from every neuron.
    GoalUnreachable = 4,
    /// Start and goal neurons are not connected in the graph.
    NoPath = 5,
    /// Paths exist, but every one found had a colliding edge sweep
    /// (or start/goal connection collides): no collision-free path.
    InCollision = 6,
    /// The request's deadline passed before a free path was found.
    DeadlineExceeded = 7,
    /// The service has no valid graph loaded yet.
    NotReady = 8,
    /// The path needs more than `MAX_WAYPOINTS` rows.
    PathTooLong = 9,
    /// Internal fault in the service (a bug); the service keeps serving.
    Internal = 10,
    /// A value this version does not know (never sent by this version).
    Unknown = u32::MAX,
}

impl Status {
    /// Every known status, in value order.
    pub const ALL: [Status; 11] = [
        Status::Ok,
        Status::InvalidRequest,
        Status::OutOfLimits,
        Status::StartUnreachable,
        Status::GoalUnreachable,
        Status::NoPath,
        Status::InCollision,
        Status::DeadlineExceeded,
        Status::NotReady,
        Status::PathTooLong,
        Status::Internal,
    ];

    /// Decodes a wire value.
    pub fn from_u32(v: u32) -> Status {
        Self::ALL
            .get(v as usize)
            .copied()
            .unwrap_or(Status::Unknown)
    }

    /// The upper-case name used in logs, JSON and the C/Python mirrors.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "OK",
            Status::InvalidRequest => "INVALID_REQUEST",
            Status::OutOfLimits => "OUT_OF_LIMITS",
            Status::StartUnreachable => "START_UNREACHABLE",
            Status::GoalUnreachable => "GOAL_UNREACHABLE",
            Status::NoPath => "NO_PATH",
            Status::InCollision => "IN_COLLISION",
            Status::DeadlineExceeded => "DEADLINE_EXCEEDED",
            Status::NotReady => "NOT_READY",
            Status::PathTooLong => "PATH_TOO_LONG",
            Status::Internal => "INTERNAL",
            Status::Unknown => "UNKNOWN",
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Sub-reason in `PlanResponse::detail`.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detail {
    /// Nothing to add.
    None = 0,
    /// `dof` is 0, above `MAX_DOF`, or not the graph's dof.
    DofMismatch = 1,
    /// An unknown flag bit is set.
    UnknownFlags = 2,
    /// `deadline_us` is 0.
    ZeroDeadline = 3,
    /// NaN or infinity in `start` (`detail_index` = joint).
    NonFiniteStart = 4,
    /// NaN or infinity in `goal` (`detail_index` = joint).
    NonFiniteGoal = 5,
    /// Entries of `start`/`goal` at or beyond `dof` are not 0.
    UnusedJointsNotZero = 6,
    /// `FLAG_OBSTACLES` with obstacles, but the service checks no robot model
    /// (served with `scene = "none"` or joint boxes), so it cannot honour them.
    ObstaclesUnsupported = 7,
    /// Obstacle slots or `n_obstacles` are non-zero without `FLAG_OBSTACLES`.
    ObstaclesNotZero = 8,
    /// The start joint `detail_index` is outside its limits.
    StartOutOfLimits = 9,
    /// The goal joint `detail_index` is outside its limits.
    GoalOutOfLimits = 10,
    /// IN_COLLISION: the start configuration itself collides (`detail_index`
    /// 0 = the static scene, `k + 1` = request obstacle `k`).
    StartInCollision = 11,
    /// IN_COLLISION: the goal configuration itself collides (`detail_index` as above).
    GoalInCollision = 12,
    /// IN_COLLISION: no neuron near the start can be reached from it by a free
    /// straight segment (`detail_index` as above, for the first one tried).
    StartSegmentCollides = 13,
    /// IN_COLLISION: no neuron near the goal reaches it by a free straight segment.
    GoalSegmentCollides = 14,
    /// Obstacle `detail_index` has a NaN or infinite field.
    ObstacleNonFinite = 15,
    /// Obstacle `detail_index` has a negative or zero size (half extent, radius).
    ObstacleBadSize = 16,
    /// Obstacle `detail_index` has an unknown `kind`.
    ObstacleUnknownKind = 17,
    /// `n_obstacles` is above `MAX_OBSTACLES`.
    TooManyObstacles = 18,
    /// Obstacle `detail_index` has non-zero padding or fields its kind does not use.
    ObstacleUnusedNotZero = 19,
    /// The flag combination is not allowed (e.g. a flag that needs a path
    /// feature the served graph file lacks).
    FlagCombination = 20,
    /// START_UNREACHABLE / GOAL_UNREACHABLE: no neuron within the reach
    /// radius is joined to the end by a free straight segment, and the
    /// bridge grew its whole node budget without reaching the roadmap
    /// (the end is enclosed, or the way out is narrower than the budget finds).
    BridgeExhausted = 21,
    /// START_UNREACHABLE / GOAL_UNREACHABLE: as above, but the request's
    /// deadline passed while the bridge grew (a longer deadline may succeed).
    BridgeDeadline = 22,
}

impl Detail {
    /// Every detail with its upper-case name (as in the C and Python mirrors), in value order.
    pub const ALL: [(Detail, &'static str); 23] = [
        (Detail::None, "NONE"),
        (Detail::DofMismatch, "DOF_MISMATCH"),
        (Detail::UnknownFlags, "UNKNOWN_FLAGS"),
        (Detail::ZeroDeadline, "ZERO_DEADLINE"),
        (Detail::NonFiniteStart, "NON_FINITE_START"),
        (Detail::NonFiniteGoal, "NON_FINITE_GOAL"),
        (Detail::UnusedJointsNotZero, "UNUSED_JOINTS_NOT_ZERO"),
        (Detail::ObstaclesUnsupported, "OBSTACLES_UNSUPPORTED"),
        (Detail::ObstaclesNotZero, "OBSTACLES_NOT_ZERO"),
        (Detail::StartOutOfLimits, "START_OUT_OF_LIMITS"),
        (Detail::GoalOutOfLimits, "GOAL_OUT_OF_LIMITS"),
        (Detail::StartInCollision, "START_IN_COLLISION"),
        (Detail::GoalInCollision, "GOAL_IN_COLLISION"),
        (Detail::StartSegmentCollides, "START_SEGMENT_COLLIDES"),
        (Detail::GoalSegmentCollides, "GOAL_SEGMENT_COLLIDES"),
        (Detail::ObstacleNonFinite, "OBSTACLE_NON_FINITE"),
        (Detail::ObstacleBadSize, "OBSTACLE_BAD_SIZE"),
        (Detail::ObstacleUnknownKind, "OBSTACLE_UNKNOWN_KIND"),
        (Detail::TooManyObstacles, "TOO_MANY_OBSTACLES"),
        (Detail::ObstacleUnusedNotZero, "OBSTACLE_UNUSED_NOT_ZERO"),
        (Detail::FlagCombination, "FLAG_COMBINATION"),
        (Detail::BridgeExhausted, "BRIDGE_EXHAUSTED"),
        (Detail::BridgeDeadline, "BRIDGE_DEADLINE"),
    ];

    /// Decodes a wire value (`None` for a value this version does not know).
    pub fn from_u32(v: u32) -> Option<Detail> {
        Self::ALL.get(v as usize).map(|(d, _)| *d)
    }

    /// The upper-case name.
    pub fn name(self) -> &'static str {
        Self::ALL[self as usize].1
    }

    /// The name of a wire value (`UNKNOWN` for a value this version does not know).
    pub fn name_of(v: u32) -> &'static str {
        Self::from_u32(v).map_or("UNKNOWN", Detail::name)
    }
}

/// Asks the status service for a [`StatusResponse`].
#[repr(C)]
#[derive(
    Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable,
)]
#[type_name("sonnplan::StatusRequest")]
pub struct StatusRequest {
    /// Reserved; 0.
    pub reserved: u64,
}

/// Server wait mode in [`StatusResponse::wait_mode`].
pub const WAIT_BUSY: u32 = 0;
/// Event-driven (blocks on the request event).
pub const WAIT_EVENT: u32 = 1;
/// Spin for a while after a request, then block.
pub const WAIT_SPIN_THEN_BLOCK: u32 = 2;

/// The service's state and counters.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("sonnplan::StatusResponse")]
pub struct StatusResponse {
    /// Server process id.
    pub pid: u32,
    /// `WAIT_*` mode.
    pub wait_mode: u32,
    /// Milliseconds since the service started.
    pub uptime_ms: u64,
    /// Served graph's version (0 = none).
    pub graph_version: u64,
    /// 1 if a graph is loaded and requests are planned.
    pub ready: u32,
    /// Graph dof.
    pub dof: u32,
    /// Neurons in the graph.
    pub n_neurons: u32,
    /// Edges in the graph.
    pub n_edges: u32,
    /// Plan requests answered.
    pub requests: u64,
    /// Answers per status value (index = `Status` value).
    pub statuses: [u64; STATUS_SLOTS],
    /// Histogram of `compute_ns`: bucket `b` = [`hist_bucket_low`]`(b)` ..
    /// `hist_bucket_low(b+1)` (4 sub-buckets per power of two).
    pub compute_hist: [u64; HIST_BUCKETS],
    /// Bytes used in `graph_path`.
    pub graph_path_len: u32,
    /// Explicit padding.
    pub _pad: u32,
    /// Path of the served graph file (UTF-8, not NUL-terminated if full).
    pub graph_path: [u8; PATH_BYTES],
    /// Hot-swap state: active version, swaps, last refusal (see [`swap`]).
    pub swap: SwapState,
    /// Plan requests answered `OK` with a bridged start or goal
    /// ([`DONE_BRIDGED_START`] / [`DONE_BRIDGED_GOAL`]).
    pub bridged: u64,
}

impl StatusResponse {
    /// The graph path as a string (empty if none).
    pub fn graph_path(&self) -> &str {
        let n = (self.graph_path_len as usize).min(PATH_BYTES);
        std::str::from_utf8(&self.graph_path[..n]).unwrap_or("")
    }
}

/// Histogram bucket of a duration in ns: 4 sub-buckets per power of two.
#[inline]
pub fn hist_bucket(ns: u32) -> usize {
    if ns < 4 {
        return ns as usize;
    }
    let msb = 31 - ns.leading_zeros();
    let sub = (ns >> (msb - 2)) & 3;
    ((msb as usize - 1) * 4 + sub as usize).min(HIST_BUCKETS - 1)
}

/// Lower bound (ns) of histogram bucket `b`.
pub fn hist_bucket_low(b: usize) -> u64 {
    if b < 4 {
        return b as u64;
    }
    let msb = b / 4 + 1;
    let sub = (b % 4) as u64;
    (4 + sub) << (msb - 2)
}

/// Announces a new graph file (publish-subscribe on `<prefix>graph`, history 1,
/// paired with an event on the same name; see [`swap`]). 304 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("sonnplan::GraphNotice")]
pub struct GraphNotice {
    /// Graph version (monotonic; must equal the file header's `graph_version`).
    pub version: u64,
    /// File size (bytes; must equal the file's length).
    pub size: u64,
    /// Payload CRC-32 of the file as stored in its header (widened to u64).
    pub checksum: u64,
    /// Bytes used in `path`.
    pub path_len: u32,
    /// Joints per neuron of the graph (the service refuses another dof).
    pub dof: u32,
    /// Publisher's wall clock at send (ns since the Unix epoch): lets the
    /// service report publish-to-active time.
    pub published_unix_ns: u64,
    /// Publisher process id (diagnostics).
    pub publisher_pid: u32,
    /// Explicit padding; 0.
    pub _pad: u32,
    /// Absolute path of the file (UTF-8, not NUL-terminated if full).
    pub path: [u8; PATH_BYTES],
}

impl Default for GraphNotice {
    fn default() -> Self {
        bytemuck::Zeroable::zeroed()
    }
}

impl GraphNotice {
    /// The path as a string (`None` if not UTF-8 or `path_len` is too large).
    pub fn path(&self) -> Option<&str> {
        let n = self.path_len as usize;
        if n > PATH_BYTES {
            return None;
        }
        std::str::from_utf8(&self.path[..n]).ok()
    }

    /// Sets `path`; `false` (and unchanged) if it needs more than `PATH_BYTES`.
    pub fn set_path(&mut self, p: &str) -> bool {
        let b = p.as_bytes();
        if b.len() > PATH_BYTES {
            return false;
        }
        self.path = [0; PATH_BYTES];
        self.path[..b.len()].copy_from_slice(b);
        self.path_len = b.len() as u32;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_the_documented_ones() {
        assert_eq!(std::mem::size_of::<Obstacle>(), 48);
        assert_eq!(std::mem::size_of::<PlanRequest>(), 480);
        assert_eq!(
            std::mem::size_of::<PlanResponse>(),
            64 + 256 * 8 * 4 + 256 * 4 + 256 * 4 + 8
        );
        assert_eq!(std::mem::align_of::<PlanResponse>(), 8);
        assert_eq!(std::mem::size_of::<GraphNotice>(), 48 + PATH_BYTES);
        assert_eq!(std::mem::size_of::<SwapState>(), swap::SWAP_STATE_BYTES);
    }

    #[test]
    fn with_obstacles_sets_flag_count_and_slots() {
        let b = Obstacle::new_box([1.0, 2.0, 3.0], [0.1, 0.2, 0.3], [0.0, 0.0, 0.0, 1.0]);
        let s = Obstacle::new_sphere([1.0, 2.0, 3.0], 0.5);
        let r = PlanRequest::new(1, &[0.0], &[1.0], 10).with_obstacles(&[b, s]);
        assert_eq!((r.flags, r.n_obstacles), (FLAG_OBSTACLES, 2));
        assert_eq!((r.obstacles[1], r.obstacles[2]), (s, Obstacle::default()));
        let r = r.with_obstacles(&[b; 9]);
        assert_eq!(r.n_obstacles, 9);
    }

    #[test]
    fn type_names_are_explicit() {
        unsafe {
            assert_eq!(PlanRequest::type_name(), "sonnplan::PlanRequest");
            assert_eq!(PlanResponse::type_name(), "sonnplan::PlanResponse");
            assert_eq!(StatusRequest::type_name(), "sonnplan::StatusRequest");
            assert_eq!(StatusResponse::type_name(), "sonnplan::StatusResponse");
            assert_eq!(GraphNotice::type_name(), "sonnplan::GraphNotice");
            assert_eq!(SwapState::type_name(), "sonnplan::SwapState");
        }
    }

    #[test]
    fn status_round_trips() {
        for s in Status::ALL {
            assert_eq!(Status::from_u32(s as u32), s);
        }
        assert_eq!(Status::from_u32(99), Status::Unknown);
        for (i, (d, _)) in Detail::ALL.iter().enumerate() {
            assert_eq!(*d as usize, i);
            assert_eq!(Detail::from_u32(i as u32), Some(*d));
        }
        assert_eq!(
            Detail::name_of(Detail::FlagCombination as u32),
            "FLAG_COMBINATION"
        );
        assert_eq!(Detail::name_of(Detail::ALL.len() as u32), "UNKNOWN");
    }

    #[test]
    fn histogram_buckets_are_monotonic_and_contain_their_values() {
        for ns in [0u32, 1, 3, 4, 5, 7, 8, 100, 1000, 12345, 1 << 20, u32::MAX] {
            let b = hist_bucket(ns);
            assert!(hist_bucket_low(b) <= ns as u64, "{ns} {b}");
            if b + 1 < HIST_BUCKETS {
                assert!((ns as u64) < hist_bucket_low(b + 1), "{ns} {b}");
            }
        }
    }
}

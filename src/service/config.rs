//! Service settings (`configs/service.toml`): plain data at the bottom of
//! the service module. Nothing here knows the server, the planner trait or
//! hot swap; the types it names from `crate::plan` ([`JointBox`], [`Search`])
//! are the planner's own settings.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use thiserror::Error;

use crate::plan::check::JointBox;
use crate::plan::Search;

/// How the server waits for requests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum WaitMode {
    /// Poll in a loop: lowest latency, burns a core.
    Busy,
    /// Block on the request event between requests.
    #[default]
    Event,
    /// Poll for `spin_us` after each request, then block.
    Spin,
}

impl WaitMode {
    /// The wire value (`sonnplan_ipc::WAIT_*`).
    pub fn wire(self) -> u32 {
        match self {
            WaitMode::Busy => sonnplan_ipc::WAIT_BUSY,
            WaitMode::Event => sonnplan_ipc::WAIT_EVENT,
            WaitMode::Spin => sonnplan_ipc::WAIT_SPIN_THEN_BLOCK,
        }
    }

    /// Parses `busy`, `event` or `spin`.
    pub fn parse(s: &str) -> Option<WaitMode> {
        match s {
            "busy" => Some(WaitMode::Busy),
            "event" => Some(WaitMode::Event),
            "spin" => Some(WaitMode::Spin),
            _ => None,
        }
    }
}

/// Settings of `sonnplan serve`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServiceConfig {
    /// Service-name prefix.
    pub prefix: String,
    /// Server wait mode.
    pub wait_mode: WaitMode,
    /// Spin time of [`WaitMode::Spin`] (µs).
    pub spin_us: u64,
    /// iceoryx2 config file; empty = built-in defaults.
    pub iceoryx2_config: String,
    /// Clients admitted.
    pub max_clients: usize,
    /// Snap distance (Euclidean, rad).
    pub snap_distance: f32,
    /// Searches per request.
    pub max_searches: u32,
    /// `[low, high]` per joint (rad).
    pub joint_limits: Vec<[f32; 2]>,
    /// Stand-in joint-space obstacles (JSON graphs only).
    pub joint_boxes: Vec<JointBox>,
    /// Scene for `.sonn` graphs: empty = the built-in table and barrier,
    /// `none` = no obstacles, else a scene TOML file.
    pub scene: String,
    /// Graph search for `.sonn` graphs.
    pub search: Search,
    /// Nodes per tree of the bridge that joins an end no straight segment
    /// joins to the roadmap (0: no bridge).
    pub bridge_nodes: usize,
    /// Append the served path of each bridged request to `bridged.csv` in the
    /// graph directory, at most this many paths (0: off); see
    /// [`crate::service::bridgelog`].
    pub bridge_log: u64,
    /// Hot-swap settings (`[swap]`: graph directory, robot name).
    pub swap: SwapSettings,
    /// Real-time settings of the serving thread (`[realtime]`, `super::realtime`).
    pub realtime: RealtimeSettings,
}

impl Default for ServiceConfig {
    fn default() -> Self {
        Self {
            prefix: sonnplan_ipc::names::DEFAULT_PREFIX.into(),
            wait_mode: WaitMode::Event,
            spin_us: 200,
            iceoryx2_config: String::new(),
            max_clients: 64,
            snap_distance: crate::plan::planner::SNAP_DISTANCE,
            max_searches: crate::plan::planner::MAX_SEARCHES,
            // The URDF is the one source of the limits; the config may narrow them.
            joint_limits: crate::robot::Robot::ur3()
                .limits()
                .iter()
                .map(|l| [l.lower as f32, l.upper as f32])
                .collect(),
            joint_boxes: Vec::new(),
            scene: String::new(),
            search: Search::Labels,
            bridge_nodes: crate::plan::planner::BRIDGE_NODES,
            bridge_log: 0,
            swap: Default::default(),
            realtime: Default::default(),
        }
    }
}

/// Hot-swap settings (`[swap]` in the service config).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SwapSettings {
    /// Directory of published `graph-v<version>.sonn` files. At start-up the
    /// service serves the newest valid one (unless `--graph` is given);
    /// publishers write new versions there. Empty = none.
    pub graph_dir: String,
    /// Robot name the service plans for; a file whose meta JSON names another
    /// robot is refused. Empty = not checked.
    pub robot: String,
    /// Loader thread wake-up period (ms) when no notice arrives: bounds how
    /// late an old graph is released and the state is republished.
    pub loader_poll_ms: u64,
    /// Largest graph file accepted (bytes; checked with `fstat` before reading).
    pub max_graph_bytes: u64,
    /// Time bound on opening, validating and building one graph (ms): a file
    /// on a stalled file system is refused after it and never delays the next
    /// notice or shutdown.
    pub load_timeout_ms: u64,
}

impl Default for SwapSettings {
    fn default() -> Self {
        Self {
            graph_dir: String::new(),
            robot: String::new(),
            loader_poll_ms: 10,
            max_graph_bytes: 1 << 30,
            load_timeout_ms: 10_000,
        }
    }
}

/// `[realtime]` settings (all off by default).
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RealtimeSettings {
    /// CPU of the serving thread; -1 = not pinned.
    pub cpu: i64,
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)` before serving: the graph copy,
    /// the iceoryx2 segments holding requests and responses, the planner's
    /// buffers and the stack are faulted in and never paged out.
    pub mlock: bool,
    /// `SCHED_FIFO` priority of the serving thread (1–99); 0 = normal scheduling.
    pub rt_priority: u32,
}

impl Default for RealtimeSettings {
    fn default() -> Self {
        Self {
            cpu: -1,
            mlock: false,
            rt_priority: 0,
        }
    }
}

/// Why the service config could not be loaded.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read service config {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid TOML for these settings.
    #[error("service config {path} is invalid: {source}; see configs/service.toml for the keys")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The TOML error.
        source: toml::de::Error,
    },
    /// A value is out of range.
    #[error("service config: {0}")]
    Invalid(String),
}

impl ServiceConfig {
    /// The settings of `path` ([`ServiceConfig::from_file`]), or the defaults.
    pub fn load(path: Option<&Path>) -> Result<Self, ConfigError> {
        path.map_or_else(|| Ok(Self::default()), Self::from_file)
    }

    /// Reads and checks a TOML file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let s = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.into(),
            source,
        })?;
        let c: ServiceConfig = toml::from_str(&s).map_err(|source| ConfigError::Parse {
            path: path.into(),
            source,
        })?;
        c.check()?;
        Ok(c)
    }

    /// Checks ranges.
    pub fn check(&self) -> Result<(), ConfigError> {
        if self.prefix.is_empty() {
            return Err(ConfigError::Invalid("prefix must not be empty".into()));
        }
        if self.max_clients == 0 {
            return Err(ConfigError::Invalid("max_clients must be >= 1".into()));
        }
        if self.max_searches == 0 {
            return Err(ConfigError::Invalid("max_searches must be >= 1".into()));
        }
        if self.snap_distance.is_nan() || self.snap_distance <= 0.0 {
            return Err(ConfigError::Invalid("snap_distance must be > 0".into()));
        }
        for (i, [lo, hi]) in self.joint_limits.iter().enumerate() {
            if lo.is_nan() || hi.is_nan() || lo >= hi {
                return Err(ConfigError::Invalid(format!(
                    "joint_limits[{i}] = [{lo}, {hi}]: low must be below high"
                )));
            }
        }
        Ok(())
    }

    /// The iceoryx2 config path, if set.
    pub fn iceoryx2_config_path(&self) -> Option<PathBuf> {
        (!self.iceoryx2_config.is_empty()).then(|| PathBuf::from(&self.iceoryx2_config))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_config_parses_and_equals_the_defaults() {
        let p = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/configs/service.toml"));
        let c = ServiceConfig::from_file(p).unwrap();
        let d = ServiceConfig::default();
        assert_eq!(c.prefix, d.prefix);
        assert_eq!(c.wait_mode, d.wait_mode);
        assert_eq!(c.max_clients, d.max_clients);
        assert_eq!(c.realtime, d.realtime);
        for (a, b) in c.joint_limits.iter().zip(&d.joint_limits) {
            assert!((a[0] - b[0]).abs() < 1e-3 && (a[1] - b[1]).abs() < 1e-3);
        }
    }

    #[test]
    fn bad_values_are_refused() {
        assert!(toml::from_str::<ServiceConfig>("wait_mode = \"nap\"").is_err());
        assert!(toml::from_str::<ServiceConfig>("typo = 1").is_err());
        let c: ServiceConfig = toml::from_str("joint_limits = [[1.0, 0.0]]").unwrap();
        assert!(c.check().is_err());
    }
}

//! What a report records about the data and the machine.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::data::Dataset;

/// Where the data came from and what it holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DataInfo {
    /// The CSV path (given, or written by the study).
    pub path: String,
    /// Whether the study generated it (`GenerateConfig::default()`).
    pub generated: bool,
    /// Trajectories.
    pub trajectories: usize,
    /// Samples (one run, before interpolation).
    pub samples: usize,
    /// `Dataset::digest()` in hex (checkpoints record it).
    pub digest: String,
    /// Data span: RMS distance of the samples to their mean (rad); QE / span compares
    /// data sets of different extent.
    pub span: f64,
    /// Generator style, if generated.
    pub style: Option<String>,
    /// Largest Chebyshev step between consecutive samples of a trajectory (degrees):
    /// above the reduction's 10°, the data itself would need long edges.
    pub max_step_deg: f64,
}

impl DataInfo {
    /// Describes `data` read from (or written to) `path`.
    pub fn of(data: &Dataset, path: &Path, generated: bool) -> DataInfo {
        DataInfo {
            path: path.display().to_string(),
            generated,
            trajectories: data.n_trajectories(),
            samples: data.n_samples(),
            digest: format!("{:016x}", data.digest()),
            span: span(data),
            style: None,
            max_step_deg: max_step(data).to_degrees(),
        }
    }
}

/// Largest Chebyshev step between consecutive samples of any trajectory (rad).
pub fn max_step(data: &Dataset) -> f64 {
    let dof = data.dof();
    (0..data.n_trajectories())
        .flat_map(|t| {
            let tr = data.trajectory(t);
            tr.chunks_exact(dof)
                .zip(tr.chunks_exact(dof).skip(1))
                .map(|(a, b)| crate::sonn::distance::chebyshev(a, b))
                .collect::<Vec<_>>()
        })
        .fold(0.0, f64::max)
}

/// RMS distance of the samples to their mean (rad).
pub fn span(data: &Dataset) -> f64 {
    let dof = data.dof();
    let n = data.n_samples();
    if n == 0 {
        return f64::NAN;
    }
    let mut mean = vec![0.0; dof];
    for q in data.flat().chunks_exact(dof) {
        for (m, v) in mean.iter_mut().zip(q) {
            *m += v / n as f64;
        }
    }
    let ss: f64 = data
        .flat()
        .chunks_exact(dof)
        .map(|q| crate::sonn::distance::dist2(q, &mean))
        .sum();
    (ss / n as f64).sqrt()
}

/// The machine a study ran on (best effort from `/proc`; `None` where unknown).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MachineInfo {
    /// Logical CPUs available to the process.
    pub cpus: usize,
    /// The CPU model name.
    pub cpu_model: Option<String>,
    /// The 1-, 5-, 15-minute load averages at the start of the study.
    pub load_start: Option<[f64; 3]>,
    /// The same at the end.
    pub load_end: Option<[f64; 3]>,
}

/// The load averages from `/proc/loadavg`.
pub fn load_average() -> Option<[f64; 3]> {
    let s = std::fs::read_to_string("/proc/loadavg").ok()?;
    let v: Vec<f64> = s
        .split_whitespace()
        .take(3)
        .filter_map(|x| x.parse().ok())
        .collect();
    (v.len() == 3).then(|| [v[0], v[1], v[2]])
}

impl MachineInfo {
    /// The current machine, load average now.
    pub fn current() -> MachineInfo {
        let cpu_model = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        });
        MachineInfo {
            cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
            cpu_model,
            load_start: load_average(),
            load_end: None,
        }
    }
}

/// `--shard i/n`: the `index`-th (1-based) of `count` shards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardSpec {
    /// 1 ..= `count`.
    pub index: u32,
    /// Shards in all (≥ 1).
    pub count: u32,
}

impl std::fmt::Display for ShardSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// One shard's run, as a merged report lists it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ShardRun {
    /// Which shard.
    pub shard: ShardSpec,
    /// Its command line.
    pub command: String,
    /// Its machine and load.
    pub machine: MachineInfo,
    /// Its wall time (s).
    pub seconds: f64,
    /// Its process CPU time (s).
    pub cpu_seconds: f64,
    /// Grid items it ran.
    pub items: usize,
}

/// The running build: the package version and a CRC-32 of the executable (two shards of
/// one binary agree; any rebuild from changed sources differs). Read once per process.
pub fn build_id() -> &'static str {
    static ID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    ID.get_or_init(read_build_id)
}

fn read_build_id() -> String {
    let exe = std::env::current_exe()
        .ok()
        .and_then(|p| std::fs::read(p).ok());
    match exe {
        Some(bytes) => format!(
            "sonnplan {} exe {:08x}/{}",
            env!("CARGO_PKG_VERSION"),
            crc32fast::hash(&bytes),
            bytes.len()
        ),
        None => format!("sonnplan {} exe unknown", env!("CARGO_PKG_VERSION")),
    }
}

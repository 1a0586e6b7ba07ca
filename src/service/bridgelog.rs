//! Learning from what was asked (opt-in, `bridge_log` in the service config):
//! the served path of each request whose start or goal needed a bridge
//! ([`sonnplan_ipc::DONE_BRIDGED_START`] / `_GOAL`) is appended to
//! [`FILE_NAME`] in the graph directory, one trajectory per request, in the
//! trajectory CSV format (`trajectory,step,q0,…`), so that
//! `sonnplan retrain --also-data <dir>/bridged.csv` trains on the regions the
//! roadmap missed. Every path written was checked like every served path.
//!
//! Bounded: at most `max` trajectories in the file (counted on open, so a
//! restart continues the count); later bridged requests are not logged. Rows
//! go through a buffered writer (no allocation per request) and reach the
//! file when the buffer fills, at the server's housekeeping (about once a
//! second) and when the log is dropped.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use sonnplan_ipc::{PlanResponse, Status, DONE_BRIDGED_GOAL, DONE_BRIDGED_START};

/// The log's file name in the graph directory.
pub const FILE_NAME: &str = "bridged.csv";

/// The open log.
pub struct BridgeLog {
    path: PathBuf,
    w: BufWriter<File>,
    /// Trajectories in the file (= the next trajectory id).
    count: u64,
    max: u64,
    header: bool,
}

impl BridgeLog {
    /// Opens (creates) `dir/bridged.csv` for appending at most `max`
    /// trajectories in all; counts those already there.
    pub fn open(dir: &Path, max: u64) -> std::io::Result<BridgeLog> {
        let path = dir.join(FILE_NAME);
        let (mut count, mut header) = (0, false);
        if let Ok(f) = File::open(&path) {
            let mut last = None;
            for line in BufReader::new(f).lines() {
                let line = line?;
                header |= line.starts_with("trajectory");
                if let Some(id) = line.split(',').next().and_then(|t| t.parse::<u64>().ok()) {
                    last = Some(id);
                }
            }
            count = last.map_or(0, |i| i + 1);
        }
        let f = OpenOptions::new().create(true).append(true).open(&path)?;
        Ok(BridgeLog {
            path,
            w: BufWriter::with_capacity(1 << 16, f),
            count,
            max,
            header,
        })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Trajectories in the file (written or buffered).
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Appends `out`'s path if it is a bridged `OK` answer and the bound
    /// allows; true if it was logged.
    pub fn record(&mut self, out: &PlanResponse) -> std::io::Result<bool> {
        let bridged = out.done_flags & (DONE_BRIDGED_START | DONE_BRIDGED_GOAL) != 0;
        if !bridged || out.status() != Status::Ok || self.count >= self.max {
            return Ok(false);
        }
        let dof = (out.dof as usize).min(sonnplan_ipc::MAX_DOF);
        if !self.header {
            write!(self.w, "trajectory,step")?;
            for j in 0..dof {
                write!(self.w, ",q{j}")?;
            }
            writeln!(self.w)?;
            self.header = true;
        }
        for r in 0..out.n_waypoints as usize {
            write!(self.w, "{},{r}", self.count)?;
            for v in out.waypoint(r) {
                // `{:?}` of an f32 is its shortest round-trip form: the file
                // holds exactly the served (and checked) values.
                write!(self.w, ",{v:?}")?;
            }
            writeln!(self.w)?;
        }
        self.count += 1;
        Ok(true)
    }

    /// Writes buffered rows to the file.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}

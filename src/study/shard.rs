//! A study split over processes or machines (`study --shard i/n`) and put back together
//! (`study merge DIR...`).
//!
//! The grid is every training of the study ([`super::run::jobs`]: row × data set ×
//! training seed) followed by one qualitative experiment per shown data set. [`assign`]
//! gives each item to a shard, longest first on [`super::run::cost`] to the least loaded
//! shard (ties: the lower shard; items in grid order), so every shard of a configuration
//! computes the same partition wherever it runs, from the configuration alone.
//!
//! A shard writes `OUT/shard.cbor` ([`FILE_NAME`]): one [`ShardFile`] in CBOR
//! (RFC 8949; self-describing, and it keeps the NaN of an unmeasured cell, which JSON
//! cannot). It names its format and version, the build that wrote it ([`build_id`]:
//! package version and a checksum of the executable), the configuration
//! ([`ShardConfig`]: every option that changes a result and the digest of every data
//! set), its place (`i/n`), the whole grid by key, the grid items it ran, and a
//! [`StudyReport`] holding only their rows. [`merge`] refuses shards of another format
//! version, build, configuration or count, a shard given twice, missing shards, and
//! shards whose items do not cover the grid exactly once.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use super::info::{build_id, ShardRun, ShardSpec};
use super::rows::{parse_models, plan, Plan};
use super::run::{cost, jobs, DataSet, Job, StudyReport};
use super::TableChoice;

/// The `format` field of every shard file.
pub const FORMAT: &str = "sonnplan-study-shard";
/// The shard format this build writes and reads.
pub const VERSION: u32 = 1;
/// The shard file's name inside a shard's output directory.
pub const FILE_NAME: &str = "shard.cbor";
/// Rough cost of one qualitative experiment, in [`cost`]'s units (eight small trainings).
const QUALITATIVE_COST: f64 = 60.0;
/// Rough cost of one sampling baseline (a few hundred RRT-Connect runs).
const SAMPLING_COST: f64 = 20.0;

impl std::str::FromStr for ShardSpec {
    type Err = ShardError;
    fn from_str(s: &str) -> Result<Self, ShardError> {
        let bad = || ShardError::Spec(s.to_string());
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (u32, u32) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(ShardSpec { index, count })
    }
}

/// One item of the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Item {
    /// A training and its measurement.
    Row(Job),
    /// The qualitative experiment on data set `set` (index into the data sets).
    Qualitative(usize),
    /// The sampling planner's baseline on the queries of data set `set`.
    Sampling(usize),
}

/// The grid of a study: [`jobs`], then the sampling planner's baseline on every data
/// set, then the qualitative experiment on every data set of replicate 0 when
/// `qualitative`.
pub fn grid(plan: &Plan, sets: &[DataSet], seeds: u32, qualitative: bool) -> Vec<Item> {
    let mut g: Vec<Item> = jobs(plan, sets, seeds).into_iter().map(Item::Row).collect();
    g.extend((0..sets.len()).map(Item::Sampling));
    if qualitative {
        g.extend(
            (0..sets.len())
                .filter(|&d| sets[d].replicate == 0)
                .map(Item::Qualitative),
        );
    }
    g
}

/// A grid item's name in a shard file (`<set>/d<data seed>/<table>/<row>/s<seed>`,
/// `sampling/<set>/d<data seed>`, `qualitative/<set>`).
pub fn key(item: Item, plan: &Plan, sets: &[DataSet]) -> String {
    match item {
        Item::Row(j) => format!(
            "{}/d{}/{}/s{}",
            sets[j.set].name,
            sets[j.set].replicate,
            plan.rows[j.row].label(),
            j.seed
        ),
        Item::Qualitative(d) => format!("qualitative/{}", sets[d].name),
        Item::Sampling(d) => format!("sampling/{}/d{}", sets[d].name, sets[d].replicate),
    }
}

/// The rough cost of a grid item (to balance shards).
pub fn item_cost(item: Item, plan: &Plan) -> f64 {
    match item {
        Item::Row(j) => cost(&plan.rows[j.row]),
        Item::Qualitative(_) => QUALITATIVE_COST,
        Item::Sampling(_) => SAMPLING_COST,
    }
}

/// The shard (0-based) of each of the items with costs `costs`, over `count` shards:
/// the costliest item first (ties in grid order) to the least loaded shard (ties: the
/// lower shard).
pub fn assign(costs: &[f64], count: u32) -> Vec<u32> {
    let count = count.max(1) as usize;
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[b].total_cmp(&costs[a]).then(a.cmp(&b)));
    let mut load = vec![0.0f64; count];
    let mut out = vec![0u32; costs.len()];
    for i in order {
        let s = (0..count)
            .min_by(|&a, &b| load[a].total_cmp(&load[b]).then(a.cmp(&b)))
            .expect("at least one shard");
        load[s] += costs[i];
        out[i] = s as u32;
    }
    out
}

/// What must be equal for shards to be merged: every option that changes a result.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardConfig {
    /// `--table`.
    pub table: String,
    /// `--models` as given.
    pub models: Option<String>,
    /// Every other result-changing option by its CLI name (`seeds`, `queries`, …) and
    /// `data/<set>/d<k>`: the digest of each data set.
    pub options: BTreeMap<String, String>,
}

impl ShardConfig {
    /// The plan this configuration runs.
    pub fn plan(&self) -> Result<Plan, super::StudyError> {
        let table: TableChoice = self.table.parse()?;
        let models = self.models.as_deref().map(parse_models).transpose()?;
        plan(table, models.as_deref())
    }

    /// The first setting in which `self` and `other` differ: `(name, ours, theirs)`.
    fn difference(&self, other: &ShardConfig) -> Option<(String, String, String)> {
        let none = || "(not set)".to_string();
        if self.table != other.table {
            return Some(("table".into(), self.table.clone(), other.table.clone()));
        }
        if self.models != other.models {
            let m = |m: &Option<String>| m.clone().unwrap_or_else(none);
            return Some(("models".into(), m(&self.models), m(&other.models)));
        }
        let keys: std::collections::BTreeSet<&String> =
            self.options.keys().chain(other.options.keys()).collect();
        keys.into_iter().find_map(|k| {
            let (a, b) = (self.options.get(k), other.options.get(k));
            (a != b).then(|| {
                (
                    k.clone(),
                    a.cloned().unwrap_or_else(none),
                    b.cloned().unwrap_or_else(none),
                )
            })
        })
    }
}

/// The content of a shard file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ShardFile {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// [`build_id`] of the writer.
    pub build: String,
    /// The configuration.
    pub config: ShardConfig,
    /// Its place.
    pub shard: ShardSpec,
    /// Every grid item by [`key`], in grid order.
    pub grid: Vec<String>,
    /// Indices into `grid` this shard ran, ascending: its rows (`report.rows`) are the
    /// row items in this order, its `report.sampling` the sampling ones and its
    /// `report.qualitative` the qualitative ones.
    pub items: Vec<usize>,
    /// The shard's rows and what the report says about its run.
    pub report: StudyReport,
}

/// Why a shard could not be written, read or merged.
#[derive(Debug, Error)]
pub enum ShardError {
    /// `--shard` is not `i/n` with `1 ≤ i ≤ n`.
    #[error(
        "--shard '{0}' is not i/n with 1 <= i <= n: give e.g. --shard 2/4 (the second of four)"
    )]
    Spec(String),
    /// No shard directory was given to merge.
    #[error(
        "no shard directories given: pass the --out directory of every `study --shard i/n` run"
    )]
    NoShards,
    /// A shard file could not be read or written.
    #[error("cannot access {path}: {source}; pass the --out directory of a `study --shard` run (it holds {FILE_NAME})")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// A shard file could not be encoded.
    #[error("cannot write the shard file {path}: {message}")]
    Encode {
        /// The file.
        path: String,
        /// The encoder's message.
        message: String,
    },
    /// The file is not CBOR of a shard file's shape.
    #[error("{path} is not a study shard file ({message}): it may be truncated (did the shard finish?) or from an older build; rerun that shard")]
    Decode {
        /// The file.
        path: String,
        /// The decoder's message.
        message: String,
    },
    /// The file names another format.
    #[error("{path} holds format '{found}', not {FORMAT}: pass only directories written by `study --shard`")]
    Format {
        /// The file.
        path: String,
        /// Its format field.
        found: String,
    },
    /// The file has another format version than this build reads.
    #[error("{path} is shard format version {found}; this build reads version {VERSION}: rerun the shards with this build")]
    Version {
        /// The file.
        path: String,
        /// Its version.
        found: u32,
    },
    /// Two shards come from different builds.
    #[error("{path} was written by build '{found}', {first} by '{expected}': run every shard with the same binary, then merge")]
    Build {
        /// The differing shard file.
        path: String,
        /// Its build.
        found: String,
        /// The first shard file.
        first: String,
        /// The first shard's build.
        expected: String,
    },
    /// Two shards ran different configurations.
    #[error("{path} ran another configuration than {first}: {setting} is '{found}' there, '{expected}' in {first}; run every shard with the same options")]
    Config {
        /// The differing shard file.
        path: String,
        /// The first shard file.
        first: String,
        /// The first setting that differs.
        setting: String,
        /// Its value in the first shard.
        expected: String,
        /// Its value in this one.
        found: String,
    },
    /// Two shards split the grid into different numbers of shards.
    #[error("{path} is shard {found} but {first} is shard {expected}: merge the shards of one split (the same n in --shard i/n)")]
    Count {
        /// The differing shard file.
        path: String,
        /// Its `i/n`.
        found: ShardSpec,
        /// The first shard file.
        first: String,
        /// The first shard's `i/n`.
        expected: ShardSpec,
    },
    /// The same shard was given twice.
    #[error("shard {shard} is given twice ({first} and {path}): pass each shard's directory once")]
    Duplicate {
        /// Its `i/n`.
        shard: ShardSpec,
        /// The first file.
        first: String,
        /// The second.
        path: String,
    },
    /// Shards are missing.
    #[error("shards {missing} of {count} are missing: run them (`study --shard i/{count}` with the same options) and pass every shard's directory")]
    Missing {
        /// The missing indices, comma-separated.
        missing: String,
        /// Shards in all.
        count: u32,
    },
    /// A shard's items do not match its place in the grid (edited, or a defect).
    #[error("{path} does not hold what shard {shard} runs ({why}): rerun that shard")]
    Coverage {
        /// The shard file.
        path: String,
        /// Its `i/n`.
        shard: ShardSpec,
        /// What is wrong.
        why: String,
    },
    /// The configuration does not plan (a defect of the writing build).
    #[error("{path}: its configuration does not plan: {source}")]
    Plan {
        /// The shard file.
        path: String,
        /// Why.
        source: Box<super::StudyError>,
    },
}

impl ShardFile {
    /// Writes the file into `dir` as [`FILE_NAME`] (through a temporary name, so a
    /// killed shard leaves no half file under the real name).
    pub fn write(&self, dir: &Path) -> Result<PathBuf, ShardError> {
        let path = dir.join(FILE_NAME);
        let tmp = dir.join(format!(".{FILE_NAME}.tmp{}", std::process::id()));
        let io = |source| ShardError::Io {
            path: path.display().to_string(),
            source,
        };
        let mut bytes = Vec::new();
        ciborium::into_writer(self, &mut bytes).map_err(|e| ShardError::Encode {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        std::fs::write(&tmp, bytes).map_err(io)?;
        std::fs::rename(&tmp, &path).map_err(io)?;
        Ok(path)
    }

    /// Reads `dir/`[`FILE_NAME`] (or `dir` itself when it is a file), checking its
    /// format and version.
    pub fn read(dir: &Path) -> Result<ShardFile, ShardError> {
        let path = if dir.is_file() {
            dir.to_path_buf()
        } else {
            dir.join(FILE_NAME)
        };
        let p = path.display().to_string();
        let bytes = std::fs::read(&path).map_err(|source| ShardError::Io {
            path: p.clone(),
            source,
        })?;
        // The header first, so that another version says so rather than failing to decode.
        #[derive(Deserialize)]
        struct Header {
            format: String,
            version: u32,
        }
        let h: Header = ciborium::from_reader(&bytes[..]).map_err(|e| ShardError::Decode {
            path: p.clone(),
            message: e.to_string(),
        })?;
        if h.format != FORMAT {
            return Err(ShardError::Format {
                path: p,
                found: h.format,
            });
        }
        if h.version != VERSION {
            return Err(ShardError::Version {
                path: p,
                found: h.version,
            });
        }
        ciborium::from_reader(&bytes[..]).map_err(|e| ShardError::Decode {
            path: p,
            message: e.to_string(),
        })
    }
}

/// 0: a row, 1: a sampling baseline, 2: a qualitative experiment (by [`key`]).
fn kind_of(key: &str) -> usize {
    if key.starts_with("qualitative/") {
        2
    } else if key.starts_with("sampling/") {
        1
    } else {
        0
    }
}

/// A merged study: the report and the pictures the shards drew (qualitative experiment),
/// to be copied beside it.
#[derive(Debug)]
pub struct Merged {
    /// The whole study, as one run would report it (rows in grid order).
    pub report: StudyReport,
    /// Picture files in the shard directories, by file name.
    pub pictures: Vec<PathBuf>,
}

/// Merges the shard files read from `dirs` (each with its directory) into one report;
/// `command` is the merge's command line.
pub fn merge(shards: Vec<(PathBuf, ShardFile)>, command: &str) -> Result<Merged, ShardError> {
    let (first_dir, first) = shards.first().ok_or(ShardError::NoShards)?;
    let name = |d: &Path| d.display().to_string();
    let count = first.shard.count;
    let mut by_index: Vec<Option<usize>> = vec![None; count as usize];
    for (k, (dir, s)) in shards.iter().enumerate() {
        if s.build != first.build {
            return Err(ShardError::Build {
                path: name(dir),
                found: s.build.clone(),
                first: name(first_dir),
                expected: first.build.clone(),
            });
        }
        if let Some((setting, expected, found)) = first.config.difference(&s.config) {
            return Err(ShardError::Config {
                path: name(dir),
                first: name(first_dir),
                setting,
                expected,
                found,
            });
        }
        if s.shard.count != count {
            return Err(ShardError::Count {
                path: name(dir),
                found: s.shard,
                first: name(first_dir),
                expected: first.shard,
            });
        }
        let slot = &mut by_index[s.shard.index as usize - 1];
        if let Some(j) = *slot {
            return Err(ShardError::Duplicate {
                shard: s.shard,
                first: name(&shards[j].0),
                path: name(dir),
            });
        }
        *slot = Some(k);
    }
    let missing: Vec<String> = (1..=count)
        .filter(|i| by_index[*i as usize - 1].is_none())
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(ShardError::Missing {
            missing: missing.join(", "),
            count,
        });
    }
    let plan = first.config.plan().map_err(|e| ShardError::Plan {
        path: name(first_dir),
        source: Box::new(e),
    })?;
    // Every grid item exactly once, from the shard that owns it.
    let mut owner: Vec<Option<u32>> = vec![None; first.grid.len()];
    let mut rows = Vec::new();
    let mut qualitative = Vec::new();
    let mut sampling = Vec::new();
    let mut pictures = Vec::new();
    for (dir, s) in &shards {
        let bad = |why: String| ShardError::Coverage {
            path: name(dir),
            shard: s.shard,
            why,
        };
        if s.grid != first.grid {
            return Err(bad(format!("its grid differs from {}'s", name(first_dir))));
        }
        let mut n = [0usize; 3];
        for &i in &s.items {
            n[first.grid.get(i).map_or(0, |k| kind_of(k))] += 1;
        }
        let held = [
            s.report.rows.len(),
            s.report.sampling.len(),
            s.report.qualitative.len(),
        ];
        if n != held {
            return Err(bad(format!(
                "{n:?} row, sampling and qualitative items listed, {held:?} held"
            )));
        }
        let (mut r, mut q) = (s.report.rows.iter(), s.report.qualitative.iter());
        let mut b = s.report.sampling.iter();
        for &i in &s.items {
            let o = owner
                .get_mut(i)
                .ok_or_else(|| bad(format!("item {i} is outside the grid")))?;
            if let Some(other) = o.replace(s.shard.index) {
                return Err(bad(format!(
                    "item {} is also in shard {other}/{count}",
                    first.grid[i]
                )));
            }
            if kind_of(&first.grid[i]) == 2 {
                let x = q.next().expect("counted above");
                pictures.extend([dir.join(&x.h1_png), dir.join(&x.models_png)]);
                qualitative.push((i, x.clone()));
            } else if kind_of(&first.grid[i]) == 1 {
                sampling.push((i, b.next().expect("counted above").clone()));
            } else {
                let mut row = r.next().expect("counted above").clone();
                if let Some(spec) = plan
                    .rows
                    .iter()
                    .find(|p| p.table == row.table && p.id == row.id)
                {
                    row.paper = spec.paper;
                    row.reading = spec.reading;
                }
                rows.push((i, row));
            }
        }
    }
    if let Some(i) = owner.iter().position(Option::is_none) {
        return Err(ShardError::Coverage {
            path: name(first_dir),
            shard: first.shard,
            why: format!("no shard ran item {}", first.grid[i]),
        });
    }
    rows.sort_by_key(|r| r.0);
    qualitative.sort_by_key(|q| q.0);
    sampling.sort_by_key(|q| q.0);
    let ordered: Vec<&ShardFile> = by_index
        .iter()
        .map(|k| &shards[k.expect("none missing")].1)
        .collect();
    let runs: Vec<ShardRun> = ordered
        .iter()
        .map(|s| ShardRun {
            shard: s.shard,
            command: s.report.command.clone(),
            machine: s.report.machine.clone(),
            seconds: s.report.seconds,
            cpu_seconds: s.report.cpu_seconds,
            items: s.items.len(),
        })
        .collect();
    let head = &ordered[0].report;
    let report = StudyReport {
        command: command.to_string(),
        data: head.data.clone(),
        data_seeds: head.data_seeds.clone(),
        seeds: head.seeds,
        eval: head.eval,
        runs_override: head.runs_override,
        quick: head.quick,
        machine: head.machine.clone(),
        rows: rows.into_iter().map(|r| r.1).collect(),
        skipped: head.skipped.clone(),
        qualitative: qualitative.into_iter().map(|q| q.1).collect(),
        sampling: sampling.into_iter().map(|q| q.1).collect(),
        seconds: runs.iter().map(|r| r.seconds).fold(0.0, f64::max),
        cpu_seconds: runs.iter().map(|r| r.cpu_seconds).sum(),
        shards: runs,
    };
    Ok(Merged { report, pictures })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_and_refuse() {
        assert_eq!(
            "2/4".parse::<ShardSpec>().unwrap(),
            ShardSpec { index: 2, count: 4 }
        );
        for bad in ["0/2", "3/2", "2", "a/b", "1/0", ""] {
            let e = bad.parse::<ShardSpec>().unwrap_err();
            assert!(e.to_string().contains("--shard 2/4"), "{bad}: {e}");
        }
    }

    #[test]
    fn assignment_balances_longest_first_and_is_deterministic() {
        // Longest first to the least loaded: 8→0 (0|0), 7→1 (8|0), 6→1 (8|7), 5→0 (8|13),
        // 4→0 (13|13, a tie: the lower shard) → loads 17 | 13.
        let costs = [5.0, 8.0, 4.0, 7.0, 6.0];
        let a = assign(&costs, 2);
        assert_eq!(a, vec![0, 0, 0, 1, 1]);
        assert_eq!(assign(&costs, 2), a);
        // One shard takes everything; more shards than items leave some empty.
        assert!(assign(&costs, 1).iter().all(|&s| s == 0));
        let many = assign(&costs, 7);
        let mut used = many.clone();
        used.sort_unstable();
        used.dedup();
        assert_eq!(used.len(), 5, "{many:?}");
    }
}

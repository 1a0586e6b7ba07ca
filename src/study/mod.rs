//! The paper's two result tables as one reproducible run (`sonnplan study`).
//!
//! A study is a list of rows ([`plan`]): the GNG parameter study (presets
//! `configs/presets/gng-<test>.toml`, embedded) and the SONN comparison (each model's
//! paper preset, [`Preset::paper`]). Every row is trained with the shared trainer,
//! checkpointed, and measured with [`crate::metrics::evaluate`], the same code as
//! `sonnplan eval`, so a row of `study.json` equals `eval` on its checkpoint.
//! [`paper`] holds the paper's numbers; [`markdown`] and [`plot_study`] put ours beside them.
//!
//! Models that this build cannot train yet ([`BuildError::NotBuilt`], or no paper preset)
//! are skipped with a note rather than failing the study, so the table grows as models
//! are registered in [`AnyModel`].

pub mod paper;
mod plot;
pub mod qualitative;
mod report;

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;
use thiserror::Error;

pub use paper::PaperRow;
pub use plot::plot_study;
pub use report::markdown;

use crate::data::Dataset;
use crate::metrics::{evaluate_model, EvalOptions, Evaluation};
use crate::plot::PlotError;
use crate::sonn::checkpoint::{AnyModel, BuildError, Checkpoint, CheckpointError};
use crate::sonn::preset::{Preset, PresetError};
use crate::sonn::trainer::{interpolate, train, TrainConfig, TrainError, TrainOptions};
use crate::sonn::{Init, ModelKind};

/// The paper's two tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TableId {
    /// "Parameter study for GNG": seven GNG presets.
    GngParams,
    /// "SONN comparison": every model with its paper preset.
    Models,
    /// Model readings: one preset per open reading of the spec, beside its baseline.
    Readings,
}

impl TableId {
    /// The CLI / file name (`gng-params`, `models`).
    pub fn name(self) -> &'static str {
        match self {
            TableId::GngParams => "gng-params",
            TableId::Models => "models",
            TableId::Readings => "readings",
        }
    }
}

/// Which tables a study runs (`--table`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableChoice {
    /// Only the GNG parameter study.
    GngParams,
    /// Only the model comparison.
    Models,
    /// Only the model readings.
    Readings,
    /// All three.
    All,
}

impl std::str::FromStr for TableChoice {
    type Err = StudyError;
    fn from_str(s: &str) -> Result<Self, StudyError> {
        match s {
            "gng-params" => Ok(TableChoice::GngParams),
            "models" => Ok(TableChoice::Models),
            "readings" => Ok(TableChoice::Readings),
            "all" => Ok(TableChoice::All),
            _ => Err(StudyError::UnknownTable(s.to_string())),
        }
    }
}

/// Why a study could not be planned or run.
#[derive(Debug, Error)]
pub enum StudyError {
    /// `--table` is not one of the three choices.
    #[error("unknown table '{0}': choose gng-params, models, readings or all")]
    UnknownTable(String),
    /// A `--models` name is not a model type.
    #[error("unknown model '{name}' in --models: choose from {valid}")]
    UnknownModel {
        /// The name given.
        name: String,
        /// The valid names, comma-separated.
        valid: String,
    },
    /// A model is named twice in `--models`.
    #[error("model '{0}' is given twice in --models: name each model once")]
    DuplicateModel(ModelKind),
    /// `--models` is empty.
    #[error("--models is empty: name at least one model (e.g. --models gng,mgng)")]
    NoModels,
    /// `--models` given although the model comparison is not run.
    #[error("--models selects rows of the model comparison, which --table gng-params does not run: use --table models or --table all")]
    ModelsWithoutComparison,
    /// Every requested row was skipped.
    #[error("nothing to run: every requested model is unavailable in this build ({0})")]
    NothingToRun(String),
    /// An embedded preset does not parse (a build defect).
    #[error("row {row}: {source}")]
    Preset {
        /// The row.
        row: String,
        /// The preset error.
        source: PresetError,
    },
    /// The model could not be built from its preset on this data.
    #[error("row {row}: {source}")]
    Build {
        /// The row.
        row: String,
        /// Why.
        source: BuildError,
    },
    /// Training failed (empty data, wrong joint count).
    #[error("row {row}: {source}")]
    Train {
        /// The row.
        row: String,
        /// Why.
        source: TrainError,
    },
    /// A checkpoint could not be written.
    #[error("row {row}: {source}")]
    Checkpoint {
        /// The row.
        row: String,
        /// Why.
        source: CheckpointError,
    },
    /// An output file could not be written.
    #[error("cannot write {path}: {source}; check that the --out directory is writable")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The picture could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// One row to train and measure.
#[derive(Debug, Clone)]
pub struct RowSpec {
    /// Its table.
    pub table: TableId,
    /// The row label: the paper's test number (`9.4`) or the model name (`gamma-gng`).
    pub id: String,
    /// The model.
    pub kind: ModelKind,
    /// Its preset (the training configuration and `[params]`).
    pub preset: Preset,
    /// The paper's numbers for this row, if the paper has the row.
    pub paper: Option<PaperRow>,
    /// For a reading: what it asks and the row (`table/id`) it is compared with.
    pub reading: Option<ReadingInfo>,
}

/// What a reading row tests.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReadingInfo {
    /// The question, in one line.
    pub question: &'static str,
    /// The baseline row, `table/id`.
    pub baseline: &'static str,
}

/// The model readings: preset file, question, baseline row, paper row to compare with.
pub const READINGS: [(&str, &str, &str, &str); 11] = [
    (
        "mgng-second-by-weight",
        "MGNG with the second winner by weight distance only",
        "models/mgng",
        "mgng",
    ),
    (
        "mgng-no-expiry",
        "MGNG without edge expiry",
        "models/mgng",
        "mgng",
    ),
    (
        "mgng-random-contexts",
        "MGNG with random initial contexts",
        "models/mgng",
        "mgng",
    ),
    (
        "mgng-plain-distance",
        "MGNG with the non-squared merged distance",
        "models/mgng",
        "mgng",
    ),
    (
        "mgng-alpha0",
        "MGNG with α = 0 and win counters (insertion without context)",
        "models/mgng",
        "mgng",
    ),
    (
        "mgng-gng-error",
        "MGNG with Fritzke error insertion (γ-GNG, K = 1)",
        "models/mgng",
        "mgng",
    ),
    (
        "gamma-gng-win-counter",
        "γ-GNG with the former default, win-counter insertion",
        "models/gamma-gng",
        "gamma-gng",
    ),
    (
        "gng-1.6-block-second",
        "GNG 1.6 with blocking of s1 and s2",
        "gng-params/1.6",
        "1.6",
    ),
    (
        "gng-9.1-block-second",
        "GNG 9.1 with blocking of s1 and s2",
        "gng-params/9.1",
        "9.1",
    ),
    (
        "gng-9.2-block-second",
        "GNG 9.2 with blocking of s1 and s2",
        "gng-params/9.2",
        "9.2",
    ),
    (
        "msom-entropy-alpha",
        "MSOM with entropy-controlled α",
        "models/msom",
        "msom",
    ),
];

fn reading_text(id: &str) -> &'static str {
    match id {
        "mgng-second-by-weight" => include_str!("../../configs/presets/mgng-second-by-weight.toml"),
        "mgng-no-expiry" => include_str!("../../configs/presets/mgng-no-expiry.toml"),
        "mgng-random-contexts" => include_str!("../../configs/presets/mgng-random-contexts.toml"),
        "mgng-plain-distance" => include_str!("../../configs/presets/mgng-plain-distance.toml"),
        "mgng-alpha0" => include_str!("../../configs/presets/mgng-alpha0.toml"),
        "mgng-gng-error" => include_str!("../../configs/presets/mgng-gng-error.toml"),
        "gamma-gng-win-counter" => include_str!("../../configs/presets/gamma-gng-win-counter.toml"),
        "gng-1.6-block-second" => include_str!("../../configs/presets/gng-1.6-block-second.toml"),
        "gng-9.1-block-second" => include_str!("../../configs/presets/gng-9.1-block-second.toml"),
        "gng-9.2-block-second" => include_str!("../../configs/presets/gng-9.2-block-second.toml"),
        _ => include_str!("../../configs/presets/msom-entropy-alpha.toml"),
    }
}

impl RowSpec {
    /// `table/id`, for messages and file names.
    pub fn label(&self) -> String {
        format!("{}/{}", self.table.name(), self.id)
    }
    fn file_stem(&self, data: &str) -> String {
        format!("{data}-{}-{}", self.table.name(), self.id)
    }
}

/// A requested row that this build cannot run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Skipped {
    /// Its table.
    pub table: TableId,
    /// The model.
    pub model: ModelKind,
    /// Why (the library's message).
    pub reason: String,
}

/// The rows of a study and the rows it had to skip.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Rows to run, in output order.
    pub rows: Vec<RowSpec>,
    /// Rows left out, with the reason.
    pub skipped: Vec<Skipped>,
}

/// The GNG parameter study's tests, in the paper's order.
pub const GNG_PARAM_TESTS: [&str; 7] = ["1.1", "1.4", "1.6", "9.1", "9.2", "9.3", "9.4"];

fn gng_preset_text(test: &str) -> &'static str {
    match test {
        "1.1" => include_str!("../../configs/presets/gng-1.1.toml"),
        "1.4" => include_str!("../../configs/presets/gng-1.4.toml"),
        "1.6" => include_str!("../../configs/presets/gng-1.6.toml"),
        "9.1" => include_str!("../../configs/presets/gng-9.1.toml"),
        "9.2" => include_str!("../../configs/presets/gng-9.2.toml"),
        "9.3" => include_str!("../../configs/presets/gng-9.3.toml"),
        _ => include_str!("../../configs/presets/gng-9.4.toml"),
    }
}

/// Parses `--models a,b,..` (names as `sonnplan train --model` takes them).
pub fn parse_models(list: &str) -> Result<Vec<ModelKind>, StudyError> {
    let mut out = Vec::new();
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let kind: ModelKind = name.parse().map_err(|_| StudyError::UnknownModel {
            name: name.to_string(),
            valid: ModelKind::ALL.map(|k| k.name()).join(", "),
        })?;
        if out.contains(&kind) {
            return Err(StudyError::DuplicateModel(kind));
        }
        out.push(kind);
    }
    if out.is_empty() {
        return Err(StudyError::NoModels);
    }
    Ok(out)
}

/// The rows of `table`; `models` restricts the model comparison (default: all nine, in
/// [`ModelKind::ALL`] order). Kinds without a trainable model in this build are skipped.
pub fn plan(table: TableChoice, models: Option<&[ModelKind]>) -> Result<Plan, StudyError> {
    let mut rows = Vec::new();
    let mut skipped = Vec::new();
    if table == TableChoice::GngParams && models.is_some() {
        return Err(StudyError::ModelsWithoutComparison);
    }
    if matches!(table, TableChoice::GngParams | TableChoice::All) {
        for test in GNG_PARAM_TESTS {
            let preset = Preset::parse(gng_preset_text(test), &format!("<built-in gng-{test}>"))
                .map_err(|source| StudyError::Preset {
                    row: format!("gng-params/{test}"),
                    source,
                })?;
            rows.push(RowSpec {
                table: TableId::GngParams,
                id: test.to_string(),
                kind: ModelKind::Gng,
                preset,
                paper: paper::gng_param_row(test),
                reading: None,
            });
        }
    }
    if matches!(table, TableChoice::Models | TableChoice::All) {
        let kinds: Vec<ModelKind> = match models {
            // Keep the paper's order whatever order --models names them in.
            Some(m) => ModelKind::ALL
                .into_iter()
                .filter(|k| m.contains(k))
                .collect(),
            None => ModelKind::ALL.to_vec(),
        };
        for kind in kinds {
            let skip = |reason: String| Skipped {
                table: TableId::Models,
                model: kind,
                reason,
            };
            if let Err(e @ BuildError::NotBuilt(_)) =
                AnyModel::check_params(kind, &toml::Table::new())
            {
                skipped.push(skip(e.to_string()));
                continue;
            }
            match Preset::paper(kind) {
                Ok(preset) => rows.push(RowSpec {
                    table: TableId::Models,
                    id: kind.name().to_string(),
                    kind,
                    preset,
                    paper: paper::comparison_row(kind),
                    reading: None,
                }),
                Err(e @ PresetError::NoDefault(_)) => skipped.push(skip(e.to_string())),
                Err(source) => {
                    return Err(StudyError::Preset {
                        row: format!("models/{kind}"),
                        source,
                    })
                }
            }
        }
    }
    if matches!(table, TableChoice::Readings | TableChoice::All) {
        for (id, question, baseline, paper_id) in READINGS {
            let preset =
                Preset::parse(reading_text(id), &format!("<built-in {id}>")).map_err(|source| {
                    StudyError::Preset {
                        row: format!("readings/{id}"),
                        source,
                    }
                })?;
            let paper = paper::gng_param_row(paper_id).or_else(|| {
                paper_id
                    .parse::<ModelKind>()
                    .ok()
                    .and_then(paper::comparison_row)
            });
            rows.push(RowSpec {
                table: TableId::Readings,
                id: id.to_string(),
                kind: preset.model.kind,
                preset,
                paper,
                reading: Some(ReadingInfo { question, baseline }),
            });
        }
    }
    if rows.is_empty() {
        let why: Vec<String> = skipped.iter().map(|s| s.reason.clone()).collect();
        return Err(StudyError::NothingToRun(why.join("; ")));
    }
    Ok(Plan { rows, skipped })
}

/// How rows are trained and measured.
#[derive(Debug, Clone)]
pub struct StudyOptions {
    /// Evaluation settings (queries, seed, snap limit, CM).
    pub eval: EvalOptions,
    /// Override every preset's `#R` (quick runs; the paper's values when `None`).
    pub runs: Option<u32>,
    /// Where checkpoints and per-row JSON go.
    pub out_dir: PathBuf,
    /// Rows trained at the same time (each training is single-threaded; the
    /// evaluation's QE/CM use the rayon pool as well).
    pub jobs: usize,
}

/// The measured result of one row.
#[derive(Debug, Clone, Serialize)]
pub struct RowResult {
    /// The data set's name (`paper`, `planner`, or `given` for `--data`).
    pub data: String,
    /// Its table.
    pub table: TableId,
    /// The row label.
    pub id: String,
    /// The model.
    pub model: ModelKind,
    /// The preset's description.
    pub description: String,
    /// How it was trained (after `--runs`).
    pub train: TrainConfig,
    /// The preset's `[params]` as JSON (norm, #B, ... for the table).
    pub params: serde_json::Value,
    /// Samples per run after interpolation.
    pub samples_per_run: usize,
    /// Adaptation steps `R·N`.
    pub steps: u64,
    /// Neurons deleted during training.
    pub deleted_neurons: u64,
    /// Why the model has no edges, when it has none by design (NG/MNG without CHL).
    pub no_edges_reason: Option<&'static str>,
    /// Training wall time (s).
    pub train_seconds: f64,
    /// Training CPU time of the training thread (s); the fair figure on a shared machine.
    pub train_cpu_seconds: f64,
    /// The checkpoint's file name inside the out directory.
    pub checkpoint: String,
    /// `metrics::evaluate` on the data set as given.
    pub evaluation: Evaluation,
    /// The paper's numbers for the row.
    pub paper: Option<PaperRow>,
    /// For a reading: its question and baseline.
    pub reading: Option<ReadingInfo>,
}

/// One data set of a study.
#[derive(Debug, Clone)]
pub struct DataSet {
    /// Its name in the report and in file names (`paper`, `planner`, `given`).
    pub name: String,
    /// The trajectories.
    pub data: Dataset,
    /// Where it came from.
    pub info: DataInfo,
}

/// Reads a CPU-time clock (s); NaN where the OS does not say.
fn cpu_clock(clock: libc::clockid_t) -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime only writes the timespec we pass.
    let rc = unsafe { libc::clock_gettime(clock, &mut ts) };
    if rc == 0 {
        ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
    } else {
        f64::NAN
    }
}

/// CPU time of the whole process so far, user + system, all threads (s).
pub fn process_cpu_seconds() -> f64 {
    cpu_clock(libc::CLOCK_PROCESS_CPUTIME_ID)
}

/// CPU time of the calling thread (s).
fn thread_cpu_seconds() -> f64 {
    cpu_clock(libc::CLOCK_THREAD_CPUTIME_ID)
}

/// Trains, checkpoints and evaluates one row.
pub fn run_row(
    spec: &RowSpec,
    set: &DataSet,
    opts: &StudyOptions,
) -> Result<RowResult, StudyError> {
    let data = &set.data;
    let row = format!("{} ({})", spec.label(), set.name);
    let mut cfg = spec.preset.train.clone();
    if let Some(r) = opts.runs {
        cfg.runs = r;
    }
    let training = interpolate(data, cfg.interpolate);
    let total = cfg.runs as u64 * training.n_samples() as u64;
    let init = Init {
        data: &training,
        total_steps: total,
        seed: cfg.seed,
    };
    let mut model = AnyModel::build(spec.kind, &spec.preset.params, &init).map_err(|source| {
        StudyError::Build {
            row: row.clone(),
            source,
        }
    })?;
    let (t0, c0) = (Instant::now(), thread_cpu_seconds());
    let report = train(
        model.model_mut(),
        &training,
        cfg.runs,
        &TrainOptions {
            stop_at: None,
            progress: false,
        },
    )
    .map_err(|source| StudyError::Train {
        row: row.clone(),
        source,
    })?;
    let (train_seconds, train_cpu_seconds) =
        (t0.elapsed().as_secs_f64(), thread_cpu_seconds() - c0);
    let checkpoint = format!("{}.ckpt", spec.file_stem(&set.name));
    Checkpoint {
        kind: spec.kind,
        data_digest: data.digest(),
        dof: data.dof(),
        train: cfg.clone(),
        model: model.clone(),
    }
    .save(&opts.out_dir.join(&checkpoint))
    .map_err(|source| StudyError::Checkpoint {
        row: row.clone(),
        source,
    })?;
    let m = model.model();
    let evaluation = evaluate_model(m, data, &opts.eval);
    let result = RowResult {
        data: set.name.clone(),
        table: spec.table,
        id: spec.id.clone(),
        model: spec.kind,
        description: spec.preset.model.description.clone(),
        train: cfg,
        params: serde_json::to_value(&spec.preset.params).unwrap_or(serde_json::Value::Null),
        samples_per_run: report.samples_per_run,
        steps: report.steps_total,
        deleted_neurons: m.deleted_neurons(),
        no_edges_reason: m.no_edges_reason(),
        train_seconds,
        train_cpu_seconds,
        checkpoint,
        evaluation,
        paper: spec.paper,
        reading: spec.reading,
    };
    write_json(
        &opts
            .out_dir
            .join(format!("{}.json", spec.file_stem(&set.name))),
        &result,
    )?;
    Ok(result)
}

/// Where the data came from and what it holds.
#[derive(Debug, Clone, Serialize)]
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
        }
    }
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
#[derive(Debug, Clone, Serialize)]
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

/// A whole study: what `study.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct StudyReport {
    /// The command line that produced it.
    pub command: String,
    /// The data sets, by name.
    pub data: Vec<(String, DataInfo)>,
    /// Evaluation settings.
    pub eval: EvalOptions,
    /// The `--runs` override, if any (the paper's `#R` otherwise).
    pub runs_override: Option<u32>,
    /// The machine.
    pub machine: MachineInfo,
    /// Rows in table order.
    pub rows: Vec<RowResult>,
    /// Rows this build could not run.
    pub skipped: Vec<Skipped>,
    /// The 3-joint, 15-trajectory qualitative experiment, per data set (empty: not run).
    pub qualitative: Vec<qualitative::Qualitative>,
    /// Wall time of the whole study (s).
    pub seconds: f64,
    /// CPU time of the whole process, user + system, all threads (s): on a shared
    /// machine, this over the CPU count bounds the wall time on an idle one.
    pub cpu_seconds: f64,
}

impl StudyReport {
    /// The rows of one table.
    pub fn table(&self, t: TableId) -> impl Iterator<Item = &RowResult> {
        self.rows.iter().filter(move |r| r.table == t)
    }

    /// The row `table/id` on data set `data`.
    pub fn row(&self, data: &str, label: &str) -> Option<&RowResult> {
        self.rows
            .iter()
            .find(|r| r.data == data && format!("{}/{}", r.table.name(), r.id) == label)
    }
}

/// What [`run`] reports while it works.
#[derive(Debug)]
pub enum Progress<'a> {
    /// A row starts (`index` of `total`, 0-based).
    Started {
        /// Position in the plan.
        index: usize,
        /// Rows in the plan.
        total: usize,
        /// The row.
        spec: &'a RowSpec,
        /// The data set's name.
        data: &'a str,
    },
    /// A row is done.
    Finished {
        /// Position in the plan.
        index: usize,
        /// Rows in the plan.
        total: usize,
        /// The result.
        result: &'a RowResult,
    },
}

/// A rough cost of a row (CPU s on the paper-scale data), to start the longest first.
fn cost(spec: &RowSpec) -> f64 {
    let base = match spec.kind {
        ModelKind::GammaSom => 35.0,
        ModelKind::Mng => 32.0,
        ModelKind::Sgng => 30.0,
        ModelKind::Ng => 26.0,
        ModelKind::Msom => 20.0,
        ModelKind::Som => 12.0,
        _ => 6.0,
    };
    base * spec.preset.train.runs.max(1) as f64 * 4f64.powi(spec.preset.train.interpolate as i32)
}

/// Runs every row of `plan` on every data set (up to `opts.jobs` at a time, longest
/// first); results keep the order data set × plan. Stops starting rows after the first
/// failure (rows already running finish).
pub fn run(
    plan: &Plan,
    sets: &[DataSet],
    opts: &StudyOptions,
    on_progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<Vec<RowResult>, StudyError> {
    std::fs::create_dir_all(&opts.out_dir).map_err(|source| StudyError::Io {
        path: opts.out_dir.display().to_string(),
        source,
    })?;
    let jobs: Vec<(usize, usize)> = (0..sets.len())
        .flat_map(|d| (0..plan.rows.len()).map(move |r| (d, r)))
        .collect();
    let total = jobs.len();
    let mut order: Vec<usize> = (0..total).collect();
    order.sort_by(|&a, &b| cost(&plan.rows[jobs[b].1]).total_cmp(&cost(&plan.rows[jobs[a].1])));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failed = std::sync::atomic::AtomicBool::new(false);
    let slots: Vec<std::sync::Mutex<Option<Result<RowResult, StudyError>>>> =
        (0..total).map(|_| std::sync::Mutex::new(None)).collect();
    let worker = || loop {
        use std::sync::atomic::Ordering::SeqCst;
        if failed.load(SeqCst) {
            return;
        }
        let k = next.fetch_add(1, SeqCst);
        let Some(&index) = order.get(k) else { return };
        let (d, r) = jobs[index];
        let spec = &plan.rows[r];
        on_progress(Progress::Started {
            index,
            total,
            spec,
            data: &sets[d].name,
        });
        let res = run_row(spec, &sets[d], opts);
        match &res {
            Ok(result) => on_progress(Progress::Finished {
                index,
                total,
                result,
            }),
            Err(_) => failed.store(true, SeqCst),
        }
        *slots[index]
            .lock()
            .expect("no panics while holding the slot") = Some(res);
    };
    std::thread::scope(|s| {
        for _ in 0..opts.jobs.max(1).min(total.max(1)) {
            s.spawn(worker);
        }
    });
    let mut out = Vec::with_capacity(total);
    for slot in slots {
        match slot.into_inner().expect("no panics while holding the slot") {
            Some(Ok(r)) => out.push(r),
            Some(Err(e)) => return Err(e),
            None => {}
        }
    }
    Ok(out)
}

/// Writes `value` as pretty JSON.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), StudyError> {
    let text = serde_json::to_string_pretty(value).expect("study values serialise");
    write_text(path, &text)
}

/// Writes a text file.
pub fn write_text(path: &Path, text: &str) -> Result<(), StudyError> {
    std::fs::write(path, text).map_err(|source| StudyError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Writes `study.json`, `study.md` and `study.png` into `dir`.
pub fn write_outputs(report: &StudyReport, dir: &Path) -> Result<(), StudyError> {
    write_json(&dir.join("study.json"), report)?;
    write_text(&dir.join("study.md"), &markdown(report, "study.png"))?;
    plot_study(report, &dir.join("study.png"))?;
    Ok(())
}

/// Copies the report and its pictures from `out` into `docs` (`docs/study.md`,
/// `docs/study.png`, `docs/qualitative-*.png`), so that one command regenerates the page.
pub fn write_docs(report: &StudyReport, out: &Path, docs: &Path) -> Result<(), StudyError> {
    std::fs::create_dir_all(docs).map_err(|source| StudyError::Io {
        path: docs.display().to_string(),
        source,
    })?;
    write_text(&docs.join("study.md"), &markdown(report, "study.png"))?;
    let mut pics = vec!["study.png".to_string()];
    for q in &report.qualitative {
        pics.push(q.h1_png.clone());
        pics.push(q.models_png.clone());
    }
    for p in pics {
        std::fs::copy(out.join(&p), docs.join(&p)).map_err(|source| StudyError::Io {
            path: docs.join(&p).display().to_string(),
            source,
        })?;
    }
    Ok(())
}

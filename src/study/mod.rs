//! The paper's two result tables as one reproducible run (`sonnplan study`).
//!
//! A study is a list of rows ([`plan`]): the GNG parameter study (presets
//! `configs/presets/gng-<test>.toml`, embedded) and the SONN comparison (each model's
//! paper preset, [`Preset::paper`]). Every row is trained with the shared trainer,
//! checkpointed, and measured with [`crate::metrics::evaluate`], the same code as
//! `sonnplan eval`, so a row of `study.json` equals `eval` on its checkpoint.
//! [`paper`] holds the paper's numbers; [`markdown`] and [`plot_study`] put ours beside them.
//!
//! A row whose model this build cannot train ([`BuildError::NotBuilt`], or no paper
//! preset) is skipped with a note rather than failing the study.
//!
//! * [`rows`]: the rows of each table and their presets ([`plan`]);
//! * [`run`]: training and measuring a row, and the whole study ([`run()`]);
//! * [`info`]: what a report records about the data and the machine;
//! * [`sampling`]: the study's queries solved by the service's RRT-Connect (baseline);
//! * [`shard`]: a deterministic part of the grid per process (`--shard i/n`), and the
//!   merge of the parts into one report;
//! * [`output`]: writing `study.json`, `study.md` and the pictures;
//! * [`measure`]: what the verdicts measure beyond `evaluate` (clustering, held-out QE,
//!   per-query paths); [`stats`]: mean and 95 % interval over seeds; [`verdict`]: the rule;
//! * [`report`], [`plot`], [`qualitative`]: the Markdown, the figures, the network pictures;
//! * [`paper`]: the paper's numbers.

pub mod info;
pub mod measure;
pub mod output;
pub mod paper;
mod plot;
pub mod qualitative;
mod report;
pub mod rows;
pub mod run;
pub mod sampling;
pub mod shard;
pub mod stats;
pub mod verdict;

use std::path::Path;

use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use info::{load_average, span, DataInfo, MachineInfo};
pub use output::{write_docs, write_outputs};
pub use paper::PaperRow;
pub use plot::plot_study;
pub use report::markdown;
pub use rows::{
    is_verdict_row, parse_models, plan, Plan, ReadingInfo, RowSpec, Skipped, GNG_PARAM_TESTS,
    READINGS, VERDICT_ROWS,
};
pub use run::{
    cost, jobs, process_cpu_seconds, run, run_jobs, run_row, DataSet, Job, Progress, RowResult,
    StudyOptions, StudyReport,
};
pub use shard::{ShardConfig, ShardError, ShardFile, ShardSpec};

use crate::plot::PlotError;
use crate::sonn::checkpoint::{BuildError, CheckpointError};
use crate::sonn::preset::PresetError;
use crate::sonn::trainer::TrainError;
use crate::sonn::ModelKind;

/// The paper's two tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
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

/// Writes `value` as pretty JSON.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), StudyError> {
    let text = serde_json::to_string_pretty(value).expect("study values serialise");
    write_text(path, &text)
}

/// Writes a text file.
pub fn write_text(path: &Path, text: &str) -> Result<(), StudyError> {
    write_bytes(path, text.as_bytes())
}

/// Writes a file.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), StudyError> {
    std::fs::write(path, bytes).map_err(|source| StudyError::Io {
        path: path.display().to_string(),
        source,
    })
}

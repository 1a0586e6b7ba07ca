//! What a study runs: the rows of each table, their presets and the paper's numbers.

use serde::Serialize;

use super::paper::{self, PaperRow};
use super::{StudyError, TableChoice, TableId};
use crate::sonn::checkpoint::{AnyModel, BuildError};
use crate::sonn::preset::Preset;
use crate::sonn::preset::PresetError;
use crate::sonn::ModelKind;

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
pub const READINGS: [(&str, &str, &str, &str); 13] = [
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
        "mgng-dense",
        "MGNG (win-counter insertion) on 2x interpolated data, R = 1",
        "models/mgng",
        "mgng",
    ),
    (
        "mgng-gng-error-dense",
        "MGNG with Fritzke error insertion on 2x interpolated data, R = 1",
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
        "mgng-dense" => include_str!("../../configs/presets/mgng-dense.toml"),
        "mgng-gng-error-dense" => {
            include_str!("../../configs/presets/mgng-gng-error-dense.toml")
        }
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
    pub(super) fn file_stem(&self, data: &str) -> String {
        format!("{data}-{}-{}", self.table.name(), self.id)
    }
}

/// A requested row that this build cannot run.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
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

/// The rows the hypotheses' verdicts use (`table/id`): they run once per training seed
/// and data seed; every other row runs once, on the first data set of each style.
pub const VERDICT_ROWS: [&str; 8] = [
    "gng-params/9.3",
    "gng-params/9.4",
    "models/gng",
    "models/mgng",
    "models/gamma-gng",
    "models/som",
    "models/msom",
    "models/gamma-som",
];

/// Whether row `label` (`table/id`) is one of [`VERDICT_ROWS`].
pub fn is_verdict_row(label: &str) -> bool {
    VERDICT_ROWS.contains(&label)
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

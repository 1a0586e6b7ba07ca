//! TOML presets (`configs/presets/*.toml`): which model, how to train, its parameters.
//!
//! ```toml
//! [model]
//! kind = "gng"
//! [train]
//! runs = 4
//! interpolate = 0
//! seed = 1
//! [params]     # the model's own parameter struct (deny_unknown_fields)
//! norm = "euclid+cos"
//! ```
//! Unknown keys and out-of-range values are errors naming the key. Every model has a
//! paper preset, embedded in the binary, used when `--preset` is absent.

use std::path::Path;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::checkpoint::{AnyModel, BuildError};
use super::trainer::TrainConfig;
use super::ModelKind;

/// `[model]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// Which model.
    pub kind: ModelKind,
    /// Free text shown by `train`.
    #[serde(default)]
    pub description: String,
}

/// A whole preset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Preset {
    /// `[model]`.
    pub model: ModelSection,
    /// `[train]` (defaults: 1 run, no interpolation, seed 1).
    #[serde(default)]
    pub train: TrainConfig,
    /// `[params]`, checked against the model's parameter struct at load time.
    #[serde(default)]
    pub params: toml::Table,
}

/// Why a preset could not be used.
#[derive(Debug, Error)]
pub enum PresetError {
    /// The file could not be read.
    #[error("preset {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// OS error.
        source: std::io::Error,
    },
    /// Not valid TOML, an unknown key, or a wrongly typed value.
    #[error("preset {path}: {reason}")]
    Syntax {
        /// The file.
        path: String,
        /// Parser message (names the key).
        reason: String,
    },
    /// `[params]` is invalid for the model.
    #[error("preset {path}: {source}")]
    Params {
        /// The file.
        path: String,
        /// What is wrong (names the key).
        source: BuildError,
    },
    /// The preset is for another model than `--model`.
    #[error("preset {path} is for model `{found}`, but --model {expected} was given")]
    WrongModel {
        /// The file.
        path: String,
        /// `--model`.
        expected: ModelKind,
        /// The preset's kind.
        found: ModelKind,
    },
    /// No embedded paper preset for this kind yet.
    #[error("no built-in preset for model `{0}` in this build: pass --preset FILE")]
    NoDefault(ModelKind),
}

/// The embedded paper preset of `kind` (one line per model).
pub fn default_preset_text(kind: ModelKind) -> Option<&'static str> {
    match kind {
        ModelKind::Gng => Some(include_str!("../../configs/presets/gng-paper.toml")),
        _ => None,
    }
}

impl Preset {
    /// Parses and checks a preset; `origin` labels errors.
    pub fn parse(text: &str, origin: &str) -> Result<Preset, PresetError> {
        let p: Preset = toml::from_str(text).map_err(|e| PresetError::Syntax {
            path: origin.into(),
            reason: e.to_string().trim().to_string(),
        })?;
        AnyModel::check_params(p.model.kind, &p.params).map_err(|source| PresetError::Params {
            path: origin.into(),
            source,
        })?;
        Ok(p)
    }

    /// Reads and checks a preset file.
    pub fn load(path: &Path) -> Result<Preset, PresetError> {
        let text = std::fs::read_to_string(path).map_err(|source| PresetError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// The embedded paper preset of `kind`.
    pub fn paper(kind: ModelKind) -> Result<Preset, PresetError> {
        let text = default_preset_text(kind).ok_or(PresetError::NoDefault(kind))?;
        Self::parse(text, &format!("<built-in {kind}-paper>"))
    }

    /// `--preset FILE` if given, else the paper preset; checks it is for `kind`.
    pub fn resolve(kind: ModelKind, file: Option<&Path>) -> Result<Preset, PresetError> {
        let p = match file {
            Some(f) => Self::load(f)?,
            None => Self::paper(kind)?,
        };
        if p.model.kind != kind {
            return Err(PresetError::WrongModel {
                path: file.map(|f| f.display().to_string()).unwrap_or_default(),
                expected: kind,
                found: p.model.kind,
            });
        }
        Ok(p)
    }
}

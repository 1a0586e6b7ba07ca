//! Checkpoints: the full training state of any model, saved atomically to a file.
//!
//! # Adding a model
//! 1. Derive `Debug, Clone, PartialEq, Serialize, Deserialize` on the model struct and its
//!    params (keep the RNG `ChaCha8Rng` inside the struct; `#[serde(skip)]` scratch buffers
//!    only, so a resumed model continues bit-identically).
//! 2. Add a variant at the end of [`AnyModel`] (named like the [`ModelKind`]) and an arm
//!    in each of its `match`es (where it stores its params, how they are checked). Add one line in
//!    `super::preset::default_preset_text` naming your `configs/presets/<kind>-paper.toml`.
//!
//! Nothing else changes: trainer, CLI, metrics and planning go through [`Model`].
//!
//! File format: `SONNCKPT` magic, a little-endian `u32` format version, then a
//! bincode-2 (serde, standard config) encoding of [`Checkpoint`]. The header is read
//! first, so a file of another version fails with a clear error before decoding.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::gamma_gng::{GammaGng, GammaGngParams};
use super::gamma_som::{GammaSom, GammaSomParams};
use super::gng::{Gng, GngParams};
use super::growing::GrowthParams;
use super::mgng::{Mgng, MgngParams};
use super::mng::{Mng, MngParams};
use super::msom::{Msom, MsomParams};
use super::ng::{Ng, NgParams};
use super::sgng::{Sgng, SgngParams};
use super::som::{Som, SomParams};
use super::trainer::TrainConfig;
use super::{Init, Model, ModelKind, ParamError};

/// Current checkpoint format version; bump when [`Checkpoint`] or a model's state changes.
pub const FORMAT_VERSION: u32 = 3;
const MAGIC: &[u8; 8] = b"SONNCKPT";

/// One trained (or partly trained) network of any of the nine kinds.
///
/// The variant order is the bincode variant index of checkpoints: append, never reorder.
/// A new kind adds a variant here and an arm in each `match` below.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum AnyModel {
    /// Growing Neural Gas (§4).
    Gng(Gng),
    /// Merge Growing Neural Gas (§5).
    Mgng(Mgng),
    /// γ-GNG (§6).
    GammaGng(GammaGng),
    /// Segment Growing Neural Gas (§7, reconstructed).
    Sgng(Sgng),
    /// Kohonen SOM (§1).
    Som(Som),
    /// Neural Gas (§2).
    Ng(Ng),
    /// Merge Neural Gas (§3).
    Mng(Mng),
    /// Merge SOM (§8). It is the K = 1 γ-SOM: it stores (and reports) the γ-SOM form.
    Msom(Msom),
    /// γ-SOM (§9).
    GammaSom(GammaSom),
}

impl AnyModel {
    /// The model behind the common interface.
    pub fn model(&self) -> &dyn Model {
        match self {
            AnyModel::Gng(m) => m,
            AnyModel::Mgng(m) => m,
            AnyModel::GammaGng(m) => m,
            AnyModel::Sgng(m) => m,
            AnyModel::Som(m) => m,
            AnyModel::Ng(m) => m,
            AnyModel::Mng(m) => m,
            AnyModel::Msom(m) => m,
            AnyModel::GammaSom(m) => m,
        }
    }

    /// The model behind the common interface, mutable.
    pub fn model_mut(&mut self) -> &mut dyn Model {
        match self {
            AnyModel::Gng(m) => m,
            AnyModel::Mgng(m) => m,
            AnyModel::GammaGng(m) => m,
            AnyModel::Sgng(m) => m,
            AnyModel::Som(m) => m,
            AnyModel::Ng(m) => m,
            AnyModel::Mng(m) => m,
            AnyModel::Msom(m) => m,
            AnyModel::GammaSom(m) => m,
        }
    }

    /// The model's parameters as JSON (provenance in graph files and reports); the SOMs
    /// with a context report the γ-SOM form they store.
    pub fn params_json(&self) -> serde_json::Value {
        let v = match self {
            AnyModel::Gng(m) => serde_json::to_value(m.params()),
            AnyModel::Mgng(m) => serde_json::to_value(m.params()),
            AnyModel::GammaGng(m) => serde_json::to_value(m.params()),
            AnyModel::Sgng(m) => serde_json::to_value(m.params()),
            AnyModel::Som(m) => serde_json::to_value(&m.params),
            AnyModel::Ng(m) => serde_json::to_value(&m.params),
            AnyModel::Mng(m) => serde_json::to_value(&m.params),
            AnyModel::Msom(m) => serde_json::to_value(&m.0.params),
            AnyModel::GammaSom(m) => serde_json::to_value(&m.0.params),
        };
        // Parameter structs are plain numbers, enums and strings: serialising cannot fail.
        v.unwrap_or(serde_json::Value::Null)
    }

    /// Checks a `[params]` table for `kind` without building (unknown keys, ranges).
    pub fn check_params(kind: ModelKind, params: &toml::Table) -> Result<(), BuildError> {
        let checked = match kind {
            ModelKind::Gng => parse::<GngParams>(params)?.validate(),
            ModelKind::Mgng => parse::<MgngParams>(params)?.validate(),
            ModelKind::GammaGng => parse::<GammaGngParams>(params)?.validate(),
            ModelKind::Sgng => parse::<SgngParams>(params)?.validate(),
            ModelKind::Som => parse::<SomParams>(params)?.validate().map(drop),
            ModelKind::Ng => parse::<NgParams>(params)?.validate(),
            ModelKind::Mng => parse::<MngParams>(params)?.validate(),
            ModelKind::Msom => parse::<MsomParams>(params)?.to_gamma().validate().map(drop),
            ModelKind::GammaSom => parse::<GammaSomParams>(params)?.validate().map(drop),
        };
        Ok(checked?)
    }

    /// Builds a fresh model of `kind` from a preset's `[params]` table.
    /// Unknown keys and out-of-range values are errors naming the key.
    pub fn build(
        kind: ModelKind,
        params: &toml::Table,
        init: &Init,
    ) -> Result<AnyModel, BuildError> {
        if init.data.is_empty() {
            return Err(BuildError::Model(ParamError::Data(
                "the data set is empty: give a CSV with at least one trajectory".into(),
            )));
        }
        Ok(match kind {
            ModelKind::Gng => AnyModel::Gng(Gng::new(&parse(params)?, init)?),
            ModelKind::Mgng => AnyModel::Mgng(Mgng::new(&parse(params)?, init)?),
            ModelKind::GammaGng => AnyModel::GammaGng(GammaGng::new(&parse(params)?, init)?),
            ModelKind::Sgng => AnyModel::Sgng(Sgng::new(&parse(params)?, init)?),
            ModelKind::Som => AnyModel::Som(Som::new(&parse(params)?, init)?),
            ModelKind::Ng => AnyModel::Ng(Ng::new(&parse(params)?, init)?),
            ModelKind::Mng => AnyModel::Mng(Mng::new(&parse(params)?, init)?),
            ModelKind::Msom => AnyModel::Msom(Msom::new(&parse(params)?, init)?),
            ModelKind::GammaSom => AnyModel::GammaSom(GammaSom::new(&parse(params)?, init)?),
        })
    }

    /// Which kind this is.
    pub fn kind(&self) -> ModelKind {
        self.model().kind()
    }

    /// The `.sonn` header metadata of this model's graph: kind, a fingerprint of
    /// the parameters, the training-data digest, and provenance JSON (`model`,
    /// `robot`, `params`, `steps`, `reduced`, plus the caller's `extra` fields).
    /// One place, so `export` and `retrain` write the same provenance.
    pub fn graph_meta(
        &self,
        robot: &str,
        data_digest: u64,
        graph_version: u64,
        reduced: bool,
        extra: serde_json::Value,
    ) -> crate::graph::file::GraphMeta {
        let params = self.params_json();
        let mut meta_json = serde_json::json!({
            "model": self.kind().name(),
            "robot": robot,
            "params": params,
            "steps": self.model().steps(),
            "reduced": reduced,
        });
        if let (Some(m), serde_json::Value::Object(e)) = (meta_json.as_object_mut(), extra) {
            m.extend(e);
        }
        let mut digest = [0u8; 32];
        digest[..8].copy_from_slice(&data_digest.to_le_bytes());
        crate::graph::file::GraphMeta {
            model_kind: self.kind().name().to_string(),
            params_digest: crate::graph::file::fingerprint(params.to_string().as_bytes()),
            data_digest: digest,
            graph_version,
            reduced,
            created_unix_ms: None,
            meta_json: Some(meta_json.to_string()),
        }
    }
}

fn parse<P: serde::de::DeserializeOwned>(t: &toml::Table) -> Result<P, BuildError> {
    super::params::refuse_renamed(t, super::entropy::RENAMED_KEYS)?;
    P::deserialize(toml::Value::Table(t.clone()))
        .map_err(|e| BuildError::Params(e.to_string().trim().to_string()))
}

/// Why a model could not be built from a preset.
#[derive(Debug, Error)]
pub enum BuildError {
    /// `[params]` has an unknown key or a value of the wrong type.
    #[error("invalid [params]: {0}")]
    Params(String),
    /// A value is out of range, or the data cannot initialise the model.
    #[error(transparent)]
    Model(#[from] ParamError),
    /// This model kind is not in this build yet.
    #[error("model `{0}` is not available in this build")]
    NotBuilt(ModelKind),
}

/// Everything needed to resume training or evaluate: model state plus provenance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The model kind (duplicated outside `model` for a cheap check).
    pub kind: ModelKind,
    /// `Dataset::digest()` of the data the model is trained on (before interpolation).
    pub data_digest: u64,
    /// Joints per sample of that data.
    pub dof: usize,
    /// How it is being trained (runs, interpolation, seed).
    pub train: TrainConfig,
    /// The full model state (weights, contexts, errors, ages, step counter, RNG).
    pub model: AnyModel,
}

/// Why a checkpoint could not be saved or loaded.
#[derive(Debug, Error)]
pub enum CheckpointError {
    /// Reading or writing the file failed.
    #[error("checkpoint {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file does not start with the checkpoint magic.
    #[error("{path} is not a sonnplan checkpoint (bad magic): give a file written by `sonnplan train --out`")]
    NotACheckpoint {
        /// The file.
        path: String,
    },
    /// The file has another format version. Version 2 predates the shared neuron and
    /// edge stores of GNG and the one entropy-α setting
    /// (`entropy_alpha = { window, momentum, gain, alpha_max }`).
    #[error("{path} has checkpoint format version {found}, this build reads version {expected}: retrain with this build (version 2 stored GNG's own neuron and edge layout and the entropy-α settings under keys this build no longer reads; the presets now write `entropy_alpha = {{ window, momentum, gain, alpha_max }}`)")]
    Version {
        /// The file.
        path: String,
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        expected: u32,
    },
    /// The payload does not decode.
    #[error("{path} is corrupt or truncated: {reason}")]
    Corrupt {
        /// The file.
        path: String,
        /// Decoder message.
        reason: String,
    },
    /// The checkpoint holds another model kind than the one asked for.
    #[error("checkpoint holds a `{found}` model, but `{expected}` was asked for")]
    WrongModel {
        /// Kind asked for.
        expected: ModelKind,
        /// Kind in the file.
        found: ModelKind,
    },
    /// The data has another joint count than the model.
    #[error("the data has {found} joints per sample, the checkpoint's model has {expected}")]
    Dof {
        /// The model's dof.
        expected: usize,
        /// The data's dof.
        found: usize,
    },
    /// Encoding failed (should not happen).
    #[error("cannot encode checkpoint: {0}")]
    Encode(String),
}

impl Checkpoint {
    /// Encodes to bytes (header + bincode).
    pub fn to_bytes(&self) -> Result<Vec<u8>, CheckpointError> {
        let mut out = Vec::with_capacity(1 << 20);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        let body = bincode::serde::encode_to_vec(self, bincode::config::standard())
            .map_err(|e| CheckpointError::Encode(e.to_string()))?;
        out.extend_from_slice(&body);
        Ok(out)
    }

    /// Decodes bytes; `path` only labels errors.
    pub fn from_bytes(bytes: &[u8], path: &str) -> Result<Self, CheckpointError> {
        if bytes.len() < 12 || &bytes[..8] != MAGIC {
            return Err(CheckpointError::NotACheckpoint { path: path.into() });
        }
        let found = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if found != FORMAT_VERSION {
            return Err(CheckpointError::Version {
                path: path.into(),
                found,
                expected: FORMAT_VERSION,
            });
        }
        let (ck, used): (Checkpoint, usize) =
            bincode::serde::decode_from_slice(&bytes[12..], bincode::config::standard()).map_err(
                |e| CheckpointError::Corrupt {
                    path: path.into(),
                    reason: e.to_string(),
                },
            )?;
        if used != bytes.len() - 12 || ck.kind != ck.model.kind() {
            return Err(CheckpointError::Corrupt {
                path: path.into(),
                reason: "trailing bytes or inconsistent kind".into(),
            });
        }
        Ok(ck)
    }

    /// Writes atomically: a temporary file in the same directory, fsync, then rename.
    pub fn save(&self, path: &Path) -> Result<(), CheckpointError> {
        let io = |source| CheckpointError::Io {
            path: path.display().to_string(),
            source,
        };
        let bytes = self.to_bytes()?;
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
        let mut f = std::fs::File::create(&tmp).map_err(io)?;
        f.write_all(&bytes).map_err(io)?;
        f.sync_all().map_err(io)?;
        drop(f);
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// Reads a checkpoint; with `expect`, a checkpoint of another kind is an error.
    pub fn load(path: &Path, expect: Option<ModelKind>) -> Result<Self, CheckpointError> {
        let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let ck = Self::from_bytes(&bytes, &path.display().to_string())?;
        if let Some(expected) = expect {
            if expected != ck.kind {
                return Err(CheckpointError::WrongModel {
                    expected,
                    found: ck.kind,
                });
            }
        }
        Ok(ck)
    }

    /// Checks that `data` has the model's joint count.
    pub fn check_data(&self, data: &crate::data::Dataset) -> Result<(), CheckpointError> {
        if data.dof() != self.dof {
            return Err(CheckpointError::Dof {
                expected: self.dof,
                found: data.dof(),
            });
        }
        Ok(())
    }
}

//! Checkpoints: the full training state of any model, saved atomically to a file.
//!
//! # Adding a model
//! 1. Derive `Debug, Clone, PartialEq, Serialize, Deserialize` on the model struct and its
//!    params (keep the RNG `ChaCha8Rng` inside the struct; `#[serde(skip)]` scratch buffers
//!    only, so a resumed model continues bit-identically).
//! 2. Add one row at the end of this file's `any_model!` table (variant named like the
//!    [`ModelKind`], model type, params type, where it stores its params, how they are
//!    checked): [`AnyModel`] and its matches are generated from it. Add one line in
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

/// Declares [`AnyModel`] from one table: per kind its variant (named like its
/// [`ModelKind`]), model type and preset parameter type, how to reach the parameters it
/// stores (`params: |m| ..`) and how to check a parsed parameter set (`check: |p| ..`).
/// Every `match` over the kinds below is generated from it.
macro_rules! any_model {
    ($(
        $(#[$doc:meta])*
        $kind:ident($ty:ty, $params:ty),
            params: |$m:ident| $stored:expr,
            check: |$p:ident| $check:expr;
    )*) => {
        /// One trained (or partly trained) network of any of the nine kinds.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        pub enum AnyModel {
            $($(#[$doc])* $kind($ty),)*
        }

        impl AnyModel {
            /// The model behind the common interface.
            pub fn model(&self) -> &dyn Model {
                match self {
                    $(AnyModel::$kind(m) => m,)*
                }
            }

            /// The model behind the common interface, mutable.
            pub fn model_mut(&mut self) -> &mut dyn Model {
                match self {
                    $(AnyModel::$kind(m) => m,)*
                }
            }

            /// The model's parameters as JSON (provenance in graph files and reports).
            pub fn params_json(&self) -> serde_json::Value {
                let v = match self {
                    $(AnyModel::$kind($m) => serde_json::to_value($stored),)*
                };
                // Parameter structs are plain numbers, enums and strings: serialising cannot fail.
                v.unwrap_or(serde_json::Value::Null)
            }

            /// Checks a `[params]` table for `kind` without building (unknown keys, ranges).
            pub fn check_params(kind: ModelKind, params: &toml::Table) -> Result<(), BuildError> {
                match kind {
                    $(ModelKind::$kind => {
                        let $p = parse::<$params>(params)?;
                        Ok($check?)
                    })*
                }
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
                match kind {
                    $(ModelKind::$kind => Ok(AnyModel::$kind(<$ty>::new(
                        &parse::<$params>(params)?,
                        init,
                    )?)),)*
                }
            }
        }
    };
}

// The variant order is the bincode variant index of checkpoints: append, never reorder.
any_model! {
    /// Growing Neural Gas (§4).
    Gng(Gng, GngParams), params: |m| m.params(), check: |p| p.validate();
    /// Merge Growing Neural Gas (§5).
    Mgng(Mgng, MgngParams), params: |m| m.params(), check: |p| p.validate();
    /// γ-GNG (§6).
    GammaGng(GammaGng, GammaGngParams), params: |m| m.params(), check: |p| p.validate();
    /// Segment Growing Neural Gas (§7, reconstructed).
    Sgng(Sgng, SgngParams), params: |m| m.params(), check: |p| p.validate();
    /// Kohonen SOM (§1).
    Som(Som, SomParams), params: |m| &m.params, check: |p| p.validate().map(drop);
    /// Neural Gas (§2).
    Ng(Ng, NgParams), params: |m| &m.params, check: |p| p.validate();
    /// Merge Neural Gas (§3).
    Mng(Mng, MngParams), params: |m| &m.params, check: |p| p.validate();
    /// Merge SOM (§8). It is the K = 1 γ-SOM: it stores (and reports) the γ-SOM form.
    Msom(Msom, MsomParams), params: |m| &m.0.params, check: |p| p.to_gamma().validate().map(drop);
    /// γ-SOM (§9).
    GammaSom(GammaSom, GammaSomParams), params: |m| &m.0.params, check: |p| p.validate().map(drop);
}

impl AnyModel {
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

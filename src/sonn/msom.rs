//! Merge SOM, MSOM (SPEC §8): the SOM lattice with one merge context per neuron.
//!
//! MSOM is the `K = 1` case of the γ-SOM implementation ([`ContextSom`]); this
//! file gives it its own kind and its parameter set ([`MsomParams`]: γ-SOM's keys
//! without `depth`).

use super::context::ContextReset;
use super::distance::Norm;
use super::entropy::{self, EntropyAlphaParams};
use super::gamma_som::{ContextSom, GammaSomParams};
use super::{Init, Model, ModelCore, ModelKind, ParamError};

/// MSOM parameters (preset `[params]` keys): [`GammaSomParams`]' keys, in their order,
/// without `depth` (MSOM is K = 1); each key is documented there. `Default` = the paper's
/// values. The field order is the order of the bincode encoding in checkpoints: append,
/// never reorder.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MsomParams {
    pub rows: usize,
    pub cols: usize,
    pub sigma0: f64,
    pub eta0: f64,
    pub alpha: f64,
    pub beta: f64,
    pub reset: ContextReset,
    pub norm: Norm,
    pub neighbourhood_cutoff: f64,
    #[serde(with = "entropy::setting")]
    pub entropy_alpha: Option<EntropyAlphaParams>,
}

impl Default for MsomParams {
    fn default() -> Self {
        MsomParams {
            rows: 100,
            cols: 100,
            sigma0: 5.0,
            eta0: 0.2,
            alpha: 0.3,
            beta: 0.7,
            reset: ContextReset::First,
            norm: Norm::Euclid,
            neighbourhood_cutoff: 0.0,
            entropy_alpha: None,
        }
    }
}

/// γ-SOM's defaults: MSOM's and K = 3 (here, so that the values are written once and
/// `gamma_som.rs` does not depend on this file).
impl Default for GammaSomParams {
    fn default() -> Self {
        MsomParams::default().with_depth(3)
    }
}

impl MsomParams {
    /// The γ-SOM parameters with these keys and context depth `depth`.
    pub fn with_depth(&self, depth: usize) -> GammaSomParams {
        // Alphabetical, so that a key left out stands out.
        GammaSomParams {
            alpha: self.alpha,
            beta: self.beta,
            cols: self.cols,
            depth,
            entropy_alpha: self.entropy_alpha,
            eta0: self.eta0,
            neighbourhood_cutoff: self.neighbourhood_cutoff,
            norm: self.norm,
            reset: self.reset,
            rows: self.rows,
            sigma0: self.sigma0,
        }
    }

    /// The equivalent γ-SOM parameters (depth K = 1).
    pub fn to_gamma(&self) -> GammaSomParams {
        self.with_depth(1)
    }
}

/// Merge SOM: [`ContextSom`] with K = 1.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct Msom(pub ContextSom);

impl Msom {
    /// An MSOM initialised from random distinct samples of `init.data` (§0.5).
    pub fn new(params: &MsomParams, init: &Init) -> Result<Msom, ParamError> {
        ContextSom::new(&params.to_gamma(), init).map(Msom)
    }
}

impl Model for Msom {
    fn kind(&self) -> ModelKind {
        ModelKind::Msom
    }
    fn present(&mut self, x: &[f64], trajectory_start: bool) {
        self.0.step(x, trajectory_start)
    }
    fn core(&self) -> &dyn ModelCore {
        &self.0.core
    }
    fn last_bmu_distance(&self) -> Option<f64> {
        self.0.last_distance()
    }
}

//! Merge SOM, MSOM (SPEC §8): the SOM lattice with one merge context per neuron.
//!
//! MSOM is the `K = 1` case of the γ-SOM implementation ([`ContextSom`]); this
//! file gives it its own parameter set (no `depth` key), defaults and kind.

use super::context::ContextReset;
use super::distance::Norm;
use super::entropy::{self, EntropyAlphaParams};
use super::gamma_som::{ContextSom, GammaSomParams};
use super::{impl_model, Init, ModelKind, ParamError};

/// MSOM parameters (preset `[model]` keys). `Default` = the paper's values.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MsomParams {
    /// Grid rows (paper: 100).
    pub rows: usize,
    /// Grid columns (paper: 100).
    pub cols: usize,
    /// Initial neighbourhood radius σ0 (paper: 5.0).
    pub sigma0: f64,
    /// Initial learning rate η0, for weights and contexts alike (paper: 0.2; §13.26).
    pub eta0: f64,
    /// Context weight α in the distance (paper: 0.3).
    pub alpha: f64,
    /// Merge weight β (paper: 0.7).
    pub beta: f64,
    /// Global-context reset at trajectory starts: `first` (default), `zero`, `carry-over`.
    pub reset: ContextReset,
    /// Weight distance `Dw`: `euclid` (default) or `euclid+cos`.
    pub norm: Norm,
    /// Skip neurons whose neighbourhood `h` is below this (0 = exact, default).
    pub neighbourhood_cutoff: f64,
    /// Entropy-controlled α (§3; off by default). When on, α starts at 0.
    #[serde(with = "entropy::setting")]
    pub entropy_alpha: Option<EntropyAlphaParams>,
}

impl Default for MsomParams {
    fn default() -> Self {
        MsomParams::from_gamma(&GammaSomParams::default())
    }
}

impl MsomParams {
    /// The equivalent γ-SOM parameters (depth K = 1).
    pub fn to_gamma(&self) -> GammaSomParams {
        GammaSomParams {
            rows: self.rows,
            cols: self.cols,
            sigma0: self.sigma0,
            eta0: self.eta0,
            alpha: self.alpha,
            beta: self.beta,
            depth: 1,
            reset: self.reset,
            norm: self.norm,
            neighbourhood_cutoff: self.neighbourhood_cutoff,
            entropy_alpha: self.entropy_alpha,
        }
    }

    fn from_gamma(g: &GammaSomParams) -> Self {
        MsomParams {
            rows: g.rows,
            cols: g.cols,
            sigma0: g.sigma0,
            eta0: g.eta0,
            alpha: g.alpha,
            beta: g.beta,
            reset: g.reset,
            norm: g.norm,
            neighbourhood_cutoff: g.neighbourhood_cutoff,
            entropy_alpha: g.entropy_alpha,
        }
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

impl_model!(Msom, ModelKind::Msom, 0, |m, x, start| m.0.step(x, start));

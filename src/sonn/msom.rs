//! Merge SOM, MSOM (SPEC §8): the SOM lattice with one merge context per neuron.
//!
//! MSOM is the `K = 1` case of the γ-SOM implementation ([`ContextSom`]); this
//! file gives it its own kind and its parameter set ([`MsomParams`]: γ-SOM's keys
//! without `depth`, declared with them in `gamma_som.rs`).

use super::gamma_som::{ContextSom, GammaSomParams};
use super::{impl_model, Init, ModelKind, ParamError};

pub use super::gamma_som::MsomParams;

impl MsomParams {
    /// The equivalent γ-SOM parameters (depth K = 1).
    pub fn to_gamma(&self) -> GammaSomParams {
        self.widen(GammaSomParams {
            depth: 1,
            ..GammaSomParams::default()
        })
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

impl_model!(Msom, ModelKind::Msom, 0.core,
    |m, x, start| m.0.step(x, start), last_bmu_distance: |m| m.0.last_distance());

//! The models built on [`ContextGng`] (MGNG, γ-GNG): their parameters, translated into a
//! [`GrowthConfig`], beside the shared network.

use serde::{Deserialize, Serialize};

use super::super::{Init, Model, ModelCore, ModelKind, ParamError};
use super::config::GrowthConfig;
use super::model::ContextGng;

/// A parameter set of a model built on [`ContextGng`].
pub trait GrowthParams: Clone {
    /// The model kind these parameters build.
    const KIND: ModelKind;

    /// The shared growth configuration.
    fn growth_config(&self) -> GrowthConfig;

    /// Checks every value's range; the error names the preset key.
    fn validate(&self) -> Result<(), ParamError> {
        self.growth_config().validate()
    }
}

/// A model built on [`ContextGng`] with parameters `P` (MGNG: [`super::super::mgng::Mgng`],
/// γ-GNG: [`super::super::gamma_gng::GammaGng`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContextGngModel<P> {
    params: P,
    core: ContextGng,
}

impl<P: GrowthParams> ContextGngModel<P> {
    /// A new network: n0 neurons at random distinct samples, no edges.
    pub fn new(params: &P, init: &Init) -> Result<Self, ParamError> {
        Ok(ContextGngModel {
            params: params.clone(),
            core: ContextGng::new(params.growth_config(), init)?,
        })
    }

    /// A network with the given start neurons (contexts flat `K × dof`) and no edges,
    /// for hand-computed examples; `start_size` is taken from `weights.len()`.
    pub fn with_neurons(
        params: &P,
        dof: usize,
        weights: &[Vec<f64>],
        contexts: &[Vec<f64>],
    ) -> Result<Self, ParamError> {
        Ok(ContextGngModel {
            params: params.clone(),
            core: ContextGng::with_neurons(params.growth_config(), dof, weights, contexts, 0)?,
        })
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &P {
        &self.params
    }

    /// The shared growth state (neurons, edges, contexts).
    pub fn core(&self) -> &ContextGng {
        &self.core
    }
}

impl<P: GrowthParams> Model for ContextGngModel<P> {
    fn kind(&self) -> ModelKind {
        P::KIND
    }
    fn present(&mut self, x: &[f64], trajectory_start: bool) {
        self.core.present(x, trajectory_start)
    }
    fn core(&self) -> &dyn ModelCore {
        &self.core.net
    }
}

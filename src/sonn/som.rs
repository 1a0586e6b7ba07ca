//! Kohonen SOM (SPEC §1): a fixed 2-D lattice, Euclidean BMU, Gaussian
//! neighbourhood, MiniSom's asymptotic decay of η and σ over all T steps.

use super::distance::{dist2, Norm};
use super::lattice::{self, Lattice, LatticeCore, MapStart};
use super::{Init, Model, ModelCore, ModelKind, ParamError};
use rand_chacha::ChaCha8Rng;

/// SOM parameters (preset `[model]` keys). `Default` = the paper's values.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SomParams {
    /// Grid rows (paper: 100).
    pub rows: usize,
    /// Grid columns (paper: 100).
    pub cols: usize,
    /// Initial neighbourhood radius σ0 in grid units (paper: 5.0).
    pub sigma0: f64,
    /// Initial learning rate η0 (paper: 0.2).
    pub eta0: f64,
    /// Skip neurons whose neighbourhood `h` is below this (0 = exact, default; 1e-9 for speed).
    pub neighbourhood_cutoff: f64,
}

impl Default for SomParams {
    fn default() -> Self {
        SomParams {
            rows: 100,
            cols: 100,
            sigma0: 5.0,
            eta0: 0.2,
            neighbourhood_cutoff: 0.0,
        }
    }
}

impl SomParams {
    /// Range checks; the error names the offending key.
    pub fn validate(&self) -> Result<Lattice, ParamError> {
        let l = lattice::check_shape(self.rows, self.cols)?;
        lattice::check_schedule(self.sigma0, self.eta0, self.neighbourhood_cutoff)?;
        Ok(l)
    }
}

/// A Kohonen self-organizing map.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Som {
    /// Parameters it was built with.
    pub params: SomParams,
    /// Lattice, schedules and weights.
    pub core: LatticeCore,
    /// Euclidean distance of the last sample to its winner's pre-update weight.
    last_distance: Option<f64>,
    rng: ChaCha8Rng,
}

impl Som {
    /// A SOM initialised from random distinct samples of `init.data` (§0.5).
    pub fn new(params: &SomParams, init: &Init) -> Result<Som, ParamError> {
        let start = MapStart::from_samples(params.validate()?, init)?;
        Ok(Som::build(params, start))
    }

    /// A SOM with given row-major `n × dof` initial weights (tests, external reproductions).
    pub fn from_weights(
        params: &SomParams,
        dof: usize,
        weights: &[f64],
        total_steps: u64,
        seed: u64,
    ) -> Result<Som, ParamError> {
        let start = MapStart::from_weights(params.validate()?, dof, weights, total_steps, seed)?;
        Ok(Som::build(params, start))
    }

    fn build(params: &SomParams, start: MapStart) -> Som {
        let (core, rng) = start.core(1, params.sigma0, params.eta0, params.neighbourhood_cutoff);
        Som {
            params: params.clone(),
            core,
            last_distance: None,
            rng,
        }
    }

    /// One step: the BMU, its pending update, and the sample's distance to its
    /// pre-update weight.
    fn step(&mut self, x: &[f64]) {
        let b = self.core.step(x, &[1.0], Norm::Euclid);
        self.last_distance = Some(dist2(x, &self.core.raw_vector(0, b)).sqrt());
    }

    /// The BMU of `x` (Euclidean, lowest index on ties), without updating.
    pub fn bmu(&self, x: &[f64]) -> usize {
        self.core.bmu(x, &[1.0], Norm::Euclid)
    }

    /// Winner of the last step.
    pub fn last_bmu(&self) -> Option<usize> {
        self.core.last_bmu.map(|b| b as usize)
    }

    /// Weight of neuron `i`.
    pub fn weight(&self, i: usize) -> Vec<f64> {
        self.core.vector(0, i)
    }

    /// The random generator (kept for checkpoint resumption; the SOM draws only at init).
    pub fn rng(&self) -> &ChaCha8Rng {
        &self.rng
    }
}

impl Model for Som {
    fn kind(&self) -> ModelKind {
        ModelKind::Som
    }
    fn present(&mut self, x: &[f64], _trajectory_start: bool) {
        self.step(x)
    }
    fn core(&self) -> &dyn ModelCore {
        &self.core
    }
    fn last_bmu_distance(&self) -> Option<f64> {
        self.last_distance
    }
}

//! γ-SOM (SPEC §9) and the shared context-SOM implementation behind MSOM (§8).
//!
//! [`ContextSom`] is the SOM lattice with `K` context vectors per neuron and the
//! shared [`GammaContext`] recursion; MSOM is exactly its `K = 1` case (see
//! `msom.rs`), so "γ-SOM with K = 1 equals MSOM" holds by construction and is
//! checked step by step in the tests. MSOM's parameter keys are γ-SOM's without
//! `depth` (`MsomParams`, in `msom.rs`).

use super::context::{ContextReset, GammaContext};
use super::distance::{dist2, Norm};
use super::entropy::{self, EntropyAlpha, EntropyAlphaParams};
use super::lattice::{self, Lattice, LatticeCore, MapStart};
use super::params::{self, ParamError};
use super::{Init, Model, ModelCore, ModelKind};
use crate::graph::Graph;
use rand_chacha::ChaCha8Rng;

/// γ-SOM parameters (preset `[params]` keys). `Default` = the paper's SOM values, K = 3:
/// MSOM's defaults plus `depth` (written in `msom.rs`, with MSOM's).
///
/// The field order is the order of the bincode encoding in checkpoints and of the JSON:
/// append, never reorder. [`MsomParams`](super::msom::MsomParams) has these keys but
/// `depth`, in this order (a test in `params.rs` checks it).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GammaSomParams {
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
    /// Memory weight β of the context recursion, MSOM's merge weight (paper: 0.7).
    pub beta: f64,
    /// Context depth K (default 3, §13.16; 1 = MSOM, where it is not a key).
    pub depth: usize,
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

impl GammaSomParams {
    /// Range checks; the error names the offending key.
    pub fn validate(&self) -> Result<Lattice, ParamError> {
        let l = lattice::check_shape(self.rows, self.cols)?;
        lattice::check_schedule(self.sigma0, self.eta0, self.neighbourhood_cutoff)?;
        params::unit("alpha", self.alpha)?;
        params::unit("beta", self.beta)?;
        params::depth(self.depth)?;
        EntropyAlphaParams::validate_option(&self.entropy_alpha)?;
        Ok(l)
    }
}

/// The SOM lattice with a γ-context of depth K (K = 1: MSOM).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContextSom {
    /// Parameters it was built with (`depth` = K).
    pub params: GammaSomParams,
    /// Lattice, schedules, weights (group 0) and contexts (groups 1..=K).
    pub core: LatticeCore,
    /// Global context and its recursion.
    pub ctx: GammaContext,
    /// Entropy α controller, when enabled.
    pub entropy: Option<EntropyAlpha>,
    /// Euclidean distance of the last sample to its winner's pre-update weight.
    last_distance: Option<f64>,
    rng: ChaCha8Rng,
}

impl ContextSom {
    /// Initialised from random distinct samples; contexts start equal to the weights.
    pub fn new(params: &GammaSomParams, init: &Init) -> Result<ContextSom, ParamError> {
        let start = MapStart::from_samples(params.validate()?, init)?;
        Ok(ContextSom::build(
            params,
            start,
            init.data.n_samples() as u64,
        ))
    }

    /// With given row-major `n × dof` initial weights (tests, external reproductions).
    /// `run_len` is N, used only by the entropy window default.
    pub fn from_weights(
        params: &GammaSomParams,
        dof: usize,
        weights: &[f64],
        total_steps: u64,
        run_len: u64,
        seed: u64,
    ) -> Result<ContextSom, ParamError> {
        let start = MapStart::from_weights(params.validate()?, dof, weights, total_steps, seed)?;
        Ok(ContextSom::build(params, start, run_len))
    }

    fn build(params: &GammaSomParams, start: MapStart, run_len: u64) -> ContextSom {
        let (core, rng) = start.core(
            1 + params.depth,
            params.sigma0,
            params.eta0,
            params.neighbourhood_cutoff,
        );
        let dof = core.dof;
        let entropy = EntropyAlpha::from_setting(&params.entropy_alpha, core.n(), run_len);
        let alpha = entropy::initial_alpha(&params.entropy_alpha, params.alpha);
        let ctx = GammaContext::new(params.depth, alpha, params.beta, params.reset, dof);
        ContextSom {
            params: params.clone(),
            core,
            ctx,
            entropy,
            last_distance: None,
            rng,
        }
    }

    /// Targets of the planes for sample `x`: `x`, then `C_1..C_K`.
    fn targets(&self, x: &[f64]) -> Vec<f64> {
        let mut t = Vec::with_capacity(self.core.groups * self.core.dof);
        t.extend_from_slice(x);
        t.extend_from_slice(&self.ctx.global);
        t
    }

    fn group_weights(&self) -> Vec<f64> {
        (0..=self.ctx.depth).map(|k| self.ctx.alpha_k(k)).collect()
    }

    /// The context-aware BMU of `x` under the current global context (no update).
    pub fn bmu(&self, x: &[f64]) -> usize {
        self.core
            .bmu(&self.targets(x), &self.group_weights(), self.params.norm)
    }

    /// One step: reset at trajectory start, context BMU, capture the winner's
    /// pre-update values, update all neurons toward `(x, C)`, build the next `C`.
    pub fn step(&mut self, x: &[f64], trajectory_start: bool) {
        if trajectory_start {
            self.ctx.reset_at_trajectory_start(x);
        }
        let targets = self.targets(x);
        let gw = self.group_weights();
        let b = self.core.step(&targets, &gw, self.params.norm);
        // The planes still hold this step's pre-update state (the update is pending):
        // read the winner directly, not through `get` (which would include it).
        let w_b = self.core.raw_vector(0, b);
        let c_b: Vec<f64> = (1..self.core.groups)
            .flat_map(|g| self.core.raw_vector(g, b))
            .collect();
        self.last_distance = Some(dist2(x, &w_b).sqrt());
        self.ctx.advance(&w_b, &c_b);
        if let Some(e) = self.entropy.as_mut() {
            e.record(b, &mut self.ctx.alpha);
        }
    }

    /// Euclidean distance of the last sample to its winner's pre-update weight.
    pub fn last_distance(&self) -> Option<f64> {
        self.last_distance
    }

    /// Winner of the last step.
    pub fn last_bmu(&self) -> Option<usize> {
        self.core.last_bmu.map(|b| b as usize)
    }

    /// The planning graph: row-major weights and the 4-neighbour lattice.
    pub fn planning_graph(&self) -> Graph {
        self.core.planning_graph()
    }

    /// The random generator (kept for checkpoint resumption; drawn from only at init).
    pub fn rng(&self) -> &ChaCha8Rng {
        &self.rng
    }
}

/// γ-SOM: [`ContextSom`] with γ-SOM defaults (K = 3).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct GammaSom(pub ContextSom);

impl GammaSom {
    /// A γ-SOM initialised from random distinct samples of `init.data` (§0.5).
    pub fn new(params: &GammaSomParams, init: &Init) -> Result<GammaSom, ParamError> {
        ContextSom::new(params, init).map(GammaSom)
    }
}

impl Model for GammaSom {
    fn kind(&self) -> ModelKind {
        ModelKind::GammaSom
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

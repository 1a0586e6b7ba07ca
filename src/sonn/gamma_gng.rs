//! γ-GNG (SPEC §6; Estévez & Vergara 2013): the growth of [`super::growing::ContextGng`]
//! with a γ-context of depth K. Insertion defaults to Fritzke errors (`gng-error`); with
//! `insertion = "win-counter"` and K = 1 it runs MGNG's code path. MGNG's parameter keys
//! are γ-GNG's without `depth` and `insertion`, so both sets are declared here, once.

use super::context::ContextReset;
use super::distance::Norm;
use super::entropy::{self, EntropyAlphaParams};
use super::growing::{
    ContextGngModel, ContextInit, GrowthConfig, GrowthParams, Insertion, MergedDistance,
    SecondWinner,
};
use super::params;
use super::ModelKind;

params::params_pair! {
    /// γ-GNG parameters. `Default` is the paper run with depth K = 3 [D] and Fritzke error
    /// insertion (changed from SPEC §13.17's win counters by the study's evidence).
    pub struct GammaGngParams;
    /// MGNG parameters: γ-GNG's without `depth` (K = 1) and `insertion` (win counters).
    /// `Default` is the paper run (SPEC §5 "Paper run").
    pub struct MgngParams;

    /// Winner learning rate ε_w (weights and contexts).
    eta_bmu: f64 = 0.06,
    /// Neighbour learning rate ε_n.
    eta_n: f64 = 0.005,
    /// Insertion every λ steps.
    lambda: u64 = 20,
    /// Counter (or error) decay η per step.
    counter_decay: f64 = 0.995,
    /// δ with the insertion rule's semantics: with win counters the fraction of e_q + e_f
    /// given to a new neuron (q and f keep (1−δ)); with GNG errors the multiplier of q and f.
    delta: f64 = 0.3,
    /// Edges older than this are removed (the listing's γ).
    max_edge_age: u32 = 100,
    /// Size cap θ; absent = unlimited (the paper's 10149 MGNG neurons contradict θ = 100).
    max_nodes: Option<usize> = None,
    /// Start size n0.
    start_size: usize = 4,
    /// Weight-term norm.
    norm: Norm = Norm::EuclidCos,
    /// Total context weight α in the distance (split α_k = α(K−k+1)/Σj over K contexts).
    alpha: f64 = 0.3,
    /// Context memory β (the γ-memory; MGNG's merge weight).
    beta: f64 = 0.7,
    @wide_only {
        /// Memory depth K.
        depth: usize = 3,
    }
    /// Global contexts at trajectory starts.
    context_reset: ContextReset = ContextReset::First,
    /// Number of blocked winners #B.
    blocked: usize = 0,
    @wide_only {
        /// `gng-error` (Fritzke errors, the default since the study: docs/models-grow.md) or
        /// `win-counter` (MGNG's rule, SPEC §13.17 as written).
        insertion: Insertion = Insertion::GngError,
    }
    /// Second winner from the merged distance (`merged`, the listing) or by weight only (`weight`).
    second: SecondWinner = SecondWinner::Merged,
    /// `squared` (SPEC) or `plain` (non-squared) merged distance.
    merged_distance: MergedDistance = MergedDistance::Squared,
    /// Start neurons' contexts: `weight` (c = w) or `random` (in the data's bounding box).
    context_init: ContextInit = ContextInit::Weight,
    /// Entropy-controlled α (off by default; MGNG's "entropy" is its insertion rule).
    #[serde(with = "entropy::setting")]
    entropy_alpha: Option<EntropyAlphaParams> = None,
}

impl GrowthParams for GammaGngParams {
    const KIND: ModelKind = ModelKind::GammaGng;

    /// The shared growth configuration.
    fn growth_config(&self) -> GrowthConfig {
        GrowthConfig {
            eta_bmu: self.eta_bmu,
            eta_n: self.eta_n,
            lambda: self.lambda,
            counter_decay: self.counter_decay,
            delta: self.delta,
            max_edge_age: self.max_edge_age,
            max_nodes: self.max_nodes.unwrap_or(usize::MAX),
            start_size: self.start_size,
            norm: self.norm,
            blocked: self.blocked,
            insertion: self.insertion,
            depth: self.depth,
            alpha: self.alpha,
            beta: self.beta,
            reset: self.context_reset,
            entropy_alpha: self.entropy_alpha,
            second: self.second,
            merged: self.merged_distance,
            context_init: self.context_init,
        }
    }
}

/// A γ-GNG network.
pub type GammaGng = ContextGngModel<GammaGngParams>;

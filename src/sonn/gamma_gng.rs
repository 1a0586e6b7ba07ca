//! γ-GNG (SPEC §6; Estévez & Vergara 2013): the growth of [`super::growing::ContextGng`]
//! with a γ-context of depth K. Insertion defaults to Fritzke errors (`gng-error`); with
//! `insertion = "win-counter"` and K = 1 it runs MGNG's code path.

use serde::{Deserialize, Serialize};

use super::context::ContextReset;
use super::distance::Norm;
use super::entropy::{self, EntropyAlphaParams};
use super::growing::{
    ContextGngModel, ContextInit, GrowthConfig, GrowthParams, Insertion, MergedDistance,
    SecondWinner,
};
use super::ModelKind;

/// γ-GNG parameters. `Default` is the paper run with depth K = 3 [D] and Fritzke error
/// insertion (changed from SPEC §13.17's win counters by the study's evidence).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GammaGngParams {
    /// Winner learning rate ε_w (weights and contexts).
    pub eta_bmu: f64,
    /// Neighbour learning rate ε_n.
    pub eta_n: f64,
    /// Insertion every λ steps.
    pub lambda: u64,
    /// Counter (or error) decay η per step.
    pub counter_decay: f64,
    /// δ with the insertion rule's semantics: transferred fraction (win counter) or
    /// multiplier (GNG error).
    pub delta: f64,
    /// Edges older than this are removed.
    pub max_edge_age: u32,
    /// Size cap θ; absent = unlimited.
    pub max_nodes: Option<usize>,
    /// Start size n0.
    pub start_size: usize,
    /// Weight-term norm.
    pub norm: Norm,
    /// Total context weight α (split α_k = α(K−k+1)/Σj).
    pub alpha: f64,
    /// γ-memory β.
    pub beta: f64,
    /// Memory depth K.
    pub depth: usize,
    /// Global contexts at trajectory starts.
    pub context_reset: ContextReset,
    /// Number of blocked winners #B.
    pub blocked: usize,
    /// `gng-error` (Fritzke errors, the default since the study: docs/models-grow.md) or
    /// `win-counter` (MGNG's rule, SPEC §13.17 as written).
    pub insertion: Insertion,
    /// Second winner from the merged distance (`merged`, the listing) or by weight only (`weight`).
    pub second: SecondWinner,
    /// `squared` (SPEC) or `plain` (non-squared) merged distance.
    pub merged_distance: MergedDistance,
    /// Start neurons' contexts: `weight` (c = w) or `random` (in the data's bounding box).
    pub context_init: ContextInit,
    /// Entropy-controlled α (off by default).
    #[serde(with = "entropy::setting")]
    pub entropy_alpha: Option<EntropyAlphaParams>,
}

impl Default for GammaGngParams {
    fn default() -> Self {
        GammaGngParams {
            eta_bmu: 0.06,
            eta_n: 0.005,
            lambda: 20,
            counter_decay: 0.995,
            delta: 0.3,
            max_edge_age: 100,
            max_nodes: None,
            start_size: 4,
            norm: Norm::EuclidCos,
            alpha: 0.3,
            beta: 0.7,
            depth: 3,
            context_reset: ContextReset::First,
            blocked: 0,
            insertion: Insertion::GngError,
            entropy_alpha: None,
            second: SecondWinner::Merged,
            merged_distance: MergedDistance::Squared,
            context_init: ContextInit::Weight,
        }
    }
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

//! γ-GNG (SPEC §6; Estévez & Vergara 2013): the growth of [`super::growing::ContextGng`]
//! with a γ-context of depth K. Insertion defaults to Fritzke errors (`gng-error`); with
//! `insertion = "win-counter"` and K = 1 it runs MGNG's code path. MGNG's parameter keys
//! are γ-GNG's without `depth` and `insertion` (`MgngParams`, in `mgng.rs`).

use super::context::ContextReset;
use super::distance::Norm;
use super::entropy::{self, EntropyAlphaParams};
use super::growing::{
    ContextGngModel, ContextInit, GrowthConfig, GrowthParams, Insertion, MergedDistance,
    SecondWinner,
};
use super::ModelKind;
use serde::{Deserialize, Serialize};

/// γ-GNG parameters (preset `[params]` keys). `Default` is the paper run with depth K = 3
/// [D] and Fritzke error insertion (changed from SPEC §13.17's win counters by the study's
/// evidence): MGNG's defaults plus `depth` and `insertion` (written in `mgng.rs`, with
/// MGNG's).
///
/// The field order is the order of the bincode encoding in checkpoints and of the JSON:
/// append, never reorder. [`MgngParams`](super::mgng::MgngParams) has these keys but
/// `depth` and `insertion`, in this order (a test in `params.rs` checks it).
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
    /// δ with the insertion rule's semantics: with win counters the fraction of e_q + e_f
    /// given to a new neuron (q and f keep (1−δ)); with GNG errors the multiplier of q and f.
    pub delta: f64,
    /// Edges older than this are removed (the listing's γ).
    pub max_edge_age: u32,
    /// Size cap θ; absent = unlimited (the paper's 10149 MGNG neurons contradict θ = 100).
    pub max_nodes: Option<usize>,
    /// Start size n0.
    pub start_size: usize,
    /// Weight-term norm.
    pub norm: Norm,
    /// Total context weight α in the distance (split α_k = α(K−k+1)/Σj over K contexts).
    pub alpha: f64,
    /// Context memory β (the γ-memory; MGNG's merge weight).
    pub beta: f64,
    /// Memory depth K (not an MGNG key: 1 there).
    pub depth: usize,
    /// Global contexts at trajectory starts.
    pub context_reset: ContextReset,
    /// Number of blocked winners #B.
    pub blocked: usize,
    /// `gng-error` (Fritzke errors, the default since the study: docs/models-grow.md) or
    /// `win-counter` (MGNG's rule, SPEC §13.17 as written; not an MGNG key).
    pub insertion: Insertion,
    /// Second winner from the merged distance (`merged`, the listing) or by weight only (`weight`).
    pub second: SecondWinner,
    /// `squared` (SPEC) or `plain` (non-squared) merged distance.
    pub merged_distance: MergedDistance,
    /// Start neurons' contexts: `weight` (c = w) or `random` (in the data's bounding box).
    pub context_init: ContextInit,
    /// Entropy-controlled α (off by default; MGNG's "entropy" is its insertion rule).
    #[serde(with = "entropy::setting")]
    pub entropy_alpha: Option<EntropyAlphaParams>,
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

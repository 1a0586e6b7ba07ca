//! Merge Growing Neural Gas, MGNG (SPEC §5; Andreakis et al. 2009).
//!
//! MGNG is the depth-1 case of the shared growing context network
//! ([`super::growing::ContextGng`]): merge context `C = (1−β)w + βc`, win counters
//! with entropy-maximising insertion, `e_l = δ(e_q+e_f)`, `(1−δ)` reduction, η decay.

use serde::{Deserialize, Serialize};

use super::context::ContextReset;
use super::distance::Norm;
use super::entropy::{self, EntropyAlphaParams};
use super::growing::{
    ContextGngModel, ContextInit, GrowthConfig, GrowthParams, Insertion, MergedDistance,
    SecondWinner,
};
use super::ModelKind;

/// MGNG parameters. `Default` is the paper run (SPEC §5 "Paper run").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MgngParams {
    /// Winner learning rate ε_w (weights and context).
    pub eta_bmu: f64,
    /// Neighbour learning rate ε_n.
    pub eta_n: f64,
    /// Insertion every λ steps.
    pub lambda: u64,
    /// Win-counter decay η per step.
    pub counter_decay: f64,
    /// Fraction δ of e_q + e_f given to a new neuron; q and f keep (1−δ).
    pub delta: f64,
    /// Edges older than this are removed (the listing's γ).
    pub max_edge_age: u32,
    /// Size cap θ; absent = unlimited (the paper's 10149 neurons contradict θ = 100).
    pub max_nodes: Option<usize>,
    /// Start size n0.
    pub start_size: usize,
    /// Weight-term norm.
    pub norm: Norm,
    /// Context weight α in the distance.
    pub alpha: f64,
    /// Context memory β.
    pub beta: f64,
    /// Global context at trajectory starts.
    pub context_reset: ContextReset,
    /// Number of blocked winners #B.
    pub blocked: usize,
    /// Second winner from the merged distance (`merged`, the listing) or by weight only (`weight`).
    pub second: SecondWinner,
    /// `squared` (SPEC) or `plain` (non-squared) merged distance.
    pub merged_distance: MergedDistance,
    /// Start neurons' contexts: `weight` (c = w) or `random` (in the data's bounding box).
    pub context_init: ContextInit,
    /// Entropy-controlled α (off by default: MGNG's "entropy" is its insertion rule).
    #[serde(with = "entropy::setting")]
    pub entropy_alpha: Option<EntropyAlphaParams>,
}

impl Default for MgngParams {
    fn default() -> Self {
        MgngParams {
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
            context_reset: ContextReset::First,
            blocked: 0,
            entropy_alpha: None,
            second: SecondWinner::Merged,
            merged_distance: MergedDistance::Squared,
            context_init: ContextInit::Weight,
        }
    }
}

impl MgngParams {
    /// The literature defaults (Tambos / Andreakis experiments), θ kept unlimited.
    pub fn literature() -> Self {
        MgngParams {
            eta_bmu: 0.05,
            eta_n: 0.0006,
            lambda: 600,
            counter_decay: 0.9995,
            delta: 0.5,
            max_edge_age: 88,
            alpha: 0.5,
            beta: 0.75,
            norm: Norm::Euclid,
            ..Default::default()
        }
    }
}

impl GrowthParams for MgngParams {
    const KIND: ModelKind = ModelKind::Mgng;

    /// The shared growth configuration: depth 1, win counters.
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
            insertion: Insertion::WinCounter,
            depth: 1,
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

/// An MGNG network.
pub type Mgng = ContextGngModel<MgngParams>;

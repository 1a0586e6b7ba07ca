//! Merge Growing Neural Gas, MGNG (SPEC §5; Andreakis et al. 2009).
//!
//! MGNG is the depth-1 case of the shared growing context network
//! ([`super::growing::ContextGng`]): merge context `C = (1−β)w + βc`, win counters
//! with entropy-maximising insertion, `e_l = δ(e_q+e_f)`, `(1−δ)` reduction, η decay.

use serde::{Deserialize, Serialize};

use super::context::ContextReset;
use super::distance::Norm;
use super::entropy::{self, EntropyAlphaParams};
use super::gamma_gng::GammaGngParams;
use super::growing::{
    ContextGngModel, ContextInit, GrowthConfig, GrowthParams, Insertion, MergedDistance,
    SecondWinner,
};
use super::ModelKind;

/// MGNG parameters (preset `[params]` keys): [`GammaGngParams`]' keys, in their order,
/// without `depth` (MGNG is K = 1) and `insertion` (win counters); each key is documented
/// there. `Default` is the paper run (SPEC §5 "Paper run"). The field order is the order
/// of the bincode encoding in checkpoints: append, never reorder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MgngParams {
    pub eta_bmu: f64,
    pub eta_n: f64,
    pub lambda: u64,
    pub counter_decay: f64,
    pub delta: f64,
    pub max_edge_age: u32,
    pub max_nodes: Option<usize>,
    pub start_size: usize,
    pub norm: Norm,
    pub alpha: f64,
    pub beta: f64,
    pub context_reset: ContextReset,
    pub blocked: usize,
    pub second: SecondWinner,
    pub merged_distance: MergedDistance,
    pub context_init: ContextInit,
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
            second: SecondWinner::Merged,
            merged_distance: MergedDistance::Squared,
            context_init: ContextInit::Weight,
            entropy_alpha: None,
        }
    }
}

/// γ-GNG's defaults: MGNG's, K = 3 and Fritzke error insertion (here, so that the
/// values are written once and `gamma_gng.rs` does not depend on this file).
impl Default for GammaGngParams {
    fn default() -> Self {
        MgngParams::default().widen(3, Insertion::GngError)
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

    /// The γ-GNG parameters with these keys and the two γ-GNG has beside them.
    pub fn widen(&self, depth: usize, insertion: Insertion) -> GammaGngParams {
        // Alphabetical, so that a key left out stands out.
        GammaGngParams {
            alpha: self.alpha,
            beta: self.beta,
            blocked: self.blocked,
            context_init: self.context_init,
            context_reset: self.context_reset,
            counter_decay: self.counter_decay,
            delta: self.delta,
            depth,
            entropy_alpha: self.entropy_alpha,
            eta_bmu: self.eta_bmu,
            eta_n: self.eta_n,
            insertion,
            lambda: self.lambda,
            max_edge_age: self.max_edge_age,
            max_nodes: self.max_nodes,
            merged_distance: self.merged_distance,
            norm: self.norm,
            second: self.second,
            start_size: self.start_size,
        }
    }
}

impl GrowthParams for MgngParams {
    const KIND: ModelKind = ModelKind::Mgng;

    /// The shared growth configuration: γ-GNG's with depth 1 and win counters.
    fn growth_config(&self) -> GrowthConfig {
        self.widen(1, Insertion::WinCounter).growth_config()
    }
}

/// An MGNG network.
pub type Mgng = ContextGngModel<MgngParams>;

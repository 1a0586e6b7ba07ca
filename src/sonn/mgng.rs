//! Merge Growing Neural Gas, MGNG (SPEC §5; Andreakis et al. 2009).
//!
//! MGNG is the depth-1 case of the shared growing context network
//! ([`super::growing::ContextGng`]): merge context `C = (1−β)w + βc`, win counters
//! with entropy-maximising insertion, `e_l = δ(e_q+e_f)`, `(1−δ)` reduction, η decay.

use super::distance::Norm;
use super::gamma_gng::GammaGngParams;
use super::growing::{ContextGngModel, GrowthConfig, GrowthParams, Insertion};
use super::ModelKind;

pub use super::gamma_gng::MgngParams;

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

    /// The shared growth configuration: γ-GNG's with depth 1 and win counters.
    fn growth_config(&self) -> GrowthConfig {
        self.widen(GammaGngParams {
            depth: 1,
            insertion: Insertion::WinCounter,
            ..GammaGngParams::default()
        })
        .growth_config()
    }
}

/// An MGNG network.
pub type Mgng = ContextGngModel<MgngParams>;

//! Configuration of the growing context network: the settings MGNG and γ-GNG
//! parameters are translated into, their options and their range checks.

use serde::{Deserialize, Serialize};

use super::super::context::ContextReset;
use super::super::distance::Norm;
use super::super::entropy::EntropyAlphaParams;
use super::super::params::{self, ParamError};
use super::insertion::Split;

/// How the insertion point is chosen and the counters are updated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Insertion {
    /// MGNG (§5): `e_r += 1`; `e_l = δ(e_q+e_f)`, `e_q, e_f ← (1−δ)·e`.
    #[default]
    WinCounter,
    /// Fritzke (§4, γ-GNG option `GngErrorInsertion`): `e_r += d_r(t)` (the context
    /// distance); `e_q, e_f ← δ·e`, then `e_l = e_q`.
    GngError,
}

/// How the second winner s is chosen (SPEC §5 line 6 reads it off the merged distance).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SecondWinner {
    /// The second smallest merged (context) distance, as the listing.
    #[default]
    Merged,
    /// The nearest weight other than r (plain Euclidean), as in GNG.
    Weight,
}

/// The form of the merged distance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MergedDistance {
    /// `α_0·Dw² + Σ α_k‖C_k − c^k‖²` (SPEC §5/§6).
    #[default]
    Squared,
    /// `α_0·Dw + Σ α_k‖C_k − c^k‖` (the non-squared reading).
    Plain,
}

/// The contexts of the start neurons.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContextInit {
    /// `c = w` (SPEC §0.3).
    #[default]
    Weight,
    /// Uniform in the data's per-joint bounding box (Tambos' random contexts).
    Random,
}

/// Everything a [`super::ContextGng`] needs besides the data (built from MGNG or γ-GNG
/// params).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GrowthConfig {
    /// Winner learning rate ε_w.
    pub eta_bmu: f64,
    /// Neighbour learning rate ε_n.
    pub eta_n: f64,
    /// Insertion interval λ.
    pub lambda: u64,
    /// Counter decay η.
    pub counter_decay: f64,
    /// Counter transfer δ (win counter) or multiplier (GNG error).
    pub delta: f64,
    /// Maximum edge age.
    pub max_edge_age: u32,
    /// Network size cap θ (`usize::MAX` = none).
    pub max_nodes: usize,
    /// Start size n0.
    pub start_size: usize,
    /// Weight-term norm.
    pub norm: Norm,
    /// Blocked winners #B.
    pub blocked: usize,
    /// Insertion rule.
    pub insertion: Insertion,
    /// Context depth K.
    pub depth: usize,
    /// Context weight α.
    pub alpha: f64,
    /// Context memory β.
    pub beta: f64,
    /// Context reset at trajectory starts.
    pub reset: ContextReset,
    /// Optional entropy control of α.
    pub entropy_alpha: Option<EntropyAlphaParams>,
    /// How the second winner is chosen.
    #[serde(default)]
    pub second: SecondWinner,
    /// Squared (default) or plain merged distance.
    #[serde(default)]
    pub merged: MergedDistance,
    /// Start neurons' contexts.
    #[serde(default)]
    pub context_init: ContextInit,
}

impl GrowthConfig {
    /// Checks every value; the error names the preset key.
    pub fn validate(&self) -> Result<(), ParamError> {
        params::growth(
            self.eta_bmu,
            self.eta_n,
            self.lambda,
            ("counter_decay", self.counter_decay),
            self.delta,
        )?;
        params::check(
            "start_size",
            self.start_size,
            self.start_size >= 2,
            "an integer >= 2 (BMU and second BMU)",
        )?;
        params::max_nodes(self.cap(), self.start_size)?;
        params::check(
            "blocked",
            self.blocked,
            self.blocked < self.start_size,
            "an integer < start_size, so that an unblocked winner exists",
        )?;
        params::depth(self.depth)?;
        params::unit("alpha", self.alpha)?;
        params::unit("beta", self.beta)?;
        EntropyAlphaParams::validate_option(&self.entropy_alpha)
    }

    /// The size cap θ as the preset writes it (`None`: no cap).
    pub fn cap(&self) -> Option<usize> {
        Some(self.max_nodes).filter(|&m| m != usize::MAX)
    }

    /// How insertion splits the counters or errors.
    pub fn split(&self) -> Split {
        match self.insertion {
            Insertion::WinCounter => Split::Transfer,
            Insertion::GngError => Split::Fritzke,
        }
    }
}

//! The self-organizing networks, one file per model (SPEC §1–9), and the
//! shared parts: distances and BMU blocking (§0.2), the [`Model`] interface.

pub mod context;
pub mod distance;

use crate::graph::Graph;

/// The nine model types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// Kohonen SOM (§1).
    Som,
    /// Neural Gas (§2).
    Ng,
    /// Merge Neural Gas (§3).
    Mng,
    /// Merge SOM (§8).
    Msom,
    /// γ-SOM (§9).
    GammaSom,
    /// Growing Neural Gas (§4).
    Gng,
    /// Merge Growing Neural Gas (§5).
    Mgng,
    /// γ-GNG (§6).
    GammaGng,
    /// Segment Growing Neural Gas (§7).
    Sgng,
}

impl ModelKind {
    /// Every kind, in the order the CLI lists them.
    pub const ALL: [ModelKind; 9] = [
        ModelKind::Som,
        ModelKind::Ng,
        ModelKind::Mng,
        ModelKind::Msom,
        ModelKind::GammaSom,
        ModelKind::Gng,
        ModelKind::Mgng,
        ModelKind::GammaGng,
        ModelKind::Sgng,
    ];

    /// The CLI / file name of the kind (`gamma-gng`, ...).
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Som => "som",
            ModelKind::Ng => "ng",
            ModelKind::Mng => "mng",
            ModelKind::Msom => "msom",
            ModelKind::GammaSom => "gamma-som",
            ModelKind::Gng => "gng",
            ModelKind::Mgng => "mgng",
            ModelKind::GammaGng => "gamma-gng",
            ModelKind::Sgng => "sgng",
        }
    }
}

impl std::fmt::Display for ModelKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ModelKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        ModelKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = ModelKind::ALL.iter().map(|k| k.name()).collect();
                format!("unknown model '{s}': choose one of {}", names.join(", "))
            })
    }
}

/// What every network offers the trainer, metrics and planner.
///
/// The trainer presents samples one at a time in data-set order (SPEC §0.1);
/// `trajectory_start` is true for the first sample of each trajectory, where
/// context models reset their global context (§0.3) and SGNG restarts its portion.
pub trait Model {
    /// Which of the nine models this is.
    fn kind(&self) -> ModelKind;
    /// One adaptation step with sample `x` (`dof` values, radians).
    fn present(&mut self, x: &[f64], trajectory_start: bool);
    /// Current number of neurons.
    fn n_neurons(&self) -> usize;
    /// Current number of undirected edges of the planning graph.
    fn n_edges(&self) -> usize;
    /// The planning graph: neuron weights and undirected edges (for SGNG, §7's graph).
    fn graph(&self) -> Graph;
    /// Global 1-based step counter `t` of the last presented sample (0 before training).
    fn steps(&self) -> u64;
}

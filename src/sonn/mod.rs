//! The self-organizing networks, one file per model (SPEC §1–9), and the
//! shared parts: distances (§0.2), temporal context (§0.3), entropy-controlled α
//! (§3), parameter checks, the growing models' machinery, the [`Model`] interface.

pub mod checkpoint;
pub mod context;
pub mod distance;
pub mod entropy;
pub mod gamma_gng;
pub mod gamma_som;
pub mod gng;
pub mod growing;
pub mod lattice;
pub mod mgng;
pub mod mng;
pub mod msom;
pub mod ng;
pub mod params;
pub mod preset;
pub mod sgng;
pub mod som;
pub mod trainer;

use crate::graph::Graph;

pub use entropy::{EntropyAlpha, EntropyAlphaParams};
pub use params::ParamError;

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
/// A kind implements `kind`, `present` and `core`; the rest is answered by its
/// [`ModelCore`] unless the kind overrides it.
pub trait Model {
    /// Which of the nine models this is.
    fn kind(&self) -> ModelKind;
    /// One adaptation step with sample `x` (`dof` values, radians).
    fn present(&mut self, x: &[f64], trajectory_start: bool);
    /// The shared state that answers the counting and graph questions below.
    fn core(&self) -> &dyn ModelCore;
    /// Current number of neurons.
    fn n_neurons(&self) -> usize {
        self.core().n_neurons()
    }
    /// Current number of undirected edges of the planning graph.
    fn n_edges(&self) -> usize {
        self.core().n_edges()
    }
    /// The planning graph: neuron weights and undirected edges (for SGNG, §7's graph).
    fn graph(&self) -> Graph {
        self.core().graph()
    }
    /// Global 1-based step counter `t` of the last presented sample (0 before training).
    fn steps(&self) -> u64 {
        self.core().steps()
    }
    /// Joints per neuron.
    fn dof(&self) -> usize {
        self.core().dof()
    }
    /// Euclidean distance of the last sample to its winner's (pre-update) weight, if known;
    /// the trainer averages it into the progress bar's running QE estimate.
    fn last_bmu_distance(&self) -> Option<f64> {
        self.core().last_bmu_distance()
    }
    /// Neurons removed during training so far (growing models; 0 otherwise).
    fn deleted_neurons(&self) -> u64 {
        self.core().deleted_neurons()
    }
    /// Why this model has no planning graph by design (e.g. NG/MNG without CHL edges),
    /// so that a planner can say why there is no path; `None` for models with edges.
    fn no_edges_reason(&self) -> Option<&'static str> {
        self.core().no_edges_reason()
    }
}

/// What a model needs to initialise itself (SPEC §0.5).
///
/// Every model file offers `Model::new(params: &XParams, init: &Init) -> Result<Self, ParamError>`,
/// where `XParams` is its serde parameter struct (`deny_unknown_fields`, `Default` = the
/// paper's values). The model owns a `rand_chacha::ChaCha8Rng` seeded from `init.seed`, kept
/// in its state so that a checkpoint resumes the same random sequence.
#[derive(Debug, Clone, Copy)]
pub struct Init<'a> {
    /// The training data (initial weights are drawn from its samples).
    pub data: &'a crate::data::Dataset,
    /// Total adaptation steps `T = R·N` (schedules of SOM/NG-type models depend on it).
    pub total_steps: u64,
    /// Seed of the model's random generator.
    pub seed: u64,
}

/// The part of [`Model`] that a shared implementation answers for the kinds built on
/// it (`Net` for GNG, MGNG and γ-GNG, `LatticeCore` for SOM, MSOM and γ-SOM, `GasCore`
/// for NG and MNG; SGNG answers for itself); [`Model::core`] returns it.
pub trait ModelCore {
    /// Current number of neurons.
    fn n_neurons(&self) -> usize;
    /// Current number of undirected edges of the planning graph.
    fn n_edges(&self) -> usize;
    /// The planning graph.
    fn graph(&self) -> Graph;
    /// Global 1-based step counter `t`.
    fn steps(&self) -> u64;
    /// Joints per neuron.
    fn dof(&self) -> usize;
    /// See [`Model::last_bmu_distance`].
    fn last_bmu_distance(&self) -> Option<f64> {
        None
    }
    /// See [`Model::deleted_neurons`].
    fn deleted_neurons(&self) -> u64 {
        0
    }
    /// See [`Model::no_edges_reason`].
    fn no_edges_reason(&self) -> Option<&'static str> {
        None
    }
}

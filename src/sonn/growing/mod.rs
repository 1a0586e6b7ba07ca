//! The growing models' machinery, one concern per file:
//!
//! * [`edges`]: undirected edges with ages (GNG, MGNG, γ-GNG, SGNG's topological links)
//!   and directed arcs (SGNG's temporal links);
//! * [`neurons`]: the structure-of-arrays neuron store and its exact distances;
//! * [`net`]: neurons, edges and counters together, kept consistent on removal;
//! * [`winners`]: the one two-best loop, BMU blocking and the exact pruned winner search
//!   that GNG, MGNG/γ-GNG and SGNG share;
//! * [`insertion`]: where a new unit goes, the error split, the rewiring;
//! * [`config`]: the growth settings of MGNG and γ-GNG and their checks;
//! * [`model`]: the MGNG/γ-GNG step ([`ContextGng`]);
//! * [`kind`]: a model built on it from its parameter set ([`ContextGngModel`]).
//!
//! MGNG is [`ContextGng`] with depth K = 1 and win-counter insertion; γ-GNG is the
//! same code with K ≥ 1. Keeping one implementation is what makes "γ-GNG with
//! K = 1 ≡ MGNG" hold step by step.
//!
//! Neuron removal is order-preserving (later indices shift down by one), so the
//! "ties → lowest index" rule keeps meaning "the oldest neuron" after deletions.

pub mod config;
pub mod edges;
pub mod insertion;
pub mod kind;
pub mod model;
pub mod net;
pub mod neurons;
pub mod winners;

pub use config::{ContextInit, GrowthConfig, Insertion, MergedDistance, SecondWinner};
pub use edges::{Arcs, Edges};
pub use insertion::argmax;
pub use kind::{ContextGngModel, GrowthParams};
pub use model::ContextGng;
pub use net::Net;
pub use neurons::{inv_norm, DistanceQuery, Neurons};
pub use winners::two_best;

//! Quality measures (SPEC §10): quantization error, topographic error, C-measure,
//! components, and path measures of the wavefront planner; [`evaluate`] computes all
//! of them for one graph (what `eval` and `study` report).
//!
//! All of them take the planning [`Graph`] (weights + edges), so every model is
//! measured the same way. Nearest-neuron searches use [`Nearest`], exact (the
//! brute force's answers, ties at the lowest index) over a copy of the weights
//! sorted along their widest axis, which a query scans only near its own place.

mod evaluate;
mod paths;
mod quality;
mod sequence;

pub use evaluate::{evaluate, evaluate_model, EvalOptions, Evaluation, ReductionSummary};
pub use paths::{median, path_metrics, PathMetrics, PathPlanner, PathStats, Query};
pub use quality::{
    c_measure, components, quantization_error, topographic_error, CmReport, Nearest,
};
pub use sequence::{sequence_preservation, shortest_length, SequenceStats, FAR_HOPS};

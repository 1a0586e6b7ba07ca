//! Quality measures (SPEC §10): quantization error, topographic error, C-measure,
//! components, and path measures of the wavefront planner.
//!
//! All of them take the planning [`Graph`] (weights + edges), so every model is
//! measured the same way. Nearest-neuron searches use [`Nearest`], an exact brute
//! force over a structure-of-arrays copy of the weights (ties: lowest index).

mod paths;
mod quality;

pub use paths::{path_metrics, PathMetrics, PathStats, Query};
pub use quality::{
    c_measure, components, quantization_error, topographic_error, CmReport, Nearest,
};

//! One evaluation of a planning graph on a data set: everything `sonnplan eval` prints
//! about the graph, computed in one place so that `eval` and `study` report the same
//! numbers from the same code.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{c_measure, components, path_metrics, quantization_error, topographic_error};
use super::{sequence_preservation, PathStats, Query, SequenceStats};
use crate::data::Dataset;
use crate::graph::Graph;
use crate::plan::reduction::{reduce, DEFAULT_THRESHOLD};
use crate::plan::IndexedGraph;
use crate::sonn::{Model, ModelKind};

/// How to evaluate (the defaults are `eval`'s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EvalOptions {
    /// Start/goal queries (first sample of one trajectory → last of another).
    pub queries: usize,
    /// Seed of the query set.
    pub query_seed: u64,
    /// Snap distance for start/goal (radians; the service's by default).
    pub max_snap: f64,
    /// Compute the C-measure (one BFS per neuron, the costly part), before and after reduction.
    pub cm: bool,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            queries: 200,
            query_seed: 7,
            max_snap: crate::plan::planner::SNAP_DISTANCE as f64,
            cm: true,
        }
    }
}

/// What the connection reduction (SPEC §11, 10° Chebyshev) did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReductionSummary {
    /// The threshold in degrees.
    pub threshold_deg: f64,
    /// Edges longer than the threshold before the reduction.
    pub candidates: usize,
    /// Edges removed.
    pub removed: usize,
    /// Long edges that remain.
    pub remaining_long: usize,
    /// Whether every remaining long edge is a bridge.
    pub remaining_are_bridges: bool,
}

/// Quality and path measures of one graph (SPEC §10–§12).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Neurons.
    pub neurons: usize,
    /// Edges before the reduction.
    pub edges: usize,
    /// Edges after the reduction; `None` for the SOM family, whose lattice
    /// SPEC §11 does not reduce (see [`evaluate_model`]).
    pub edges_reduced: Option<usize>,
    /// What the reduction did.
    pub reduction: ReductionSummary,
    /// Quantization error on the data as given (not interpolated).
    pub qe: f64,
    /// Topographic error.
    pub te: f64,
    /// C-measure of the unreduced graph (`None` without `cm`).
    pub cm: Option<f64>,
    /// C-measure of the reduced graph.
    pub cm_reduced: Option<f64>,
    /// Connected components of the unreduced graph.
    pub components: usize,
    /// Ordered neuron pairs in different components (unreduced; `None` without `cm`).
    pub unreachable_pairs: Option<u64>,
    /// Path measures on the reduced graph, as the service plans them.
    pub paths: PathStats,
    /// Path measures on the unreduced graph, as the service plans them.
    pub paths_unreduced: PathStats,
    /// Path preservation along the training trajectories (unreduced graph).
    pub sequence: SequenceStats,
    /// Wall time of this evaluation (s).
    pub seconds: f64,
}

/// Evaluates `model`'s planning graph on `data`, reporting no reduced edge
/// count for the SOM family (SOM, MSOM, γ-SOM): SPEC §11 reduces the grown and
/// ranked networks only, and the paper leaves those cells empty for SOMs.
pub fn evaluate_model(model: &dyn Model, data: &Dataset, opts: &EvalOptions) -> Evaluation {
    let mut e = evaluate(&model.graph(), data, opts);
    if matches!(
        model.kind(),
        ModelKind::Som | ModelKind::Msom | ModelKind::GammaSom
    ) {
        e.edges_reduced = None;
    }
    e
}

/// Evaluates graph `g` on `data`.
pub fn evaluate(g: &Graph, data: &Dataset, opts: &EvalOptions) -> Evaluation {
    let t0 = Instant::now();
    let (red, rep) = reduce(g, DEFAULT_THRESHOLD);
    let qe = quantization_error(g, data);
    let te = topographic_error(g, data);
    let cm = opts.cm.then(|| c_measure(g));
    let cm_red = opts.cm.then(|| c_measure(&red));
    let queries = Query::from_trajectories(data, opts.queries, opts.query_seed);
    let ig_red = IndexedGraph::new(red.clone());
    let ig = IndexedGraph::new(g.clone());
    let paths = path_metrics(&ig_red, &queries, opts.max_snap);
    let paths_unreduced = path_metrics(&ig, &queries, opts.max_snap);
    Evaluation {
        neurons: g.n_neurons(),
        edges: g.n_edges(),
        edges_reduced: Some(red.n_edges()),
        reduction: ReductionSummary {
            threshold_deg: DEFAULT_THRESHOLD.to_degrees(),
            candidates: rep.candidates,
            removed: rep.removed,
            remaining_long: rep.remaining_long.len(),
            remaining_are_bridges: rep.remaining_are_bridges,
        },
        qe,
        te,
        cm: cm.map(|c| c.cm),
        cm_reduced: cm_red.map(|c| c.cm),
        components: components(&g.csr()).1,
        unreachable_pairs: cm.map(|c| c.unreachable_pairs),
        paths,
        paths_unreduced,
        sequence: sequence_preservation(g, data),
        seconds: t0.elapsed().as_secs_f64(),
    }
}

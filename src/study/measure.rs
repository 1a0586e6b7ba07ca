//! The measures the verdicts rest on beyond `metrics::evaluate`: clustering along the
//! training sequence (H1), QE on held-out dense samples (H1), and the path of every
//! query on the unreduced and the reduced graph (H3: statistics over the queries both
//! model families solve).

use rayon::prelude::*;
use serde::Serialize;

use crate::data::Dataset;
use crate::graph::Graph;
use crate::metrics::{quantization_error, Nearest, PathMetrics, PathPlanner, Query};
use crate::plan::reduction::{reduce, DEFAULT_THRESHOLD};
use crate::plan::IndexedGraph;
use crate::sonn::distance::{chebyshev, dist2};

/// What a verdict row measures besides its [`crate::metrics::Evaluation`].
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct VerdictMeasures {
    /// Mean length of a run of consecutive training inputs (the sequence as presented,
    /// i.e. interpolated as the row trains) with the same BMU in the trained network:
    /// the "same BMU chosen for many iterations" of H1.
    pub bmu_run_mean: f64,
    /// Distinct BMUs along a training trajectory per radian of its length (mean over
    /// trajectories): how many neurons cover a stretch of the input.
    pub neurons_per_rad: f64,
    /// QE on held-out samples (trajectories generated with another seed, interpolated
    /// twice: denser than any training set); `NaN` without a held-out set.
    pub heldout_dense_qe: f64,
    /// Per query: the path on the unreduced graph (`None`: no path).
    pub paths_unreduced: Vec<Option<PathMetrics>>,
    /// Per query: the path on the reduced graph (empty for the SOM family).
    pub paths_reduced: Vec<Option<PathMetrics>>,
}

/// `(mean run length of equal BMUs, distinct BMUs per radian)` along the trajectories of
/// `seq` in `g`.
pub fn bmu_runs(g: &Graph, seq: &Dataset) -> (f64, f64) {
    if g.n_neurons() == 0 || seq.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let nn = Nearest::new(g);
    let dof = seq.dof();
    // Per trajectory: (inputs, runs, distinct BMUs, length in rad).
    let per: Vec<(usize, usize, usize, f64)> = (0..seq.n_trajectories())
        .into_par_iter()
        .map(|t| {
            let pts: Vec<&[f64]> = seq.trajectory(t).chunks_exact(dof).collect();
            let bmus: Vec<usize> = pts.iter().map(|x| nn.nearest2(x).0).collect();
            let runs = 1 + bmus.windows(2).filter(|w| w[0] != w[1]).count();
            let mut distinct = bmus.clone();
            distinct.sort_unstable();
            distinct.dedup();
            let len: f64 = pts.windows(2).map(|w| dist2(w[0], w[1]).sqrt()).sum();
            (bmus.len(), runs, distinct.len(), len)
        })
        .collect();
    let inputs: usize = per.iter().map(|p| p.0).sum();
    let runs: usize = per.iter().map(|p| p.1).sum();
    let dense: Vec<f64> = per
        .iter()
        .filter(|p| p.3 > 0.0)
        .map(|p| p.2 as f64 / p.3)
        .collect();
    (
        inputs as f64 / runs.max(1) as f64,
        dense.iter().sum::<f64>() / dense.len().max(1) as f64,
    )
}

/// Median Chebyshev edge length of `g` (rad; NaN without edges).
pub fn edge_median(g: &Graph) -> f64 {
    let mut v: Vec<f64> = g
        .edges()
        .iter()
        .map(|&[a, b]| chebyshev(g.weight(a as usize), g.weight(b as usize)))
        .collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The path of every query on `g` (the service's planner, as `metrics` plans them).
pub fn per_query(g: &IndexedGraph, queries: &[Query], snap: f64) -> Vec<Option<PathMetrics>> {
    let Ok(mut p) = PathPlanner::new(g, snap) else {
        return vec![None; queries.len()];
    };
    queries
        .iter()
        .map(|q| p.plan(q).ok().map(|path| PathMetrics::of(g, path)))
        .collect()
}

/// All verdict measures of graph `g`, trained on the sequence `seq`, on the study's
/// `data` (the query source) and the `heldout` samples; the reduced graph's paths only
/// when `reduced` (the SOM lattices are not reduced: empty).
#[allow(clippy::too_many_arguments)]
pub fn measure(
    g: &Graph,
    reduced: bool,
    seq: &Dataset,
    data: &Dataset,
    heldout: Option<&Dataset>,
    queries: usize,
    query_seed: u64,
    snap: f64,
) -> VerdictMeasures {
    let (bmu_run_mean, neurons_per_rad) = bmu_runs(g, seq);
    let q = Query::from_trajectories(data, queries, query_seed);
    VerdictMeasures {
        bmu_run_mean,
        neurons_per_rad,
        heldout_dense_qe: heldout.map_or(f64::NAN, |h| quantization_error(g, h)),
        paths_unreduced: per_query(&IndexedGraph::new(g.clone()), &q, snap),
        paths_reduced: if reduced {
            per_query(&IndexedGraph::new(reduce(g, DEFAULT_THRESHOLD).0), &q, snap)
        } else {
            Vec::new()
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_count_equal_neighbours() {
        // Two neurons at 0 and 1 (1 joint); inputs 0, 0.1, 0.2, 0.9, 1.0 → BMUs 0 0 0 1 1:
        // 5 inputs in 2 runs, 2 distinct BMUs over a length of 1.0 rad.
        let g = Graph::new(1, vec![0.0, 1.0], vec![[0, 1]]).unwrap();
        let mut d = Dataset::new(1);
        d.push_trajectory(&[0.0, 0.1, 0.2, 0.9, 1.0]).unwrap();
        let (run, per_rad) = bmu_runs(&g, &d);
        assert!((run - 2.5).abs() < 1e-12, "{run}");
        assert!((per_rad - 2.0).abs() < 1e-12, "{per_rad}");
    }
}

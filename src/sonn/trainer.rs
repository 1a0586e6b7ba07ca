//! The trainer shared by all models (SPEC §0.1): trajectories in file order, samples
//! in order inside each, `#R` runs, one global step counter that is never reset.
//!
//! Resuming needs no trainer state of its own: the model's step counter `t` says
//! where training stopped (run `t / N`, sample `t mod N`), so a checkpointed model
//! continues with exactly the sample it would have seen next.

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::Model;
use crate::data::Dataset;

/// How a model is trained (preset `[train]`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// `#R`: passes over all trajectories.
    pub runs: u32,
    /// Interpolation passes (the paper's "2x" = 2): each pass inserts midpoints.
    pub interpolate: u32,
    /// Seed of the model's random generator.
    pub seed: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            runs: 1,
            interpolate: 0,
            seed: 1,
        }
    }
}

/// Options of one training call.
#[derive(Debug, Clone, Copy, Default)]
pub struct TrainOptions {
    /// Stop when the global step counter reaches this value (for checkpoints / tests).
    pub stop_at: Option<u64>,
    /// Show a progress bar on stderr (hidden automatically without a terminal).
    pub progress: bool,
}

/// What a training call did.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainReport {
    /// Samples per run `N` (after interpolation).
    pub samples_per_run: usize,
    /// Steps performed by this call.
    pub steps_done: u64,
    /// Global step counter at the end.
    pub steps_total: u64,
    /// Whether all `R·N` steps are done.
    pub finished: bool,
    /// Neurons at the end.
    pub neurons: usize,
    /// Edges at the end.
    pub edges: usize,
    /// Mean Euclidean BMU distance over the last run's samples seen (progress estimate, not QE).
    pub qe_estimate: Option<f64>,
    /// Wall time.
    pub elapsed: Duration,
}

/// Why training could not run.
#[derive(Debug, Error, PartialEq)]
pub enum TrainError {
    /// No samples.
    #[error("the data set is empty: give at least one trajectory")]
    EmptyData,
    /// The data's joint count differs from the model's.
    #[error("the data has {found} joints per sample, the model has {expected}")]
    Dof {
        /// Model dof.
        expected: usize,
        /// Data dof.
        found: usize,
    },
    /// `runs` is 0.
    #[error("runs = 0: train at least one run")]
    NoRuns,
}

/// Midpoint interpolation (the foundation's, re-exported for trainer users).
pub use crate::data::interpolate;

/// Trains `model` on `data` (already interpolated) for `runs` runs, resuming at
/// `model.steps()`; stops early at `opts.stop_at`.
pub fn train(
    model: &mut dyn Model,
    data: &Dataset,
    runs: u32,
    opts: &TrainOptions,
) -> Result<TrainReport, TrainError> {
    if data.is_empty() {
        return Err(TrainError::EmptyData);
    }
    if runs == 0 {
        return Err(TrainError::NoRuns);
    }
    if data.dof() != model.dof() {
        return Err(TrainError::Dof {
            expected: model.dof(),
            found: data.dof(),
        });
    }
    let n = data.n_samples();
    let total = runs as u64 * n as u64;
    let end = opts.stop_at.map_or(total, |s| s.min(total));
    let start = model.steps();
    let mut is_start = Vec::with_capacity(n);
    is_start.extend(data.iter().map(|s| s.is_trajectory_start()));
    let dof = data.dof();
    let flat = data.flat();
    let bar = opts
        .progress
        .then(|| crate::progress::bar(end.saturating_sub(start), "train"));
    let began = Instant::now();
    // Running mean of the BMU distance over a window of about one run.
    let window = (n as f64).min(20_000.0);
    let mut qe: Option<f64> = None;
    let mut t = start;
    while t < end {
        let k = (t % n as u64) as usize;
        model.present(&flat[k * dof..(k + 1) * dof], is_start[k]);
        t += 1;
        if let Some(d) = model.last_bmu_distance() {
            qe = Some(match qe {
                None => d,
                Some(q) => q + (d - q) / window,
            });
        }
        if let Some(b) = &bar {
            if t.is_multiple_of(1024) || t == end {
                b.set_position(t - start);
                b.set_message(format!(
                    "run {}/{runs} neurons {} edges {} QE estimate {:.4} rad",
                    (t - 1) / n as u64 + 1,
                    model.n_neurons(),
                    model.n_edges(),
                    qe.unwrap_or(f64::NAN)
                ));
            }
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(TrainReport {
        samples_per_run: n,
        steps_done: t - start,
        steps_total: t,
        finished: t >= total,
        neurons: model.n_neurons(),
        edges: model.n_edges(),
        qe_estimate: qe,
        elapsed: began.elapsed(),
    })
}

//! Wavefront planning (SPEC §12) on any [`GraphView`], allocation-free per request.
//!
//! 1. Start and goal snap to their nearest neurons `b_s`, `b_g` (Euclidean, no context).
//! 2. BFS from `b_g` labels hop distances, neighbours visited in ascending index order.
//! 3. Descent from `b_s` to a neighbour with label − 1; ties: smallest Euclidean step,
//!    then smallest index.
//!
//! The BFS stops as soon as `b_s` gets its label. That returns exactly the spec's
//! path: when `b_s` is discovered at level L, every neuron of level < L is already
//! labelled (BFS finishes a level before the next one is discovered), and the
//! descent only ever looks at labels < L. Neurons left unlabelled have true level ≥ L
//! and could never be chosen.
//!
//! Labels are validated by a per-request stamp, so nothing is cleared between
//! requests: the cost is proportional to the part of the graph the wave covers.

use thiserror::Error;

use super::search::{self, Exclusion, Scratch};
use super::GraphView;

/// Snap limit used when none is configured: 20° (twice the reduction threshold),
/// in radians. A query farther than this from every neuron lies outside the learned
/// space; planning from there would start with an unchecked jump.
pub const DEFAULT_MAX_SNAP: f64 = std::f64::consts::PI / 9.0;

/// Why no path was returned.
#[derive(Debug, Clone, Copy, Error, PartialEq)]
pub enum PlanError {
    /// The graph has no neurons.
    #[error("the graph has no neurons")]
    EmptyGraph,
    /// A query vector has the wrong length.
    #[error("query has {found} joints, the graph has {expected}")]
    Dof {
        /// Graph dof.
        expected: usize,
        /// Query length.
        found: usize,
    },
    /// The start is farther than the snap limit from every neuron.
    #[error(
        "start is {distance:.4} rad from the nearest neuron, more than the limit {limit:.4} rad"
    )]
    StartTooFar {
        /// Distance to the nearest neuron.
        distance: f64,
        /// The limit.
        limit: f64,
    },
    /// The goal is farther than the snap limit from every neuron.
    #[error(
        "goal is {distance:.4} rad from the nearest neuron, more than the limit {limit:.4} rad"
    )]
    GoalTooFar {
        /// Distance to the nearest neuron.
        distance: f64,
        /// The limit.
        limit: f64,
    },
    /// Start and goal neurons are in different components (with the exclusions applied).
    #[error("no path from neuron {start} to neuron {goal}: they are not connected")]
    NoPath {
        /// Start neuron.
        start: u32,
        /// Goal neuron.
        goal: u32,
    },
}

/// A successful plan: which neurons the ends snapped to. The path itself is in `out`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanInfo {
    /// `b_s`.
    pub start: u32,
    /// `b_g`.
    pub goal: u32,
    /// Distance from the start query to `b_s`.
    pub start_distance: f64,
    /// Distance from the goal query to `b_g`.
    pub goal_distance: f64,
    /// Hops (path length − 1).
    pub hops: u32,
    /// Neurons the wave labelled (a cost measure).
    pub visited: u32,
}

/// Planner with scratch buffers sized at construction (reused by every request).
#[derive(Debug, Clone)]
pub struct Wavefront {
    sc: Scratch,
    ex: Exclusion,
    /// Snap limit (radians), see [`DEFAULT_MAX_SNAP`].
    pub max_snap: f64,
}

impl Wavefront {
    /// A planner for graphs of up to `n_neurons` neurons (larger graphs grow the buffers once).
    pub fn new(n_neurons: usize) -> Self {
        Wavefront {
            sc: Scratch::new(n_neurons),
            ex: Exclusion::new(0, 64),
            max_snap: DEFAULT_MAX_SNAP,
        }
    }

    /// With another snap limit (radians; `f64::INFINITY` disables the check).
    pub fn with_max_snap(mut self, max_snap: f64) -> Self {
        self.max_snap = max_snap;
        self
    }

    fn exclude(&mut self, g: &impl GraphView, excluded: &[[u32; 2]]) {
        self.ex.ensure(g.n_edges());
        self.ex.clear();
        self.ex.insert_pairs(g, excluded);
    }
}

/// The spec's wavefront between two neurons on a caller's [`Scratch`] and
/// [`Exclusion`]: BFS from `bg` until `bs` is labelled, then the descent from
/// `bs` (ties: smallest Euclidean step, then lowest index). Writes `b_s … b_g`
/// to `out`; returns `(hops, labelled neurons)`.
pub fn wavefront(
    g: &impl GraphView,
    sc: &mut Scratch,
    ex: &Exclusion,
    bs: u32,
    bg: u32,
    out: &mut Vec<u32>,
) -> Result<(u32, u32), PlanError> {
    out.clear();
    let visited = search::bfs(g, sc, ex, bg, Some(bs)) as u32;
    let Some(l0) = sc.label(bs as usize) else {
        return Err(PlanError::NoPath {
            start: bs,
            goal: bg,
        });
    };
    let mut cur = bs as usize;
    out.push(bs);
    let mut l = l0;
    while l > 0 {
        let mut best = usize::MAX;
        let mut best_d = f64::INFINITY;
        let (nb, ids) = (g.neighbors(cur), g.edge_ids(cur));
        for (&u, &e) in nb.iter().zip(ids) {
            let nu = u as usize;
            if sc.label(nu) != Some(l - 1) || ex.contains(e) {
                continue;
            }
            let d = search::step_length2(g, nu, cur);
            // Ascending neighbour order + strict `<`: equal steps keep the lower index.
            if d < best_d || best == usize::MAX {
                best = nu;
                best_d = d;
            }
        }
        debug_assert!(best != usize::MAX, "a labelled neuron has a parent");
        cur = best;
        out.push(cur as u32);
        l -= 1;
    }
    Ok((l0, visited))
}

impl Wavefront {
    /// The search between two neurons, skipping the undirected edges in
    /// `excluded`: writes `b_s … b_g` to `out`, returns `(hops, labelled neurons)`.
    pub fn plan_neurons(
        &mut self,
        g: &impl GraphView,
        bs: u32,
        bg: u32,
        excluded: &[[u32; 2]],
        out: &mut Vec<u32>,
    ) -> Result<(u32, u32), PlanError> {
        self.exclude(g, excluded);
        wavefront(g, &mut self.sc, &self.ex, bs, bg, out)
    }

    /// Plans from `start` to `goal` ([`snap`], then [`Self::plan_neurons`]). Writes the
    /// neuron sequence `b_s … b_g` into `out` (cleared first); no heap allocation
    /// when `out` has capacity and the graph fits the buffers.
    pub fn plan(
        &mut self,
        g: &impl GraphView,
        start: &[f64],
        goal: &[f64],
        excluded: &[[u32; 2]],
        out: &mut Vec<u32>,
    ) -> Result<PlanInfo, PlanError> {
        out.clear();
        if g.n_neurons() == 0 {
            return Err(PlanError::EmptyGraph);
        }
        let (bs, ds, bg, dg) = snap(g, start, goal, self.max_snap)?;
        let (hops, visited) = self.plan_neurons(g, bs as u32, bg as u32, excluded, out)?;
        Ok(PlanInfo {
            start: bs as u32,
            goal: bg as u32,
            start_distance: ds,
            goal_distance: dg,
            hops,
            visited,
        })
    }
}

/// Maps start and goal to their nearest neurons (SPEC §12 step 1), refusing a
/// wrong joint count or a configuration farther than `max_snap` from every
/// neuron. Returns `(start neuron, its distance, goal neuron, its distance)`.
/// The spec planner's rule; the service snaps with its own distance (`plan::planner`).
pub fn snap(
    g: &impl GraphView,
    start: &[f64],
    goal: &[f64],
    max_snap: f64,
) -> Result<(usize, f64, usize, f64), PlanError> {
    for q in [start, goal] {
        if q.len() != g.dof() {
            return Err(PlanError::Dof {
                expected: g.dof(),
                found: q.len(),
            });
        }
    }
    let (bs, ds) = g.nearest(start);
    if ds > max_snap {
        return Err(PlanError::StartTooFar {
            distance: ds,
            limit: max_snap,
        });
    }
    let (bg, dg) = g.nearest(goal);
    if dg > max_snap {
        return Err(PlanError::GoalTooFar {
            distance: dg,
            limit: max_snap,
        });
    }
    Ok((bs, ds, bg, dg))
}

//! Neural Gas (SPEC §2) and the gas machinery MNG shares: exact ranking,
//! the exponential schedules and optional competitive Hebbian edges. MNG's parameter
//! keys are NG's plus the merge context (`MngParams`, in `mng.rs`).
//!
//! Exact ranking without a full sort: a rank-k neuron moves by
//! `ε·exp(−k/λ)·(x − w)`. Once `exp(−k/λ)` is exactly 0.0 in f64 (k/λ ≳ 745),
//! the update is `w + 0` = `w`, so only the first `K0` ranks are needed, found with
//! a selection and a sort of that prefix (ties by index). The result is
//! identical to ranking all M neurons. The option `rank_cutoff` stops earlier
//! (at `exp(−k/λ) < rank_cutoff`), which is an approximation.

use super::distance::{dist2, Norm};
use super::lattice;
use super::params::{self, ParamError};
use super::{Init, Model, ModelCore, ModelKind};
use crate::graph::Graph;
use rand_chacha::ChaCha8Rng;

/// `a_i·(a_f/a_i)^(t/T)`: the exponential NG schedule at global step `t` of `T`.
#[inline]
pub fn exp_schedule(initial: f64, last: f64, t: u64, total_steps: u64) -> f64 {
    initial * (last / initial).powf(t as f64 / total_steps as f64)
}

/// NG parameters (preset `[params]` keys). `Default` = literature values (§2, §13.27),
/// written with MNG's in `mng.rs`, whose keys are these plus the merge context.
///
/// The field order is the order of the bincode encoding in checkpoints and of the JSON:
/// append, never reorder; [`MngParams`](super::mng::MngParams) starts with these keys, in
/// this order (a test in `params.rs` checks it).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NgParams {
    /// Number of neurons M (10000, for comparability with the SOMs).
    pub n_neurons: usize,
    /// Initial learning rate ε_i (0.5).
    pub eps_i: f64,
    /// Final learning rate ε_f (0.005).
    pub eps_f: f64,
    /// Initial neighbourhood range λ_i (10).
    pub lambda_i: f64,
    /// Final neighbourhood range λ_f (0.01).
    pub lambda_f: f64,
    /// Stop updating at the rank where `exp(−k/λ) < rank_cutoff` (0 = exact, default; e.g. 1e-9).
    pub rank_cutoff: f64,
    /// Competitive Hebbian edges between the two best neurons (off: no edges, §2).
    pub chl: bool,
    /// Initial maximum edge age T_i of CHL (20).
    pub age_i: f64,
    /// Final maximum edge age T_f of CHL (200).
    pub age_f: f64,
    /// Weight distance `Dw` (ranked by `Dw²`): `euclid` (default) or `euclid+cos`.
    pub norm: Norm,
}

impl NgParams {
    /// Range checks; the error names the offending key.
    pub fn validate(&self) -> Result<(), ParamError> {
        params::check(
            "n_neurons",
            self.n_neurons,
            self.n_neurons >= 2,
            "an integer >= 2",
        )?;
        params::rate("eps_i", self.eps_i)?;
        params::rate("eps_f", self.eps_f)?;
        params::positive("lambda_i", self.lambda_i)?;
        params::positive("lambda_f", self.lambda_f)?;
        params::below_one("rank_cutoff", self.rank_cutoff, "in [0, 1) (0 = exact)")?;
        params::positive("age_i", self.age_i)?;
        params::positive("age_f", self.age_f)
    }
}

/// Competitive Hebbian edges with ages (Martinetz & Schulten), symmetric adjacency.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Chl {
    /// `adj[i]` = `(neighbour, age)` pairs.
    pub adj: Vec<Vec<(u32, u32)>>,
}

impl Chl {
    fn new(n: usize) -> Self {
        Chl {
            adj: vec![Vec::new(); n],
        }
    }

    fn set_age(&mut self, a: usize, b: u32, age: u32) -> bool {
        if let Some(e) = self.adj[a].iter_mut().find(|e| e.0 == b) {
            e.1 = age;
            true
        } else {
            false
        }
    }

    /// Create/refresh `(s1, s2)` at age 0, age the other edges of s1, drop those older
    /// than `max_age`.
    pub fn step(&mut self, s1: usize, s2: usize, max_age: f64) {
        if !self.set_age(s1, s2 as u32, 0) {
            self.adj[s1].push((s2 as u32, 0));
            self.adj[s2].push((s1 as u32, 0));
        } else {
            self.set_age(s2, s1 as u32, 0);
        }
        let mut nbrs = std::mem::take(&mut self.adj[s1]);
        for e in nbrs.iter_mut() {
            if e.0 as usize != s2 {
                e.1 += 1;
                self.set_age(e.0 as usize, s1 as u32, e.1);
            }
        }
        nbrs.retain(|e| {
            let keep = (e.1 as f64) <= max_age;
            if !keep {
                self.adj[e.0 as usize].retain(|f| f.0 as usize != s1);
            }
            keep
        });
        self.adj[s1] = nbrs;
    }

    /// Edges as `[min, max]`.
    pub fn edges(&self) -> Vec<[u32; 2]> {
        let mut e = Vec::new();
        for (i, l) in self.adj.iter().enumerate() {
            for &(j, _) in l {
                if (i as u32) < j {
                    e.push([i as u32, j]);
                }
            }
        }
        e
    }

    /// Number of undirected edges.
    pub fn n_edges(&self) -> usize {
        self.adj.iter().map(Vec::len).sum::<usize>() / 2
    }
}

/// The state every gas shares: neurons as `groups` vectors each (`[w, c^1..]`,
/// row-major, stride `groups·dof`), schedules, the step counter and optional edges.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GasCore {
    /// Joints per vector.
    pub dof: usize,
    /// Vectors per neuron: 1 (NG) or 2 (MNG: weight and context).
    pub groups: usize,
    /// Neuron vectors, `n × groups × dof`.
    pub v: Vec<f64>,
    /// Schedules: ε_i, ε_f, λ_i, λ_f.
    pub eps: (f64, f64),
    /// λ_i, λ_f.
    pub lambda: (f64, f64),
    /// CHL maximum age T_i, T_f.
    pub age: (f64, f64),
    /// Rank truncation (0 = exact).
    pub rank_cutoff: f64,
    /// Total steps T.
    pub total_steps: u64,
    /// Global 1-based step of the last update.
    pub t: u64,
    /// Winner of the last step.
    pub last_bmu: Option<u32>,
    /// Competitive Hebbian edges, when enabled.
    pub chl: Option<Chl>,
    /// Euclidean distance of the last sample to its winner's pre-update weight.
    pub last_distance: Option<f64>,
    #[serde(skip)]
    scratch: GasScratch,
}

#[derive(Debug, Clone, Default, PartialEq)]
struct GasScratch {
    dist: Vec<f64>,
    order: Vec<u32>,
}

impl GasCore {
    /// A gas from row-major `n × dof` weights; contexts (if any) start equal to them.
    pub(crate) fn new(p: &NgParams, groups: usize, dof: usize, w: &[f64], total: u64) -> Self {
        let n = w.len() / dof;
        let stride = groups * dof;
        let mut v = vec![0.0; n * stride];
        for i in 0..n {
            for g in 0..groups {
                v[i * stride + g * dof..i * stride + (g + 1) * dof]
                    .copy_from_slice(&w[i * dof..(i + 1) * dof]);
            }
        }
        GasCore {
            dof,
            groups,
            v,
            eps: (p.eps_i, p.eps_f),
            lambda: (p.lambda_i, p.lambda_f),
            age: (p.age_i, p.age_f),
            rank_cutoff: p.rank_cutoff,
            total_steps: total.max(1),
            t: 0,
            last_bmu: None,
            chl: p.chl.then(|| Chl::new(n)),
            last_distance: None,
            scratch: GasScratch::default(),
        }
    }

    /// Number of neurons.
    pub fn n(&self) -> usize {
        self.v.len() / (self.groups * self.dof)
    }

    /// Vector `group` of neuron `i` (0 = weight, 1 = context).
    pub fn vector(&self, group: usize, i: usize) -> &[f64] {
        let s = self.groups * self.dof;
        &self.v[i * s + group * self.dof..i * s + (group + 1) * self.dof]
    }

    /// All vectors of neuron `i` (`[w, c^1..]`).
    pub fn neuron(&self, i: usize) -> &[f64] {
        let s = self.groups * self.dof;
        &self.v[i * s..(i + 1) * s]
    }

    /// `(ε(t), λ(t))` at global step `t`.
    pub fn schedule(&self, t: u64) -> (f64, f64) {
        (
            exp_schedule(self.eps.0, self.eps.1, t, self.total_steps),
            exp_schedule(self.lambda.0, self.lambda.1, t, self.total_steps),
        )
    }

    /// Number of leading ranks that get a non-zero (or, with truncation, ≥ cutoff) factor.
    pub fn active_ranks(&self, lambda: f64) -> usize {
        let n = self.n();
        let skip = |k: usize| {
            let f = (-(k as f64) / lambda).exp();
            if self.rank_cutoff > 0.0 {
                f < self.rank_cutoff
            } else {
                f == 0.0
            }
        };
        // exp underflows to 0 near k/λ ≈ 745.1; start there, then settle exactly.
        let guess = if self.rank_cutoff > 0.0 {
            -(self.rank_cutoff.ln()) * lambda
        } else {
            745.2 * lambda
        };
        let mut k = (guess.max(0.0) as usize).min(n);
        while k > 0 && skip(k - 1) {
            k -= 1;
        }
        while k < n && !skip(k) {
            k += 1;
        }
        let min = if self.chl.is_some() { 2 } else { 1 };
        k.max(min).min(n)
    }

    /// Ranks neurons by `dist` (ties by index); returns the first `k0` neuron indices in
    /// rank order (in scratch).
    fn rank_prefix(&mut self, k0: usize) -> &[u32] {
        let sc = &mut self.scratch;
        let n = sc.dist.len();
        sc.order.clear();
        sc.order.extend(0..n as u32);
        let d = &sc.dist;
        let key = |a: &u32, b: &u32| {
            d[*a as usize]
                .total_cmp(&d[*b as usize])
                .then_with(|| a.cmp(b))
        };
        if k0 < n {
            sc.order.select_nth_unstable_by(k0, key);
        }
        sc.order[..k0].sort_unstable_by(key);
        &sc.order[..k0]
    }

    /// Distance buffer to fill before [`GasCore::adapt`].
    pub(crate) fn dist_mut(&mut self) -> &mut Vec<f64> {
        let n = self.n();
        self.scratch.dist.resize(n, 0.0);
        &mut self.scratch.dist
    }

    /// One step after the distances are filled: rank, copy the winner's pre-update
    /// vectors into `winner_pre` (the context is built from them, §0.3), move the
    /// first ranks toward `targets` (`[x, C^1..]`), CHL. Returns the winner.
    pub(crate) fn adapt(&mut self, targets: &[f64], winner_pre: &mut Vec<f64>) -> usize {
        self.t += 1;
        let (eps, lambda) = self.schedule(self.t);
        let k0 = self.active_ranks(lambda);
        let stride = self.groups * self.dof;
        let ranked: Vec<u32> = self.rank_prefix(k0).to_vec();
        winner_pre.clear();
        winner_pre.extend_from_slice(self.neuron(ranked[0] as usize));
        self.last_distance = Some(dist2(&targets[..self.dof], &winner_pre[..self.dof]).sqrt());
        for (k, &i) in ranked.iter().enumerate() {
            let g = eps * (-(k as f64) / lambda).exp();
            let v = &mut self.v[i as usize * stride..(i as usize + 1) * stride];
            for (vv, t) in v.iter_mut().zip(targets) {
                *vv += g * (t - *vv);
            }
        }
        let s1 = ranked[0] as usize;
        if let Some(chl) = self.chl.as_mut() {
            let max_age = exp_schedule(self.age.0, self.age.1, self.t, self.total_steps);
            chl.step(s1, ranked[1] as usize, max_age);
        }
        self.last_bmu = Some(s1 as u32);
        s1
    }

    /// Row-major weights.
    pub fn weights(&self) -> Vec<f64> {
        (0..self.n())
            .flat_map(|i| self.vector(0, i).iter().copied())
            .collect()
    }

    /// The planning graph: weights and CHL edges (none without CHL).
    pub fn graph(&self) -> Graph {
        let edges = self.chl.as_ref().map(Chl::edges).unwrap_or_default();
        Graph::new(self.dof, self.weights(), edges).expect("CHL edges are valid")
    }

    /// Number of edges.
    pub fn n_edges(&self) -> usize {
        self.chl.as_ref().map_or(0, Chl::n_edges)
    }
}

/// Why a gas without CHL has no planning graph.
pub const NO_CHL_REASON: &str =
    "this model has no edges: NG/MNG learn no topology unless `chl = true` \
     (competitive Hebbian learning) is set in the preset";

/// Neural Gas.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Ng {
    /// Parameters it was built with.
    pub params: NgParams,
    /// Neurons, schedules, edges.
    pub core: GasCore,
    rng: ChaCha8Rng,
}

/// The number of neurons in row-major `n × dof` start weights (a gas takes its size
/// from them).
pub(crate) fn whole_vectors(dof: usize, weights: &[f64]) -> Result<usize, ParamError> {
    if dof == 0 || weights.is_empty() || !weights.len().is_multiple_of(dof) {
        return Err(ParamError::Data(format!(
            "{} weights are not a whole number of {dof}-D vectors",
            weights.len()
        )));
    }
    Ok(weights.len() / dof)
}

impl Ng {
    /// An NG initialised from random distinct samples of `init.data` (§0.5).
    pub fn new(params: &NgParams, init: &Init) -> Result<Ng, ParamError> {
        params.validate()?;
        let (w, rng) = lattice::start_from_samples(init, params.n_neurons)?;
        Ok(Ng {
            params: params.clone(),
            core: GasCore::new(params, 1, init.data.dof(), &w, init.total_steps),
            rng,
        })
    }

    /// With given row-major `n × dof` initial weights (`n_neurons` is taken from them).
    pub fn from_weights(
        params: &NgParams,
        dof: usize,
        weights: &[f64],
        total_steps: u64,
        seed: u64,
    ) -> Result<Ng, ParamError> {
        let mut p = params.clone();
        p.n_neurons = whole_vectors(dof, weights)?;
        p.validate()?;
        lattice::check_total_steps(total_steps)?;
        Ok(Ng {
            core: GasCore::new(&p, 1, dof, weights, total_steps),
            params: p,
            rng: lattice::rng_from_seed(seed),
        })
    }

    /// Winner of the last step.
    pub fn last_bmu(&self) -> Option<usize> {
        self.core.last_bmu.map(|b| b as usize)
    }

    /// The random generator (kept for checkpoints; drawn from only at init).
    pub fn rng(&self) -> &ChaCha8Rng {
        &self.rng
    }
}

impl Ng {
    /// One NG step: rank by `Dw²`, update the leading ranks.
    fn rank_step(&mut self, x: &[f64]) {
        let norm = self.params.norm;
        let n = self.core.n();
        let dof = self.core.dof;
        let mut dist = std::mem::take(self.core.dist_mut());
        for (i, d) in dist.iter_mut().enumerate().take(n) {
            let w = &self.core.v[i * dof..(i + 1) * dof];
            *d = match norm {
                Norm::Euclid => dist2(x, w),
                Norm::EuclidCos => {
                    let dw = norm.dw(x, w);
                    dw * dw
                }
            };
        }
        *self.core.dist_mut() = dist;
        self.core.adapt(x, &mut Vec::new());
    }
}

impl Model for Ng {
    fn kind(&self) -> ModelKind {
        ModelKind::Ng
    }
    fn present(&mut self, x: &[f64], _trajectory_start: bool) {
        self.rank_step(x)
    }
    fn core(&self) -> &dyn ModelCore {
        &self.core
    }
}

impl ModelCore for GasCore {
    fn n_neurons(&self) -> usize {
        self.n()
    }
    fn n_edges(&self) -> usize {
        GasCore::n_edges(self)
    }
    fn graph(&self) -> Graph {
        GasCore::graph(self)
    }
    fn steps(&self) -> u64 {
        self.t
    }
    fn dof(&self) -> usize {
        self.dof
    }
    fn last_bmu_distance(&self) -> Option<f64> {
        self.last_distance
    }
    fn no_edges_reason(&self) -> Option<&'static str> {
        self.chl.is_none().then_some(NO_CHL_REASON)
    }
}

//! Growing Neural Gas (Fritzke 1995), SPEC §4, in two variants:
//! [`GngVariant::Fritzke`] (canonical, default) and [`GngVariant::NeupyCompat`]
//! (neupy 0.8.2 `one_training_update`, probably what the paper's authors ran).
//!
//! Layout: weights are stored structure-of-arrays (one column per joint) so the
//! BMU search, the hot loop of training, vectorises over neurons. Neuron indices
//! stay in insertion order; a deleted neuron shifts the later ones down (like
//! neupy's node list), so "lowest index wins ties" keeps meaning "oldest".

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

use super::distance::Norm;
use super::{Init, Model, ModelKind, ParamError};
use crate::graph::Graph;

/// Which GNG step to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GngVariant {
    /// Fritzke's step (SPEC §4, steps 1–8): squared error, age before adapt,
    /// `e_r = e_q` after reduction, initial neurons distinct samples.
    #[default]
    Fritzke,
    /// neupy 0.8.2: plain error, winner moves first, ages after refresh
    /// (refreshed edge ends at 1), `e_r = 0`, initial neurons drawn with replacement.
    NeupyCompat,
}

/// GNG parameters (preset `[params]`); `Default` is the paper's test 9.4.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GngParams {
    /// Which step rule.
    pub variant: GngVariant,
    /// Start size n0 (paper: 4).
    pub start_size: usize,
    /// η_BMU = ε_b (paper: 0.06).
    pub eta_bmu: f64,
    /// η_n = ε_n (paper: 0.005).
    pub eta_n: f64,
    /// λ: insert every λ steps (paper: 20).
    pub lambda: u64,
    /// ζ = d: global error decay per step (paper: 0.995).
    pub error_decay: f64,
    /// δ = α: error multiplier of q and f at insertion (paper: 0.3).
    pub delta: f64,
    /// a_max: edges older than this are removed (paper: 100).
    pub max_edge_age: u32,
    /// Cap on neurons; absent = unlimited (SPEC §13.12).
    pub max_nodes: Option<usize>,
    /// Weight distance `Dw` (paper 1.1: euclid, others euclid+cos).
    pub norm: Norm,
    /// #B: number of recent winners barred from being BMU (§0.2).
    pub blocked: usize,
    /// Experiment (not the spec): blocked neurons may not be the second BMU either.
    /// Default false = SPEC §0.2 (they may be s2).
    pub block_second: bool,
}

impl Default for GngParams {
    fn default() -> Self {
        GngParams {
            variant: GngVariant::Fritzke,
            start_size: 4,
            eta_bmu: 0.06,
            eta_n: 0.005,
            lambda: 20,
            error_decay: 0.995,
            delta: 0.3,
            max_edge_age: 100,
            max_nodes: None,
            norm: Norm::EuclidCos,
            blocked: 0,
            block_second: false,
        }
    }
}

fn range(
    key: &'static str,
    ok: bool,
    value: String,
    expected: &'static str,
) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            key,
            value,
            expected,
        })
    }
}

impl GngParams {
    /// Checks every value's range; the error names the key.
    pub fn validate(&self) -> Result<(), ParamError> {
        let unit = |x: f64| (0.0..=1.0).contains(&x);
        range(
            "start_size",
            self.start_size >= 2,
            self.start_size.to_string(),
            ">= 2 (a GNG needs two neurons)",
        )?;
        range(
            "eta_bmu",
            unit(self.eta_bmu),
            self.eta_bmu.to_string(),
            "in [0, 1]",
        )?;
        range(
            "eta_n",
            unit(self.eta_n),
            self.eta_n.to_string(),
            "in [0, 1]",
        )?;
        range("lambda", self.lambda >= 1, self.lambda.to_string(), ">= 1")?;
        range(
            "error_decay",
            unit(self.error_decay),
            self.error_decay.to_string(),
            "in [0, 1]",
        )?;
        range(
            "delta",
            unit(self.delta),
            self.delta.to_string(),
            "in [0, 1]",
        )?;
        range(
            "max_edge_age",
            self.max_edge_age >= 1,
            self.max_edge_age.to_string(),
            ">= 1",
        )?;
        if let Some(m) = self.max_nodes {
            range(
                "max_nodes",
                m >= self.start_size,
                m.to_string(),
                ">= start_size",
            )?;
        }
        range(
            "blocked",
            self.blocked + 2 <= self.start_size,
            self.blocked.to_string(),
            "<= start_size - 2 (a BMU must stay selectable)",
        )?;
        Ok(())
    }
}

/// One adjacency entry: neighbour id and the edge's age (stored on both ends).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Link {
    /// Neighbour neuron.
    pub to: u32,
    /// Edge age.
    pub age: u32,
}

/// A Growing Neural Gas: the full training state (serialisable for checkpoints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gng {
    params: GngParams,
    dof: usize,
    /// `dof` columns of `n` weights each (structure of arrays).
    cols: Vec<Vec<f64>>,
    /// ‖w_i‖ (used by euclid+cos).
    wnorm: Vec<f64>,
    /// Accumulated errors `e_i`.
    errors: Vec<f64>,
    /// Adjacency lists with ages, unordered.
    adj: Vec<Vec<Link>>,
    n_edges: usize,
    /// Global step counter t.
    t: u64,
    /// FIFO of the last B winners.
    recent: VecDeque<u32>,
    /// Neurons deleted so far (lost their last edge).
    deleted: u64,
    /// Euclidean distance of the last sample to its BMU (for the progress QE estimate).
    last_dist: f64,
    rng: ChaCha8Rng,
    /// Scratch: distances of the current sample (not state; skipped in checkpoints).
    #[serde(skip)]
    scratch: Vec<f64>,
}

impl Gng {
    /// A GNG with `start_size` neurons at random samples of `init.data` (SPEC §0.5), no edges.
    pub fn new(params: &GngParams, init: &Init) -> Result<Self, ParamError> {
        params.validate()?;
        let data = init.data;
        let n_samples = data.n_samples();
        let mut rng = ChaCha8Rng::seed_from_u64(init.seed);
        let picks: Vec<usize> = match params.variant {
            GngVariant::Fritzke => {
                if n_samples < params.start_size {
                    return Err(ParamError::Data(format!(
                        "{n_samples} samples, but start_size = {} distinct samples are needed",
                        params.start_size
                    )));
                }
                rand::seq::index::sample(&mut rng, n_samples, params.start_size).into_vec()
            }
            GngVariant::NeupyCompat => {
                if n_samples == 0 {
                    return Err(ParamError::Data("the data set has no samples".into()));
                }
                (0..params.start_size)
                    .map(|_| rng.random_range(0..n_samples))
                    .collect()
            }
        };
        let w: Vec<Vec<f64>> = picks.iter().map(|&k| data.sample(k).to_vec()).collect();
        Ok(Self::from_weights(params, data.dof(), &w, rng))
    }

    /// A GNG with the given initial weights and no edges (tests pin the initial state here).
    pub fn with_weights(
        params: &GngParams,
        weights: &[Vec<f64>],
        seed: u64,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        let dof = weights.first().map(|w| w.len()).unwrap_or(0);
        if weights.len() < 2 || dof == 0 || weights.iter().any(|w| w.len() != dof) {
            return Err(ParamError::Data(
                "need at least two initial weights of equal, non-zero length".into(),
            ));
        }
        Ok(Self::from_weights(
            params,
            dof,
            weights,
            ChaCha8Rng::seed_from_u64(seed),
        ))
    }

    fn from_weights(params: &GngParams, dof: usize, w: &[Vec<f64>], rng: ChaCha8Rng) -> Self {
        let mut g = Gng {
            params: params.clone(),
            dof,
            cols: vec![Vec::new(); dof],
            wnorm: Vec::new(),
            errors: Vec::new(),
            adj: Vec::new(),
            n_edges: 0,
            t: 0,
            recent: VecDeque::new(),
            deleted: 0,
            last_dist: f64::NAN,
            rng,
            scratch: Vec::new(),
        };
        for wi in w {
            g.push_neuron(wi, 0.0);
        }
        g
    }

    /// The parameters.
    pub fn params(&self) -> &GngParams {
        &self.params
    }

    /// Weight of neuron i (copied out of the columns).
    pub fn weight(&self, i: usize) -> Vec<f64> {
        self.cols.iter().map(|c| c[i]).collect()
    }

    /// Accumulated error of neuron i.
    pub fn error(&self, i: usize) -> f64 {
        self.errors[i]
    }

    /// All accumulated errors.
    pub fn errors(&self) -> &[f64] {
        &self.errors
    }

    /// Age of edge {a, b}, if it exists.
    pub fn edge_age(&self, a: usize, b: usize) -> Option<u32> {
        self.adj[a]
            .iter()
            .find(|l| l.to as usize == b)
            .map(|l| l.age)
    }

    /// Edges as sorted `(min, max, age)` triples.
    pub fn edges_with_ages(&self) -> Vec<(u32, u32, u32)> {
        let mut v: Vec<(u32, u32, u32)> = self
            .adj
            .iter()
            .enumerate()
            .flat_map(|(i, l)| {
                l.iter()
                    .filter(move |x| (x.to as usize) > i)
                    .map(move |x| (i as u32, x.to, x.age))
            })
            .collect();
        v.sort_unstable();
        v
    }

    /// Neurons deleted so far (they lost their last edge, step 6).
    pub fn deleted(&self) -> u64 {
        self.deleted
    }

    fn push_neuron(&mut self, w: &[f64], e: f64) {
        for (c, v) in self.cols.iter_mut().zip(w) {
            c.push(*v);
        }
        self.wnorm.push(w.iter().map(|v| v * v).sum::<f64>().sqrt());
        self.errors.push(e);
        self.adj.push(Vec::new());
    }

    fn n(&self) -> usize {
        self.errors.len()
    }

    /// `w_i += eps (x − w_i)`, keeping the cached norm.
    #[inline]
    fn adapt(&mut self, i: usize, x: &[f64], eps: f64) {
        let mut nn = 0.0;
        for (c, xv) in self.cols.iter_mut().zip(x) {
            c[i] += eps * (xv - c[i]);
            nn += c[i] * c[i];
        }
        self.wnorm[i] = nn.sqrt();
    }

    /// Full `Dw(x, w_i)`, the same formula as `Norm::dw` (on the SoA layout).
    #[inline]
    fn dw_full(&self, i: usize, x: &[f64], nx: f64) -> f64 {
        let mut d2 = 0.0;
        let mut dot = 0.0;
        for (c, &xv) in self.cols.iter().zip(x) {
            let t = xv - c[i];
            d2 += t * t;
            dot += xv * c[i];
        }
        match self.params.norm {
            Norm::Euclid => d2.sqrt(),
            Norm::EuclidCos => {
                let nw = self.wnorm[i];
                let cos_term = if nx < 1e-12 || nw < 1e-12 {
                    0.0
                } else {
                    1.0 - dot / (nx * nw)
                };
                d2.sqrt() + cos_term
            }
        }
    }

    /// `(s1, s2, Dw(x, w_s1))` with blocking: s1 skips the recent winners, s2 does not.
    ///
    /// Exact, in three passes: (1) squared Euclidean distances of all neurons,
    /// vectorised over the SoA columns; (2) the two unblocked neurons nearest in that
    /// distance give an upper bound `U` on both `Dw(s1)` and `Dw(s2)`; (3) since
    /// `Dw ≥ ‖x − w‖` for both norms, only neurons with `‖x − w‖ ≤ U` can win, and
    /// only they get the full `Dw`, compared in index order (ties: lowest index).
    fn bmu2(&mut self, x: &[f64]) -> (usize, usize, f64) {
        let n = self.n();
        self.scratch.clear();
        self.scratch.resize(n, 0.0);
        {
            let d = &mut self.scratch[..];
            for (c, &xv) in self.cols.iter().zip(x) {
                for (di, &wi) in d.iter_mut().zip(&c[..n]) {
                    let t = xv - wi;
                    *di += t * t;
                }
            }
        }
        let blocked = |i: usize| !self.recent.is_empty() && self.recent.contains(&(i as u32));
        let d = &self.scratch;
        // Pass 2: two smallest squared distances among unblocked neurons.
        let (mut a, mut da, mut b, mut db) = (usize::MAX, f64::INFINITY, usize::MAX, f64::INFINITY);
        for (i, &v) in d.iter().enumerate() {
            if v < db && !blocked(i) {
                if v < da {
                    b = a;
                    db = da;
                    a = i;
                    da = v;
                } else {
                    b = i;
                    db = v;
                }
            }
        }
        let nx = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        let bound = if a != usize::MAX && b != usize::MAX {
            let u = self.dw_full(a, x, nx).max(self.dw_full(b, x, nx));
            // Slack for rounding between `sqrt(d2)` and `d2 ≤ U²`.
            u * u * (1.0 + 1e-9) + 1e-300
        } else {
            f64::INFINITY // fewer than two unblocked neurons (or NaN data): check all
        };
        // Pass 3: exact selection among the candidates.
        let (mut s1, mut d1) = (usize::MAX, f64::INFINITY);
        let (mut s2, mut d2) = (usize::MAX, f64::INFINITY);
        let mut cand: [(usize, f64); 64] = [(0, 0.0); 64];
        let mut nc = 0;
        let mut overflow = false;
        for (i, &v) in d.iter().enumerate() {
            if v <= bound {
                if nc < cand.len() {
                    cand[nc] = (i, self.dw_full(i, x, nx));
                    nc += 1;
                } else {
                    overflow = true;
                    break;
                }
            }
        }
        let mut all: Vec<(usize, f64)>;
        let list: &[(usize, f64)] = if overflow {
            all = Vec::with_capacity(n);
            for (i, &v) in d.iter().enumerate() {
                if v <= bound {
                    all.push((i, self.dw_full(i, x, nx)));
                }
            }
            &all
        } else {
            &cand[..nc]
        };
        for &(i, v) in list {
            if v < d1 && !blocked(i) {
                d1 = v;
                s1 = i;
            }
        }
        if s1 == usize::MAX {
            s1 = (0..n).find(|&i| !blocked(i)).unwrap_or(0);
            d1 = self.dw_full(s1, x, nx);
        }
        for &(i, v) in list {
            if i != s1 && v < d2 && !(self.params.block_second && blocked(i)) {
                d2 = v;
                s2 = i;
            }
        }
        if s2 == usize::MAX {
            s2 = if s1 == 0 { 1 } else { 0 };
        }
        (s1, s2, d1)
    }

    fn link_mut(&mut self, a: usize, b: usize) -> Option<&mut Link> {
        self.adj[a].iter_mut().find(|l| l.to as usize == b)
    }

    /// Creates {a,b} at age 0 or resets its age to 0.
    fn refresh_edge(&mut self, a: usize, b: usize) {
        if let Some(l) = self.link_mut(a, b) {
            l.age = 0;
            self.link_mut(b, a)
                .expect("edges are stored on both ends")
                .age = 0;
        } else {
            self.adj[a].push(Link {
                to: b as u32,
                age: 0,
            });
            self.adj[b].push(Link {
                to: a as u32,
                age: 0,
            });
            self.n_edges += 1;
        }
    }

    fn remove_edge(&mut self, a: usize, b: usize) {
        let before = self.adj[a].len();
        self.adj[a].retain(|l| l.to as usize != b);
        self.adj[b].retain(|l| l.to as usize != a);
        if self.adj[a].len() != before {
            self.n_edges -= 1;
        }
    }

    /// Removes neuron i (isolated), shifting later indices down by one.
    fn remove_neuron(&mut self, i: usize) {
        debug_assert!(self.adj[i].is_empty());
        for c in &mut self.cols {
            c.remove(i);
        }
        self.wnorm.remove(i);
        self.errors.remove(i);
        self.adj.remove(i);
        let iu = i as u32;
        for l in self.adj.iter_mut().flatten() {
            if l.to > iu {
                l.to -= 1;
            }
        }
        self.recent.retain(|&r| r != iu);
        for r in self.recent.iter_mut() {
            if *r > iu {
                *r -= 1;
            }
        }
        self.deleted += 1;
    }

    fn note_winner(&mut self, s1: usize) {
        if self.params.blocked > 0 {
            self.recent.push_back(s1 as u32);
            while self.recent.len() > self.params.blocked {
                self.recent.pop_front();
            }
        }
    }

    fn can_insert(&self) -> bool {
        self.t.is_multiple_of(self.params.lambda)
            && self.params.max_nodes.is_none_or(|m| self.n() < m)
    }

    /// q = argmax e (lowest index on ties), f = its max-error neighbour (lowest index on ties).
    fn insertion_pair(&self) -> Option<(usize, usize)> {
        let mut q = 0;
        for (i, &e) in self.errors.iter().enumerate() {
            if e > self.errors[q] {
                q = i;
            }
        }
        let mut f: Option<usize> = None;
        for l in &self.adj[q] {
            let n = l.to as usize;
            f = match f {
                None => Some(n),
                Some(b)
                    if self.errors[n] > self.errors[b]
                        || (self.errors[n] == self.errors[b] && n < b) =>
                {
                    Some(n)
                }
                keep => keep,
            };
        }
        f.map(|f| (q, f))
    }

    fn insert(&mut self, q: usize, f: usize, neupy: bool) {
        let w: Vec<f64> = self.cols.iter().map(|c| 0.5 * (c[q] + c[f])).collect();
        self.errors[q] *= self.params.delta;
        self.errors[f] *= self.params.delta;
        let er = if neupy { 0.0 } else { self.errors[q] };
        self.push_neuron(&w, er);
        let r = self.n() - 1;
        self.remove_edge(q, f);
        self.refresh_edge(q, r);
        self.refresh_edge(r, f);
    }

    fn step_fritzke(&mut self, x: &[f64]) {
        let (s1, s2, d1) = self.bmu2(x);
        self.last_dist = self.euclid_to(s1, x);
        self.note_winner(s1);
        // 2. age the edges of s1.
        for k in 0..self.adj[s1].len() {
            let n = self.adj[s1][k].to as usize;
            self.adj[s1][k].age += 1;
            self.link_mut(n, s1).expect("symmetric").age += 1;
        }
        // 3. squared error.
        self.errors[s1] += d1 * d1;
        // 4. move s1 and its current neighbours.
        self.adapt(s1, x, self.params.eta_bmu);
        for k in 0..self.adj[s1].len() {
            let n = self.adj[s1][k].to as usize;
            self.adapt(n, x, self.params.eta_n);
        }
        // 5. refresh / create (s1, s2).
        self.refresh_edge(s1, s2);
        // 6. only s1's edges aged, so only they can expire.
        let amax = self.params.max_edge_age;
        let expired: Vec<usize> = self.adj[s1]
            .iter()
            .filter(|l| l.age > amax)
            .map(|l| l.to as usize)
            .collect();
        let mut orphans: Vec<usize> = Vec::new();
        for &n in &expired {
            self.remove_edge(s1, n);
            if self.adj[n].is_empty() {
                orphans.push(n);
            }
        }
        // s1 keeps its edge to s2 (age 0), so it never becomes an orphan here.
        orphans.sort_unstable();
        for &n in orphans.iter().rev() {
            self.remove_neuron(n);
        }
        // 7. insertion.
        if self.can_insert() {
            if let Some((q, f)) = self.insertion_pair() {
                self.insert(q, f, false);
            }
        }
        // 8. decay.
        let d = self.params.error_decay;
        self.errors.iter_mut().for_each(|e| *e *= d);
    }

    fn step_neupy(&mut self, x: &[f64]) {
        let (s1, s2, d1) = self.bmu2(x);
        self.last_dist = self.euclid_to(s1, x);
        self.note_winner(s1);
        // 2. plain error, winner moves first.
        self.errors[s1] += d1;
        self.adapt(s1, x, self.params.eta_bmu);
        // 3. refresh / create (s1, s2).
        self.refresh_edge(s1, s2);
        // 4. expire or age-and-move every neighbour (s2 included).
        let amax = self.params.max_edge_age;
        let neighbours: Vec<usize> = self.adj[s1].iter().map(|l| l.to as usize).collect();
        let mut orphans = Vec::new();
        for n in neighbours {
            let age = self.edge_age(s1, n).expect("listed neighbour");
            if age >= amax {
                self.remove_edge(s1, n);
                if self.adj[n].is_empty() {
                    orphans.push(n);
                }
            } else {
                self.link_mut(s1, n).expect("listed").age += 1;
                self.link_mut(n, s1).expect("symmetric").age += 1;
                self.adapt(n, x, self.params.eta_n);
            }
        }
        orphans.sort_unstable();
        for &n in orphans.iter().rev() {
            self.remove_neuron(n);
        }
        // 5. insertion with e_r = 0.
        if self.can_insert() {
            if let Some((q, f)) = self.insertion_pair() {
                self.insert(q, f, true);
            }
        }
        // 6. decay.
        let d = self.params.error_decay;
        self.errors.iter_mut().for_each(|e| *e *= d);
    }

    fn euclid_to(&self, i: usize, x: &[f64]) -> f64 {
        self.cols
            .iter()
            .zip(x)
            .map(|(c, v)| (v - c[i]) * (v - c[i]))
            .sum::<f64>()
            .sqrt()
    }
}

impl Model for Gng {
    fn kind(&self) -> ModelKind {
        ModelKind::Gng
    }

    fn present(&mut self, x: &[f64], _trajectory_start: bool) {
        debug_assert_eq!(x.len(), self.dof);
        self.t += 1;
        match self.params.variant {
            GngVariant::Fritzke => self.step_fritzke(x),
            GngVariant::NeupyCompat => self.step_neupy(x),
        }
    }

    fn n_neurons(&self) -> usize {
        self.n()
    }

    fn n_edges(&self) -> usize {
        self.n_edges
    }

    fn graph(&self) -> Graph {
        let n = self.n();
        let mut w = Vec::with_capacity(n * self.dof);
        for i in 0..n {
            w.extend(self.cols.iter().map(|c| c[i]));
        }
        let edges = self
            .edges_with_ages()
            .into_iter()
            .map(|(a, b, _)| [a, b])
            .collect();
        Graph::new(self.dof, w, edges).expect("a GNG's edges are valid")
    }

    fn steps(&self) -> u64 {
        self.t
    }

    fn dof(&self) -> usize {
        self.dof
    }

    fn last_bmu_distance(&self) -> Option<f64> {
        self.last_dist.is_finite().then_some(self.last_dist)
    }

    fn deleted_neurons(&self) -> u64 {
        self.deleted
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    /// The reference: `Norm::dw` on every neuron, strict `<` in index order.
    fn brute(g: &Gng, x: &[f64]) -> (usize, usize, f64) {
        let d: Vec<f64> = (0..g.n())
            .map(|i| g.params.norm.dw(x, &g.weight(i)))
            .collect();
        let mut s1 = usize::MAX;
        for i in 0..d.len() {
            if !g.recent.contains(&(i as u32)) && (s1 == usize::MAX || d[i] < d[s1]) {
                s1 = i;
            }
        }
        let mut s2 = usize::MAX;
        for i in 0..d.len() {
            if i != s1 && (s2 == usize::MAX || d[i] < d[s2]) {
                s2 = i;
            }
        }
        (s1, s2, d[s1])
    }

    #[test]
    fn pruned_bmu_search_equals_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for norm in [Norm::Euclid, Norm::EuclidCos] {
            for blocked in [0usize, 2] {
                let p = GngParams {
                    norm,
                    blocked,
                    ..GngParams::default()
                };
                let mut w: Vec<Vec<f64>> = (0..300)
                    .map(|_| (0..6).map(|_| rng.random_range(-2.0..2.0)).collect())
                    .collect();
                // Exact duplicates and a zero vector exercise ties and the cos guard.
                w[17] = w[3].clone();
                w[40] = vec![0.0; 6];
                let mut g = Gng::with_weights(&p, &w, 1).unwrap();
                g.recent.extend([5u32, 3]);
                g.recent.truncate(blocked);
                for k in 0..2000 {
                    let x: Vec<f64> = if k % 7 == 0 {
                        w[3].clone()
                    } else {
                        (0..6).map(|_| rng.random_range(-2.0..2.0)).collect()
                    };
                    let want = brute(&g, &x);
                    let got = g.bmu2(&x);
                    assert_eq!(got.0, want.0, "{norm:?} B={blocked}");
                    assert_eq!(got.1, want.1, "{norm:?} B={blocked}");
                    assert_eq!(got.2.to_bits(), want.2.to_bits());
                }
            }
        }
    }
}

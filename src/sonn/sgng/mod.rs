//! Segment Growing Neural Gas, SGNG (SPEC §7; Vergara, Estévez, Serrano 2016/2017).
//!
//! **Reconstructed, low confidence**: no public implementation or full text was
//! available. The unit is a linear segment `(a, b)` between two nodes; the input is a
//! trajectory portion `x_{t−τ} → x_t` chosen by a chord/arc linearity test; the Best
//! Matching Linear Segment (BMLS) minimises midpoint distance plus a directed
//! parallelism term. Topological edges join the 1st and 2nd BMLS, temporal edges
//! join the BMLS of consecutive steps. Every open choice is a documented option in
//! [`SgngParams`] (see `docs/models-grow.md`).
//!
//! Each segment owns its two nodes: segment i has nodes `2i` (a) and `2i + 1` (b)
//! in [`Model::graph`]. Removal is order-preserving, as in the other growing models.

use std::collections::VecDeque;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

mod geometry;

use geometry::Portion;
pub use geometry::{planning_edges, portion_tau};

use super::distance::dist2;
use super::growing::insertion::{self, Split};
use super::growing::winners::{self, Blocked, SearchState};
use super::growing::{Arcs, Edges};
use super::params::{self, ParamError};
use super::{Init, Model, ModelCore, ModelKind};
use crate::graph::Graph;

/// When the temporal edges at the BMLS age.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TemporalAging {
    /// Only when a temporal link `s_prev → s1` is created or refreshed (SPEC §7 step 4, literal).
    #[default]
    OnNewLink,
    /// Whenever s1 wins, like the topological edges.
    EveryWin,
}

/// SGNG parameters. `Default` = the GNG paper run (test 9.4) plus §7's reconstruction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SgngParams {
    /// Start size in nodes; ⌊start_size/2⌋ segments are created (paper: 4 → 2 segments).
    pub start_size: usize,
    /// ε_b for the BMLS's two nodes.
    pub eta_bmu: f64,
    /// ε_n for the nodes of topological neighbour segments.
    pub eta_n: f64,
    /// Insertion every λ steps.
    pub lambda: u64,
    /// ζ: segment error decay per step.
    pub error_decay: f64,
    /// δ: error multiplier of q and f at insertion (Fritzke semantics).
    pub delta: f64,
    /// Edges (topological and temporal) older than this are removed.
    pub max_edge_age: u32,
    /// Cap on nodes; absent = unlimited.
    pub max_nodes: Option<usize>,
    /// ρ: a portion is linear while chord ≥ ρ·arc length.
    pub rho: f64,
    /// τ_max: longest portion, in steps back.
    pub tau_max: usize,
    /// Weight of `d_par` in the distance; absent = ½‖u‖ (the portion's half chord, so
    /// both terms are in radians).
    pub parallel_scale: Option<f64>,
    /// Directed cosine `1 − cos∠(v, u)` (default) or undirected `1 − |cos|`.
    pub directed: bool,
    /// When temporal edges age.
    pub temporal_aging: TemporalAging,
    /// Put temporal links `(b_i, a_j)` into the planning graph.
    pub graph_temporal: bool,
}

impl Default for SgngParams {
    fn default() -> Self {
        SgngParams {
            start_size: 4,
            eta_bmu: 0.06,
            eta_n: 0.005,
            lambda: 20,
            error_decay: 0.995,
            delta: 0.3,
            max_edge_age: 100,
            max_nodes: None,
            rho: 0.99,
            tau_max: 8,
            parallel_scale: None,
            directed: true,
            temporal_aging: TemporalAging::OnNewLink,
            graph_temporal: true,
        }
    }
}

impl SgngParams {
    /// Checks every value's range; the error names the preset key.
    pub fn validate(&self) -> Result<(), ParamError> {
        params::check(
            "start_size",
            self.start_size,
            self.start_size >= 4,
            ">= 4 (two segments: a BMLS and a second BMLS)",
        )?;
        params::growth(
            self.eta_bmu,
            self.eta_n,
            self.lambda,
            ("error_decay", self.error_decay),
            self.delta,
        )?;
        params::check(
            "rho",
            self.rho,
            self.rho > 0.0 && self.rho <= 1.0,
            "in (0, 1]",
        )?;
        params::check(
            "tau_max",
            self.tau_max,
            (1..=1000).contains(&self.tau_max),
            "an integer in 1..=1000",
        )?;
        if let Some(s) = self.parallel_scale {
            params::check(
                "parallel_scale",
                s,
                s >= 0.0 && s.is_finite(),
                ">= 0, or absent for ½‖u‖",
            )?;
        }
        params::max_nodes(self.max_nodes, self.start_size)?;
        Ok(())
    }
}

/// An SGNG network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sgng {
    params: SgngParams,
    dof: usize,
    /// Start nodes a: `dof` columns over segments.
    a: Vec<Vec<f64>>,
    /// End nodes b.
    b: Vec<Vec<f64>>,
    /// Segment errors.
    err: Vec<f64>,
    topo: Edges,
    temporal: Arcs,
    t: u64,
    /// The current trajectory's last `tau_max + 1` samples, oldest first.
    hist: VecDeque<Vec<f64>>,
    /// BMLS of the previous step of the same trajectory.
    prev: Option<usize>,
    deleted: u64,
    last_dist: Option<f64>,
    last_tau: usize,
    rng: ChaCha8Rng,
    #[serde(skip)]
    search: SearchState,
}

impl Sgng {
    /// ⌊start_size/2⌋ segments from random distinct pairs of consecutive samples
    /// (inside one trajectory), no edges.
    pub fn new(params: &SgngParams, init: &Init) -> Result<Sgng, ParamError> {
        params.validate()?;
        let data = init.data;
        let pairs: Vec<usize> = (0..data.n_trajectories())
            .flat_map(|t| {
                let start: usize = (0..t).map(|k| data.trajectory_len(k)).sum();
                (start..start + data.trajectory_len(t).saturating_sub(1)).collect::<Vec<_>>()
            })
            .collect();
        let n_seg = params.start_size / 2;
        if pairs.len() < n_seg {
            return Err(ParamError::Data(format!(
                "{} pairs of consecutive samples, but {n_seg} start segments need distinct pairs: give longer trajectories",
                pairs.len()
            )));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(init.seed);
        let picks = rand::seq::index::sample(&mut rng, pairs.len(), n_seg);
        let segs: Vec<(Vec<f64>, Vec<f64>)> = picks
            .iter()
            .map(|p| {
                let k = pairs[p];
                (data.sample(k).to_vec(), data.sample(k + 1).to_vec())
            })
            .collect();
        let mut s = Self::empty(params, data.dof(), rng);
        for (a, b) in &segs {
            s.push_segment(a, b, 0.0);
        }
        Ok(s)
    }

    /// A network with the given segments `(a, b)` and no edges (pins hand-computed cases).
    pub fn with_segments(
        params: &SgngParams,
        dof: usize,
        segments: &[(Vec<f64>, Vec<f64>)],
    ) -> Result<Sgng, ParamError> {
        let p = SgngParams {
            start_size: 2 * segments.len(),
            ..params.clone()
        };
        p.validate()?;
        if segments
            .iter()
            .any(|(a, b)| a.len() != dof || b.len() != dof)
        {
            return Err(ParamError::Data(format!(
                "every segment end needs {dof} values"
            )));
        }
        let mut s = Self::empty(&p, dof, ChaCha8Rng::seed_from_u64(0));
        for (a, b) in segments {
            s.push_segment(a, b, 0.0);
        }
        Ok(s)
    }

    fn empty(params: &SgngParams, dof: usize, rng: ChaCha8Rng) -> Sgng {
        Sgng {
            params: params.clone(),
            dof,
            a: vec![Vec::new(); dof],
            b: vec![Vec::new(); dof],
            err: Vec::new(),
            topo: Edges::new(0),
            temporal: Arcs::new(0),
            t: 0,
            hist: VecDeque::new(),
            prev: None,
            deleted: 0,
            last_dist: None,
            last_tau: 0,
            rng,
            search: SearchState::default(),
        }
    }

    fn push_segment(&mut self, a: &[f64], b: &[f64], e: f64) {
        for (c, v) in self.a.iter_mut().zip(a) {
            c.push(*v);
        }
        for (c, v) in self.b.iter_mut().zip(b) {
            c.push(*v);
        }
        self.err.push(e);
        self.topo.push_node();
        self.temporal.push_node();
    }

    fn remove_segment(&mut self, i: usize) {
        for c in self.a.iter_mut().chain(self.b.iter_mut()) {
            c.remove(i);
        }
        self.err.remove(i);
        self.topo.remove_node(i);
        self.temporal.remove_node(i);
        self.deleted += 1;
        self.prev = match self.prev {
            Some(p) if p == i => None,
            Some(p) if p > i => Some(p - 1),
            other => other,
        };
    }

    /// The parameters.
    pub fn params(&self) -> &SgngParams {
        &self.params
    }

    /// Number of segments.
    pub fn n_segments(&self) -> usize {
        self.err.len()
    }

    /// Start node of segment i.
    pub fn a(&self, i: usize) -> Vec<f64> {
        self.a.iter().map(|c| c[i]).collect()
    }

    /// End node of segment i.
    pub fn b(&self, i: usize) -> Vec<f64> {
        self.b.iter().map(|c| c[i]).collect()
    }

    /// Segment errors.
    pub fn errors(&self) -> &[f64] {
        &self.err
    }

    /// Topological edges between segments, `(min, max, age)`.
    pub fn topological(&self) -> Vec<(u32, u32, u32)> {
        self.topo.pairs_with_ages()
    }

    /// Temporal arcs `(from, to, age)`.
    pub fn temporal(&self) -> Vec<(u32, u32, u32)> {
        self.temporal.arcs()
    }

    /// τ of the last portion (0 if the last sample had none).
    pub fn last_tau(&self) -> usize {
        self.last_tau
    }

    /// `d(S, P)` of every segment for the portion `p_minus → p_plus`.
    pub fn distances(&self, p_minus: &[f64], p_plus: &[f64]) -> Vec<f64> {
        let mut out = Vec::new();
        self.distances_into(p_minus, p_plus, &mut out);
        out
    }

    fn distances_into(&self, p_minus: &[f64], p_plus: &[f64], out: &mut Vec<f64>) {
        let n = self.n_segments();
        let q = Portion::new(p_minus, p_plus, self.params.parallel_scale);
        // Three accumulators per segment, one column at a time (vectorises over segments).
        let mut close = vec![0.0; n];
        let mut dot = vec![0.0; n];
        let mut vv = vec![0.0; n];
        for d in 0..self.dof {
            let (ca, cb) = (&self.a[d][..n], &self.b[d][..n]);
            let (m, ud) = (q.mp[d], q.u[d]);
            for ((((c, p), v2), &av), &bv) in close
                .iter_mut()
                .zip(dot.iter_mut())
                .zip(vv.iter_mut())
                .zip(ca)
                .zip(cb)
            {
                let diff = 0.5 * (av + bv) - m;
                let v = bv - av;
                *c += diff * diff;
                *p += v * ud;
                *v2 += v * v;
            }
        }
        out.clear();
        out.resize(n, 0.0);
        let directed = self.params.directed;
        for (((o, &c), &p), &v2) in out.iter_mut().zip(&close).zip(&dot).zip(&vv) {
            *o = q.distance(c, p, v2, directed);
        }
    }

    /// Exact `d(S_i, P)`, the same operations in the same order as `distances_into`.
    #[inline]
    fn seg_one(&self, i: usize, q: &Portion) -> f64 {
        let (mut c, mut p, mut v2) = (0.0, 0.0, 0.0);
        for d in 0..self.dof {
            let (av, bv) = (self.a[d][i], self.b[d][i]);
            let diff = 0.5 * (av + bv) - q.mp[d];
            let v = bv - av;
            c += diff * diff;
            p += v * q.u[d];
            v2 += v * v;
        }
        q.distance(c, p, v2, self.params.directed)
    }

    /// Exact BMLS and second BMLS with the shared pruned search: `d ≥ d_close`, so one
    /// pass computes `d_close²` for all segments as lower bounds, and only segments with
    /// `d_close ≤ U` get the full distance (same result as the full scan).
    fn select(&mut self, p_minus: &[f64], p_plus: &[f64]) -> (usize, usize, f64) {
        let n = self.n_segments();
        let q = Portion::new(p_minus, p_plus, self.params.parallel_scale);
        let mut lb = std::mem::take(&mut self.search.buf);
        let exact = |i| self.seg_one(i, &q);
        let none = Blocked::none();
        let found = if self.search.exhaustive {
            None
        } else {
            lb.clear();
            lb.resize(n, 0.0);
            for ((ca, cb), &m) in self.a.iter().zip(&self.b).zip(&q.mp) {
                for ((l, &av), &bv) in lb.iter_mut().zip(&ca[..n]).zip(&cb[..n]) {
                    let diff = 0.5 * (av + bv) - m;
                    *l += diff * diff;
                }
            }
            let hints = winners::hints(self.search.last, &self.topo);
            // Slack: the parallel term may round a hair below 0.
            let threshold = |u2: f64| {
                let lim = u2 * (1.0 + 1e-9) + q.scale * 1e-12 + 1e-300;
                lim * lim
            };
            winners::pruned(&lb, &hints, &none, exact, threshold)
        };
        let picked = match found {
            Some(((s1, d1), (s2, _))) => (s1, s2, d1),
            None => {
                let (s1, s2) = winners::full_scan(n, &none, exact);
                (s1, s2, exact(s1))
            }
        };
        self.search.buf = lb;
        picked
    }

    /// Use the full scan instead of the pruned search (same results; test reference).
    pub fn set_exhaustive_search(&mut self, on: bool) {
        self.search.exhaustive = on;
    }

    fn adapt(&mut self, i: usize, eps: f64, p_minus: &[f64], p_plus: &[f64]) {
        for (c, v) in self.a.iter_mut().zip(p_minus) {
            c[i] += eps * (v - c[i]);
        }
        for (c, v) in self.b.iter_mut().zip(p_plus) {
            c[i] += eps * (v - c[i]);
        }
    }

    fn step(&mut self, x: &[f64]) {
        let hist: Vec<&[f64]> = self.hist.iter().map(|v| v.as_slice()).collect();
        let tau = portion_tau(&hist, self.params.rho, self.params.tau_max);
        self.last_tau = tau;
        let p_minus = hist[hist.len() - 1 - tau].to_vec();
        let p_plus = x.to_vec();
        let (s1, s2, d1) = self.select(&p_minus, &p_plus);
        self.search.last = Some((s1, s2));
        self.last_dist = Some(dist2(x, &self.b(s1)).sqrt());
        // 1. adaptation of the BMLS and its topological neighbours.
        self.adapt(s1, self.params.eta_bmu, &p_minus, &p_plus);
        for k in 0..self.topo.degree(s1) {
            let n = self.topo.neighbors(s1)[k].0 as usize;
            self.adapt(n, self.params.eta_n, &p_minus, &p_plus);
        }
        // 2. error.
        self.err[s1] += d1 * d1;
        // 3. topological edges: age, then create/refresh (s1, s2) at 0.
        self.topo.age_incident(s1, None);
        self.topo.connect(s1, s2);
        // 4. temporal edges.
        let link = self.prev.filter(|&p| p != s1);
        if let Some(p) = link {
            self.temporal.connect(p, s1);
        }
        if link.is_some() || self.params.temporal_aging == TemporalAging::EveryWin {
            self.temporal.age_incident(s1, link.map(|p| (p, s1)));
        }
        // 5. expiry; segments that lost their last connection of either kind go.
        let max = self.params.max_edge_age;
        let mut touched = self.topo.expire_incident(s1, max);
        touched.extend(self.temporal.expire_incident(s1, max));
        touched.push(s1);
        touched.sort_unstable();
        touched.dedup();
        let lost: Vec<usize> = touched
            .into_iter()
            .filter(|&i| self.topo.degree(i) == 0 && self.temporal.degree(i) == 0)
            .collect();
        self.prev = Some(s1);
        for &i in lost.iter().rev() {
            self.remove_segment(i);
        }
    }

    fn insert(&mut self) {
        let Some((q, f)) = insertion::insertion_pair(&self.err, &self.topo) else {
            return;
        };
        let mid = |x: Vec<f64>, y: Vec<f64>| -> Vec<f64> {
            x.iter().zip(&y).map(|(p, q)| 0.5 * (p + q)).collect()
        };
        let al = mid(self.a(q), self.a(f));
        let bl = mid(self.b(q), self.b(f));
        let el = insertion::split(&mut self.err, q, f, self.params.delta, Split::Fritzke);
        self.push_segment(&al, &bl, el);
        let l = self.n_segments() - 1;
        insertion::rewire(&mut self.topo, q, f, l);
    }

    fn planning_graph_edges(&self) -> Vec<[u32; 2]> {
        let n = self.n_segments();
        let a: Vec<Vec<f64>> = (0..n).map(|i| self.a(i)).collect();
        let b: Vec<Vec<f64>> = (0..n).map(|i| self.b(i)).collect();
        let temporal: Vec<(u32, u32)> = if self.params.graph_temporal {
            self.temporal
                .arcs()
                .iter()
                .map(|&(i, j, _)| (i, j))
                .collect()
        } else {
            Vec::new()
        };
        planning_edges(&a, &b, &self.topo.pairs(), &temporal)
    }

    /// The random generator (kept for checkpoints).
    pub fn rng(&self) -> &ChaCha8Rng {
        &self.rng
    }
}

impl Model for Sgng {
    fn kind(&self) -> ModelKind {
        ModelKind::Sgng
    }

    /// A trajectory's first sample has no portion: it only starts the history. The global
    /// step counter, the insertion schedule and the decay still advance [D].
    fn present(&mut self, x: &[f64], trajectory_start: bool) {
        assert_eq!(x.len(), self.dof, "sample has the wrong number of joints");
        self.t += 1;
        if trajectory_start {
            self.hist.clear();
            self.prev = None;
        }
        self.hist.push_back(x.to_vec());
        while self.hist.len() > self.params.tau_max + 1 {
            self.hist.pop_front();
        }
        if self.hist.len() >= 2 {
            self.step(x);
        } else {
            self.last_tau = 0;
            self.last_dist = None;
        }
        // 6. insertion (two new nodes).
        if self.t.is_multiple_of(self.params.lambda)
            && params::room_for(self.params.max_nodes, 2 * self.n_segments(), 2)
        {
            self.insert();
        }
        // 7. decay.
        let z = self.params.error_decay;
        self.err.iter_mut().for_each(|e| *e *= z);
    }

    fn core(&self) -> &dyn ModelCore {
        self
    }
}

impl ModelCore for Sgng {
    fn n_neurons(&self) -> usize {
        2 * self.n_segments()
    }

    fn n_edges(&self) -> usize {
        let mut e = self.planning_graph_edges();
        for p in e.iter_mut() {
            *p = [p[0].min(p[1]), p[0].max(p[1])];
        }
        e.sort_unstable();
        e.dedup();
        e.len()
    }

    fn graph(&self) -> Graph {
        let n = self.n_segments();
        let mut w = Vec::with_capacity(2 * n * self.dof);
        for i in 0..n {
            w.extend(self.a(i));
            w.extend(self.b(i));
        }
        Graph::new(self.dof, w, self.planning_graph_edges())
            .expect("segments own distinct nodes: no self-loops")
    }

    fn steps(&self) -> u64 {
        self.t
    }

    fn dof(&self) -> usize {
        self.dof
    }

    fn last_bmu_distance(&self) -> Option<f64> {
        self.last_dist
    }

    fn deleted_neurons(&self) -> u64 {
        2 * self.deleted
    }
}

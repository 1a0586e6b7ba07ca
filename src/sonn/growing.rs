//! Shared machinery of the growing context models MGNG (§5) and γ-GNG (§6):
//! an edge store with ages, a structure-of-arrays neuron store with an exact
//! brute-force BMU search, and the growth step itself ([`ContextGng`]).
//!
//! MGNG is [`ContextGng`] with depth K = 1 and win-counter insertion; γ-GNG is the
//! same code with K ≥ 1. Keeping one implementation is what makes "γ-GNG with
//! K = 1 ≡ MGNG" hold step by step.
//!
//! Neuron removal is order-preserving (later indices shift down by one), so the
//! "ties → lowest index" rule keeps meaning "the oldest neuron" after deletions.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::context::{ContextReset, GammaContext};
use super::distance::Norm;
use super::{Init, ParamError};
use crate::graph::Graph;

// ---------------------------------------------------------------------------
// Edges with ages
// ---------------------------------------------------------------------------

/// Undirected edges with integer ages, as per-node adjacency lists `(neighbour, age)`.
/// Both directions are stored and kept equal, so a node's incident edges are one slice.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Edges {
    adj: Vec<Vec<(u32, u32)>>,
    count: usize,
}

impl Edges {
    /// `n` isolated nodes.
    pub fn new(n: usize) -> Self {
        Edges {
            adj: vec![Vec::new(); n],
            count: 0,
        }
    }

    /// Appends an isolated node.
    pub fn push_node(&mut self) {
        self.adj.push(Vec::new());
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.adj.len()
    }

    /// Number of undirected edges.
    pub fn count(&self) -> usize {
        self.count
    }

    /// `(neighbour, age)` of node `i`, in creation order.
    pub fn neighbors(&self, i: usize) -> &[(u32, u32)] {
        &self.adj[i]
    }

    /// Degree of node `i`.
    pub fn degree(&self, i: usize) -> usize {
        self.adj[i].len()
    }

    /// Age of edge `{i, j}`, if it exists.
    pub fn age(&self, i: usize, j: usize) -> Option<u32> {
        self.adj[i]
            .iter()
            .find(|(n, _)| *n as usize == j)
            .map(|&(_, a)| a)
    }

    fn set_half(&mut self, i: usize, j: usize, age: u32) -> bool {
        match self.adj[i].iter_mut().find(|(n, _)| *n as usize == j) {
            Some(e) => {
                e.1 = age;
                true
            }
            None => {
                self.adj[i].push((j as u32, age));
                false
            }
        }
    }

    /// Creates edge `{i, j}` with age 0, or resets its age to 0.
    pub fn connect(&mut self, i: usize, j: usize) {
        debug_assert_ne!(i, j, "self-loop");
        let existed = self.set_half(i, j, 0);
        self.set_half(j, i, 0);
        if !existed {
            self.count += 1;
        }
    }

    /// Removes edge `{i, j}`; returns whether it existed.
    pub fn disconnect(&mut self, i: usize, j: usize) -> bool {
        let before = self.adj[i].len();
        self.adj[i].retain(|(n, _)| *n as usize != j);
        if self.adj[i].len() == before {
            return false;
        }
        self.adj[j].retain(|(n, _)| *n as usize != i);
        self.count -= 1;
        true
    }

    /// Adds 1 to the age of every edge at `i`, except the edge to `except`.
    pub fn age_incident(&mut self, i: usize, except: Option<usize>) {
        for k in 0..self.adj[i].len() {
            let (j, _) = self.adj[i][k];
            if Some(j as usize) == except {
                continue;
            }
            self.adj[i][k].1 += 1;
            let a = self.adj[i][k].1;
            self.set_half(j as usize, i, a);
        }
    }

    /// Removes the edges at `i` older than `max_edge_age` (age > max_edge_age) and returns the
    /// nodes (endpoints of removed edges, `i` included) left without any edge, ascending.
    /// Only the winner's edges age, so only they can expire.
    pub fn expire_incident(&mut self, i: usize, max_edge_age: u32) -> Vec<usize> {
        let old: Vec<usize> = self.adj[i]
            .iter()
            .filter(|(_, a)| *a > max_edge_age)
            .map(|(j, _)| *j as usize)
            .collect();
        let mut lost = Vec::new();
        for &j in &old {
            self.disconnect(i, j);
            if self.adj[j].is_empty() {
                lost.push(j);
            }
        }
        if !old.is_empty() && self.adj[i].is_empty() {
            lost.push(i);
        }
        lost.sort_unstable();
        lost
    }

    /// Removes node `i` (its edges too); nodes above `i` shift down by one.
    pub fn remove_node(&mut self, i: usize) {
        let nb: Vec<usize> = self.adj[i].iter().map(|(j, _)| *j as usize).collect();
        for j in nb {
            self.disconnect(i, j);
        }
        self.adj.remove(i);
        let iu = i as u32;
        for list in &mut self.adj {
            for e in list.iter_mut() {
                if e.0 > iu {
                    e.0 -= 1;
                }
            }
        }
    }

    /// Every edge once, as `[min, max]`, sorted.
    pub fn pairs(&self) -> Vec<[u32; 2]> {
        let mut v = Vec::with_capacity(self.count);
        for (i, list) in self.adj.iter().enumerate() {
            for &(j, _) in list {
                if (i as u32) < j {
                    v.push([i as u32, j]);
                }
            }
        }
        v.sort_unstable();
        v
    }

    /// Every edge once with its age, as `(min, max, age)`, sorted.
    pub fn pairs_with_ages(&self) -> Vec<(u32, u32, u32)> {
        let mut v = Vec::with_capacity(self.count);
        for (i, list) in self.adj.iter().enumerate() {
            for &(j, a) in list {
                if (i as u32) < j {
                    v.push((i as u32, j, a));
                }
            }
        }
        v.sort_unstable();
        v
    }
}

// ---------------------------------------------------------------------------
// Neuron store (structure of arrays) and BMU search
// ---------------------------------------------------------------------------

/// `1/‖x‖`, or 0 when `‖x‖ < 1e-12` (where the cosine term is dropped, SPEC §0.2).
#[inline]
pub fn inv_norm(x: &[f64]) -> f64 {
    let n = super::distance::norm(x);
    if n < 1e-12 {
        0.0
    } else {
        1.0 / n
    }
}

/// Neurons as columns: `w[d][i]`, `c[(k−1)·dof + d][i]`, plus the cached `1/‖w_i‖`
/// and the counter/error `e_i`. Columns let the distance loop run over contiguous
/// memory so the compiler vectorises it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Neurons {
    dof: usize,
    depth: usize,
    w: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    winv: Vec<f64>,
    /// Win counter (MGNG) or accumulated error (Fritzke insertion).
    pub e: Vec<f64>,
}

/// Neurons per block of the distance loop: small enough for the partial sums to stay in L1.
const BLOCK: usize = 256;

impl Neurons {
    /// No neurons, `dof` joints, `depth` contexts each.
    pub fn new(dof: usize, depth: usize) -> Self {
        Neurons {
            dof,
            depth,
            w: vec![Vec::new(); dof],
            c: vec![Vec::new(); dof * depth],
            winv: Vec::new(),
            e: Vec::new(),
        }
    }

    /// Number of neurons.
    pub fn len(&self) -> usize {
        self.winv.len()
    }

    /// True if there are none.
    pub fn is_empty(&self) -> bool {
        self.winv.is_empty()
    }

    /// Appends a neuron with weight `w`, contexts `c` (flat `K × dof`) and counter `e`.
    pub fn push(&mut self, w: &[f64], c: &[f64], e: f64) {
        for (col, v) in self.w.iter_mut().zip(w) {
            col.push(*v);
        }
        for (col, v) in self.c.iter_mut().zip(c) {
            col.push(*v);
        }
        self.winv.push(inv_norm(w));
        self.e.push(e);
    }

    /// Removes neuron `i`; later neurons shift down.
    pub fn remove(&mut self, i: usize) {
        for col in self.w.iter_mut().chain(self.c.iter_mut()) {
            col.remove(i);
        }
        self.winv.remove(i);
        self.e.remove(i);
    }

    /// Weight of neuron `i` (copied out of the columns).
    pub fn weight(&self, i: usize) -> Vec<f64> {
        self.w.iter().map(|col| col[i]).collect()
    }

    /// Contexts of neuron `i`, flat `K × dof`.
    pub fn contexts(&self, i: usize) -> Vec<f64> {
        self.c.iter().map(|col| col[i]).collect()
    }

    /// All weights, row-major `n × dof`.
    pub fn weights_flat(&self) -> Vec<f64> {
        let n = self.len();
        let mut out = Vec::with_capacity(n * self.dof);
        for i in 0..n {
            out.extend(self.w.iter().map(|col| col[i]));
        }
        out
    }

    /// Moves neuron `i` toward `x` (weight) and `g` (contexts) by `eps`.
    pub fn adapt(&mut self, i: usize, eps: f64, x: &[f64], g: &[f64]) {
        for (col, xv) in self.w.iter_mut().zip(x) {
            col[i] += eps * (xv - col[i]);
        }
        for (col, gv) in self.c.iter_mut().zip(g) {
            col[i] += eps * (gv - col[i]);
        }
        let w = self.weight(i);
        self.winv[i] = inv_norm(&w);
    }

    /// Fills `out[i]` with `a[0]·Dw(x, w_i)² + Σ_k a[k]·‖g_k − c_i^k‖²` for every neuron.
    /// `a` holds `α_0..α_K`; `g` the global contexts, flat `K × dof`.
    pub fn distances(&self, norm: Norm, x: &[f64], g: &[f64], a: &[f64], out: &mut Vec<f64>) {
        let n = self.len();
        out.clear();
        out.resize(n, 0.0);
        let xinv = inv_norm(x);
        let dof = self.dof;
        let mut d2 = [0.0f64; BLOCK];
        let mut dot = [0.0f64; BLOCK];
        let mut cx = [0.0f64; BLOCK];
        let mut start = 0;
        while start < n {
            let end = (start + BLOCK).min(n);
            let m = end - start;
            let (d2, dot, cx) = (&mut d2[..m], &mut dot[..m], &mut cx[..m]);
            d2.fill(0.0);
            dot.fill(0.0);
            cx.fill(0.0);
            for (col, &xv) in self.w.iter().zip(x) {
                for ((s, p), &wv) in d2.iter_mut().zip(dot.iter_mut()).zip(&col[start..end]) {
                    let diff = xv - wv;
                    *s += diff * diff;
                    *p += xv * wv;
                }
            }
            for k in 0..self.depth {
                let ak = a[k + 1];
                let mut part = [0.0f64; BLOCK];
                let part = &mut part[..m];
                for d in 0..dof {
                    let gv = g[k * dof + d];
                    for (s, &cv) in part.iter_mut().zip(&self.c[k * dof + d][start..end]) {
                        let diff = gv - cv;
                        *s += diff * diff;
                    }
                }
                for (s, p) in cx.iter_mut().zip(part.iter()) {
                    *s += ak * p;
                }
            }
            let o = &mut out[start..end];
            let winv = &self.winv[start..end];
            match norm {
                Norm::Euclid => {
                    for ((o, &s), &c) in o.iter_mut().zip(d2.iter()).zip(cx.iter()) {
                        *o = a[0] * s + c;
                    }
                }
                Norm::EuclidCos => {
                    for ((((o, &s), &p), &c), &wi) in o
                        .iter_mut()
                        .zip(d2.iter())
                        .zip(dot.iter())
                        .zip(cx.iter())
                        .zip(winv)
                    {
                        let cos = if wi == 0.0 || xinv == 0.0 {
                            0.0
                        } else {
                            1.0 - p * xinv * wi
                        };
                        let dw = s.sqrt() + cos;
                        *o = a[0] * dw * dw + c;
                    }
                }
            }
            start = end;
        }
    }
}

/// What one sample's context distance needs, besides the neuron.
#[derive(Debug, Clone, Copy)]
pub struct DistanceQuery<'a> {
    /// Weight-term norm.
    pub norm: Norm,
    /// The sample.
    pub x: &'a [f64],
    /// `1/‖x‖` ([`inv_norm`]).
    pub xinv: f64,
    /// Global contexts, flat `K × dof`.
    pub g: &'a [f64],
    /// `α_0..α_K`.
    pub a: &'a [f64],
    /// Non-squared (`plain`) merged distance instead of the squared one.
    pub plain: bool,
}

impl<'a> DistanceQuery<'a> {
    /// The query for sample `x`.
    pub fn new(norm: Norm, x: &'a [f64], g: &'a [f64], a: &'a [f64], plain: bool) -> Self {
        DistanceQuery {
            norm,
            x,
            xinv: inv_norm(x),
            g,
            a,
            plain,
        }
    }
}

impl Neurons {
    /// Exact distance of neuron `i`, with the same operations in the same order as
    /// [`Neurons::distances`] (so both give bit-identical values).
    #[inline]
    pub fn distance_one(&self, i: usize, q: &DistanceQuery<'_>) -> f64 {
        let DistanceQuery {
            norm,
            x,
            xinv,
            g,
            a,
            plain,
        } = *q;
        let (mut s, mut p) = (0.0, 0.0);
        for (col, &xv) in self.w.iter().zip(x) {
            let wv = col[i];
            let diff = xv - wv;
            s += diff * diff;
            p += xv * wv;
        }
        let dof = self.dof;
        let mut cx = 0.0;
        for k in 0..self.depth {
            let mut part = 0.0;
            for d in 0..dof {
                let diff = g[k * dof + d] - self.c[k * dof + d][i];
                part += diff * diff;
            }
            cx += a[k + 1] * if plain { part.sqrt() } else { part };
        }
        let dw = match norm {
            Norm::Euclid => s.sqrt(),
            Norm::EuclidCos => {
                let wi = self.winv[i];
                let cos = if wi == 0.0 || xinv == 0.0 {
                    0.0
                } else {
                    1.0 - p * xinv * wi
                };
                s.sqrt() + cos
            }
        };
        if plain {
            a[0] * dw + cx
        } else if norm == Norm::Euclid {
            // Keep the squared form bit-identical to the block pass (no sqrt round trip).
            a[0] * s + cx
        } else {
            a[0] * dw * dw + cx
        }
    }

    /// `‖x − w_i‖²` of every neuron (a vectorised pass over the weight columns only).
    pub fn weight_d2(&self, x: &[f64], out: &mut Vec<f64>) {
        let n = self.len();
        out.clear();
        out.resize(n, 0.0);
        for (col, &xv) in self.w.iter().zip(x) {
            for (o, &wv) in out.iter_mut().zip(&col[..n]) {
                let diff = xv - wv;
                *o += diff * diff;
            }
        }
    }

    /// Exact `(s1, s2, d_s1)` without blocking, by pruning: the context distance is at
    /// least `α_0·‖x − w‖²` (Dw ≥ ‖x − w‖, context terms ≥ 0). The exact distances of a few
    /// likely neurons (the two weight-nearest and `hints`) bound the second-best value `U`;
    /// only neurons with `α_0·‖x − w‖² ≤ U` can be s1 or s2, and only they are evaluated,
    /// in index order, so ties and results equal the full scan's. `hints` only affect speed.
    pub fn best_two(
        &self,
        q: &DistanceQuery<'_>,
        hints: &[usize],
        lb: &mut Vec<f64>,
    ) -> (usize, usize, f64) {
        let n = self.len();
        let (x, a, plain) = (q.x, q.a, q.plain);
        if a[0] <= 0.0 {
            // No weight term, no bound: full scan.
            let d: Vec<f64> = (0..n).map(|i| self.distance_one(i, q)).collect();
            let (s1, s2) = two_best(&d, &[]);
            return (s1, s2, d[s1]);
        }
        self.weight_d2(x, lb);
        let (i1, i2) = two_best(lb, &[]);
        let (mut u1, mut u2) = (f64::INFINITY, f64::INFINITY);
        // The bound must come from distinct neurons: a neuron counted twice would make U
        // its own distance and cut off the true second winner.
        let mut probe: Vec<usize> = [i1, i2]
            .iter()
            .chain(hints)
            .copied()
            .filter(|&i| i < n)
            .collect();
        probe.sort_unstable();
        probe.dedup();
        for &i in &probe {
            let d = self.distance_one(i, q);
            if d < u1 {
                u2 = u1;
                u1 = d;
            } else if d < u2 {
                u2 = d;
            }
        }
        // Slack for rounding between the bound and the exact formula.
        // Squared form: d ≥ a0‖x−w‖²; plain form: d ≥ a0‖x−w‖, i.e. ‖x−w‖² ≤ (U/a0)².
        let thr = if plain {
            (u2 / a[0]).powi(2) * (1.0 + 1e-9) + 1e-300
        } else {
            u2 / a[0] * (1.0 + 1e-9) + 1e-300
        };
        let (mut b1, mut b2) = (usize::MAX, usize::MAX);
        let (mut v1, mut v2) = (f64::INFINITY, f64::INFINITY);
        for (i, &l) in lb.iter().enumerate() {
            if l > thr {
                continue;
            }
            let v = self.distance_one(i, q);
            if v < v2 {
                if v < v1 {
                    b2 = b1;
                    v2 = v1;
                    b1 = i;
                    v1 = v;
                } else {
                    b2 = i;
                    v2 = v;
                }
            }
        }
        if b1 == usize::MAX || b2 == usize::MAX || !thr.is_finite() {
            // NaN/inf data: fall back to the full scan.
            let d: Vec<f64> = (0..n).map(|i| self.distance_one(i, q)).collect();
            let (s1, s2) = two_best(&d, &[]);
            return (s1, s2, d[s1]);
        }
        (b1, b2, v1)
    }
}

/// Winner `s1` (not in `blocked`) and second winner `s2 = argmin_{i≠s1}` of `d`;
/// ties → lowest index (SPEC §0.2). Needs at least two entries and one unblocked.
pub fn two_best(d: &[f64], blocked: &[usize]) -> (usize, usize) {
    if blocked.is_empty() {
        let (mut b1, mut b2) = (usize::MAX, usize::MAX);
        let (mut v1, mut v2) = (f64::INFINITY, f64::INFINITY);
        for (i, &v) in d.iter().enumerate() {
            if v < v2 {
                if v < v1 {
                    b2 = b1;
                    v2 = v1;
                    b1 = i;
                    v1 = v;
                } else {
                    b2 = i;
                    v2 = v;
                }
            }
        }
        // All-infinite distances cannot happen with finite data; keep indices valid anyway.
        if b1 == usize::MAX {
            return (0, 1);
        }
        if b2 == usize::MAX {
            b2 = if b1 == 0 { 1 } else { 0 };
        }
        return (b1, b2);
    }
    let mut s1 = usize::MAX;
    let mut v1 = f64::INFINITY;
    for (i, &v) in d.iter().enumerate() {
        if (v < v1 || s1 == usize::MAX) && !blocked.contains(&i) {
            s1 = i;
            v1 = v;
        }
    }
    let mut s2 = usize::MAX;
    let mut v2 = f64::INFINITY;
    for (i, &v) in d.iter().enumerate() {
        if i != s1 && (v < v2 || s2 == usize::MAX) {
            s2 = i;
            v2 = v;
        }
    }
    (s1, s2)
}

/// Index of the largest value, ties → lowest index.
pub fn argmax(v: &[f64]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, &x) in v.iter().enumerate() {
        if best.is_none_or(|b| x > v[b]) {
            best = Some(i);
        }
    }
    best
}

// ---------------------------------------------------------------------------
// The growth step shared by MGNG and γ-GNG
// ---------------------------------------------------------------------------

/// How the insertion point is chosen and the counters are updated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Insertion {
    /// MGNG (§5): `e_r += 1`; `e_l = δ(e_q+e_f)`, `e_q, e_f ← (1−δ)·e`.
    #[default]
    WinCounter,
    /// Fritzke (§4, γ-GNG option `GngErrorInsertion`): `e_r += d_r(t)` (the context
    /// distance); `e_q, e_f ← δ·e`, then `e_l = e_q`.
    GngError,
}

/// Entropy-controlled α (§3's `EntropyAlpha` recipe), off by default for MGNG/γ-GNG.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EntropyAlpha {
    /// Window length W in steps (0 = one run, N samples).
    #[serde(default)]
    pub window: u64,
    /// Momentum μ.
    #[serde(default = "EntropyAlpha::default_mu")]
    pub mu: f64,
    /// Gain κ.
    #[serde(default = "EntropyAlpha::default_kappa")]
    pub kappa: f64,
    /// Upper clamp α_max.
    #[serde(default = "EntropyAlpha::default_alpha_max")]
    pub alpha_max: f64,
}

impl EntropyAlpha {
    fn default_mu() -> f64 {
        0.9
    }
    fn default_kappa() -> f64 {
        0.1
    }
    fn default_alpha_max() -> f64 {
        0.5
    }
}

impl Default for EntropyAlpha {
    fn default() -> Self {
        EntropyAlpha {
            window: 0,
            mu: Self::default_mu(),
            kappa: Self::default_kappa(),
            alpha_max: Self::default_alpha_max(),
        }
    }
}

/// Controller state of [`EntropyAlpha`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct EntropyState {
    cfg: EntropyAlpha,
    window: u64,
    wins: Vec<u32>,
    in_window: u64,
    h_prev: f64,
    delta: f64,
}

/// Initial α and controller state: with [`EntropyAlpha`], α starts at 0 (the recipe lets
/// the controller raise it); window 0 = `run_len` steps.
fn entropy_state(cfg: &GrowthConfig, run_len: u64) -> (f64, Option<EntropyState>) {
    match &cfg.entropy_alpha {
        None => (cfg.alpha, None),
        Some(e) => {
            let window = if e.window == 0 {
                run_len.max(1)
            } else {
                e.window
            };
            let st = EntropyState {
                cfg: e.clone(),
                window,
                wins: vec![0; cfg.start_size],
                in_window: 0,
                h_prev: 0.0,
                delta: 0.0,
            };
            (0.0, Some(st))
        }
    }
}

/// Everything a [`ContextGng`] needs besides the data (built from MGNG or γ-GNG params).
/// How the second winner s is chosen (SPEC §5 line 6 reads it off the merged distance).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SecondWinner {
    /// The second smallest merged (context) distance, as the listing.
    #[default]
    Merged,
    /// The nearest weight other than r (plain Euclidean), as in GNG.
    Weight,
}

/// The form of the merged distance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MergedDistance {
    /// `α_0·Dw² + Σ α_k‖C_k − c^k‖²` (SPEC §5/§6).
    #[default]
    Squared,
    /// `α_0·Dw + Σ α_k‖C_k − c^k‖` (the non-squared reading).
    Plain,
}

/// The contexts of the start neurons.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContextInit {
    /// `c = w` (SPEC §0.3).
    #[default]
    Weight,
    /// Uniform in the data's per-joint bounding box (Tambos' random contexts).
    Random,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GrowthConfig {
    /// Winner learning rate ε_w.
    pub eta_bmu: f64,
    /// Neighbour learning rate ε_n.
    pub eta_n: f64,
    /// Insertion interval λ.
    pub lambda: u64,
    /// Counter decay η.
    pub counter_decay: f64,
    /// Counter transfer δ (win counter) or multiplier (GNG error).
    pub delta: f64,
    /// Maximum edge age.
    pub max_edge_age: u32,
    /// Network size cap θ (`usize::MAX` = none).
    pub max_nodes: usize,
    /// Start size n0.
    pub start_size: usize,
    /// Weight-term norm.
    pub norm: Norm,
    /// Blocked winners #B.
    pub blocked: usize,
    /// Insertion rule.
    pub insertion: Insertion,
    /// Context depth K.
    pub depth: usize,
    /// Context weight α.
    pub alpha: f64,
    /// Context memory β.
    pub beta: f64,
    /// Context reset at trajectory starts.
    pub reset: ContextReset,
    /// Optional entropy control of α.
    pub entropy_alpha: Option<EntropyAlpha>,
    /// How the second winner is chosen.
    #[serde(default)]
    pub second: SecondWinner,
    /// Squared (default) or plain merged distance.
    #[serde(default)]
    pub merged: MergedDistance,
    /// Start neurons' contexts.
    #[serde(default)]
    pub context_init: ContextInit,
}

/// A growing network with γ-context (K = 1: merge context): MGNG's 18-step listing
/// (SPEC §5) generalised to depth K (§6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContextGng {
    cfg: GrowthConfig,
    dof: usize,
    neurons: Neurons,
    edges: Edges,
    ctx: GammaContext,
    t: u64,
    /// Last B winners (oldest first).
    recent: std::collections::VecDeque<usize>,
    rng: ChaCha8Rng,
    entropy: Option<EntropyState>,
    /// Neurons deleted so far (they lost their last edge).
    deleted: u64,
    /// Euclidean distance of the last sample to its winner's pre-update weight.
    last_dist: Option<f64>,
    #[serde(skip)]
    scratch: Vec<f64>,
    /// Last step's (r, s): search hints only (any value gives the same result).
    #[serde(skip)]
    hint: Option<(usize, usize)>,
    /// Force the full scan (reference for tests of the pruned search).
    #[serde(skip)]
    exhaustive: bool,
}

/// Range checks shared by MGNG and γ-GNG params.
pub(crate) fn check_range(
    key: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), ParamError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            key,
            value: value.to_string(),
            expected,
        })
    }
}

impl GrowthConfig {
    /// Checks every value; the error names the preset key.
    pub fn validate(&self) -> Result<(), ParamError> {
        let unit = |v: f64| (0.0..=1.0).contains(&v);
        check_range(
            "eta_bmu",
            self.eta_bmu,
            unit(self.eta_bmu),
            "0 <= eta_bmu <= 1",
        )?;
        check_range("eta_n", self.eta_n, unit(self.eta_n), "0 <= eta_n <= 1")?;
        check_range(
            "lambda",
            self.lambda as f64,
            self.lambda >= 1,
            "an integer >= 1",
        )?;
        check_range(
            "counter_decay",
            self.counter_decay,
            unit(self.counter_decay),
            "0 <= counter_decay <= 1",
        )?;
        check_range("delta", self.delta, unit(self.delta), "0 <= delta <= 1")?;
        check_range(
            "start_size",
            self.start_size as f64,
            self.start_size >= 2,
            "an integer >= 2 (BMU and second BMU)",
        )?;
        check_range(
            "max_nodes",
            self.max_nodes as f64,
            self.max_nodes >= self.start_size,
            ">= start_size, or absent for no cap",
        )?;
        check_range(
            "blocked",
            self.blocked as f64,
            self.blocked < self.start_size,
            "an integer < start_size, so that an unblocked winner exists",
        )?;
        check_range(
            "depth",
            self.depth as f64,
            (1..=16).contains(&self.depth),
            "an integer in 1..=16",
        )?;
        check_range("alpha", self.alpha, unit(self.alpha), "0 <= alpha <= 1")?;
        check_range("beta", self.beta, unit(self.beta), "0 <= beta <= 1")?;
        if let Some(e) = &self.entropy_alpha {
            check_range("entropy_alpha.mu", e.mu, unit(e.mu), "0 <= mu <= 1")?;
            check_range("entropy_alpha.kappa", e.kappa, e.kappa >= 0.0, ">= 0")?;
            check_range(
                "entropy_alpha.alpha_max",
                e.alpha_max,
                unit(e.alpha_max),
                "0 <= alpha_max <= 1",
            )?;
        }
        Ok(())
    }
}

impl ContextGng {
    /// n0 neurons at random distinct samples (`c = w`, counter 0), no edges (SPEC §0.5).
    pub fn new(cfg: GrowthConfig, init: &Init) -> Result<Self, ParamError> {
        cfg.validate()?;
        let data = init.data;
        let dof = data.dof();
        if data.n_samples() < cfg.start_size {
            return Err(ParamError::Data(format!(
                "{} samples, but start_size = {} distinct samples are needed: give more data or lower start_size",
                data.n_samples(),
                cfg.start_size
            )));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(init.seed);
        let picks = rand::seq::index::sample(&mut rng, data.n_samples(), cfg.start_size);
        let mut neurons = Neurons::new(dof, cfg.depth);
        let (mut lo, mut hi) = (vec![f64::INFINITY; dof], vec![f64::NEG_INFINITY; dof]);
        if cfg.context_init == ContextInit::Random {
            for q in data.flat().chunks_exact(dof) {
                for j in 0..dof {
                    lo[j] = lo[j].min(q[j]);
                    hi[j] = hi[j].max(q[j]);
                }
            }
        }
        for k in picks.iter() {
            let w = data.sample(k);
            let c: Vec<f64> = match cfg.context_init {
                ContextInit::Weight => w.iter().copied().cycle().take(cfg.depth * dof).collect(),
                ContextInit::Random => (0..cfg.depth * dof)
                    .map(|m| {
                        use rand::Rng;
                        let j = m % dof;
                        if hi[j] > lo[j] {
                            rng.random_range(lo[j]..=hi[j])
                        } else {
                            lo[j]
                        }
                    })
                    .collect(),
            };
            neurons.push(w, &c, 0.0);
        }
        let (alpha, entropy) = entropy_state(&cfg, data.n_samples() as u64);
        let ctx = GammaContext::new(cfg.depth, alpha, cfg.beta, cfg.reset, dof);
        Ok(ContextGng {
            edges: Edges::new(cfg.start_size),
            cfg,
            dof,
            neurons,
            ctx,
            t: 0,
            recent: Default::default(),
            rng,
            entropy,
            deleted: 0,
            last_dist: None,
            scratch: Vec::new(),
            hint: None,
            exhaustive: false,
        })
    }

    /// A network with given neurons (weights and flat `K × dof` contexts, counters 0) and
    /// no edges: pins the initial state for hand-computed examples and tests.
    pub fn with_neurons(
        cfg: GrowthConfig,
        dof: usize,
        weights: &[Vec<f64>],
        contexts: &[Vec<f64>],
        seed: u64,
    ) -> Result<Self, ParamError> {
        let n = weights.len();
        let cfg = GrowthConfig {
            start_size: n,
            max_nodes: cfg.max_nodes.max(n),
            ..cfg
        };
        cfg.validate()?;
        if contexts.len() != n
            || weights.iter().any(|w| w.len() != dof)
            || contexts.iter().any(|c| c.len() != cfg.depth * dof)
        {
            return Err(ParamError::Data(format!(
                "need {n} weights of {dof} values and {n} contexts of depth × dof = {} values",
                cfg.depth * dof
            )));
        }
        let mut neurons = Neurons::new(dof, cfg.depth);
        for (w, c) in weights.iter().zip(contexts) {
            neurons.push(w, c, 0.0);
        }
        // No data here: a window of 0 ("one run") never closes.
        let (alpha, entropy) = entropy_state(&cfg, u64::MAX);
        let ctx = GammaContext::new(cfg.depth, alpha, cfg.beta, cfg.reset, dof);
        Ok(ContextGng {
            edges: Edges::new(n),
            entropy,
            cfg,
            dof,
            neurons,
            ctx,
            t: 0,
            recent: Default::default(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            deleted: 0,
            last_dist: None,
            scratch: Vec::new(),
            hint: None,
            exhaustive: false,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &GrowthConfig {
        &self.cfg
    }

    /// Neuron store (weights, contexts, counters).
    pub fn neurons(&self) -> &Neurons {
        &self.neurons
    }

    /// Edge store.
    pub fn edges(&self) -> &Edges {
        &self.edges
    }

    /// The global context (current `C_1..C_K`, α, β).
    pub fn context(&self) -> &GammaContext {
        &self.ctx
    }

    /// Global step counter t.
    pub fn steps(&self) -> u64 {
        self.t
    }

    /// Joints per neuron.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Neurons deleted so far.
    pub fn deleted(&self) -> u64 {
        self.deleted
    }

    /// `‖x − w_r‖` of the last step (winner's weight before the update).
    pub fn last_bmu_distance(&self) -> Option<f64> {
        self.last_dist
    }

    /// The random generator (kept for checkpoints; growth itself is deterministic).
    pub fn rng(&self) -> &ChaCha8Rng {
        &self.rng
    }

    /// Current α (changes only with the entropy option).
    pub fn alpha(&self) -> f64 {
        self.ctx.alpha
    }

    /// Distances of every neuron to `x` under the current global context (for tests).
    pub fn distances(&self, x: &[f64]) -> Vec<f64> {
        let a: Vec<f64> = (0..=self.cfg.depth).map(|k| self.ctx.alpha_k(k)).collect();
        let mut out = Vec::new();
        self.neurons
            .distances(self.cfg.norm, x, &self.ctx.global, &a, &mut out);
        out
    }

    /// The planning graph (weights + undirected edges).
    pub fn graph(&self) -> Graph {
        Graph::new(self.dof, self.neurons.weights_flat(), self.edges.pairs())
            .expect("edge store holds valid, loop-free indices")
    }

    /// Use the full scan instead of the pruned search (same results, slower): the
    /// reference the pruned search is tested against.
    pub fn set_exhaustive_search(&mut self, on: bool) {
        self.exhaustive = on;
    }

    /// Winner, second winner and the winner's distance for `x` under the current global
    /// context (exact; blocking applies to the winner only). Changes no state.
    pub fn select(&mut self, x: &[f64]) -> (usize, usize, f64) {
        let a: Vec<f64> = (0..=self.cfg.depth).map(|k| self.ctx.alpha_k(k)).collect();
        let plain = self.cfg.merged == MergedDistance::Plain;
        let mut buf = std::mem::take(&mut self.scratch);
        let (r, mut s, d) = if self.recent.is_empty() && !self.exhaustive {
            let mut hints = Vec::with_capacity(16);
            if let Some((r, s)) = self.hint {
                hints.push(r);
                hints.push(s);
                if r < self.edges.n_nodes() {
                    hints.extend(self.edges.neighbors(r).iter().map(|&(n, _)| n as usize));
                }
            }
            self.neurons.best_two(
                &DistanceQuery::new(self.cfg.norm, x, &self.ctx.global, &a, plain),
                &hints,
                &mut buf,
            )
        } else {
            if plain {
                let q = DistanceQuery::new(self.cfg.norm, x, &self.ctx.global, &a, true);
                buf.clear();
                buf.extend((0..self.neurons.len()).map(|i| self.neurons.distance_one(i, &q)));
            } else {
                self.neurons
                    .distances(self.cfg.norm, x, &self.ctx.global, &a, &mut buf);
            }
            let blocked: Vec<usize> = self.recent.iter().copied().collect();
            let (r, s) = two_best(&buf, &blocked);
            (r, s, buf[r])
        };
        if self.cfg.second == SecondWinner::Weight {
            self.neurons.weight_d2(x, &mut buf);
            let mut best = f64::INFINITY;
            for (i, &v) in buf.iter().enumerate() {
                if i != r && v < best {
                    best = v;
                    s = i;
                }
            }
        }
        self.scratch = buf;
        (r, s, d)
    }

    /// One step of the listing with sample `x` (SPEC §5 lines 6–16).
    pub fn present(&mut self, x: &[f64], trajectory_start: bool) {
        assert_eq!(x.len(), self.dof, "sample has the wrong number of joints");
        self.t += 1;
        if trajectory_start {
            self.ctx.reset_at_trajectory_start(x);
        }
        // (6) winner r and second winner s by the context distance.
        let (r, s, d_r) = self.select(x);
        self.hint = Some((r, s));
        if self.cfg.blocked > 0 {
            self.recent.push_back(r);
            while self.recent.len() > self.cfg.blocked {
                self.recent.pop_front();
            }
        }
        // (7) C_{t+1} from r's pre-update values; C_t is still needed for (11).
        let c_t = self.ctx.global.clone();
        let w_r = self.neurons.weight(r);
        let c_r = self.neurons.contexts(r);
        self.last_dist = Some(super::distance::dist2(x, &w_r).sqrt());
        self.ctx.advance(&w_r, &c_r);
        // (8–9) create or refresh (r, s) at age 0.
        self.edges.connect(r, s);
        // (10) win counter (or Fritzke error).
        match self.cfg.insertion {
            Insertion::WinCounter => self.neurons.e[r] += 1.0,
            Insertion::GngError => self.neurons.e[r] += d_r,
        }
        if let Some(es) = &mut self.entropy {
            es.wins[r] += 1;
        }
        // (11) adapt r and its neighbours (s included) toward x and C_t.
        self.neurons.adapt(r, self.cfg.eta_bmu, x, &c_t);
        for k in 0..self.edges.degree(r) {
            let n = self.edges.neighbors(r)[k].0 as usize;
            self.neurons.adapt(n, self.cfg.eta_n, x, &c_t);
        }
        // (12) age r's other edges; (r, s) stays at 0 [D].
        self.edges.age_incident(r, Some(s));
        // (13–14) expire old edges, delete neurons that lost their last edge (highest first,
        // so the lower indices stay valid).
        let lost = self.edges.expire_incident(r, self.cfg.max_edge_age);
        for &i in lost.iter().rev() {
            self.remove_neuron(i);
        }
        // (15) insertion.
        if self.t.is_multiple_of(self.cfg.lambda) && self.neurons.len() < self.cfg.max_nodes {
            self.insert();
        }
        // (16) decay.
        let counter_decay = self.cfg.counter_decay;
        self.neurons.e.iter_mut().for_each(|e| *e *= counter_decay);
        self.entropy_step();
    }

    fn remove_neuron(&mut self, i: usize) {
        self.deleted += 1;
        self.edges.remove_node(i);
        self.neurons.remove(i);
        if let Some(es) = &mut self.entropy {
            es.wins.remove(i);
        }
        self.recent.retain(|&b| b != i);
        for b in self.recent.iter_mut() {
            if *b > i {
                *b -= 1;
            }
        }
    }

    fn insert(&mut self) {
        let Some(q) = argmax(&self.neurons.e) else {
            return;
        };
        // f = argmax of e over N(q), ties → lowest index; no neighbour → skip [D].
        let mut f: Option<usize> = None;
        for &(n, _) in self.edges.neighbors(q) {
            let n = n as usize;
            let e = self.neurons.e[n];
            if f.is_none_or(|b| e > self.neurons.e[b] || (e == self.neurons.e[b] && n < b)) {
                f = Some(n);
            }
        }
        let Some(f) = f else {
            return;
        };
        let (wq, wf) = (self.neurons.weight(q), self.neurons.weight(f));
        let (cq, cf) = (self.neurons.contexts(q), self.neurons.contexts(f));
        let w: Vec<f64> = wq.iter().zip(&wf).map(|(a, b)| 0.5 * (a + b)).collect();
        let c: Vec<f64> = cq.iter().zip(&cf).map(|(a, b)| 0.5 * (a + b)).collect();
        let d = self.cfg.delta;
        let (eq, ef) = (self.neurons.e[q], self.neurons.e[f]);
        let el = match self.cfg.insertion {
            Insertion::WinCounter => {
                self.neurons.e[q] = (1.0 - d) * eq;
                self.neurons.e[f] = (1.0 - d) * ef;
                d * (eq + ef)
            }
            Insertion::GngError => {
                self.neurons.e[q] = d * eq;
                self.neurons.e[f] = d * ef;
                d * eq
            }
        };
        self.neurons.push(&w, &c, el);
        self.edges.push_node();
        if let Some(es) = &mut self.entropy {
            es.wins.push(0);
        }
        let l = self.neurons.len() - 1;
        self.edges.disconnect(q, f);
        self.edges.connect(q, l);
        self.edges.connect(l, f);
    }

    /// Entropy controller: at the end of each window, `Δα ← μΔα + κ(H − H_prev)`.
    fn entropy_step(&mut self) {
        let Some(es) = &mut self.entropy else {
            return;
        };
        es.in_window += 1;
        if es.in_window < es.window {
            return;
        }
        let total: f64 = es.wins.iter().map(|&v| v as f64).sum();
        let h: f64 = es
            .wins
            .iter()
            .filter(|&&v| v > 0)
            .map(|&v| {
                let p = v as f64 / total;
                -p * p.ln()
            })
            .sum();
        es.delta = es.cfg.mu * es.delta + es.cfg.kappa * (h - es.h_prev);
        es.h_prev = h;
        self.ctx.alpha = (self.ctx.alpha + es.delta).clamp(0.0, es.cfg.alpha_max);
        es.wins.iter_mut().for_each(|v| *v = 0);
        es.in_window = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The blocked, vectorised loop gives `GammaContext::distance` for every neuron,
    /// across block boundaries (600 neurons > 2 blocks), for both norms and K = 1, 3.
    #[test]
    fn block_distances_match_the_reference() {
        let dof = 6;
        for depth in [1, 3] {
            let mut nr = Neurons::new(dof, depth);
            let val = |i: usize, j: usize| ((i * 31 + j * 7) as f64 * 0.123).sin();
            for i in 0..600 {
                let w: Vec<f64> = (0..dof).map(|j| val(i, j)).collect();
                let c: Vec<f64> = (0..dof * depth).map(|j| val(i + 1000, j)).collect();
                nr.push(&w, &c, 0.0);
            }
            let mut g = GammaContext::new(depth, 0.3, 0.7, ContextReset::First, dof);
            g.global = (0..dof * depth).map(|j| val(5, j + 3)).collect();
            let x: Vec<f64> = (0..dof).map(|j| val(9, j)).collect();
            let a: Vec<f64> = (0..=depth).map(|k| g.alpha_k(k)).collect();
            for norm in [Norm::Euclid, Norm::EuclidCos] {
                let mut out = Vec::new();
                nr.distances(norm, &x, &g.global, &a, &mut out);
                for (i, &d) in out.iter().enumerate() {
                    let r = g.distance(norm, &x, &nr.weight(i), &nr.contexts(i));
                    assert!((d - r).abs() < 1e-12, "neuron {i}: {d} vs {r}");
                }
            }
        }
    }

    /// The pruned search picks exactly what the full scan picks, at every step of a
    /// training run (both norms, K = 1 and 3), with its hints.
    #[test]
    fn pruned_search_equals_full_scan() {
        let mut d = crate::data::Dataset::new(6);
        for t in 0..40 {
            let flat: Vec<f64> = (0..30 * 6)
                .map(|k| ((t * 13 + k % 6) as f64 * 0.7).sin() + (k / 6) as f64 * 0.01)
                .collect();
            d.push_trajectory(&flat).unwrap();
        }
        for (depth, norm) in [
            (1, Norm::EuclidCos),
            (3, Norm::EuclidCos),
            (3, Norm::Euclid),
        ] {
            let cfg = GrowthConfig {
                eta_bmu: 0.06,
                eta_n: 0.005,
                lambda: 5,
                counter_decay: 0.995,
                delta: 0.3,
                max_edge_age: 30,
                max_nodes: usize::MAX,
                start_size: 4,
                norm,
                blocked: 0,
                insertion: Insertion::WinCounter,
                depth,
                alpha: 0.3,
                beta: 0.7,
                reset: ContextReset::First,
                entropy_alpha: None,
                second: SecondWinner::Merged,
                merged: MergedDistance::Squared,
                context_init: ContextInit::Weight,
            };
            let init = Init {
                data: &d,
                total_steps: 0,
                seed: 5,
            };
            let mut m = ContextGng::new(cfg, &init).unwrap();
            let mut checked = 0;
            for s in d.iter() {
                // Hints that repeat neurons (s is also a neighbour of r) must not matter.
                if !s.is_trajectory_start() {
                    let full = m.distances(s.q);
                    let (r, q) = two_best(&full, &[]);
                    let (pr, pq, pd) = m.select(s.q);
                    assert_eq!((pr, pq), (r, q), "step {}", m.steps() + 1);
                    assert_eq!(pd.to_bits(), full[r].to_bits());
                    checked += 1;
                }
                m.present(s.q, s.is_trajectory_start());
            }
            assert!(checked > 1000 && m.neurons().len() > 200);
        }
    }

    /// Whole runs with pruned and with full search end in bit-identical states.
    #[test]
    fn pruned_training_equals_full_training() {
        let mut d = crate::data::Dataset::new(6);
        for t in 0..120 {
            let flat: Vec<f64> = (0..41 * 6)
                .map(|k| ((t * 17 + k % 6) as f64 * 0.31).cos() + (k / 6) as f64 * 0.015)
                .collect();
            d.push_trajectory(&flat).unwrap();
        }
        for depth in [1, 3] {
            let cfg = GrowthConfig {
                eta_bmu: 0.06,
                eta_n: 0.005,
                lambda: 20,
                counter_decay: 0.995,
                delta: 0.3,
                max_edge_age: 100,
                max_nodes: usize::MAX,
                start_size: 4,
                norm: Norm::EuclidCos,
                blocked: 0,
                insertion: Insertion::WinCounter,
                depth,
                alpha: 0.3,
                beta: 0.7,
                reset: ContextReset::First,
                entropy_alpha: None,
                second: SecondWinner::Merged,
                merged: MergedDistance::Squared,
                context_init: ContextInit::Weight,
            };
            let init = Init {
                data: &d,
                total_steps: 0,
                seed: 9,
            };
            let mut fast = ContextGng::new(cfg.clone(), &init).unwrap();
            let mut full = ContextGng::new(cfg, &init).unwrap();
            full.set_exhaustive_search(true);
            for _ in 0..2 {
                for s in d.iter() {
                    fast.present(s.q, s.is_trajectory_start());
                    full.present(s.q, s.is_trajectory_start());
                }
            }
            assert_eq!(fast.neurons(), full.neurons());
            assert_eq!(fast.edges(), full.edges());
        }
    }

    #[test]
    fn two_best_ties_and_blocking() {
        assert_eq!(two_best(&[1.0, 1.0, 1.0], &[]), (0, 1));
        assert_eq!(two_best(&[3.0, 1.0, 2.0, 1.0], &[]), (1, 3));
        // Blocked 1 cannot be s1, but can be s2.
        assert_eq!(two_best(&[3.0, 1.0, 2.0], &[1]), (2, 1));
        assert_eq!(argmax(&[1.0, 5.0, 5.0]), Some(1));
    }

    #[test]
    fn edges_age_expire_and_renumber() {
        let mut e = Edges::new(4);
        e.connect(0, 1);
        e.connect(1, 2);
        e.connect(3, 1);
        e.age_incident(1, Some(2));
        assert_eq!(e.pairs_with_ages(), vec![(0, 1, 1), (1, 2, 0), (1, 3, 1)]);
        e.age_incident(1, None);
        // Ages now (0,1)=2, (1,2)=1, (1,3)=2: max age 1 removes the two age-2 edges.
        assert_eq!(e.expire_incident(1, 1), vec![0, 3]);
        assert_eq!(e.count(), 1);
        e.remove_node(0);
        assert_eq!(e.pairs(), vec![[0, 1]]);
    }
}

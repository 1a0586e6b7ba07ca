//! The neuron store of the growing models (GNG, MGNG, γ-GNG): weights and contexts as
//! columns (structure of arrays), so the distance loops run over contiguous memory
//! and vectorise, with the exact distances the winner search needs.

use serde::{Deserialize, Serialize};

use super::super::distance::Norm;

/// `1/‖x‖`, or 0 when `‖x‖ < 1e-12` (where the cosine term is dropped, SPEC §0.2).
#[inline]
pub fn inv_norm(x: &[f64]) -> f64 {
    inv_of(super::super::distance::norm(x))
}

/// `1/n`, or 0 when `n < 1e-12`.
#[inline]
fn inv_of(n: f64) -> f64 {
    if n < 1e-12 {
        0.0
    } else {
        1.0 / n
    }
}

/// Neurons as columns: `w[d][i]`, `c[(k−1)·dof + d][i]`, plus the cached `‖w_i‖` and
/// `1/‖w_i‖` and the counter/error `e_i`. Columns let the distance loop run over contiguous
/// memory so the compiler vectorises it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Neurons {
    dof: usize,
    depth: usize,
    w: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    /// `‖w_i‖` (GNG's cosine term divides by it).
    wnorm: Vec<f64>,
    /// `1/‖w_i‖`, 0 below 1e-12 (the context models' cosine term multiplies by it).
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
            wnorm: Vec::new(),
            winv: Vec::new(),
            e: Vec::new(),
        }
    }

    /// Joints per neuron.
    pub fn dof(&self) -> usize {
        self.dof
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
        let n = super::super::distance::norm(w);
        self.wnorm.push(n);
        self.winv.push(inv_of(n));
        self.e.push(e);
    }

    /// Removes neuron `i`; later neurons shift down.
    pub fn remove(&mut self, i: usize) {
        for col in self.w.iter_mut().chain(self.c.iter_mut()) {
            col.remove(i);
        }
        self.wnorm.remove(i);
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
        // The same sum as `distance::norm`, without copying the weight out.
        let n = self.w.iter().map(|col| col[i] * col[i]).sum::<f64>().sqrt();
        self.wnorm[i] = n;
        self.winv[i] = inv_of(n);
    }

    /// The midpoints of neurons `q` and `f`: weight and contexts of an inserted neuron.
    pub fn midpoint(&self, q: usize, f: usize) -> (Vec<f64>, Vec<f64>) {
        let mid = |cols: &[Vec<f64>]| cols.iter().map(|c| 0.5 * (c[q] + c[f])).collect();
        (mid(&self.w), mid(&self.c))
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

    /// `Dw(x, w_i)` as `Norm::dw` computes it (GNG's distance), with `nx = ‖x‖`.
    #[inline]
    pub fn dw(&self, i: usize, norm: Norm, x: &[f64], nx: f64) -> f64 {
        let (mut d2, mut dot) = (0.0, 0.0);
        for (col, &xv) in self.w.iter().zip(x) {
            let t = xv - col[i];
            d2 += t * t;
            dot += xv * col[i];
        }
        match norm {
            Norm::Euclid => d2.sqrt(),
            Norm::EuclidCos => {
                let nw = self.wnorm[i];
                let cos = if nx < 1e-12 || nw < 1e-12 {
                    0.0
                } else {
                    1.0 - dot / (nx * nw)
                };
                d2.sqrt() + cos
            }
        }
    }

    /// `‖x − w_i‖` (the progress estimate's distance).
    pub fn euclid(&self, i: usize, x: &[f64]) -> f64 {
        self.w
            .iter()
            .zip(x)
            .map(|(c, v)| (v - c[i]) * (v - c[i]))
            .sum::<f64>()
            .sqrt()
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
}

#[cfg(test)]
mod tests {
    use super::super::super::context::{ContextReset, GammaContext};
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
}

//! The lattice's fused per-step pass: the pending neighbourhood update of every
//! neuron and the next sample's BMU search in one sweep over the planes, row by
//! row, built twice (plain and AVX2) from the same code.

use super::super::distance::Norm;
use super::{Lattice, LatticeCore, PendingView};

/// What one fused pass works on: the core, the pending update, the search targets with
/// their group weights and norm, and the row buffers.
pub(super) struct Pass<'a> {
    pub(super) core: &'a mut LatticeCore,
    pub(super) pv: Option<&'a PendingView<'a>>,
    pub(super) search: Option<&'a [f64]>,
    pub(super) gw: &'a [f64],
    pub(super) norm: Norm,
    pub(super) grow: &'a mut [f64],
    pub(super) acc: &'a mut [f64],
    pub(super) s: &'a mut [f64],
}

/// Dispatches the pass to an AVX2 build of the same code when the CPU has it.
/// Only the vector width changes (no FMA contraction in Rust), so results are identical.
pub(super) fn run_pass(pass: Pass<'_>) -> Option<usize> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { pass_avx2(pass) };
        }
    }
    pass_impl(pass)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn pass_avx2(pass: Pass<'_>) -> Option<usize> {
    pass_impl(pass)
}

#[inline(always)]
fn pass_impl(
    Pass {
        core,
        pv,
        search,
        gw,
        norm,
        grow,
        acc,
        s,
    }: Pass<'_>,
) -> Option<usize> {
    let Lattice { rows, cols } = core.lattice;
    let n = rows * cols;
    let dof = core.dof;
    let n_planes = core.groups * dof;
    let cutoff = core.cutoff;
    let nx = search.map(|t| t[..dof].iter().map(|v| v * v).sum::<f64>().sqrt());
    let mut best = f64::INFINITY;
    let mut best_i = 0usize;
    for r in 0..rows {
        let base = r * cols;
        if let Some(p) = pv {
            let hr = p.hr[r];
            let (c0, c1) = if cutoff > 0.0 {
                if hr < cutoff {
                    (0, 0)
                } else {
                    // hc is unimodal around bc: the kept columns are one contiguous range.
                    let mut c0 = p.bc;
                    while c0 > 0 && hr * p.hc[c0 - 1] >= cutoff {
                        c0 -= 1;
                    }
                    let mut c1 = p.bc + 1;
                    while c1 < cols && hr * p.hc[c1] >= cutoff {
                        c1 += 1;
                    }
                    (c0, c1)
                }
            } else {
                (0, cols)
            };
            if c1 > c0 {
                // MiniSom's order: g = (h_row·h_col)·η, then v += g·(t − v).
                for (g, h) in grow[c0..c1].iter_mut().zip(&p.hc[c0..c1]) {
                    *g = (hr * h) * p.eta;
                }
                let g = &grow[c0..c1];
                for (pl, &t) in p.targets.iter().enumerate().take(n_planes) {
                    let v = &mut core.planes[pl * n + base + c0..pl * n + base + c1];
                    for (vv, gg) in v.iter_mut().zip(g) {
                        *vv += gg * (t - *vv);
                    }
                }
            }
        }
        let Some(targets) = search else { continue };
        acc.fill(0.0);
        for (grp, &a) in gw.iter().enumerate() {
            s.fill(0.0);
            for d in 0..dof {
                let t = targets[grp * dof + d];
                let pl = &core.planes[(grp * dof + d) * n + base..][..cols];
                for (sv, pv) in s.iter_mut().zip(pl) {
                    let e = t - pv;
                    *sv += e * e;
                }
            }
            if grp == 0 && norm == Norm::EuclidCos {
                euclid_cos_row(&core.planes, n, dof, base, targets, nx.unwrap_or(0.0), s);
            }
            for (av, sv) in acc.iter_mut().zip(s.iter()) {
                *av += a * sv;
            }
        }
        // Strict `<` in index order keeps the lowest index on ties (§0.2).
        for (j, &v) in acc.iter().enumerate() {
            if v < best {
                best = v;
                best_i = base + j;
            }
        }
    }
    search.map(|_| best_i)
}

/// Replaces the squared distances `s` of row `base..base+len` by `(‖x−w‖ + 1 − cos∠(x,w))²`.
fn euclid_cos_row(
    planes: &[f64],
    n: usize,
    dof: usize,
    base: usize,
    x: &[f64],
    nx: f64,
    s: &mut [f64],
) {
    for (j, sv) in s.iter_mut().enumerate() {
        let i = base + j;
        let mut dot = 0.0;
        let mut nw2 = 0.0;
        for (d, xd) in x[..dof].iter().enumerate() {
            let w = planes[d * n + i];
            dot += xd * w;
            nw2 += w * w;
        }
        let nw = nw2.sqrt();
        let cos_term = if nx < 1e-12 || nw < 1e-12 {
            0.0
        } else {
            1.0 - dot / (nx * nw)
        };
        let dw = sv.sqrt() + cos_term;
        *sv = dw * dw;
    }
}

//! SGNG's geometry of portions and segments: the portion length by the
//! chord/arc test, a portion's midpoint and direction with the segment distance
//! `d(S, P)`, and the planning graph's edges over the segments' nodes.

use super::super::distance::{dist2, norm};

/// The portion length τ for the last sample of `hist` (oldest first, current last):
/// grow τ = 1, 2, … while `‖x_t − x_{t−τ}‖ ≥ ρ·Σ‖x_{j+1} − x_j‖`, up to `tau_max` and the
/// history length; τ = 1 always passes. Needs `hist.len() >= 2`.
pub fn portion_tau(hist: &[&[f64]], rho: f64, tau_max: usize) -> usize {
    let m = hist.len() - 1;
    let x = hist[m];
    let mut arc = dist2(hist[m], hist[m - 1]).sqrt();
    let mut tau = 1;
    while tau < tau_max.min(m) {
        let next = tau + 1;
        arc += dist2(hist[m - tau], hist[m - next]).sqrt();
        let chord = dist2(x, hist[m - next]).sqrt();
        if chord < rho * arc {
            break;
        }
        tau = next;
    }
    tau
}

/// Planning-graph edges of §7 over nodes `2i` (a_i), `2i+1` (b_i): each segment,
/// the closest endpoint pair of each topological edge (ties in the order aa, ab, ba, bb),
/// and `(b_i, a_j)` for each temporal arc `i → j`. Duplicates are merged by [`Graph`](crate::graph::Graph).
pub fn planning_edges(
    a: &[Vec<f64>],
    b: &[Vec<f64>],
    topo: &[[u32; 2]],
    temporal: &[(u32, u32)],
) -> Vec<[u32; 2]> {
    let mut out = Vec::with_capacity(a.len() + topo.len() + temporal.len());
    for i in 0..a.len() as u32 {
        out.push([2 * i, 2 * i + 1]);
    }
    for &[i, j] in topo {
        let (iu, ju) = (i as usize, j as usize);
        let cands = [
            (dist2(&a[iu], &a[ju]), [2 * i, 2 * j]),
            (dist2(&a[iu], &b[ju]), [2 * i, 2 * j + 1]),
            (dist2(&b[iu], &a[ju]), [2 * i + 1, 2 * j]),
            (dist2(&b[iu], &b[ju]), [2 * i + 1, 2 * j + 1]),
        ];
        let mut best = cands[0];
        for c in &cands[1..] {
            if c.0 < best.0 {
                best = *c;
            }
        }
        out.push(best.1);
    }
    for &(i, j) in temporal {
        out.push([2 * i + 1, 2 * j]);
    }
    out
}

/// A portion `P = (p−, p+)` prepared for segment distances: its midpoint, its direction
/// `u = p+ − p−` with length, and the weight of the parallel term.
pub(super) struct Portion {
    pub(super) mp: Vec<f64>,
    pub(super) u: Vec<f64>,
    pub(super) nu: f64,
    pub(super) scale: f64,
}

impl Portion {
    pub(super) fn new(p_minus: &[f64], p_plus: &[f64], parallel_scale: Option<f64>) -> Self {
        let u: Vec<f64> = p_plus.iter().zip(p_minus).map(|(p, m)| p - m).collect();
        let mp: Vec<f64> = p_plus
            .iter()
            .zip(p_minus)
            .map(|(p, m)| 0.5 * (p + m))
            .collect();
        let nu = norm(&u);
        let scale = parallel_scale.unwrap_or(0.5 * nu);
        Portion { mp, u, nu, scale }
    }

    /// `d(S, P)` of a segment with `v = b − a` from `close2 = ‖m_S − m_P‖²`, `dot = v·u`
    /// and `v2 = ‖v‖²`.
    #[inline]
    pub(super) fn distance(&self, close2: f64, dot: f64, v2: f64, directed: bool) -> f64 {
        let nv = v2.sqrt();
        let par = if nv < 1e-12 || self.nu < 1e-12 {
            0.0
        } else {
            let cos = dot / (nv * self.nu);
            if directed {
                1.0 - cos
            } else {
                1.0 - cos.abs()
            }
        };
        close2.sqrt() + self.scale * par
    }
}

//! The collision check of one blend of a timed trajectory: the curve the arm
//! runs around a waypoint instead of its corner.
//!
//! # The bound
//! A blend ([`sonnplan_ipc::trajectory`]) is, in joint space, the quadratic
//! Bézier `P(u) = (1−u)²A + 2u(1−u)C + u²B` with `A = q_k − v_{k−1}b/2`,
//! `C = q_k`, `B = q_k + v_k b/2` (`u` linear in time). Between two
//! parameters `u₀ < u₁` the curve differs from the straight chord
//! `P(u₀) → P(u₁)`, at the same parameter, by
//! `s(1−s)(u₁−u₀)²·w` (`s ∈ [0,1]`), `w = 2C − A − B`: at most
//! `|w_j|(u₁−u₀)²/4` on joint `j`. Every point of the arm then lies within
//! `D = Σ_j |w_j| R_j (u₁−u₀)²/4` metres of where it is on the chord at the
//! same instant (`R_j` as in [`crate::robot::Robot::max_point_displacement`]).
//! First the blend is cut into `m_c` equal coarse spans, `m_c` the smallest
//! with `D ≤` [`COARSE_BUDGET_M`], and each span's chord is checked with `D`
//! more clearance ([`MotionCheck::shortcut_free_within`]): the curve on it
//! then keeps the full [`ARM_MARGIN_M`], in a few checks. A span whose coarse
//! check fails (it passes near an obstacle; or the checker has no workspace
//! clearance) is cut into fine chords: together with the other spans' they
//! would be `m` equal chords, `m` the smallest with `D ≤`
//! [`CHORD_BUDGET_M`], and each must pass [`MotionCheck::shortcut_free`]
//! (free with the edges' clearance, [`ARM_MARGIN_M`]). So the executed
//! curve keeps at least `ARM_MARGIN_M − CHORD_BUDGET_M − drift` (about
//! 1 mm) from every obstacle,
//! where the drift (under 10 µm) is how far a later refit may move a checked
//! blend before it is checked again ([`DRIFT_RAD`] per control point).
//! A blend needing more than [`MAX_CHORDS`] fine chords counts as colliding
//! where a coarse span fails (it is made smaller, which is cheaper to check). Checkers without a
//! clearance (joint-space boxes) get the same chords with `R_j` = 1 m/rad.

use sonnplan_ipc::trajectory::Trajectory;
use sonnplan_ipc::MAX_DOF;

use super::check::{MotionCheck, ARM_MARGIN_M};

/// Largest deviation (m) of the arm on a blend from the arm on its chord.
pub const CHORD_BUDGET_M: f64 = ARM_MARGIN_M / 2.0;
/// Largest deviation (m) of the arm on a coarse span of a blend from the arm
/// on its chord (checked with that much more clearance).
pub const COARSE_BUDGET_M: f64 = 0.01;
/// Most chords one blend is checked with.
pub const MAX_CHORDS: usize = 32;
/// A checked blend whose control points all moved by at most this (rad, per
/// joint) since its check is not checked again.
pub const DRIFT_RAD: f64 = 1e-6;

/// One blend's control points (rad), `dof` long.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blend {
    a: [f64; MAX_DOF],
    c: [f64; MAX_DOF],
    b: [f64; MAX_DOF],
    dof: usize,
}

impl Blend {
    /// The blend around waypoint `k` of `tr`, or `None` where it runs along a
    /// segment (no blend, or at rest on one side).
    pub fn of(tr: &Trajectory, k: usize) -> Option<Self> {
        let dof = tr.dof();
        let half = tr.blends()[k] as f64 / 2.0;
        let mut bl = Self {
            a: [0.0; MAX_DOF],
            c: [0.0; MAX_DOF],
            b: [0.0; MAX_DOF],
            dof,
        };
        let (mut in_moves, mut out_moves) = (false, false);
        for j in 0..dof {
            let (v0, v1) = (
                tr.segment_velocity(k as isize - 1, j),
                tr.segment_velocity(k as isize, j),
            );
            in_moves |= v0 != 0.0;
            out_moves |= v1 != 0.0;
            let q = tr.rows()[k][j] as f64;
            bl.c[j] = q;
            bl.a[j] = q - v0 * half;
            bl.b[j] = q + v1 * half;
        }
        (half > 0.0 && in_moves && out_moves).then_some(bl)
    }

    /// The configuration at `u ∈ [0, 1]`.
    pub fn at(&self, u: f64) -> [f64; MAX_DOF] {
        let mut q = [0.0; MAX_DOF];
        let (p, r) = ((1.0 - u) * (1.0 - u), 2.0 * u * (1.0 - u));
        for (j, x) in q.iter_mut().enumerate().take(self.dof) {
            *x = p * self.a[j] + r * self.c[j] + u * u * self.b[j];
        }
        q
    }

    /// Whether every control point is within [`DRIFT_RAD`] of `other`'s.
    pub fn near(&self, other: &Blend) -> bool {
        self.dof == other.dof
            && (0..self.dof).all(|j| {
                (self.a[j] - other.a[j]).abs() <= DRIFT_RAD
                    && (self.b[j] - other.b[j]).abs() <= DRIFT_RAD
                    && (self.c[j] - other.c[j]).abs() <= DRIFT_RAD
            })
    }

    /// `Σ_j |w_j| R_j / 4` (m): the bound on the whole blend against its one chord `A → B`.
    pub fn deviation_m(&self, reach: &[f64]) -> f64 {
        (0..self.dof)
            .map(|j| (2.0 * self.c[j] - self.a[j] - self.b[j]).abs() * reach[j])
            .sum::<f64>()
            / 4.0
    }

    /// How far (m) the arm on this blend, and on the polyline `A → C → B`
    /// under it, can be from the arm on the straight segment `A → B`, from
    /// the part of `w = 2C − A − B` across that segment: `P(u)` is the point
    /// `(1−u)A + uB` of the segment plus `u(1−u)w`, and the along-segment part
    /// of `w` keeps it on the segment, so the curve is within `|w⊥|/4` and `C`
    /// within `|w⊥|/2` of it (joint-wise, then `Σ_j R_j`). Infinite if `A = B`.
    /// Small for a blend between collinear segments (a speed change).
    pub fn off_line_m(&self, reach: &[f64]) -> f64 {
        let dof = self.dof;
        let d: [f64; MAX_DOF] =
            std::array::from_fn(|j| if j < dof { self.b[j] - self.a[j] } else { 0.0 });
        let w: [f64; MAX_DOF] = std::array::from_fn(|j| {
            if j < dof {
                2.0 * self.c[j] - self.a[j] - self.b[j]
            } else {
                0.0
            }
        });
        let dd: f64 = d.iter().map(|x| x * x).sum();
        if dd == 0.0 {
            return f64::INFINITY;
        }
        let k = d.iter().zip(&w).map(|(x, y)| x * y).sum::<f64>() / dd;
        0.75 * (0..dof)
            .map(|j| (w[j] - k * d[j]).abs() * reach[j])
            .sum::<f64>()
    }

    /// Chords the bound needs (0: more than [`MAX_CHORDS`]).
    pub fn chords(&self, reach: &[f64]) -> usize {
        let m = (self.deviation_m(reach) / CHORD_BUDGET_M)
            .sqrt()
            .ceil()
            .max(1.0);
        if m > MAX_CHORDS as f64 {
            0
        } else {
            m as usize
        }
    }
}

/// Whether the blend is free by the module's bound; counts checks in `checks`.
pub fn blend_free<C: MotionCheck + ?Sized>(
    bl: &Blend,
    reach: &[f64],
    check: &mut C,
    checks: &mut u32,
) -> bool {
    let dof = bl.dof;
    let whole = bl.deviation_m(reach);
    // Coarse spans: each within `extra` of its chord.
    let mc = ((whole / COARSE_BUDGET_M).sqrt().ceil() as usize).clamp(1, MAX_CHORDS);
    let extra = whole / (mc * mc) as f64;
    // Fine chords of a span that fails coarse: together the module's `m`.
    let fine = bl.chords(reach);
    let mf = fine.div_ceil(mc).max(1);
    let mut p = bl.at(0.0);
    for i in 1..=mc {
        let q = bl.at(i as f64 / mc as f64);
        *checks += 1;
        if check
            .shortcut_free_within(&p[..dof], &q[..dof], extra)
            .is_err()
        {
            if fine == 0 {
                return false;
            }
            let u0 = (i - 1) as f64 / mc as f64;
            let mut a = p;
            for k in 1..=mf {
                let b = if k == mf {
                    q
                } else {
                    bl.at(u0 + k as f64 / (mc * mf) as f64)
                };
                *checks += 1;
                if check.shortcut_free(&a[..dof], &b[..dof]).is_err() {
                    return false;
                }
                a = b;
            }
        }
        p = q;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chords_meet_the_budget_and_the_curve_stays_within_it() {
        // A right-angle corner on two joints with reach 0.5 and 0.3 m/rad.
        let mut bl = Blend {
            a: [0.0; MAX_DOF],
            c: [0.0; MAX_DOF],
            b: [0.0; MAX_DOF],
            dof: 2,
        };
        bl.a[..2].copy_from_slice(&[-0.2, 0.0]);
        bl.b[..2].copy_from_slice(&[0.0, 0.3]);
        let reach = [0.5, 0.3];
        let m = bl.chords(&reach);
        assert!(m >= 2, "{m}");
        // Measured: the curve's largest distance from its chord, in metres by the reach.
        let mut worst = 0.0f64;
        for i in 0..m {
            let (u0, u1) = (i as f64 / m as f64, (i + 1) as f64 / m as f64);
            let (p, q) = (bl.at(u0), bl.at(u1));
            for k in 0..=100 {
                let s = k as f64 / 100.0;
                let on = bl.at(u0 + s * (u1 - u0));
                let d: f64 = (0..2)
                    .map(|j| (on[j] - (p[j] + s * (q[j] - p[j]))).abs() * reach[j])
                    .sum();
                worst = worst.max(d);
            }
        }
        assert!(worst <= CHORD_BUDGET_M * (1.0 + 1e-9), "{worst}");
        // One chord fewer would not do.
        assert!(bl.deviation_m(&reach) / ((m - 1) as f64).powi(2) > CHORD_BUDGET_M);
        // The ends are A and B, the middle the corner's quarter point.
        assert_eq!(bl.at(0.0)[..2], [-0.2, 0.0]);
        assert_eq!(bl.at(1.0)[..2], [0.0, 0.3]);
    }

    /// Records every check; `coarse_ok`: whether checks with extra clearance pass.
    struct Rec {
        coarse_ok: bool,
        calls: Vec<([f64; 2], [f64; 2], f64)>,
    }

    impl MotionCheck for Rec {
        fn attach(
            &mut self,
            _: &crate::graph::GraphFile,
            _: &mut crate::plan::search::Exclusion,
        ) -> Result<(), crate::plan::check::CheckError> {
            Ok(())
        }
        fn config_free(&mut self, _: &[f64]) -> Result<(), u32> {
            Ok(())
        }
        fn segment_free(&mut self, _: &[f64], _: &[f64]) -> Result<(), u32> {
            unreachable!("blends are checked with the edges' clearance")
        }
        fn shortcut_free(&mut self, a: &[f64], b: &[f64]) -> Result<(), u32> {
            self.calls.push(([a[0], a[1]], [b[0], b[1]], 0.0));
            Ok(())
        }
        fn shortcut_free_within(&mut self, a: &[f64], b: &[f64], x: f64) -> Result<(), u32> {
            self.calls.push(([a[0], a[1]], [b[0], b[1]], x));
            if self.coarse_ok {
                Ok(())
            } else {
                Err(0)
            }
        }
        fn edge_free(&mut self, _: &crate::graph::GraphFile, _: u32) -> bool {
            true
        }
    }

    #[test]
    fn coarse_spans_hold_the_curve_within_their_extra_clearance_else_fine_chords() {
        // A wide corner: 0.8 m/rad and 0.6 m/rad reach, deviation ~ 10 cm.
        let mut bl = Blend {
            a: [0.0; MAX_DOF],
            c: [0.0; MAX_DOF],
            b: [0.0; MAX_DOF],
            dof: 2,
        };
        bl.a[..2].copy_from_slice(&[-0.4, 0.0]);
        bl.b[..2].copy_from_slice(&[0.0, 0.5]);
        let reach = [0.8, 0.6];
        let mut rec = Rec {
            coarse_ok: true,
            calls: vec![],
        };
        let mut checks = 0;
        assert!(blend_free(&bl, &reach, &mut rec, &mut checks));
        let mc = rec.calls.len();
        assert!(mc >= 2 && checks as usize == mc, "{mc} {checks}");
        assert!(
            mc < bl.chords(&reach),
            "coarse spans are fewer than fine chords"
        );
        // Measured: on each span the curve stays within the extra clearance
        // of its chord (metres by the reach), which is within the budget.
        for (i, (a, b, x)) in rec.calls.iter().enumerate() {
            assert!(*x > 0.0 && *x <= COARSE_BUDGET_M, "{x}");
            let (u0, u1) = (i as f64 / mc as f64, (i + 1) as f64 / mc as f64);
            for k in 0..=100 {
                let s = k as f64 / 100.0;
                let on = bl.at(u0 + s * (u1 - u0));
                let d: f64 = (0..2)
                    .map(|j| (on[j] - (a[j] + s * (b[j] - a[j]))).abs() * reach[j])
                    .sum();
                assert!(d <= x * (1.0 + 1e-9), "span {i} at {s}: {d} > {x}");
            }
        }
        // Spans that fail coarse are checked with fine chords (no extra),
        // as many in all as the fine bound needs.
        let mut rec = Rec {
            coarse_ok: false,
            calls: vec![],
        };
        let mut checks = 0;
        assert!(blend_free(&bl, &reach, &mut rec, &mut checks));
        let fine = rec.calls.iter().filter(|c| c.2 == 0.0).count();
        assert_eq!(rec.calls.len() - fine, mc);
        assert!(fine >= bl.chords(&reach), "{fine}");
        assert_eq!(checks as usize, rec.calls.len());
        // The fine chords join up from A to B.
        let fine: Vec<_> = rec.calls.iter().filter(|c| c.2 == 0.0).collect();
        assert_eq!(fine[0].0, [-0.4, 0.0]);
        assert_eq!(fine[fine.len() - 1].1, [0.0, 0.5]);
        assert!(fine.windows(2).all(|w| w[0].1 == w[1].0));
    }
}

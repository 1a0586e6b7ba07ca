//! Shortcut smoothing of a waypoint path by straight joint-space segments.
//!
//! Deterministic stages, each segment they introduce passing the planner's
//! [`MotionCheck::shortcut_free`] (whole arm against the scene and the
//! request's obstacles, with the clearance the stored edges were checked
//! with, so that shortcuts pulled onto an obstacle do not graze it). Only
//! new segments are checked: a sub-segment of a checked segment (the legs a
//! cut leaves) is not checked again, and neither are the graph's own edges
//! between the shortcuts (checked at export and per request).
//!
//! 1. **Shortcut, coarse.** From the current corner, a binary search over the
//!    later waypoints for the farthest one a free straight segment reaches
//!    (the goal is tried first); O(log n) checks per corner. It assumes
//!    reachability falls off with distance along the path; where it does not,
//!    it finds a nearer shortcut, never a wrong one.
//! 2. **Shortcut, exact greedy** (off by default, [`Passes::exact`]: on the
//!    demo graph's cross-barrier pairs it never shortened a path the coarse
//!    pass left). On the few corners left: the farthest later corner
//!    reachable, tried from the far end.
//! 3. **Corner cutting.** A corner `c` between `p` and `q` is replaced by
//!    `a = c + t(p − c)` and `b = c + t(q − c)` if `a → b` is free (`t` = 1/2,
//!    then 1/4); a few passes. `p → a` and `b → q` lie on segments already
//!    checked, so only `a → b` is new.
//! 4. **Relaxation.** A few passes that move each corner `c` (between `p`
//!    and `q`) towards the midpoint `m` of `p` and `q`: `c' = c + t(m − c)`
//!    for `t` = 1/2, then 1/4, kept if `p → c'` and `c' → q` are both free.
//!    `|p − x| + |x − q|` is convex in `x` and least at `m`, so the move
//!    never lengthens the path; it pulls the corners that cutting left (and
//!    the ones it made) towards the taut path around the obstacle, a
//!    discrete elastic band under the checker. Gauss–Seidel order (a moved
//!    corner is the next one's `p`); a corner whose moves all failed is not
//!    tried again until a neighbour moves (the checks are deterministic).
//!
//! Cuts and moves that would save less than [`MIN_GAIN`] are not checked.
//! The next waypoint is always reachable (the path's own, checked segment), so
//! every stage keeps a complete path, and by the triangle inequality none
//! lengthens it. Candidates go straight to the sweep check: the vectorized
//! checker's first pass already places 8 states along the whole motion in
//! one lane-parallel forward kinematics, so separate single-state probes
//! (once a cheap early reject) cost more than they saved.
//!
//! The work is in place (rows are compacted or shifted inside the caller's
//! buffer) and bounded twice: by a deadline checked before every check and
//! by at most [`MAX_CHECKS`] checks ([`Passes::max_checks`]). On either, the
//! current path, always complete and checked, is kept and
//! [`Smoothed::finished`] is false.

use std::time::Instant;

use sonnplan_ipc::{MAX_DOF, MAX_WAYPOINTS};

use super::check::MotionCheck;

/// Corner-cutting passes after the shortcut.
pub const CUT_PASSES: usize = 2;
/// Fractions tried per corner, largest first.
pub const CUT_FRACTIONS: [f32; 2] = [0.5, 0.25];
/// A cut or relaxation move that would save less joint-space length (rad)
/// than this is not tried (not worth a check: on the demo graph's
/// cross-barrier pairs 0.01 instead of 0.001 saves a quarter of the checks
/// and leaves the mean length the same).
pub const MIN_GAIN: f32 = 1e-2;
/// Relaxation passes after corner cutting (a corner whose moves failed is
/// tried again only after a neighbour moved, so later passes are cheap).
pub const RELAX_PASSES: usize = 4;
/// Fractions of the way to the neighbours' midpoint tried per corner, largest first.
pub const RELAX_FRACTIONS: [f32; 2] = [0.5, 0.25];
/// Most segment checks one [`smooth`] makes: the worst case by design
/// (a typical cross-barrier path on the demo graph needs about 30).
pub const MAX_CHECKS: u32 = 64;

/// What [`smooth`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Smoothed {
    /// Rows of the smoothed path (`rows[..n]`).
    pub n: usize,
    /// Every stage ran to the end before the deadline.
    pub finished: bool,
    /// Full segment checks made.
    pub checks: u32,
    /// Of those, per stage (module doc order).
    pub stage_checks: [u32; 4],
    /// Stopped at [`Passes::max_checks`] (the path is complete, partly smoothed).
    pub budget_spent: bool,
    /// The check budget of this run ([`Passes::max_checks`]).
    budget: u32,
    /// The stage running (index into `stage_checks`).
    stage: usize,
}

#[inline]
fn dist(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f32>()
        .sqrt()
}

/// `q` widened to the checker's `f64` (the rows are what the client gets,
/// so their exact values are checked).
#[inline]
fn widen(q: &[f32]) -> [f64; MAX_DOF] {
    let mut w = [0f64; MAX_DOF];
    for (d, s) in w.iter_mut().zip(q) {
        *d = *s as f64;
    }
    w
}

/// Checks `a → b`; `None` once the deadline has passed or the check budget
/// (`out.budget`) is spent.
fn try_segment<C: MotionCheck + ?Sized>(
    a: &[f32],
    b: &[f32],
    until: Instant,
    check: &mut C,
    out: &mut Smoothed,
) -> Option<bool> {
    if out.checks >= out.budget {
        out.budget_spent = true;
        return None;
    }
    if Instant::now() >= until {
        return None;
    }
    let dof = a.len();
    let (wa, wb) = (widen(a), widen(b));
    out.checks += 1;
    out.stage_checks[out.stage] += 1;
    Some(check.shortcut_free(&wa[..dof], &wb[..dof]).is_ok())
}

/// One shortcut pass over `rows[..n]`; returns the new row count, or `Err`
/// with it once the deadline passed (the path is then complete, partly
/// shortcut). `binary`: stage 1's search, else stage 2's.
fn shortcut_pass<C: MotionCheck + ?Sized>(
    rows: &mut [[f32; MAX_DOF]],
    n: usize,
    dof: usize,
    until: Instant,
    binary: bool,
    check: &mut C,
    out: &mut Smoothed,
) -> Result<usize, usize> {
    // rows[..=w] is the new prefix; rows[i + 1..n] are untouched rows of the
    // input, and rows[w] is input row i (w <= i).
    let (mut w, mut i) = (0usize, 0usize);
    while i + 1 < n {
        let corner = rows[w];
        let mut reach = |j: usize, rows: &[[f32; MAX_DOF]], out: &mut Smoothed| {
            try_segment(&corner[..dof], &rows[j][..dof], until, check, out)
        };
        // Largest j known reachable, smallest j known not (or n).
        let (mut lo, mut hi) = (i + 1, n);
        if binary {
            while lo + 1 < hi {
                // The goal first, then halving.
                let mid = if hi == n { n - 1 } else { (lo + hi) / 2 };
                match reach(mid, rows, out) {
                    None => {
                        rows.copy_within(i + 1..n, w + 1);
                        return Err(w + n - i);
                    }
                    Some(true) => lo = mid,
                    Some(false) => hi = mid,
                }
            }
        } else {
            let mut j = n - 1;
            while j > i + 1 {
                match reach(j, rows, out) {
                    None => {
                        rows.copy_within(i + 1..n, w + 1);
                        return Err(w + n - i);
                    }
                    Some(true) => {
                        lo = j;
                        break;
                    }
                    Some(false) => j -= 1,
                }
            }
        }
        w += 1;
        rows[w] = rows[lo];
        i = lo;
    }
    Ok(w + 1)
}

fn mark(stuck: &mut [bool], k: usize, v: bool) {
    if let Some(s) = stuck.get_mut(k) {
        *s = v;
    }
}

/// What relaxation keeps between passes.
struct RelaxState {
    /// Corners whose moves failed since a neighbour last moved.
    stuck: [bool; MAX_WAYPOINTS],
    /// [`Passes::min_gain`].
    min_gain: f32,
}

/// One relaxation pass over `rows[..n]` (stage 4); `None` once the
/// deadline passed (the path is complete: a corner moves only after both its
/// new segments passed), else whether a corner moved. `stuck[k]`: corner `k`
/// failed every move and neither neighbour has moved since, so the same
/// (deterministic) checks would fail again and are skipped; a move clears
/// its neighbours' marks.
fn relax_pass<C: MotionCheck + ?Sized>(
    rows: &mut [[f32; MAX_DOF]],
    n: usize,
    dof: usize,
    until: Instant,
    check: &mut C,
    out: &mut Smoothed,
    st: &mut RelaxState,
) -> Option<bool> {
    let (stuck, min_gain) = (&mut st.stuck, st.min_gain);
    let mut moved = false;
    for k in 1..n.saturating_sub(1) {
        // Rows beyond MAX_WAYPOINTS (a longer buffer) are never marked.
        if stuck.get(k) == Some(&true) {
            continue;
        }
        let (p, c, q) = (rows[k - 1], rows[k], rows[k + 1]);
        let legs = |x: &[f32]| dist(&p[..dof], x) + dist(x, &q[..dof]);
        let toward = |t: f32| {
            let mut x = c;
            for j in 0..dof {
                x[j] = c[j] + t * (0.5 * (p[j] + q[j]) - c[j]);
            }
            x
        };
        if legs(&c[..dof]) - legs(&toward(RELAX_FRACTIONS[0])[..dof]) < min_gain {
            continue;
        }
        mark(stuck, k, true);
        for t in RELAX_FRACTIONS {
            let x = toward(t);
            // f32 rounding may break the convexity argument by an ulp: keep
            // only a corner that is not longer in the rows' own arithmetic.
            if legs(&x[..dof]) > legs(&c[..dof]) {
                continue;
            }
            if !try_segment(&p[..dof], &x[..dof], until, check, out)? {
                continue;
            }
            if try_segment(&x[..dof], &q[..dof], until, check, out)? {
                rows[k] = x;
                moved = true;
                for i in k - 1..=k + 1 {
                    mark(stuck, i, false);
                }
                break;
            }
        }
    }
    Some(moved)
}

/// How many passes of each stage [`smooth_with`] runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Passes {
    /// Run the exact greedy shortcut after the binary one.
    pub exact: bool,
    /// Corner-cutting passes.
    pub cut: usize,
    /// Relaxation passes.
    pub relax: usize,
    /// Least length (rad) a cut or move must save to be checked.
    pub min_gain: f32,
    /// Most segment checks.
    pub max_checks: u32,
}

impl Passes {
    /// What [`smooth`] runs.
    pub const DEFAULT: Passes = Passes {
        exact: false,
        cut: CUT_PASSES,
        relax: RELAX_PASSES,
        min_gain: MIN_GAIN,
        max_checks: MAX_CHECKS,
    };
}

/// Smooths the path `rows[..n]` (each row `dof` long) in place and reports
/// its new row count; `rows[n..]` is room for corner cutting (rows beyond
/// the buffer's end are never written, so a full buffer only shortcuts).
/// First and last rows are kept; nothing is allocated.
pub fn smooth<C: MotionCheck + ?Sized>(
    rows: &mut [[f32; MAX_DOF]],
    n: usize,
    dof: usize,
    until: Instant,
    check: &mut C,
) -> Smoothed {
    smooth_with(rows, n, dof, until, check, &Passes::DEFAULT)
}

/// [`smooth`] with these passes.
pub fn smooth_with<C: MotionCheck + ?Sized>(
    rows: &mut [[f32; MAX_DOF]],
    n: usize,
    dof: usize,
    until: Instant,
    check: &mut C,
    passes: &Passes,
) -> Smoothed {
    let mut out = Smoothed {
        n,
        budget: passes.max_checks,
        ..Smoothed::default()
    };
    if n < 3 {
        out.finished = true;
        return out;
    }
    for (stage, binary) in [true, false].into_iter().enumerate() {
        if !binary && !passes.exact {
            break;
        }
        out.stage = stage;
        match shortcut_pass(rows, out.n, dof, until, binary, check, &mut out) {
            Ok(m) => out.n = m,
            Err(m) => {
                out.n = m;
                return out;
            }
        }
    }
    out.stage = 2;
    let mut n = out.n;
    for _ in 0..passes.cut {
        let mut cut_any = false;
        let mut k = 1;
        while k + 1 < n && n < rows.len() {
            let (p, c, q) = (rows[k - 1], rows[k], rows[k + 1]);
            let cut = |t: f32| -> ([f32; MAX_DOF], [f32; MAX_DOF]) {
                let (mut a, mut b) = (c, c);
                for j in 0..dof {
                    a[j] = c[j] + t * (p[j] - c[j]);
                    b[j] = c[j] + t * (q[j] - c[j]);
                }
                (a, b)
            };
            let (a, b) = cut(0.5);
            let gain = dist(&a[..dof], &c[..dof]) + dist(&c[..dof], &b[..dof])
                - dist(&a[..dof], &b[..dof]);
            if gain >= passes.min_gain {
                for t in CUT_FRACTIONS {
                    let (a, b) = cut(t);
                    match try_segment(&a[..dof], &b[..dof], until, check, &mut out) {
                        None => return out,
                        Some(false) => {}
                        Some(true) => {
                            rows.copy_within(k + 1..n, k + 2);
                            rows[k] = a;
                            rows[k + 1] = b;
                            n += 1;
                            out.n = n;
                            k += 1;
                            cut_any = true;
                            break;
                        }
                    }
                }
            }
            k += 1;
        }
        if !cut_any {
            break;
        }
    }
    out.stage = 3;
    let mut st = RelaxState {
        stuck: [false; MAX_WAYPOINTS],
        min_gain: passes.min_gain,
    };
    for _ in 0..passes.relax {
        match relax_pass(rows, n, dof, until, check, &mut out, &mut st) {
            None => return out,
            Some(false) => break,
            Some(true) => {}
        }
    }
    out.finished = true;
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::GraphFile;
    use crate::plan::check::{CheckError, JointBox, JointBoxes, NoChecks};
    use crate::plan::search::Exclusion;
    use sonnplan_ipc::trajectory::path_length;
    use std::time::Duration;

    fn rows(pts: &[[f32; 2]]) -> Vec<[f32; MAX_DOF]> {
        let mut v = vec![[0.0; MAX_DOF]; 64];
        for (r, p) in v.iter_mut().zip(pts) {
            r[..2].copy_from_slice(p);
        }
        v
    }

    fn later() -> Instant {
        Instant::now() + Duration::from_secs(10)
    }

    /// The wall x ∈ [0.9, 1.1], y < 1 in joint space.
    fn wall() -> JointBoxes {
        JointBoxes::new(&[JointBox {
            lo: vec![0.9, -10.0],
            hi: vec![1.1, 1.0],
        }])
    }

    fn free(c: &mut JointBoxes, a: &[f32], b: &[f32]) -> bool {
        c.segment_free(&widen(a)[..2], &widen(b)[..2]).is_ok()
    }

    #[test]
    fn straight_free_segment_is_the_identity() {
        let mut r = rows(&[[0.0, 0.0], [1.0, 2.0]]);
        let s = smooth(&mut r, 2, 2, later(), &mut NoChecks);
        assert_eq!((s.n, s.finished, s.checks), (2, true, 0));
        assert_eq!(
            (r[0][..2].to_vec(), r[1][..2].to_vec()),
            (vec![0.0, 0.0], vec![1.0, 2.0])
        );
        // Collinear points on a free line: the same motion, from start to goal.
        let mut r = rows(&[[0.0, 0.0], [0.25, 0.5], [0.5, 1.0], [1.0, 2.0]]);
        let s = smooth(&mut r, 4, 2, later(), &mut NoChecks);
        assert_eq!(s.n, 2);
        assert_eq!(r[1][..2], [1.0, 2.0]);
    }

    #[test]
    fn a_wall_keeps_its_corner_and_the_path_gets_shorter() {
        // Between (0,0) and (2,0); the path goes around the wall over (1, 1.5)
        // in many small steps.
        let mut pts = vec![];
        for k in 0..=10 {
            pts.push([0.1 * k as f32, 0.15 * k as f32]);
        }
        for k in 1..=10 {
            pts.push([1.0 + 0.1 * k as f32, 1.5 - 0.15 * k as f32]);
        }
        let mut r = rows(&pts);
        let before = path_length(&r[..pts.len()], 2);
        let mut c = wall();
        let s = smooth(&mut r, pts.len(), 2, later(), &mut c);
        assert!(s.finished && s.checks > 0, "{s:?}");
        let after = path_length(&r[..s.n], 2);
        assert!(after < before - 1e-3, "{after} vs {before}");
        assert!(s.n >= 3, "the wall keeps a corner");
        assert_eq!(r[0][..2], [0.0, 0.0]);
        assert_eq!(r[s.n - 1][..2], [2.0, 0.0]);
        for k in 0..s.n - 1 {
            assert!(
                free(&mut c, &r[k], &r[k + 1]),
                "segment {k} crosses the wall"
            );
        }
    }

    #[test]
    fn relaxation_pulls_a_corner_towards_the_wall_and_never_through_it() {
        // (0,0) → (1,3) → (2,0) over the wall x ∈ [0.9, 1.1], y < 1.
        let mut r = rows(&[[0.0, 0.0], [1.0, 3.0], [2.0, 0.0]]);
        let mut c = wall();
        let mut out = Smoothed {
            budget: MAX_CHECKS,
            ..Smoothed::default()
        };
        let mut st = RelaxState {
            stuck: [false; MAX_WAYPOINTS],
            min_gain: MIN_GAIN,
        };
        let mut pass =
            |r: &mut [[f32; MAX_DOF]]| relax_pass(r, 3, 2, later(), &mut c, &mut out, &mut st);
        let mut lengths = vec![path_length(&r[..3], 2)];
        // Halfway to the neighbours' midpoint (1, 0): (1, 1.5) is free.
        assert_eq!(pass(&mut r), Some(true));
        assert_eq!(r[1][..2], [1.0, 1.5]);
        lengths.push(path_length(&r[..3], 2));
        // (1, 0.75) would cross the wall at x = 0.9; a quarter, (1, 1.125), does not.
        assert_eq!(pass(&mut r), Some(true));
        assert_eq!(r[1][..2], [1.0, 1.125]);
        lengths.push(path_length(&r[..3], 2));
        assert!(lengths.windows(2).all(|w| w[1] < w[0]), "{lengths:?}");
        assert!(free(&mut c, &r[0], &r[1]) && free(&mut c, &r[1], &r[2]));
        assert_eq!(r[0][..2], [0.0, 0.0]);
        assert_eq!(r[2][..2], [2.0, 0.0]);
    }

    /// Segments reach at most 3 along joint 0; the deadline passes during
    /// segment check `slow_at`.
    struct Reach3 {
        calls: u32,
        slow_at: u32,
        until: Instant,
    }

    impl MotionCheck for Reach3 {
        fn attach(&mut self, _: &GraphFile, _: &mut Exclusion) -> Result<(), CheckError> {
            Ok(())
        }
        fn config_free(&mut self, _: &[f64]) -> Result<(), u32> {
            Ok(())
        }
        fn segment_free(&mut self, _: &[f64], _: &[f64]) -> Result<(), u32> {
            unreachable!("smoothing checks shortcuts with shortcut_free")
        }
        fn shortcut_free(&mut self, a: &[f64], b: &[f64]) -> Result<(), u32> {
            self.calls += 1;
            if self.calls == self.slow_at {
                while Instant::now() < self.until {
                    std::hint::spin_loop();
                }
            }
            if b[0] - a[0] <= 3.0 {
                Ok(())
            } else {
                Err(0)
            }
        }
        fn edge_free(&mut self, _: &GraphFile, _: u32) -> bool {
            true
        }
    }

    #[test]
    fn an_expired_deadline_returns_the_whole_path() {
        let pts: Vec<[f32; 2]> = (0..10).map(|k| [k as f32, (k % 2) as f32]).collect();
        let mut r = rows(&pts);
        let s = smooth(&mut r, 10, 2, Instant::now(), &mut NoChecks);
        assert!(!s.finished);
        assert_eq!(s.n, 10);
        for (k, p) in pts.iter().enumerate() {
            assert_eq!(r[k][..2], p[..]);
        }
        // The deadline passes during the 8th check (which then succeeds): the
        // binary pass ends (0 → 3 → 6 → 9), the exact pass stops at once.
        let mut r = rows(&pts);
        let until = Instant::now() + Duration::from_millis(20);
        let mut c = Reach3 {
            calls: 0,
            slow_at: 8,
            until,
        };
        let s = smooth(&mut r, 10, 2, until, &mut c);
        assert!(!s.finished);
        assert_eq!(s.checks, 8);
        let xs: Vec<f32> = r[..s.n].iter().map(|q| q[0]).collect();
        assert_eq!(xs, vec![0.0, 3.0, 6.0, 9.0]);
    }
}

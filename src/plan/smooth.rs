//! Shortcut smoothing of a waypoint path by straight joint-space segments.
//!
//! Two deterministic stages, each segment it introduces passing the caller's
//! check (the same one the path's own segments passed):
//!
//! 1. **Greedy farthest-reachable shortcut.** From the current corner, the
//!    farthest later waypoint that a free straight segment reaches becomes the
//!    next corner (checked from the far end, so one free check per corner;
//!    O(n²) checks at worst). The next waypoint is always reachable: it is the
//!    path's own, already checked segment.
//! 2. **Corner cutting.** A corner `c` between `p` and `q` is replaced by
//!    `a = c + t(p − c)` and `b = c + t(q − c)` if the segment `a → b` is free
//!    (`t` = 1/2, then 1/4); a few passes. `p → a` and `b → q` lie on segments
//!    already checked, so only `a → b` is new.
//!
//! By the triangle inequality neither stage lengthens the path. The work is
//! in place (rows are compacted or shifted inside the caller's buffer), and
//! bounded by a deadline checked before every segment check: on expiry the
//! current path, which is always complete and checked, is kept and
//! [`Smoothed::finished`] is false.

use std::time::Instant;

use sonnplan_ipc::MAX_DOF;

/// Corner-cutting passes after the shortcut.
pub const CUT_PASSES: usize = 2;
/// Fractions tried per corner, largest first.
pub const CUT_FRACTIONS: [f32; 2] = [0.5, 0.25];
/// A corner whose cut at `t = 1/2` would save less joint-space length (rad)
/// than this is left alone (not worth a check).
pub const MIN_CUT_GAIN: f32 = 1e-3;

/// What [`smooth`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Smoothed {
    /// Rows of the smoothed path (`rows[..n]`).
    pub n: usize,
    /// Both stages ran to the end before the deadline.
    pub finished: bool,
    /// Segment checks made.
    pub checks: u32,
}

#[inline]
fn dist(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f32>()
        .sqrt()
}

/// Smooths the path `rows[..n]` (each row `dof` long) in place and returns
/// its new row count; `rows[n..]` is room for corner cutting (rows beyond the
/// buffer's end are never written, so a full buffer only shortcuts).
/// `free(a, b)` must be true only if the straight segment `a → b` passes the
/// path's checks. First and last rows are kept; nothing is allocated.
pub fn smooth<F>(
    rows: &mut [[f32; MAX_DOF]],
    n: usize,
    dof: usize,
    until: Instant,
    mut free: F,
) -> Smoothed
where
    F: FnMut(&[f32], &[f32]) -> bool,
{
    let mut out = Smoothed {
        n,
        finished: false,
        checks: 0,
    };
    if n < 3 {
        out.finished = true;
        return out;
    }
    // Stage 1. rows[..=w] is the new prefix; rows[i + 1..n] are untouched
    // original rows, rows[w] is original row i (w <= i).
    let (mut w, mut i) = (0usize, 0usize);
    while i + 1 < n {
        let corner = rows[w];
        let mut next = i + 1;
        let mut j = n - 1;
        while j > i + 1 {
            if Instant::now() >= until {
                rows.copy_within(i + 1..n, w + 1);
                out.n = w + n - i;
                return out;
            }
            out.checks += 1;
            if free(&corner[..dof], &rows[j][..dof]) {
                next = j;
                break;
            }
            j -= 1;
        }
        w += 1;
        rows[w] = rows[next];
        i = next;
    }
    let mut n = w + 1;
    out.n = n;
    // Stage 2.
    for _ in 0..CUT_PASSES {
        let mut cut_any = false;
        let mut k = 1;
        while k + 1 < n && n < rows.len() {
            let (p, c, q) = (rows[k - 1], rows[k], rows[k + 1]);
            let half = |t: f32| -> ([f32; MAX_DOF], [f32; MAX_DOF]) {
                let mut a = c;
                let mut b = c;
                for j in 0..dof {
                    a[j] = c[j] + t * (p[j] - c[j]);
                    b[j] = c[j] + t * (q[j] - c[j]);
                }
                (a, b)
            };
            let (a, b) = half(0.5);
            let gain = dist(&a[..dof], &c[..dof]) + dist(&c[..dof], &b[..dof])
                - dist(&a[..dof], &b[..dof]);
            if gain >= MIN_CUT_GAIN {
                for t in CUT_FRACTIONS {
                    if Instant::now() >= until {
                        return out;
                    }
                    let (a, b) = half(t);
                    out.checks += 1;
                    if free(&a[..dof], &b[..dof]) {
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
            k += 1;
        }
        if !cut_any {
            break;
        }
    }
    out.finished = true;
    out
}

#[cfg(test)]
mod tests {
    use super::*;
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

    #[test]
    fn straight_free_segment_is_the_identity() {
        let mut r = rows(&[[0.0, 0.0], [1.0, 2.0]]);
        let s = smooth(&mut r, 2, 2, later(), |_, _| true);
        assert_eq!((s.n, s.finished, s.checks), (2, true, 0));
        assert_eq!(
            (r[0][..2].to_vec(), r[1][..2].to_vec()),
            (vec![0.0, 0.0], vec![1.0, 2.0])
        );
        // Collinear points on a free line: the same motion, from start to goal.
        let mut r = rows(&[[0.0, 0.0], [0.25, 0.5], [0.5, 1.0], [1.0, 2.0]]);
        let s = smooth(&mut r, 4, 2, later(), |_, _| true);
        assert_eq!(s.n, 2);
        assert_eq!(r[1][..2], [1.0, 2.0]);
    }

    #[test]
    fn a_wall_keeps_its_corner_and_the_path_gets_shorter() {
        // A wall x ∈ [0.9, 1.1], y < 1 between (0,0) and (2,0); the path goes
        // around it over (1, 1.5) in many small steps.
        let wall = |a: &[f32], b: &[f32]| {
            (0..=1000).all(|k| {
                let t = k as f32 / 1000.0;
                let (x, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
                !(0.9..=1.1).contains(&x) || y >= 1.0
            })
        };
        let mut pts = vec![];
        for k in 0..=10 {
            pts.push([0.1 * k as f32, 0.15 * k as f32]);
        }
        for k in 1..=10 {
            pts.push([1.0 + 0.1 * k as f32, 1.5 - 0.15 * k as f32]);
        }
        let mut r = rows(&pts);
        let before = path_length(&r[..pts.len()], 2);
        let s = smooth(&mut r, pts.len(), 2, later(), wall);
        assert!(s.finished);
        let after = path_length(&r[..s.n], 2);
        assert!(after < before - 1e-3, "{after} vs {before}");
        assert_eq!(r[0][..2], [0.0, 0.0]);
        assert_eq!(r[s.n - 1][..2], [2.0, 0.0]);
        for k in 0..s.n - 1 {
            assert!(wall(&r[k], &r[k + 1]), "segment {k} crosses the wall");
        }
    }

    #[test]
    fn an_expired_deadline_returns_the_whole_path() {
        let pts: Vec<[f32; 2]> = (0..10).map(|k| [k as f32, (k % 2) as f32]).collect();
        let mut r = rows(&pts);
        let s = smooth(&mut r, 10, 2, Instant::now(), |_, _| true);
        assert!(!s.finished);
        assert_eq!(s.n, 10);
        for (k, p) in pts.iter().enumerate() {
            assert_eq!(r[k][..2], p[..]);
        }
        // The deadline passes during the 8th check (which then succeeds):
        // the path is start → row 3 (first shortcut) → the rest unchanged.
        let mut r = rows(&pts);
        let mut calls = 0;
        let until = Instant::now() + Duration::from_millis(20);
        let s = smooth(&mut r, 10, 2, until, |a, b| {
            calls += 1;
            if calls == 8 {
                while Instant::now() < until {
                    std::hint::spin_loop();
                }
            }
            b[0] - a[0] <= 3.0
        });
        assert!(!s.finished);
        assert_eq!(s.checks, 8);
        let xs: Vec<f32> = r[..s.n].iter().map(|q| q[0]).collect();
        assert_eq!(xs, vec![0.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
    }
}

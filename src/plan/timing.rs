//! Non-stop timing of a waypoint path under the wire's model
//! ([`sonnplan_ipc::trajectory`]: linear segments with parabolic blends),
//! and the collision check of the curve it executes.
//!
//! # Schedule
//! Each segment `i` gets a duration `T_i`, each waypoint a blend duration
//! `b_k = max_j |v_k − v_{k−1}|_j / a_j` (at least [`MIN_BLEND_S`] where it is
//! not 0), with `v_i = Δq_i / T_i`. `T_i` starts at the shortest the
//! velocity limits allow (the slowest joint at its limit); then the blend
//! windows must fit, `(b_i + b_{i+1}) / 2 ≤ T_i`: a segment where they do not
//! is slowed by bisection on `T_i` to the first duration where they do, for a
//! few passes (slowing one segment changes its neighbours' blends); should
//! windows still overlap, all segments are slowed together until they fit
//! (that always ends: durations grow, blends shrink). Durations only grow, so
//! no velocity limit is ever exceeded. The limits are planned at
//! [`VELOCITY_SHARE`] and [`ACCELERATION_SHARE`] of the robot's so that the
//! `f32` rounding of the wire's values stays inside them; the written values
//! are then verified exactly as a client samples them.
//!
//! This is the classic via-point scheme (each joint at its velocity limit on
//! the long segments, at its acceleration limit in the binding blends); it is
//! not exactly time-optimal for the curve it runs (a time-optimal
//! parameterization would vary the speed along segments and blends), see
//! docs/service.md for how far from TOPP-RA it lands.
//!
//! # The executed curve
//! Straight parts of the motion lie on the path's segments, which were
//! checked before timing; the first and last blend and any blend next to a
//! stop run along a segment too, and so does a speed change between
//! collinear segments ([`ALONG_SEGMENT_M`]). Every other blend leaves the
//! polyline and is checked by [`super::blend::blend_free`] (chords through
//! [`MotionCheck::shortcut_free`], with a stated bound). A blend that
//! collides is made smaller: the first time its legs are split just outside
//! it (`split_corner`); then the parts next to the corner are slowed by
//! [`SHRINK`] (the blend's deviation from the corner falls by `SHRINK²`) and
//! shortened to what the blend needs (`tighten`), so the arm stays fast on
//! the rest of each leg, and the schedule is refitted; after [`MAX_SHRINKS`]
//! the waypoint becomes a stop
//! (the row is repeated, the arm halts on it exactly). Blends are re-checked
//! whenever a refit moved them. When the deadline passes (or
//! [`MAX_CHORD_CHECKS`] are spent) before every blend
//! is checked, every waypoint becomes a stop (rest to rest on the checked
//! segments, nothing left to check); a path too long for that (more than
//! half of `MAX_WAYPOINTS`) is then not timed.

use std::time::Instant;

use sonnplan_ipc::trajectory::Trajectory;
use sonnplan_ipc::{MAX_DOF, MAX_WAYPOINTS};

use super::blend::{blend_free, Blend};
use super::check::MotionCheck;
pub use super::limits::{Limits, TimingError};

/// Share of each velocity limit the schedule plans with.
pub const VELOCITY_SHARE: f64 = 0.999;
/// Share of each acceleration limit the schedule plans with (room for the
/// `f32` rounding of times and blends, which shifts segment velocities).
pub const ACCELERATION_SHARE: f64 = 0.99;
/// Shortest non-zero blend (s): bounds how much rounding can add to a blend's acceleration.
pub const MIN_BLEND_S: f64 = 0.01;
/// Factor by which a colliding blend's two segments are slowed.
pub const SHRINK: f64 = 1.5;
/// Shrinks of one blend before its waypoint becomes a stop.
pub const MAX_SHRINKS: u8 = 10;
/// A blend within this (m) of a straight segment through its ends runs along
/// the polyline ([`Blend::off_line_m`]) and is not checked: the `f32`
/// rounding of a split corner's points leaves well under it.
pub const ALONG_SEGMENT_M: f64 = 1e-5;
/// Least share of a leg a corner split leaves next to the corner.
pub const MIN_SPLIT: f64 = 0.01;
/// How much longer than its blend windows need a split corner's slow part is made.
pub const SPLIT_ROOM: f64 = 1.1;
/// Most blend checks (chords) one [`time_path`] makes before every waypoint
/// becomes a stop: the worst case by design (a typical cross-barrier path
/// on the demo graph needs about 15).
pub const MAX_CHORD_CHECKS: u32 = 512;
/// Passes of per-segment refitting before all segments are slowed together.
pub const FIT_PASSES: usize = 8;
/// Halvings of the bisection that fits one segment: its duration comes out
/// at most about 2⁻²⁰ (1 ppm) longer than the least that fits.
pub const FIT_BISECTIONS: usize = 20;

/// What [`time_path`] did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timed {
    /// Rows of the timed path: more than given where waypoints became stops.
    pub n: usize,
    /// Duration (s) of the trajectory the written values give.
    pub duration: f64,
    /// Blends checked for collisions.
    pub blend_checks: u32,
    /// Checks those made ([`MotionCheck::shortcut_free_within`] and
    /// [`MotionCheck::shortcut_free`] calls, see [`super::blend::blend_free`]).
    pub chord_checks: u32,
    /// Times a colliding blend was made smaller.
    pub shrinks: u32,
    /// Corners whose legs were split for a colliding blend.
    pub splits: u32,
    /// Waypoints made stops after [`MAX_SHRINKS`].
    pub stops: u32,
    /// The deadline passed before every blend was checked: every waypoint is a stop.
    pub all_stops: bool,
}

/// The schedule in `f64`: segment durations and blend durations.
struct Schedule {
    dur: [f64; MAX_WAYPOINTS],
    blend: [f64; MAX_WAYPOINTS],
}

impl Schedule {
    #[inline]
    fn velocity(&self, rows: &[[f32; MAX_DOF]], i: isize, j: usize) -> f64 {
        if i < 0 || i as usize + 1 >= rows.len() {
            return 0.0;
        }
        let i = i as usize;
        if self.dur[i] <= 0.0 {
            return 0.0;
        }
        (rows[i + 1][j] as f64 - rows[i][j] as f64) / self.dur[i]
    }

    /// The blend waypoint `k` needs with the current durations.
    fn need(&self, rows: &[[f32; MAX_DOF]], k: usize, lim: &Limits) -> f64 {
        let mut b = 0.0f64;
        for j in 0..lim.dof {
            let dv = self.velocity(rows, k as isize, j) - self.velocity(rows, k as isize - 1, j);
            b = b.max(dv.abs() / (lim.acceleration[j] * ACCELERATION_SHARE));
        }
        if b > 0.0 {
            b.max(MIN_BLEND_S)
        } else {
            0.0
        }
    }

    /// Every segment at the velocity limit of its slowest joint.
    fn fastest(rows: &[[f32; MAX_DOF]], lim: &Limits) -> Self {
        let mut s = Self {
            dur: [0.0; MAX_WAYPOINTS],
            blend: [0.0; MAX_WAYPOINTS],
        };
        for i in 0..rows.len().saturating_sub(1) {
            let mut t = 0.0f64;
            let mut moving = false;
            for (j, (b, a)) in rows[i + 1].iter().zip(&rows[i]).enumerate().take(lim.dof) {
                let d = (*b as f64 - *a as f64).abs();
                moving |= d > 0.0;
                t = t.max(d / (lim.velocity[j] * VELOCITY_SHARE));
            }
            // Unlimited velocity: the blends' fit below sets the pace.
            s.dur[i] = if moving { t.max(1e-9) } else { 0.0 };
        }
        s
    }

    /// For a path at rest on every waypoint: each moving segment at the
    /// least duration whose two blends (from rest to its velocity and back)
    /// fit, `T² ≥ max_j |Δq_j| / a_j` (and `T ≥` [`MIN_BLEND_S`]), so that
    /// [`Self::fit`] needs no bisection: the fallback costs O(rows), not a
    /// search per segment.
    fn rest_to_rest(&mut self, rows: &[[f32; MAX_DOF]], lim: &Limits) {
        for i in 0..rows.len().saturating_sub(1) {
            if self.dur[i] <= 0.0 {
                continue;
            }
            let t2 = (0..lim.dof)
                .map(|j| {
                    let d = (rows[i + 1][j] as f64 - rows[i][j] as f64).abs();
                    d / (lim.acceleration[j] * ACCELERATION_SHARE)
                })
                .fold(0.0f64, f64::max);
            // The factor absorbs the rounding of need()'s v / a.
            self.dur[i] = self.dur[i].max(t2.sqrt()).max(MIN_BLEND_S) * (1.0 + 1e-12);
        }
    }

    fn fits(&self, i: usize) -> bool {
        self.dur[i] >= (self.blend[i] + self.blend[i + 1]) / 2.0
    }

    /// Lengthens segments until no two blend windows overlap (module doc).
    #[allow(clippy::needless_range_loop)] // need() reads the schedule being written
    fn fit(&mut self, rows: &[[f32; MAX_DOF]], lim: &Limits) {
        let n = rows.len();
        if n < 2 {
            self.blend[0] = 0.0;
            return;
        }
        let moving = |i: usize| rows[i][..lim.dof] != rows[i + 1][..lim.dof];
        for _ in 0..FIT_PASSES {
            for k in 0..n {
                self.blend[k] = self.need(rows, k, lim);
            }
            let mut all = true;
            for i in 0..n - 1 {
                if self.fits(i) {
                    continue;
                }
                all = false;
                if !moving(i) {
                    // At rest: its duration changes no blend.
                    self.dur[i] = (self.blend[i] + self.blend[i + 1]) / 2.0;
                    continue;
                }
                let over = |s: &mut Self, t: f64| {
                    s.dur[i] = t;
                    (s.need(rows, i, lim) + s.need(rows, i + 1, lim)) / 2.0 > t
                };
                let mut lo = self.dur[i];
                let mut hi = lo * 2.0;
                let mut k = 0;
                while over(self, hi) && k < 64 {
                    lo = hi;
                    hi *= 2.0;
                    k += 1;
                }
                for _ in 0..FIT_BISECTIONS {
                    let mid = 0.5 * (lo + hi);
                    if over(self, mid) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                self.dur[i] = hi;
                self.blend[i] = self.need(rows, i, lim);
                self.blend[i + 1] = self.need(rows, i + 1, lim);
            }
            if all {
                return;
            }
        }
        // Still overlapping: slower everywhere (blends shrink, durations grow).
        loop {
            for k in 0..n {
                self.blend[k] = self.need(rows, k, lim);
            }
            if (0..n - 1).all(|i| self.fits(i)) {
                return;
            }
            for i in 0..n - 1 {
                if moving(i) {
                    self.dur[i] *= 1.25;
                } else {
                    self.dur[i] = self.dur[i].max((self.blend[i] + self.blend[i + 1]) / 2.0);
                }
            }
        }
    }

    /// Writes `times` and `blends` (`f32`), each difference and window at
    /// least what the schedule asks once widened back to `f64`.
    fn write(&self, n: usize, times: &mut [f32], blends: &mut [f32]) {
        for (out, want) in blends[..n].iter_mut().zip(&self.blend) {
            let mut b = *want as f32;
            while (b as f64) < *want {
                b = b.next_up();
            }
            *out = b;
        }
        times[0] = blends[0] * 0.5;
        for i in 0..n.saturating_sub(1) {
            let prev = times[i] as f64;
            let open = prev + blends[i] as f64 / 2.0;
            let mut t = (prev + self.dur[i]) as f32;
            while (t as f64 - prev) < self.dur[i] || open > t as f64 - blends[i + 1] as f64 / 2.0 {
                t = t.next_up();
            }
            times[i + 1] = t;
        }
    }
}

fn within(tr: &Trajectory, lim: &Limits) -> bool {
    (0..lim.dof).all(|j| {
        let (v, a) = tr.peaks(j);
        v <= lim.velocity[j] && a <= lim.acceleration[j]
    })
}

/// Schedules `rows`, writes the wire's values and returns the checked
/// trajectory's duration, slowing everything by 1% until the written values
/// keep every limit exactly (rounding; at most a few rounds). `None` if they
/// never do (not expected).
fn settle(
    s: &mut Schedule,
    rows: &[[f32; MAX_DOF]],
    lim: &Limits,
    times: &mut [f32],
    blends: &mut [f32],
) -> Option<f64> {
    let n = rows.len();
    for _ in 0..64 {
        s.write(n, times, blends);
        let tr = Trajectory::new(rows, &times[..n], &blends[..n], lim.dof).ok()?;
        if within(&tr, lim) {
            return Some(tr.duration());
        }
        for d in &mut s.dur[..n - 1] {
            *d *= 1.01;
        }
        s.fit(rows, lim);
    }
    None
}

/// Times `rows[..n]` (each `dof` long) and writes `times[..]` and
/// `blends[..]` for the returned row count; checks every blend that leaves
/// the polyline with `check` until `until` (module doc). Rows are inserted
/// (repeated) where waypoints become stops, within `rows.len()`. `None`: the
/// path could not be timed within the room (it is left as given only if no
/// stop was inserted; the caller then answers without `FLAG_TIMED`).
/// Allocates nothing.
///
/// # Panics
/// If `times` or `blends` is shorter than `rows`, or `rows` is longer than `MAX_WAYPOINTS`.
#[allow(clippy::needless_range_loop)] // waypoint k indexes the trajectory and the checked blends
pub fn time_path<C: MotionCheck + ?Sized>(
    rows: &mut [[f32; MAX_DOF]],
    n: usize,
    lim: &Limits,
    times: &mut [f32],
    blends: &mut [f32],
    until: Instant,
    check: &mut C,
) -> Option<Timed> {
    let mut out = Timed {
        n,
        ..Timed::default()
    };
    if n == 0 {
        return Some(out);
    }
    // No time left for any blend check: straight to the fallback, without
    // fitting a non-stop schedule first.
    if Instant::now() >= until {
        return all_stops(rows, n, lim, times, blends, out);
    }
    let mut n = n;
    let mut s = Schedule::fastest(&rows[..n], lim);
    s.fit(&rows[..n], lim);
    let mut verified: [Option<Blend>; MAX_WAYPOINTS] = [None; MAX_WAYPOINTS];
    let mut shrinks = [0u8; MAX_WAYPOINTS];
    // Per row: PLAIN, or a corner that was split (SPLIT_CORNER) and the
    // points its split added on its legs (SPLIT_POINT).
    let mut role = [PLAIN; MAX_WAYPOINTS];
    let rounds = n * (MAX_SHRINKS as usize + 4) + 16;
    for _ in 0..rounds {
        let duration = settle(&mut s, &rows[..n], lim, times, blends)?;
        let mut failed = None;
        {
            let tr = Trajectory::new(&rows[..n], &times[..n], &blends[..n], lim.dof).ok()?;
            for k in 1..n - 1 {
                let Some(bl) = Blend::of(&tr, k) else {
                    continue;
                };
                // A speed change on a straight line (a split corner's
                // points): on its checked segment, within rounding.
                if bl.off_line_m(lim.reach()) <= ALONG_SEGMENT_M {
                    continue;
                }
                if verified[k].is_some_and(|v| v.near(&bl)) {
                    continue;
                }
                if Instant::now() >= until || out.chord_checks >= MAX_CHORD_CHECKS {
                    return all_stops(rows, n, lim, times, blends, out);
                }
                out.blend_checks += 1;
                if blend_free(&bl, lim.reach(), check, &mut out.chord_checks) {
                    verified[k] = Some(bl);
                } else {
                    failed = Some(k);
                    break;
                }
            }
        }
        let Some(k) = failed else {
            out.n = n;
            out.duration = duration;
            return Some(out);
        };
        verified[k] = None;
        if role[k] == PLAIN && n + 2 <= rows.len() {
            split_corner(rows, n, k, &mut s, lim.dof);
            // Row k is now the leg's new point; the corner is k + 1.
            verified.copy_within(k + 1..n, k + 3);
            shrinks.copy_within(k + 1..n, k + 3);
            role.copy_within(k + 1..n, k + 3);
            shrinks[k..k + 3].fill(0);
            verified[k..k + 3].fill(None);
            role[k..k + 3].copy_from_slice(&[SPLIT_POINT, SPLIT_CORNER, SPLIT_POINT]);
            n += 2;
            out.splits += 1;
            s.fit(&rows[..n], lim);
            continue;
        }
        shrinks[k] += 1;
        out.shrinks += 1;
        if shrinks[k] <= MAX_SHRINKS {
            s.dur[k - 1] *= SHRINK;
            s.dur[k] *= SHRINK;
            if role[k] == SPLIT_CORNER && k >= 2 && k + 2 < n {
                tighten(&mut rows[..n], k, &mut s, lim);
            }
        } else if n < rows.len() {
            // A stop: row k again, joined by a segment at rest.
            rows.copy_within(k..n, k + 1);
            s.dur.copy_within(k..n - 1, k + 1);
            s.dur[k] = 0.0;
            verified.copy_within(k + 1..n, k + 2);
            shrinks.copy_within(k + 1..n, k + 2);
            role.copy_within(k + 1..n, k + 2);
            role[k + 1] = role[k];
            verified[k + 1] = None;
            n += 1;
            out.stops += 1;
        } else {
            return all_stops(rows, n, lim, times, blends, out);
        }
        s.fit(&rows[..n], lim);
    }
    all_stops(rows, n, lim, times, blends, out)
}

const PLAIN: u8 = 0;
const SPLIT_POINT: u8 = 1;
const SPLIT_CORNER: u8 = 2;

/// Splits both legs of corner `k` of `rows[..n]` (room for two more rows)
/// just outside its blend window: `a = c + f(p − c)`, `b = c + f(q − c)`
/// with `f` the share of the leg a little more than the blend's half window
/// takes (at least [`MIN_SPLIT`], at most 1/2). The legs keep their
/// velocities (durations split in proportion), so the schedule is unchanged
/// until the corner's blend is made smaller: then only `a → c → b` slows
/// ([`tighten`]).
fn split_corner(rows: &mut [[f32; MAX_DOF]], n: usize, k: usize, s: &mut Schedule, dof: usize) {
    let (p, c, q) = (rows[k - 1], rows[k], rows[k + 1]);
    let (t0, t1) = (s.dur[k - 1], s.dur[k]);
    let share = |t: f64| {
        if t > 0.0 {
            (SPLIT_ROOM * s.blend[k] / 2.0 / t).clamp(MIN_SPLIT, 0.5)
        } else {
            0.5
        }
    };
    let (f0, f1) = (share(t0), share(t1));
    let (mut a, mut b) = (c, c);
    for j in 0..dof {
        a[j] = c[j] + (f0 as f32) * (p[j] - c[j]);
        b[j] = c[j] + (f1 as f32) * (q[j] - c[j]);
    }
    rows.copy_within(k + 1..n, k + 3);
    rows[k] = a;
    rows[k + 1] = c;
    rows[k + 2] = b;
    s.dur.copy_within(k + 1..n - 1, k + 3);
    s.dur[k - 1] = t0 * (1.0 - f0);
    s.dur[k] = t0 * f0;
    s.dur[k + 1] = t1 * f1;
    s.dur[k + 2] = t1 * (1.0 - f1);
}

/// After the slow parts `a → c → b` next to split corner `k` were slowed:
/// moves `a` (and `b`) along its segment towards `c` to where the slow part
/// is just long enough for the corner's blend and the speed change at `a`
/// (`T(a → c) = SPLIT_ROOM · (b_a + b_c)/2` at the slow velocity), so the
/// arm runs fast for as much of each leg as it can. Points only move
/// towards `c`, along the line the leg was checked on; velocities are kept.
fn tighten(rows: &mut [[f32; MAX_DOF]], k: usize, s: &mut Schedule, lim: &Limits) {
    let dof = lim.dof;
    let bc = s.need(rows, k, lim);
    // (point, outer row, slow segment, fast segment)
    for (x, o, slow, fast) in [(k - 1, k - 2, k - 1, k - 2), (k + 1, k + 2, k, k + 1)] {
        let (ts, tf) = (s.dur[slow], s.dur[fast]);
        if ts <= 0.0 || tf <= 0.0 {
            continue;
        }
        let c = rows[k];
        let dist = |a: &[f32; MAX_DOF], b: &[f32; MAX_DOF]| {
            (0..dof)
                .map(|j| (a[j] as f64 - b[j] as f64).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let (full, near) = (dist(&rows[o], &c), dist(&rows[x], &c));
        if full <= 0.0 || near <= 0.0 || near >= full {
            continue;
        }
        let g_old = near / full;
        // Velocities of the slow and fast parts (joint-wise), their change at x.
        let mut bx = 0.0f64;
        for j in 0..dof {
            let vs = (rows[x][j] as f64 - c[j] as f64).abs() / ts;
            let vf = (rows[o][j] as f64 - rows[x][j] as f64).abs() / tf;
            bx = bx.max((vf - vs).abs() / (lim.acceleration[j] * ACCELERATION_SHARE));
        }
        let want = SPLIT_ROOM * (bx.max(MIN_BLEND_S) + bc) / 2.0;
        let g = (g_old * want / ts).clamp(MIN_SPLIT * g_old, g_old);
        if g >= g_old {
            continue;
        }
        let (out, cc) = (rows[o], c);
        for j in 0..dof {
            rows[x][j] = cc[j] + (g as f32) * (out[j] - cc[j]);
        }
        s.dur[slow] = ts * g / g_old;
        s.dur[fast] = tf * (1.0 - g) / (1.0 - g_old);
    }
}

/// Every interior waypoint a stop (rows repeated in place), rest to rest on
/// the checked segments: no blend leaves the polyline. `None` without room.
fn all_stops(
    rows: &mut [[f32; MAX_DOF]],
    n: usize,
    lim: &Limits,
    times: &mut [f32],
    blends: &mut [f32],
    mut out: Timed,
) -> Option<Timed> {
    let dof = lim.dof;
    let stopped = |r: &[[f32; MAX_DOF]], k: usize| {
        r[k][..dof] == r[k - 1][..dof] || r[k][..dof] == r[k + 1][..dof]
    };
    let extra = (1..n.saturating_sub(1))
        .filter(|&k| !stopped(rows, k))
        .count();
    let m = n + extra;
    if m > rows.len() {
        return None;
    }
    // From the back, so every row moves once.
    let mut w = m;
    for k in (0..n).rev() {
        let twice = k > 0 && k + 1 < n && !stopped(rows, k);
        w -= 1;
        rows[w] = rows[k];
        if twice {
            w -= 1;
            rows[w] = rows[k];
        }
    }
    let rows = &rows[..m];
    let mut s = Schedule::fastest(rows, lim);
    s.rest_to_rest(rows, lim);
    s.fit(rows, lim);
    let duration = settle(&mut s, rows, lim, times, blends)?;
    let tr = Trajectory::new(rows, &times[..m], &blends[..m], dof).ok()?;
    if (1..m.saturating_sub(1)).any(|k| Blend::of(&tr, k).is_some()) {
        return None;
    }
    out.n = m;
    out.duration = duration;
    out.all_stops = true;
    Some(out)
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::check::{JointBox, JointBoxes, NoChecks};
    use crate::robot::Robot;
    use std::time::Duration;

    fn rows(pts: &[[f32; 2]]) -> Vec<[f32; MAX_DOF]> {
        let mut v = vec![[0.0; MAX_DOF]; MAX_WAYPOINTS];
        for (r, p) in v.iter_mut().zip(pts) {
            r[..2].copy_from_slice(p);
        }
        v
    }

    fn lim2() -> Limits {
        Limits::new(&[1.0, 1.0], &[2.0, 2.0], None).unwrap()
    }

    struct Out {
        rows: Vec<[f32; MAX_DOF]>,
        times: Vec<f32>,
        blends: Vec<f32>,
        t: Timed,
    }

    fn time<C: MotionCheck>(pts: &[[f32; 2]], until: Instant, check: &mut C) -> Out {
        let mut r = rows(pts);
        let (mut times, mut blends) = (vec![0f32; MAX_WAYPOINTS], vec![0f32; MAX_WAYPOINTS]);
        let t = time_path(
            &mut r,
            pts.len(),
            &lim2(),
            &mut times,
            &mut blends,
            until,
            check,
        )
        .unwrap();
        Out {
            rows: r,
            times,
            blends,
            t,
        }
    }

    impl Out {
        fn tr(&self) -> Trajectory<'_> {
            let n = self.t.n;
            Trajectory::new(&self.rows[..n], &self.times[..n], &self.blends[..n], 2).unwrap()
        }
    }

    fn later() -> Instant {
        Instant::now() + Duration::from_secs(10)
    }

    /// A right-angle corner at (1, 0), then up to (1, 1).
    const CORNER: [[f32; 2]; 3] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]];

    #[test]
    fn a_straight_segment_is_the_time_optimal_trapezoid() {
        // 2 rad at 1 rad/s and 2 rad/s² (planned at their shares): 2.5 s.
        let o = time(&[[0.0, 0.0], [2.0, 0.0]], later(), &mut NoChecks);
        let ideal =
            2.0 / (1.0 * VELOCITY_SHARE) + 1.0 * VELOCITY_SHARE / (2.0 * ACCELERATION_SHARE);
        assert!(
            (o.t.duration - ideal).abs() < 1e-5,
            "{} vs {ideal}",
            o.t.duration
        );
        assert_eq!((o.t.blend_checks, o.t.n), (0, 2));
        // Too short to cruise: the triangle, 2·√(d/a).
        let o = time(&[[0.0, 0.0], [0.1, 0.0]], later(), &mut NoChecks);
        let ideal = 2.0 * (0.1 / (2.0 * ACCELERATION_SHARE)).sqrt();
        assert!(
            (o.t.duration - ideal).abs() < 1e-5,
            "{} vs {ideal}",
            o.t.duration
        );
    }

    #[test]
    fn corners_are_not_stops_and_every_limit_holds() {
        let o = time(&CORNER, later(), &mut NoChecks);
        let tr = o.tr();
        // Faster than stopping at the corner (two 1 rad trapezoids, 1.5 s each).
        assert!(o.t.duration < 3.0 - 0.2, "{}", o.t.duration);
        assert_eq!(o.t.blend_checks, 1);
        let at = tr.sample(tr.times()[1] as f64);
        assert!(
            at.qd[0] > 0.1 && at.qd[1] > 0.1,
            "moving through the corner: {at:?}"
        );
        for j in 0..2 {
            let (v, a) = tr.peaks(j);
            assert!(v <= 1.0 && a <= 2.0, "joint {j}: {v} {a}");
        }
        assert_eq!(o.t.duration, tr.duration());
    }

    /// The box x ∈ [0.8, 0.95], y ∈ [0.05, 0.2]: inside the corner, off the polyline.
    fn in_the_corner() -> JointBoxes {
        JointBoxes::new(&[JointBox {
            lo: vec![0.8, 0.05],
            hi: vec![0.95, 0.2],
        }])
    }

    #[test]
    fn a_blend_that_would_clip_an_obstacle_gets_smaller() {
        let free = time(&CORNER, later(), &mut NoChecks);
        let mut boxes = in_the_corner();
        // The free blend cuts through the box.
        let tr = free.tr();
        let cut = (0..=1000).any(|k| {
            let q = tr.sample(k as f64 * tr.duration() / 1000.0).q;
            boxes.config_free(&q[..2]).is_err()
        });
        assert!(cut, "the test needs a blend that clips the box");
        let o = time(&CORNER, later(), &mut boxes);
        assert!(
            o.t.splits == 1 && o.t.shrinks > 0 && o.t.stops == 0,
            "{:?}",
            o.t
        );
        assert!(o.t.duration > free.t.duration);
        // Free along the executed curve, by at least the chords' bound (m/rad = 1 here).
        let tr = o.tr();
        let mut eroded = JointBoxes::new(&[JointBox {
            lo: vec![0.8 + blend_budget(), 0.05 + blend_budget()],
            hi: vec![0.95 - blend_budget(), 0.2 - blend_budget()],
        }]);
        for k in 0..=(tr.duration() * 1000.0) as usize {
            let q = tr.sample(k as f64 * 1e-3).q;
            assert!(
                eroded.config_free(&q[..2]).is_ok(),
                "t {} ms: {:?}",
                k,
                &q[..2]
            );
        }
        // Still not a stop: the corner is cut.
        let k = (0..o.t.n).find(|&k| o.rows[k][..2] == CORNER[1]).unwrap();
        let at = tr.sample(tr.times()[k] as f64);
        assert!(at.qd[0] > 0.0 && at.qd[1] > 0.0, "{at:?}");
        // Only the split legs' parts next to the corner slowed: the first
        // leg still reaches the velocity limit.
        assert!(tr.peaks(0).0 > 0.99, "{:?}", tr.peaks(0));
    }

    fn blend_budget() -> f32 {
        super::super::blend::CHORD_BUDGET_M as f32
    }

    /// Every motion collides: one joint-space box without bounds.
    fn nothing() -> crate::plan::check::JointBoxes {
        crate::plan::check::JointBoxes::new(&[crate::plan::check::JointBox {
            lo: vec![],
            hi: vec![],
        }])
    }

    #[test]
    fn a_blend_that_never_fits_becomes_a_stop_and_a_passed_deadline_stops_everywhere() {
        let o = time(&CORNER, later(), &mut nothing());
        // The legs split once (their new points are speed changes on the
        // segments, never checked), then the corner shrinks until it stops.
        assert_eq!(
            (o.t.splits, o.t.stops, o.t.n, o.t.shrinks),
            (1, 1, 6, MAX_SHRINKS as u32 + 1)
        );
        assert_eq!(o.rows[2], o.rows[3]);
        assert_eq!(o.rows[2][..2], CORNER[1]);
        let tr = o.tr();
        // At rest on the corner (the two blend windows meet at the stop
        // segment's middle: at rest there up to the f32 times' rounding).
        let mid = 0.5 * (tr.times()[2] + tr.times()[3]) as f64;
        let s = tr.sample(mid);
        assert!((s.q[0] - 1.0).abs() < 1e-9 && s.q[1].abs() < 1e-9, "{s:?}");
        assert!(s.qd[0].abs() < 1e-6 && s.qd[1].abs() < 1e-6, "{s:?}");
        // No time to check: every corner a stop, nothing checked.
        let pts = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 2.0]];
        let o = time(&pts, Instant::now(), &mut NoChecks);
        assert!(o.t.all_stops && o.t.blend_checks == 0, "{:?}", o.t);
        assert_eq!(o.t.n, 8);
        let tr = o.tr();
        for k in 1..7 {
            assert!(Blend::of(&tr, k).is_none(), "blend {k} leaves the polyline");
        }
        for j in 0..2 {
            let (v, a) = tr.peaks(j);
            assert!(v <= 1.0 && a <= 2.0);
        }
    }

    #[test]
    fn the_all_stop_fallback_is_time_optimal_rest_to_rest_on_each_segment() {
        // Long, short (triangle profile), diagonal and long again.
        let pts = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.1], [0.0, 1.1], [0.0, 3.0]];
        let o = time(&pts, Instant::now(), &mut NoChecks);
        assert!(o.t.all_stops, "{:?}", o.t);
        // A straight joint motion from rest to rest is the scalar problem
        // s: 0 → 1 with the tightest joint's velocity and acceleration.
        let (v, a) = (VELOCITY_SHARE, 2.0 * ACCELERATION_SHARE);
        let ideal: f64 = pts
            .windows(2)
            .map(|w| {
                let d = (0..2)
                    .map(|j| (w[1][j] - w[0][j]).abs() as f64)
                    .fold(0.0, f64::max);
                let (vs, as_) = (v / d, a / d);
                if vs * vs / as_ <= 1.0 {
                    1.0 / vs + vs / as_
                } else {
                    2.0 / as_.sqrt()
                }
            })
            .sum();
        let r = o.t.duration / ideal;
        assert!((0.9999..1.011).contains(&r), "{} vs {ideal}", o.t.duration);
    }

    #[test]
    fn limits_are_checked_with_clear_messages() {
        let e = Limits::new(&[1.0; 2], &[1.0; 3], None).unwrap_err();
        assert!(
            e.to_string().contains("max_acceleration has 3 entries"),
            "{e}"
        );
        let e = Limits::new(&[1.0, f64::NAN], &[1.0; 2], None).unwrap_err();
        assert!(e.to_string().contains("velocity[1]"), "{e}");
        let e = Limits::new(&[1.0; 2], &[1.0, f64::INFINITY], None).unwrap_err();
        assert!(e.to_string().contains("positive and finite"), "{e}");
        assert!(Limits::new(&[f64::INFINITY; 2], &[1.0; 2], Some(&[2.0, 2.0])).is_ok());
        let l = Limits::from_robot(&Robot::ur3()).unwrap();
        assert_eq!(l.velocity(), &[2.16, 2.16, 3.15, 3.2, 3.2, 3.2]);
        assert_eq!(l.acceleration(), &[5.0; 6]);
    }
}

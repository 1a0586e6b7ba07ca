//! The timing model of a timed plan response, and how to execute it.
//!
//! **Linear segments with parabolic blends.** Waypoint `i` has a time
//! `t_i = times[i]` and a blend duration `b_i = blends[i]` (s). Segment `i`
//! (waypoint `i` to `i + 1`) moves at the constant joint velocity
//! `v_i = (q_{i+1} − q_i) / (t_{i+1} − t_i)` (0 if the two times are equal);
//! outside the path the velocity is 0 (`v_{−1} = v_{n−1} = 0`). Around each
//! waypoint, for `|t − t_i| ≤ b_i / 2`, every joint changes its velocity from
//! `v_{i−1}` to `v_i` at the constant acceleration `(v_i − v_{i−1}) / b_i`:
//!
//! ```text
//! q(t) = q_i + v_{i−1}(t − t_i) + ½ (v_i − v_{i−1}) / b_i · (t − t_i + b_i/2)²   (blend i)
//! q(t) = q_i + v_i (t − t_i)                                                  (between blends)
//! ```
//!
//! So the arm does not stop at a waypoint: it cuts the corner on the parabola
//! (in joint space the quadratic Bézier with control points
//! `q_i − v_{i−1} b_i/2`, `q_i`, `q_i + v_i b_i/2`), and passes through the
//! waypoint itself only where the path is straight. The motion starts at rest
//! at `q_0` at `t = t_0 − b_0/2 = 0` and ends at rest at `q_{n−1}` at the
//! duration `t_{n−1} + b_{n−1}/2` (`PlanResponse::duration_s`); the first and
//! last blends run along the first and last segments. Blend windows do not
//! overlap. Velocity stays a convex combination of segment velocities, so its
//! peaks are `|v_i|`; acceleration peaks are `|v_i − v_{i−1}| / b_i`. A
//! waypoint given twice is a stop there (a zero-length segment at rest). The
//! acceleration is piecewise constant: jerk is not limited.
//!
//! Any client (C, Python, a PLC) executes the trajectory exactly from
//! `waypoints`, `times` and `blends` with the two formulas above, computed in
//! `f64` from the `f32` values. [`Trajectory`] samples position, velocity and
//! acceleration at any time; nothing here allocates.

use crate::{PlanResponse, Status, FLAG_TIMED, MAX_DOF};

/// Joint-space length of a path (rad): the sum of the Euclidean lengths of its
/// segments, each row `dof` long (what `PlanResponse::path_length` reports).
pub fn path_length(rows: &[[f32; MAX_DOF]], dof: usize) -> f64 {
    rows.windows(2)
        .map(|w| {
            (0..dof)
                .map(|j| {
                    let d = w[1][j] as f64 - w[0][j] as f64;
                    d * d
                })
                .sum::<f64>()
                .sqrt()
        })
        .sum()
}

/// Why a response or rows/times/blends cannot be executed as a timed trajectory.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// The response is not `OK`.
    #[error("the response status is {0}, not OK: there is no trajectory")]
    NotOk(Status),
    /// `FLAG_TIMED` is not in `done_flags`.
    #[error("the response carries no timing; ask with FLAG_TIMED")]
    NotTimed,
    /// No waypoints, a dof of 0 or above `MAX_DOF`, or fewer times or blends than rows.
    #[error("{rows} waypoints of dof {dof} with {times} times and {blends} blends: need at least one waypoint, 1..={MAX_DOF} joints and one time and one blend per waypoint")]
    Shape {
        /// Rows given.
        rows: usize,
        /// Joints per row.
        dof: usize,
        /// Times given.
        times: usize,
        /// Blend durations given.
        blends: usize,
    },
    /// A time is not finite or smaller than the one before, or `times[0]` is
    /// not `blends[0] / 2` (the motion starts at 0), or two equal times
    /// enclose a moving segment.
    #[error("times[{0}] is not finite, not ascending, not blends[0]/2 first, or equal to the next time across a moving segment")]
    BadTimes(usize),
    /// A blend duration is negative or not finite, or blend windows
    /// `[t_i − b_i/2, t_i + b_i/2]` overlap.
    #[error("blends[{0}] is negative or not finite, or its window overlaps the next one")]
    BadBlends(usize),
    /// A waypoint has a NaN or infinite joint value.
    #[error("waypoint {0} is not finite")]
    NonFinite(usize),
}

/// Position, velocity and acceleration of every joint at one instant
/// (rad, rad/s, rad/s²; entries from `dof` on are 0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrajectoryState {
    /// Position.
    pub q: [f64; MAX_DOF],
    /// Velocity.
    pub qd: [f64; MAX_DOF],
    /// Acceleration.
    pub qdd: [f64; MAX_DOF],
}

/// A timed trajectory over borrowed rows, times and blend durations (e.g.
/// straight from the response in shared memory).
#[derive(Debug, Clone, Copy)]
pub struct Trajectory<'a> {
    rows: &'a [[f32; MAX_DOF]],
    times: &'a [f32],
    blends: &'a [f32],
    dof: usize,
}

impl<'a> Trajectory<'a> {
    /// From waypoint rows, one time and one blend duration per row (checked
    /// as [`TrajectoryError`] lists).
    pub fn new(
        rows: &'a [[f32; MAX_DOF]],
        times: &'a [f32],
        blends: &'a [f32],
        dof: usize,
    ) -> Result<Self, TrajectoryError> {
        let n = rows.len();
        if n == 0 || dof == 0 || dof > MAX_DOF || times.len() < n || blends.len() < n {
            return Err(TrajectoryError::Shape {
                rows: n,
                dof,
                times: times.len(),
                blends: blends.len(),
            });
        }
        if let Some(i) = rows
            .iter()
            .position(|r| r[..dof].iter().any(|x| !x.is_finite()))
        {
            return Err(TrajectoryError::NonFinite(i));
        }
        let tr = Self {
            rows,
            times: &times[..n],
            blends: &blends[..n],
            dof,
        };
        for i in 0..n {
            let b = tr.blends[i];
            if !b.is_finite() || b < 0.0 {
                return Err(TrajectoryError::BadBlends(i));
            }
            let t = tr.times[i];
            if !t.is_finite() || (i > 0 && t < tr.times[i - 1]) {
                return Err(TrajectoryError::BadTimes(i));
            }
        }
        if tr.times[0] as f64 != tr.blends[0] as f64 / 2.0 {
            return Err(TrajectoryError::BadTimes(0));
        }
        for i in 0..n - 1 {
            let (t0, t1) = (tr.times[i] as f64, tr.times[i + 1] as f64);
            if t0 + tr.blends[i] as f64 / 2.0 > t1 - tr.blends[i + 1] as f64 / 2.0 {
                return Err(TrajectoryError::BadBlends(i));
            }
            if t1 == t0 && rows[i][..dof] != rows[i + 1][..dof] {
                return Err(TrajectoryError::BadTimes(i + 1));
            }
        }
        Ok(tr)
    }

    /// The timed trajectory of an `OK` response that has `FLAG_TIMED` in `done_flags`.
    pub fn from_response(r: &'a PlanResponse) -> Result<Self, TrajectoryError> {
        if r.status() != Status::Ok {
            return Err(TrajectoryError::NotOk(r.status()));
        }
        if r.done_flags & FLAG_TIMED == 0 {
            return Err(TrajectoryError::NotTimed);
        }
        let n = (r.n_waypoints as usize).min(crate::MAX_WAYPOINTS);
        Self::new(
            &r.waypoints[..n],
            &r.times[..n],
            &r.blends[..n],
            r.dof as usize,
        )
    }

    /// Joints per waypoint.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The waypoints.
    pub fn rows(&self) -> &'a [[f32; MAX_DOF]] {
        self.rows
    }

    /// The blend centres `times[..len()]`.
    pub fn times(&self) -> &'a [f32] {
        self.times
    }

    /// The blend durations `blends[..len()]`.
    pub fn blends(&self) -> &'a [f32] {
        self.blends
    }

    /// Waypoints.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Never: a trajectory has at least one waypoint.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Total duration (s): the end of the last blend.
    pub fn duration(&self) -> f64 {
        let n = self.rows.len();
        self.times[n - 1] as f64 + self.blends[n - 1] as f64 / 2.0
    }

    /// Velocity of joint `j` on segment `i` (`-1` and `len() - 1` are the
    /// rest before and after the path).
    #[inline]
    pub fn segment_velocity(&self, i: isize, j: usize) -> f64 {
        if i < 0 || i as usize + 1 >= self.rows.len() {
            return 0.0;
        }
        let i = i as usize;
        let dt = self.times[i + 1] as f64 - self.times[i] as f64;
        if dt <= 0.0 {
            return 0.0;
        }
        (self.rows[i + 1][j] as f64 - self.rows[i][j] as f64) / dt
    }

    /// The peak `|velocity|` and `|acceleration|` of joint `j` over the whole
    /// trajectory, exactly as [`Trajectory::sample`] produces them.
    pub fn peaks(&self, j: usize) -> (f64, f64) {
        let (mut v, mut a) = (0.0f64, 0.0f64);
        for (i, &b) in self.blends.iter().enumerate() {
            let (v0, v1) = (
                self.segment_velocity(i as isize - 1, j),
                self.segment_velocity(i as isize, j),
            );
            v = v.max(v1.abs());
            let b = b as f64;
            if b > 0.0 {
                a = a.max((v1 - v0).abs() / b);
            }
        }
        (v, a)
    }

    /// The state at `t` (s from the start); before 0 the start and from the
    /// end on the goal, at rest.
    pub fn sample(&self, t: f64) -> TrajectoryState {
        let mut s = TrajectoryState::default();
        self.sample_into(t, &mut s);
        s
    }

    /// [`Trajectory::sample`] into `out`.
    pub fn sample_into(&self, t: f64, out: &mut TrajectoryState) {
        *out = TrajectoryState::default();
        let n = self.rows.len();
        let rest = if t.is_nan() || t <= 0.0 {
            Some(0)
        } else if t >= self.duration() {
            Some(n - 1)
        } else {
            None
        };
        if let Some(i) = rest {
            for (d, s) in out.q.iter_mut().zip(&self.rows[i][..self.dof]) {
                *d = *s as f64;
            }
            return;
        }
        // The last waypoint whose time is <= t (0 before t_0).
        let i = self.times.partition_point(|&x| x as f64 <= t).max(1) - 1;
        let half = |k: usize| self.blends[k] as f64 / 2.0;
        let ti = self.times[i] as f64;
        let blend = if t <= ti + half(i) {
            Some(i)
        } else if i + 1 < n && t >= self.times[i + 1] as f64 - half(i + 1) {
            Some(i + 1)
        } else {
            None
        };
        match blend {
            Some(k) => {
                let (tk, b) = (self.times[k] as f64, self.blends[k] as f64);
                let s = t - tk + b / 2.0;
                for j in 0..self.dof {
                    let (v0, v1) = (
                        self.segment_velocity(k as isize - 1, j),
                        self.segment_velocity(k as isize, j),
                    );
                    let a = if b > 0.0 { (v1 - v0) / b } else { 0.0 };
                    out.q[j] = self.rows[k][j] as f64 + v0 * (t - tk) + 0.5 * a * s * s;
                    out.qd[j] = v0 + a * s;
                    out.qdd[j] = a;
                }
            }
            None => {
                for j in 0..self.dof {
                    let v = self.segment_velocity(i as isize, j);
                    out.q[j] = self.rows[i][j] as f64 + v * (t - ti);
                    out.qd[j] = v;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(pts: &[[f32; 2]]) -> Vec<[f32; MAX_DOF]> {
        pts.iter()
            .map(|p| {
                let mut r = [0f32; MAX_DOF];
                r[..2].copy_from_slice(p);
                r
            })
            .collect()
    }

    #[test]
    fn bad_inputs_are_refused() {
        let r = rows(&[[0.0, 0.0], [1.0, 0.0]]);
        assert!(matches!(
            Trajectory::new(&r, &[0.0], &[0.0, 0.0], 2),
            Err(TrajectoryError::Shape { .. })
        ));
        // The motion must start at 0: times[0] = blends[0] / 2.
        assert_eq!(
            Trajectory::new(&r, &[0.5, 2.0], &[0.5, 0.5], 2).unwrap_err(),
            TrajectoryError::BadTimes(0)
        );
        assert_eq!(
            Trajectory::new(&r, &[0.25, 0.1], &[0.5, 0.5], 2).unwrap_err(),
            TrajectoryError::BadTimes(1)
        );
        // Windows [0, 0.5] and [0.4, 1.0] overlap.
        assert_eq!(
            Trajectory::new(&r, &[0.25, 0.7], &[0.5, 0.6], 2).unwrap_err(),
            TrajectoryError::BadBlends(0)
        );
        assert_eq!(
            Trajectory::new(&r, &[0.0, 1.0], &[0.0, -1.0], 2).unwrap_err(),
            TrajectoryError::BadBlends(1)
        );
        // Two equal times across a moving segment: an infinite velocity.
        assert_eq!(
            Trajectory::new(&r, &[0.0, 0.0], &[0.0, 0.0], 2).unwrap_err(),
            TrajectoryError::BadTimes(1)
        );
        let resp = PlanResponse::default();
        assert_eq!(
            Trajectory::from_response(&resp).unwrap_err(),
            TrajectoryError::NotTimed
        );
    }

    #[test]
    fn a_single_segment_is_the_trapezoid() {
        // 0 → 1.5 rad: accelerate 0.5 s at 2 rad/s², cruise 0.5 s at 1 rad/s,
        // decelerate 0.5 s; the segment's line passes 0 at t = 0.25 s.
        let r = rows(&[[0.0, 0.0], [1.5, 0.0]]);
        let (times, blends) = ([0.25f32, 1.75], [0.5f32, 0.5]);
        let tr = Trajectory::new(&r, &times, &blends, 2).unwrap();
        assert_eq!(tr.duration(), 2.0);
        let at = |t: f64| tr.sample(t);
        assert_eq!(
            (at(0.25).q[0], at(0.25).qd[0], at(0.25).qdd[0]),
            (0.0625, 0.5, 2.0)
        );
        assert_eq!(
            (at(0.75).q[0], at(0.75).qd[0], at(0.75).qdd[0]),
            (0.5, 1.0, 0.0)
        );
        assert_eq!(
            (at(1.75).q[0], at(1.75).qd[0], at(1.75).qdd[0]),
            (1.4375, 0.5, -2.0)
        );
        assert_eq!(at(2.0).q[0], 1.5);
        assert_eq!(tr.peaks(0), (1.0, 2.0));
        assert_eq!(tr.peaks(1), (0.0, 0.0));
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // joints index rows and samples alike
    fn the_sampler_is_continuous_its_derivatives_match_and_it_cuts_corners() {
        // A right-angle corner at (1, 0) and a stop (a repeated waypoint) at (1, 1).
        let r = rows(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 1.0], [0.0, 1.0]]);
        let blends = [0.5f32, 0.4, 0.5, 0.5, 0.5];
        let times = [0.25f32, 1.25, 2.25, 2.75, 3.75];
        let tr = Trajectory::new(&r, &times, &blends, 2).unwrap();
        assert_eq!(tr.duration(), 4.0);
        let (h, dt) = (1e-7, 1e-3);
        let mut prev = tr.sample(0.0);
        let mut k = 1;
        while k as f64 * dt < tr.duration() {
            let t = k as f64 * dt;
            let (s, p, m) = (tr.sample(t), tr.sample(t + h), tr.sample(t - h));
            for j in 0..2 {
                // Continuous position and velocity (1 ms apart, |a| <= 5).
                assert!((s.q[j] - prev.q[j]).abs() <= 1.0 * dt + 1e-9, "t {t}");
                assert!((s.qd[j] - prev.qd[j]).abs() <= 5.0 * dt + 1e-9, "t {t}");
                let v = (p.q[j] - m.q[j]) / (2.0 * h);
                assert!((v - s.qd[j]).abs() < 1e-6, "t {t}: {v} vs {}", s.qd[j]);
            }
            prev = s;
            k += 1;
        }
        // The corner at (1, 0) is cut: at its time the arm is inside the corner.
        let c = tr.sample(1.25);
        assert!(c.q[0] < 1.0 && c.q[1] > 0.0, "{:?}", &c.q[..2]);
        let b = 0.4f32 as f64;
        assert_eq!(c.qdd[..2], [-1.0 / b, 1.0 / b]);
        // The stop at (1, 1): reached exactly, at rest, between the two blends.
        let s = tr.sample(2.5);
        assert_eq!((&s.q[..2], &s.qd[..2]), (&[1.0, 1.0][..], &[0.0, 0.0][..]));
        // At rest at both ends.
        for t in [-1.0, 0.0, 4.0, 9.0] {
            let s = tr.sample(t);
            assert!(s.qd.iter().chain(&s.qdd).all(|x| *x == 0.0), "t {t}");
        }
        assert_eq!(tr.sample(9.0).q[..2], [0.0, 1.0]);
        assert_eq!(tr.peaks(0), (1.0, 1.0 / b));
    }
}

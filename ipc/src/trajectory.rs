//! The timing model of a timed plan response, and how to execute it.
//!
//! The motion between waypoint `i` and `i + 1` is the straight joint-space
//! segment, rest to rest, with the minimum-jerk (quintic) time scaling
//! `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`, `τ = (t − times[i]) / (times[i+1] − times[i])`:
//! `q(t) = q_i + s(τ)(q_{i+1} − q_i)`. With `T = times[i+1] − times[i]`, joint
//! `j` peaks at `|q̇_j| = 1.875·|Δq_j|/T`, `|q̈_j| = (10/√3)·|Δq_j|/T²` and jerk
//! `60·|Δq_j|/T³`. The shape is fixed, so any client (C, Python, a PLC) runs
//! the trajectory from `waypoints` and `times` alone; the service picks each
//! `T` with [`segment_duration`], the smallest that keeps every joint within
//! its limits.
//!
//! [`Trajectory`] samples position, velocity and acceleration at any time;
//! nothing here allocates.

use crate::{PlanResponse, Status, FLAG_TIMED, MAX_DOF};

/// Peak of `ds/dτ` (at `τ = 1/2`).
pub const PEAK_VELOCITY: f64 = 1.875;
/// Peak of `|d²s/dτ²|` (at `τ = 1/2 ± √3/6`): `10/√3 ≈ 5.7735`.
pub const PEAK_ACCELERATION: f64 = 5.773_502_691_896_258;
/// Peak of `|d³s/dτ³|` (at `τ = 0` and `1`).
pub const PEAK_JERK: f64 = 60.0;

/// The time scaling and its first two derivatives in `τ`: `(s, s', s'')`.
/// `τ` is clamped to `[0, 1]`.
#[inline]
pub fn min_jerk(tau: f64) -> (f64, f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let t2 = t * t;
    let s = t2 * t * (10.0 + t * (-15.0 + 6.0 * t));
    let ds = t2 * (30.0 + t * (-60.0 + 30.0 * t));
    let dds = t * (60.0 + t * (-180.0 + 120.0 * t));
    (s, ds, dds)
}

/// The shortest duration (s) of the rest-to-rest segment `a → b` under the
/// model: `max_j max(1.875|Δq_j|/v_j, √((10/√3)|Δq_j|/a_j), ∛(60|Δq_j|/j_j))`,
/// the jerk term only with `jerk`. Infinite limits add nothing; `Δq = 0` gives 0.
/// Computed in `f64` from the `f32` rows, as [`Trajectory`] samples them.
pub fn segment_duration(
    a: &[f32],
    b: &[f32],
    velocity: &[f64],
    acceleration: &[f64],
    jerk: Option<&[f64]>,
) -> f64 {
    let mut t = 0.0f64;
    for j in 0..a.len().min(b.len()) {
        let d = (b[j] as f64 - a[j] as f64).abs();
        if d == 0.0 {
            continue;
        }
        t = t.max(PEAK_VELOCITY * d / velocity[j]);
        t = t.max((PEAK_ACCELERATION * d / acceleration[j]).sqrt());
        if let Some(jk) = jerk {
            t = t.max((PEAK_JERK * d / jk[j]).cbrt());
        }
    }
    t
}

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

/// Why a response or rows/times cannot be executed as a timed trajectory.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// The response is not `OK`.
    #[error("the response status is {0}, not OK: there is no trajectory")]
    NotOk(Status),
    /// `FLAG_TIMED` is not in `done_flags`.
    #[error("the response carries no timing; ask with FLAG_TIMED")]
    NotTimed,
    /// No waypoints, a dof of 0 or above `MAX_DOF`, or fewer times than rows.
    #[error("{rows} waypoints of dof {dof} with {times} times: need at least one waypoint, 1..={MAX_DOF} joints and one time per waypoint")]
    Shape {
        /// Rows given.
        rows: usize,
        /// Joints per row.
        dof: usize,
        /// Times given.
        times: usize,
    },
    /// A time is NaN, negative, not 0 first, or smaller than the one before.
    #[error("times[{0}] is not finite, or not ascending from times[0] = 0")]
    BadTimes(usize),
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

/// A timed trajectory over borrowed rows and times (e.g. straight from the
/// response in shared memory).
#[derive(Debug, Clone, Copy)]
pub struct Trajectory<'a> {
    rows: &'a [[f32; MAX_DOF]],
    times: &'a [f32],
    dof: usize,
}

impl<'a> Trajectory<'a> {
    /// From waypoint rows and one time per row (checked: finite, ascending, 0 first).
    pub fn new(
        rows: &'a [[f32; MAX_DOF]],
        times: &'a [f32],
        dof: usize,
    ) -> Result<Self, TrajectoryError> {
        if rows.is_empty() || dof == 0 || dof > MAX_DOF || times.len() < rows.len() {
            return Err(TrajectoryError::Shape {
                rows: rows.len(),
                dof,
                times: times.len(),
            });
        }
        let times = &times[..rows.len()];
        if times[0] != 0.0 {
            return Err(TrajectoryError::BadTimes(0));
        }
        for i in 1..times.len() {
            if !times[i].is_finite() || times[i] < times[i - 1] {
                return Err(TrajectoryError::BadTimes(i));
            }
        }
        if let Some(i) = rows
            .iter()
            .position(|r| r[..dof].iter().any(|x| !x.is_finite()))
        {
            return Err(TrajectoryError::NonFinite(i));
        }
        Ok(Self { rows, times, dof })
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
        Self::new(&r.waypoints[..n], &r.times[..n], r.dof as usize)
    }

    /// Joints per waypoint.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Total duration (s): the last waypoint's time.
    pub fn duration(&self) -> f64 {
        *self.times.last().expect("non-empty") as f64
    }

    /// The segment `i` (from waypoint `i` to `i + 1`) that is moving at `t`,
    /// or `None` before the start and from the end on (at rest).
    pub fn segment_at(&self, t: f64) -> Option<usize> {
        if t.is_nan() || t < 0.0 {
            return None;
        }
        // Last i with times[i] <= t; a zero-length segment is skipped this way.
        let i = self.times.partition_point(|&x| x as f64 <= t) - 1;
        (i + 1 < self.times.len()).then_some(i)
    }

    /// The state at `t` (s from the start); before 0 the start and after the
    /// end the goal, at rest.
    pub fn sample(&self, t: f64) -> TrajectoryState {
        let mut s = TrajectoryState::default();
        self.sample_into(t, &mut s);
        s
    }

    /// [`Trajectory::sample`] into `out`.
    pub fn sample_into(&self, t: f64, out: &mut TrajectoryState) {
        *out = TrajectoryState::default();
        let Some(i) = self.segment_at(t) else {
            let r = if t > 0.0 {
                self.rows.last().expect("non-empty")
            } else {
                &self.rows[0]
            };
            for (d, s) in out.q.iter_mut().zip(&r[..self.dof]) {
                *d = *s as f64;
            }
            return;
        };
        let (t0, t1) = (self.times[i] as f64, self.times[i + 1] as f64);
        let dt = t1 - t0;
        let (s, ds, dds) = min_jerk((t - t0) / dt);
        let (a, b) = (&self.rows[i], &self.rows[i + 1]);
        for j in 0..self.dof {
            let d = b[j] as f64 - a[j] as f64;
            out.q[j] = a[j] as f64 + s * d;
            out.qd[j] = ds * d / dt;
            out.qdd[j] = dds * d / (dt * dt);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaling_peaks_are_the_documented_constants() {
        let n = 200_000;
        let (mut v, mut a) = (0.0f64, 0.0f64);
        for k in 0..=n {
            let (_, ds, dds) = min_jerk(k as f64 / n as f64);
            v = v.max(ds.abs());
            a = a.max(dds.abs());
        }
        assert!((v - PEAK_VELOCITY).abs() < 1e-9, "{v}");
        assert!(
            a <= PEAK_ACCELERATION && PEAK_ACCELERATION - a < 1e-6,
            "{a}"
        );
        assert_eq!(min_jerk(0.0), (0.0, 0.0, 0.0));
        let (s1, ds1, dds1) = min_jerk(1.0);
        assert!((s1 - 1.0).abs() < 1e-15 && ds1.abs() < 1e-12 && dds1.abs() < 1e-12);
    }

    #[test]
    fn bad_inputs_are_refused() {
        let rows = [[0.0f32; MAX_DOF]; 2];
        assert!(matches!(
            Trajectory::new(&rows, &[0.0], 6),
            Err(TrajectoryError::Shape { .. })
        ));
        assert_eq!(
            Trajectory::new(&rows, &[0.0, -1.0], 6).unwrap_err(),
            TrajectoryError::BadTimes(1)
        );
        assert_eq!(
            Trajectory::new(&rows, &[0.5, 1.0], 6).unwrap_err(),
            TrajectoryError::BadTimes(0)
        );
        let r = PlanResponse::default();
        assert_eq!(
            Trajectory::from_response(&r).unwrap_err(),
            TrajectoryError::NotTimed
        );
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // joints index rows and samples alike
    fn sampler_matches_the_formula_and_its_derivatives() {
        let mut rows = [[0.0f32; MAX_DOF]; 3];
        rows[1][..2].copy_from_slice(&[0.4, -0.2]);
        rows[2][..2].copy_from_slice(&[0.1, 0.3]);
        let times = [0.0f32, 0.5, 1.25];
        let tr = Trajectory::new(&rows, &times, 2).unwrap();
        assert_eq!(tr.duration(), 1.25);
        let h = 1e-6;
        for k in 0..=250 {
            let t = k as f64 * 0.005;
            let s = tr.sample(t);
            // The formula written out, independently of min_jerk.
            let (i, t0, t1) = if t < 0.5 {
                (0, 0.0, 0.5)
            } else {
                (1, 0.5, 1.25)
            };
            let tau = ((t - t0) / (t1 - t0)).min(1.0);
            let sc = 10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5);
            for j in 0..2 {
                let (a, b) = (rows[i][j] as f64, rows[i + 1][j] as f64);
                assert!((s.q[j] - (a + sc * (b - a))).abs() < 1e-12, "t {t}");
                if t > h && t + h < 1.25 && (t - 0.5).abs() > h {
                    let (p, m) = (tr.sample(t + h), tr.sample(t - h));
                    let v = (p.q[j] - m.q[j]) / (2.0 * h);
                    let acc = (p.qd[j] - m.qd[j]) / (2.0 * h);
                    assert!((v - s.qd[j]).abs() < 1e-5, "t {t}: {v} vs {}", s.qd[j]);
                    assert!(
                        (acc - s.qdd[j]).abs() < 1e-3,
                        "t {t}: {acc} vs {}",
                        s.qdd[j]
                    );
                }
            }
        }
        // At rest at every waypoint, and outside the time range.
        for t in [-1.0, 0.0, 0.5, 1.25, 9.0] {
            let s = tr.sample(t);
            assert!(s.qd.iter().chain(&s.qdd).all(|x| x.abs() < 1e-9), "t {t}");
        }
        assert_eq!(tr.sample(9.0).q[1], 0.3f32 as f64);
        assert_eq!(tr.segment_at(0.5), Some(1));
        assert_eq!(tr.segment_at(1.25), None);
    }

    #[test]
    fn segment_duration_meets_each_limit_with_equality_on_the_binding_one() {
        let a = [0.0f32, 0.0];
        let b = [1.0f32, -0.5];
        let v = [2.0, 1.0];
        let acc = [100.0, 100.0];
        // Velocity binds: joint 0 needs 0.9375 s, joint 1 0.9375 s.
        let t = segment_duration(&a, &b, &v, &acc, None);
        assert!((t - 0.9375).abs() < 1e-12, "{t}");
        // Acceleration binds.
        let t = segment_duration(&a, &b, &[1e9; 2], &[1.0, 1.0], None);
        assert!((t - PEAK_ACCELERATION.sqrt()).abs() < 1e-12, "{t}");
        // Jerk binds.
        let t = segment_duration(&a, &b, &[1e9; 2], &[1e9; 2], Some(&[60.0, 60.0]));
        assert!((t - 1.0).abs() < 1e-12, "{t}");
        assert_eq!(segment_duration(&a, &a, &v, &acc, None), 0.0);
    }
}

//! Time stamps for a waypoint path under the wire's timing model
//! ([`sonnplan_ipc::trajectory`]): every segment rest to rest with the
//! minimum-jerk profile, each as short as the joint limits allow.
//!
//! The profile is fixed so that a client needs nothing but `waypoints` and
//! `times` to execute the motion; the price is stopping at every waypoint,
//! which shortcut smoothing (few corners) keeps cheap.

use sonnplan_ipc::trajectory::segment_duration;
use sonnplan_ipc::MAX_DOF;

use crate::robot::Robot;

/// Why timing limits could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimingError {
    /// The robot model has no `[dynamics]` table (acceleration limits).
    #[error("the robot config has no [dynamics] table; add `max_acceleration = [...]` (rad/s², one per joint) to robot.toml")]
    NoDynamics,
    /// A limit list has the wrong length, or dof is 0 or above `MAX_DOF`.
    #[error(
        "{what} has {got} entries for dof {dof} (at most {MAX_DOF} joints); give one per joint"
    )]
    Length {
        /// Which list.
        what: &'static str,
        /// Entries given.
        got: usize,
        /// Joints.
        dof: usize,
    },
    /// A limit is NaN, zero or negative (velocity may be infinite: unlimited).
    #[error("{what}[{joint}] = {value} must be positive{finite}")]
    BadValue {
        /// Which list.
        what: &'static str,
        /// Joint index.
        joint: usize,
        /// The value.
        value: f64,
        /// " and finite" where infinity is not allowed.
        finite: &'static str,
    },
}

/// Per-joint velocity, acceleration and optional jerk limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    dof: usize,
    velocity: [f64; MAX_DOF],
    acceleration: [f64; MAX_DOF],
    jerk: Option<[f64; MAX_DOF]>,
}

fn fill(
    what: &'static str,
    v: &[f64],
    dof: usize,
    allow_inf: bool,
) -> Result<[f64; MAX_DOF], TimingError> {
    if v.len() != dof || dof == 0 || dof > MAX_DOF {
        return Err(TimingError::Length {
            what,
            got: v.len(),
            dof,
        });
    }
    let mut out = [f64::INFINITY; MAX_DOF];
    for (j, &x) in v.iter().enumerate() {
        if x.is_nan() || x <= 0.0 || (!allow_inf && !x.is_finite()) {
            return Err(TimingError::BadValue {
                what,
                joint: j,
                value: x,
                finite: if allow_inf { "" } else { " and finite" },
            });
        }
        out[j] = x;
    }
    Ok(out)
}

impl Limits {
    /// From per-joint velocity (rad/s; infinite = none), acceleration (rad/s²)
    /// and optional jerk (rad/s³) limits, all `dof` long.
    pub fn new(
        velocity: &[f64],
        acceleration: &[f64],
        jerk: Option<&[f64]>,
    ) -> Result<Self, TimingError> {
        let dof = velocity.len();
        Ok(Self {
            dof,
            velocity: fill("velocity", velocity, dof, true)?,
            acceleration: fill("max_acceleration", acceleration, dof, false)?,
            jerk: jerk.map(|j| fill("max_jerk", j, dof, false)).transpose()?,
        })
    }

    /// The robot's URDF velocity limits and its `[dynamics]` table.
    pub fn from_robot(robot: &Robot) -> Result<Self, TimingError> {
        let d = robot.dynamics().ok_or(TimingError::NoDynamics)?;
        let v: Vec<f64> = robot.limits().iter().map(|l| l.velocity).collect();
        Self::new(&v, &d.max_acceleration, d.max_jerk.as_deref())
    }

    /// Joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Velocity limits (rad/s), `dof` long.
    pub fn velocity(&self) -> &[f64] {
        &self.velocity[..self.dof]
    }

    /// Acceleration limits (rad/s²), `dof` long.
    pub fn acceleration(&self) -> &[f64] {
        &self.acceleration[..self.dof]
    }

    /// Jerk limits (rad/s³), if any.
    pub fn jerk(&self) -> Option<&[f64]> {
        self.jerk.as_ref().map(|j| &j[..self.dof])
    }

    /// The shortest duration (s) of the segment `a → b` (both `dof` long).
    pub fn segment_duration(&self, a: &[f32], b: &[f32]) -> f64 {
        segment_duration(
            &a[..self.dof],
            &b[..self.dof],
            self.velocity(),
            self.acceleration(),
            self.jerk(),
        )
    }
}

/// Writes `times[i]` (s from the start, `times[0] = 0`) for the path `rows`
/// and returns the duration (s). Each stored `f32` difference
/// `times[i+1] − times[i]` (taken in `f64`, as the sampler does) is at least
/// the segment's shortest duration, so rounding never speeds a segment up.
/// Allocates nothing.
///
/// # Panics
/// If `times` is shorter than `rows`.
pub fn time_path(rows: &[[f32; MAX_DOF]], limits: &Limits, times: &mut [f32]) -> f64 {
    if rows.is_empty() {
        return 0.0;
    }
    times[0] = 0.0;
    for i in 1..rows.len() {
        let prev = times[i - 1];
        let need = limits.segment_duration(&rows[i - 1], &rows[i]);
        let mut t = (prev as f64 + need) as f32;
        while (t as f64 - prev as f64) < need {
            t = t.next_up();
        }
        times[i] = t;
    }
    times[rows.len() - 1] as f64
}

#[cfg(test)]
mod tests {
    use super::*;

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

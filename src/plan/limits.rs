//! The joint limits a timed trajectory keeps ([`Limits`]: URDF velocities,
//! the `[dynamics]` accelerations of `robot.toml`, optional jerk, and the
//! per-joint reach the blend check converts joint space to metres with).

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
    pub(super) dof: usize,
    pub(super) velocity: [f64; MAX_DOF],
    pub(super) acceleration: [f64; MAX_DOF],
    jerk: Option<[f64; MAX_DOF]>,
    reach: [f64; MAX_DOF],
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
            reach: [1.0; MAX_DOF],
        })
    }

    /// The robot's URDF velocity limits and its `[dynamics]` table.
    pub fn from_robot(robot: &Robot) -> Result<Self, TimingError> {
        let d = robot.dynamics().ok_or(TimingError::NoDynamics)?;
        let v: Vec<f64> = robot.limits().iter().map(|l| l.velocity).collect();
        let mut l = Self::new(&v, &d.max_acceleration, d.max_jerk.as_deref())?;
        for (d, s) in l.reach.iter_mut().zip(robot.joint_reach()) {
            *d = *s;
        }
        Ok(l)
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

    /// Jerk limits (rad/s³), if any. The blend model does not limit jerk
    /// (its acceleration is piecewise constant); they are kept for reports.
    pub fn jerk(&self) -> Option<&[f64]> {
        self.jerk.as_ref().map(|j| &j[..self.dof])
    }

    /// Per-joint reach `R_j` (m/rad) the blend check converts joint-space
    /// deviations to metres with: the robot's
    /// ([`Robot::joint_reach`]) from [`Limits::from_robot`], else 1.
    pub fn reach(&self) -> &[f64] {
        &self.reach[..self.dof]
    }
}

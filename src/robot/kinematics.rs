//! Forward kinematics: link frames, named frames, the tool pose; limit checks.

use nalgebra::{Isometry3, UnitQuaternion};

use super::{LimitError, Robot, RobotError};

impl Robot {
    /// Checks length, finiteness and position limits of `q`.
    pub fn check_limits(&self, q: &[f64]) -> Result<(), LimitError> {
        if q.len() != self.dof() {
            return Err(LimitError::WrongDof {
                got: q.len(),
                dof: self.dof(),
            });
        }
        for ((v, l), n) in q.iter().zip(&self.limits).zip(&self.joint_names) {
            if !v.is_finite() {
                return Err(LimitError::NotFinite {
                    joint: n.clone(),
                    value: *v,
                });
            }
            if *v < l.lower || *v > l.upper {
                return Err(LimitError::OutOfRange {
                    joint: n.clone(),
                    value: *v,
                    lower: l.lower,
                    upper: l.upper,
                });
            }
        }
        Ok(())
    }

    /// Every chain link frame in the world (root) frame, root first, tip last.
    ///
    /// # Panics
    /// If `q.len() != dof()` (a programming error; validate user input with
    /// [`Robot::check_limits`]).
    pub fn link_frames(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        let mut frames = Vec::with_capacity(self.links.len());
        self.link_frames_into(q, &mut frames);
        frames
    }

    /// [`Robot::link_frames`] into `frames` (cleared; no allocation once it has
    /// capacity for every link): the hot path's FK.
    pub fn link_frames_into(&self, q: &[f64], frames: &mut Vec<Isometry3<f64>>) {
        assert_eq!(q.len(), self.dof(), "link_frames: q has the wrong length");
        frames.clear();
        let mut t = Isometry3::identity();
        frames.push(t);
        let mut j = 0;
        for s in &self.steps {
            t *= s.origin;
            if let Some(axis) = s.axis {
                t *= UnitQuaternion::from_axis_angle(&axis, q[j]);
                j += 1;
            }
            frames.push(t);
        }
    }

    /// Pose of a named frame (a chain link or a fixed frame off the chain, e.g. `ee_link`).
    pub fn frame_pose(&self, q: &[f64], name: &str) -> Result<Isometry3<f64>, RobotError> {
        if let Some(i) = self.links.iter().position(|l| l == name) {
            return Ok(self.link_frames(q)[i]);
        }
        if let Some((i, off)) = self.side_frames.get(name) {
            return Ok(self.link_frames(q)[*i] * off);
        }
        Err(RobotError::MissingFrame {
            frame: name.to_string(),
            context: "frame_pose".into(),
        })
    }

    /// Pose of the tip frame (`tool0` for the UR3).
    pub fn tool_pose(&self, q: &[f64]) -> Isometry3<f64> {
        *self.link_frames(q).last().expect("chain has a root")
    }
}

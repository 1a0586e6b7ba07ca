//! The capsule collision model (`configs/robot.toml`): its file, its capsules bound to
//! chain links, and where they are for a configuration.

use nalgebra::{Isometry3, Point3, UnitQuaternion};
use serde::Deserialize;
use std::path::Path;

use super::{CapsuleSegment, Robot, RobotError, UR3_COLLISION_TOML};

/// A capsule of the collision model: a segment on a link, and a radius.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Capsule {
    /// Link (frame) the capsule is attached to (the tool capsule: the tip link).
    pub link: String,
    /// First segment end point (m).
    pub a: [f64; 3],
    /// Second segment end point (m).
    pub b: [f64; 3],
    /// Radius (m), positive.
    pub radius: f64,
}

/// A capsule in its link's frame, as in `configs/robot.toml`.
pub type CapsuleSpec = Capsule;

/// A capsule placed in the world (`base_link`) frame.
pub type WorldCapsule = Capsule;

/// The collision model: link capsules plus one tool capsule.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionConfig {
    /// Capsules of the arm's links.
    pub capsule: Vec<CapsuleSpec>,
    /// The end-effector capsule (checked like the others, listed last).
    pub tool: CapsuleSpec,
    /// The `[dynamics]` table of the same file: acceleration (and jerk)
    /// limits for timed trajectories; `None` when the file has none.
    #[serde(default)]
    pub dynamics: Option<Dynamics>,
}

/// Joint acceleration and optional jerk limits (`[dynamics]` in
/// `configs/robot.toml`); velocity limits come from the URDF.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dynamics {
    /// Largest joint acceleration (rad/s²), one per joint, positive.
    pub max_acceleration: Vec<f64>,
    /// Largest joint jerk (rad/s³), one per joint, positive; `None` = not limited.
    #[serde(default)]
    pub max_jerk: Option<Vec<f64>>,
}

impl Dynamics {
    /// Checks the values and that each list has `dof` entries (the message names the key).
    pub fn check(&self, dof: usize) -> Result<(), String> {
        let lists = [
            ("max_acceleration", Some(&self.max_acceleration)),
            ("max_jerk", self.max_jerk.as_ref()),
        ];
        for (key, v) in lists {
            let Some(v) = v else { continue };
            if v.len() != dof {
                return Err(format!(
                    "dynamics.{key} has {} entries, the robot has {dof} joints; give one per joint",
                    v.len()
                ));
            }
            if let Some(j) = v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(format!(
                    "dynamics.{key}[{j}] = {} must be finite and positive",
                    v[j]
                ));
            }
        }
        Ok(())
    }
}

impl CollisionConfig {
    /// Parses a collision config from TOML text (`path` is for messages only).
    pub fn from_toml_str(text: &str, path: &str) -> Result<Self, RobotError> {
        let cfg: CollisionConfig =
            toml::from_str(text).map_err(|e| RobotError::CollisionConfig {
                path: path.to_string(),
                message: e.to_string(),
            })?;
        for c in cfg.capsule.iter().chain(std::iter::once(&cfg.tool)) {
            let finite = c.a.iter().chain(c.b.iter()).all(|v| v.is_finite());
            if !(finite && c.radius.is_finite() && c.radius > 0.0) {
                return Err(RobotError::CollisionConfig {
                    path: path.to_string(),
                    message: format!(
                        "capsule on `{}` needs finite end points and a positive radius",
                        c.link
                    ),
                });
            }
        }
        if let Some(d) = &cfg.dynamics {
            d.check(d.max_acceleration.len())
                .map_err(|message| RobotError::CollisionConfig {
                    path: path.to_string(),
                    message,
                })?;
        }
        Ok(cfg)
    }

    /// Reads a collision config from a TOML file.
    pub fn from_toml_file(path: &Path) -> Result<Self, RobotError> {
        let text = std::fs::read_to_string(path).map_err(|e| RobotError::CollisionConfig {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The embedded UR3 default.
    pub fn ur3() -> Self {
        Self::from_toml_str(UR3_COLLISION_TOML, "<embedded robot.toml>")
            .expect("embedded robot.toml is valid")
    }
}

/// A capsule bound to a chain link index.
#[derive(Debug, Clone)]
pub(super) struct BoundCapsule {
    pub(super) link: String,
    pub(super) link_index: usize,
    pub(super) a: Point3<f64>,
    pub(super) b: Point3<f64>,
    pub(super) radius: f64,
}

impl Robot {
    /// Replaces the collision model (capsules must sit on chain links).
    pub fn set_collision(&mut self, collision: CollisionConfig) -> Result<(), RobotError> {
        let mut caps = Vec::new();
        for c in collision
            .capsule
            .iter()
            .chain(std::iter::once(&collision.tool))
        {
            let Some(i) = self.links.iter().position(|l| l == &c.link) else {
                return Err(RobotError::MissingFrame {
                    frame: c.link.clone(),
                    context: "collision config (capsules must be on chain links)".into(),
                });
            };
            caps.push(BoundCapsule {
                link: c.link.clone(),
                link_index: i,
                a: Point3::from(c.a),
                b: Point3::from(c.b),
                radius: c.radius,
            });
        }
        if let Some(d) = &collision.dynamics {
            d.check(self.dof())
                .map_err(|message| RobotError::CollisionConfig {
                    path: "<collision config>".into(),
                    message,
                })?;
        }
        self.capsules = caps;
        self.dynamics = collision.dynamics;
        self.capsule_reach = self.compute_capsule_reach();
        let nc = self.capsules.len();
        self.reach = (0..self.dof())
            .map(|j| {
                self.capsule_reach[j * nc..(j + 1) * nc]
                    .iter()
                    .fold(0.0, |a: f64, b| a.max(*b))
            })
            .collect();
        Ok(())
    }

    /// For each movable joint and capsule, a q-independent bound on the distance from the
    /// joint's origin to any point of that capsule, 0 if the joint does not move it: along
    /// the chain, distances add up (triangle inequality).
    fn compute_capsule_reach(&self) -> Vec<f64> {
        self.joint_step
            .iter()
            .flat_map(|&k| {
                // Joint at step k moves links k+1.. ; its origin is the origin of link k+1.
                self.capsules.iter().map(move |c| {
                    if c.link_index <= k {
                        return 0.0;
                    }
                    let chain: f64 = (k + 1..c.link_index)
                        .map(|s| self.steps[s].origin.translation.vector.norm())
                        .sum();
                    chain + c.a.coords.norm().max(c.b.coords.norm()) + c.radius
                })
            })
            .collect()
    }

    /// The collision capsules in the world frame; the tool capsule is last.
    pub fn capsules(&self, q: &[f64]) -> Vec<WorldCapsule> {
        let frames = self.link_frames(q);
        self.capsules
            .iter()
            .map(|c| {
                let f = &frames[c.link_index];
                let a = f * c.a;
                let b = f * c.b;
                WorldCapsule {
                    link: c.link.clone(),
                    a: [a.x, a.y, a.z],
                    b: [b.x, b.y, b.z],
                    radius: c.radius,
                }
            })
            .collect()
    }

    /// The capsules' world segments and radii as `(a, b, radius)`, in the order of
    /// [`Robot::capsules`], written into `out` without allocating names (hot loops).
    pub fn capsule_segments_into(&self, q: &[f64], out: &mut Vec<CapsuleSegment>) {
        out.clear();
        out.resize(self.capsules.len(), ([0.0; 3], [0.0; 3], 0.0));
        self.capsule_segments_fill(q, out);
    }

    /// Like [`Robot::capsule_segments_into`] into a slice of at least
    /// [`Robot::n_capsules`] entries; allocates nothing (the frames are walked
    /// along the chain, not collected).
    ///
    /// # Panics
    /// If `q.len() != dof()` or `out` is shorter than `n_capsules()`.
    pub fn capsule_segments_fill(&self, q: &[f64], out: &mut [CapsuleSegment]) {
        assert_eq!(
            q.len(),
            self.dof(),
            "capsule_segments_fill: q has the wrong length"
        );
        let mut t = Isometry3::identity();
        let mut place = |t: &Isometry3<f64>, link: usize| {
            for (c, o) in self.capsules.iter().zip(out.iter_mut()) {
                if c.link_index == link {
                    let (a, b) = (t * c.a, t * c.b);
                    *o = ([a.x, a.y, a.z], [b.x, b.y, b.z], c.radius);
                }
            }
        };
        place(&t, 0);
        let mut j = 0;
        for (k, s) in self.steps.iter().enumerate() {
            t *= s.origin;
            if let Some(axis) = s.axis {
                t *= UnitQuaternion::from_axis_angle(&axis, q[j]);
                j += 1;
            }
            place(&t, k + 1);
        }
    }

    /// Link name of capsule `i` (order of [`Robot::capsules`]).
    pub fn capsule_link(&self, i: usize) -> &str {
        &self.capsules[i].link
    }

    /// Number of capsules (tool included).
    pub fn n_capsules(&self) -> usize {
        self.capsules.len()
    }
}

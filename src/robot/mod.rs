//! The arm from its URDF: a serial kinematic chain (FK), joint limits, velocity
//! limits, a capsule collision model and a conservative motion bound.
//!
//! The chain runs from the URDF's root link to a tip frame (`tool0` for the UR3).
//! Fixed joints that branch off the chain (the UR's `ee_link` and `base`) are kept
//! as extra named frames for [`Robot::frame_pose`]; a movable joint off the chain
//! makes the model non-serial and is refused.

pub mod ik;

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::Path;
use thiserror::Error;

/// The default UR3 URDF, embedded so [`Robot::ur3`] works from any directory.
pub const UR3_URDF: &str = include_str!("../../configs/ur3.urdf");
/// The default UR3 collision model (capsule radii), embedded.
pub const UR3_COLLISION_TOML: &str = include_str!("../../configs/robot.toml");

/// Why a robot could not be loaded.
#[derive(Debug, Error)]
pub enum RobotError {
    /// The URDF file could not be read or parsed as URDF XML.
    #[error("cannot read URDF {path}: {message}; check the path and that it is valid URDF XML")]
    Urdf {
        /// File (or `<embedded>`).
        path: String,
        /// What urdf-rs reported.
        message: String,
    },
    /// A joint names a link that is not defined, or a requested frame does not exist.
    #[error("frame `{frame}` not found (needed by {context}); define the link in the URDF or ask for an existing frame")]
    MissingFrame {
        /// The missing link/frame name.
        frame: String,
        /// Who needed it (a joint name, "tip", "collision config", "frame_pose").
        context: String,
    },
    /// The links do not form a single serial chain to the tip.
    #[error("joint `{joint}` makes the model non-serial: {why}; sonnplan needs one serial chain from the root to the tip")]
    NonSerial {
        /// The joint at fault.
        joint: String,
        /// What is wrong with it.
        why: String,
    },
    /// A joint type other than revolute, continuous or fixed.
    #[error("joint `{joint}` has unsupported type {kind}; only revolute, continuous and fixed joints are supported")]
    UnsupportedJoint {
        /// The joint at fault.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A revolute joint with a zero axis or an inverted/NaN limit.
    #[error("joint `{joint}` is invalid: {why}; fix the URDF")]
    BadJoint {
        /// The joint at fault.
        joint: String,
        /// What is wrong.
        why: String,
    },
    /// The collision config is not valid TOML or has unknown keys / bad values.
    #[error("collision config {path}: {message}; see configs/robot.toml for the format")]
    CollisionConfig {
        /// File (or `<embedded>`).
        path: String,
        /// What was wrong.
        message: String,
    },
}

/// A joint configuration outside the joint limits, or of the wrong length.
#[derive(Debug, Error, PartialEq)]
pub enum LimitError {
    /// Wrong number of joint values.
    #[error("{got} joint values given, the robot has {dof} joints")]
    WrongDof {
        /// Values given.
        got: usize,
        /// Joints of the robot.
        dof: usize,
    },
    /// A value is NaN or infinite.
    #[error("joint `{joint}` value {value} is not finite")]
    NotFinite {
        /// Joint name.
        joint: String,
        /// The value.
        value: f64,
    },
    /// A value outside `[lower, upper]`.
    #[error("joint `{joint}` = {value} rad is outside its limits [{lower}, {upper}] rad")]
    OutOfRange {
        /// Joint name.
        joint: String,
        /// The value (rad).
        value: f64,
        /// Lower limit (rad).
        lower: f64,
        /// Upper limit (rad).
        upper: f64,
    },
}

/// Position and velocity limits of one movable joint (from the URDF `<limit>`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimit {
    /// Lower position limit (rad).
    pub lower: f64,
    /// Upper position limit (rad).
    pub upper: f64,
    /// Maximum speed (rad/s); infinite when the URDF gives none.
    pub velocity: f64,
}

/// A capsule of the collision model placed in the world (`base_link`) frame.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldCapsule {
    /// Link the capsule belongs to (`tool` capsule: the tip link name).
    pub link: String,
    /// First segment end point (m, world).
    pub a: [f64; 3],
    /// Second segment end point (m, world).
    pub b: [f64; 3],
    /// Radius (m).
    pub radius: f64,
}

/// One capsule in a link frame, as in `configs/robot.toml`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CapsuleSpec {
    /// Link (frame) the capsule is attached to.
    pub link: String,
    /// First end point in the link frame (m).
    pub a: [f64; 3],
    /// Second end point in the link frame (m).
    pub b: [f64; 3],
    /// Radius (m), positive.
    pub radius: f64,
}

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

/// One step of the chain: a joint from link `k` to link `k + 1`.
#[derive(Debug, Clone)]
struct ChainStep {
    name: String,
    origin: Isometry3<f64>,
    /// `Some(axis)` for a movable joint, `None` for a fixed one.
    axis: Option<Unit<Vector3<f64>>>,
}

/// A capsule bound to a chain link index.
#[derive(Debug, Clone)]
struct BoundCapsule {
    link: String,
    link_index: usize,
    a: Point3<f64>,
    b: Point3<f64>,
    radius: f64,
}

/// A serial arm loaded from URDF, with its collision capsules.
#[derive(Debug, Clone)]
pub struct Robot {
    name: String,
    /// Link names along the chain, root first, tip last.
    links: Vec<String>,
    /// `steps[k]` connects `links[k]` to `links[k + 1]`.
    steps: Vec<ChainStep>,
    /// Movable joint names, in chain order.
    joint_names: Vec<String>,
    limits: Vec<JointLimit>,
    /// For movable joint `j`: the chain step index.
    joint_step: Vec<usize>,
    /// Frames attached by fixed joints off the chain: name -> (chain link index, offset).
    side_frames: HashMap<String, (usize, Isometry3<f64>)>,
    capsules: Vec<BoundCapsule>,
    dynamics: Option<Dynamics>,
    /// `reach[j]`: an upper bound on the distance from joint `j`'s origin to any point
    /// of any capsule moved by joint `j` (radius included).
    reach: Vec<f64>,
    /// `capsule_reach[j * n_capsules + c]`: the same bound for capsule `c` alone
    /// (0 when joint `j` does not move it).
    capsule_reach: Vec<f64>,
}

/// A capsule's world segment and radius: `(a, b, radius)` (m).
pub type CapsuleSegment = ([f64; 3], [f64; 3], f64);

fn pose_from_urdf(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, yw] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, yw),
    )
}

impl Robot {
    /// The UR3 from the embedded URDF and collision model, tip `tool0`.
    pub fn ur3() -> Robot {
        let urdf = urdf_rs::read_from_string(UR3_URDF).expect("embedded UR3 URDF parses");
        Robot::from_urdf_model(&urdf, "tool0", CollisionConfig::ur3())
            .expect("embedded UR3 model is valid")
    }

    /// Loads a URDF file with the default (UR3) collision model; `tip` ends the chain.
    pub fn from_urdf_file(path: &Path, tip: &str) -> Result<Robot, RobotError> {
        Self::from_urdf_file_with_collision(path, tip, CollisionConfig::ur3())
    }

    /// Loads a URDF file with a given collision model.
    pub fn from_urdf_file_with_collision(
        path: &Path,
        tip: &str,
        collision: CollisionConfig,
    ) -> Result<Robot, RobotError> {
        let urdf = urdf_rs::read_file(path).map_err(|e| RobotError::Urdf {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_urdf_model(&urdf, tip, collision)
    }

    /// Parses URDF text with a given collision model.
    pub fn from_urdf_str(
        text: &str,
        tip: &str,
        collision: CollisionConfig,
    ) -> Result<Robot, RobotError> {
        let urdf = urdf_rs::read_from_string(text).map_err(|e| RobotError::Urdf {
            path: "<string>".into(),
            message: e.to_string(),
        })?;
        Self::from_urdf_model(&urdf, tip, collision)
    }

    /// Builds the chain from a parsed URDF.
    pub fn from_urdf_model(
        urdf: &urdf_rs::Robot,
        tip: &str,
        collision: CollisionConfig,
    ) -> Result<Robot, RobotError> {
        let link_names: Vec<&str> = urdf.links.iter().map(|l| l.name.as_str()).collect();
        let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        for j in &urdf.joints {
            for l in [&j.parent.link, &j.child.link] {
                if !link_names.contains(&l.as_str()) {
                    return Err(RobotError::MissingFrame {
                        frame: l.clone(),
                        context: format!("joint `{}`", j.name),
                    });
                }
            }
            if parent_joint.insert(&j.child.link, j).is_some() {
                return Err(RobotError::NonSerial {
                    joint: j.name.clone(),
                    why: format!("link `{}` has two parent joints", j.child.link),
                });
            }
        }
        if !link_names.contains(&tip) {
            return Err(RobotError::MissingFrame {
                frame: tip.to_string(),
                context: "tip".into(),
            });
        }
        // Walk back from the tip to the root.
        let mut rev_links = vec![tip.to_string()];
        let mut rev_joints: Vec<&urdf_rs::Joint> = Vec::new();
        let mut cur = tip;
        while let Some(j) = parent_joint.get(cur) {
            if rev_links.iter().any(|l| l == &j.parent.link) {
                return Err(RobotError::NonSerial {
                    joint: j.name.clone(),
                    why: "the joints form a loop".into(),
                });
            }
            rev_joints.push(j);
            rev_links.push(j.parent.link.clone());
            cur = &j.parent.link;
        }
        let links: Vec<String> = rev_links.into_iter().rev().collect();
        let chain_joints: Vec<&urdf_rs::Joint> = rev_joints.into_iter().rev().collect();

        let mut steps = Vec::new();
        let mut joint_names = Vec::new();
        let mut limits = Vec::new();
        let mut joint_step = Vec::new();
        for (k, j) in chain_joints.iter().enumerate() {
            let origin = pose_from_urdf(&j.origin);
            let axis = match j.joint_type {
                urdf_rs::JointType::Fixed => None,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    let v = Vector3::from(j.axis.xyz.0);
                    if v.norm().is_nan() || v.norm() <= 1e-9 {
                        return Err(RobotError::BadJoint {
                            joint: j.name.clone(),
                            why: "axis is zero".into(),
                        });
                    }
                    let (lower, upper) = if j.joint_type == urdf_rs::JointType::Continuous {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    } else {
                        (j.limit.lower, j.limit.upper)
                    };
                    if lower.is_nan() || upper.is_nan() || lower > upper {
                        return Err(RobotError::BadJoint {
                            joint: j.name.clone(),
                            why: format!("limits [{lower}, {upper}] are not an interval"),
                        });
                    }
                    let velocity = if j.limit.velocity > 0.0 {
                        j.limit.velocity
                    } else {
                        f64::INFINITY
                    };
                    joint_names.push(j.name.clone());
                    limits.push(JointLimit {
                        lower,
                        upper,
                        velocity,
                    });
                    joint_step.push(k);
                    Some(Unit::new_normalize(v))
                }
                ref other => {
                    return Err(RobotError::UnsupportedJoint {
                        joint: j.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    })
                }
            };
            steps.push(ChainStep {
                name: j.name.clone(),
                origin,
                axis,
            });
        }

        // Frames hanging off the chain: only through fixed joints (else non-serial).
        let mut side_frames: HashMap<String, (usize, Isometry3<f64>)> = HashMap::new();
        for l in &link_names {
            if links.iter().any(|c| c == l) {
                continue;
            }
            let mut offset = Isometry3::identity();
            let mut cur: &str = l;
            let mut guard = 0;
            let anchor = loop {
                guard += 1;
                let Some(j) = parent_joint.get(cur) else {
                    break None; // a separate tree: not reachable from the chain
                };
                if j.joint_type != urdf_rs::JointType::Fixed {
                    return Err(RobotError::NonSerial {
                        joint: j.name.clone(),
                        why: format!(
                            "movable joint off the chain to `{tip}` (only fixed joints may branch)"
                        ),
                    });
                }
                offset = pose_from_urdf(&j.origin) * offset;
                cur = &j.parent.link;
                if let Some(i) = links.iter().position(|c| c == cur) {
                    break Some(i);
                }
                if guard > link_names.len() {
                    break None;
                }
            };
            if let Some(i) = anchor {
                side_frames.insert((*l).to_string(), (i, offset));
            }
        }

        let mut robot = Robot {
            name: urdf.name.clone(),
            links,
            steps,
            joint_names,
            limits,
            joint_step,
            side_frames,
            capsules: Vec::new(),
            dynamics: None,
            reach: Vec::new(),
            capsule_reach: Vec::new(),
        };
        robot.set_collision(collision)?;
        Ok(robot)
    }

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

    /// Robot name from the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// Movable joint names in chain order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Link names along the chain, root first, tip last (the order of [`Robot::link_frames`]).
    pub fn link_names(&self) -> &[String] {
        &self.links
    }

    /// Joint limits in chain order.
    pub fn limits(&self) -> &[JointLimit] {
        &self.limits
    }

    /// Acceleration and jerk limits (`[dynamics]` of the collision config), if given.
    pub fn dynamics(&self) -> Option<&Dynamics> {
        self.dynamics.as_ref()
    }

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

    /// Name of the tip frame.
    pub fn tip(&self) -> &str {
        self.links.last().expect("chain has a root")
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

    /// Number of chain links (root and tip included): the length of [`Robot::link_frames`].
    pub fn n_links(&self) -> usize {
        self.links.len()
    }

    /// Upper bound (m) on how far any point of any capsule moves along the straight
    /// joint-space segment `qa → qb`.
    ///
    /// A point at distance `r` from a revolute axis moves at `r·|q̇|`; along the segment
    /// every joint turns monotonically, so the path length of any capsule point is at most
    /// `Σ_j |Δq_j| · R_j`, where `R_j` bounds the distance from joint `j`'s origin to any
    /// point of a capsule that joint `j` moves (chain offsets beyond `j`, plus the capsule's
    /// farthest end point, plus its radius). `R_j` does not depend on `q`, so the bound is
    /// exact-conservative for every segment.
    pub fn max_point_displacement(&self, qa: &[f64], qb: &[f64]) -> f64 {
        qa.iter()
            .zip(qb)
            .zip(&self.reach)
            .map(|((a, b), r)| (b - a).abs() * r)
            .sum()
    }

    /// The per-joint reach `R_j` used by [`Robot::max_point_displacement`] (m).
    pub fn joint_reach(&self) -> &[f64] {
        &self.reach
    }

    /// Per-capsule form of [`Robot::max_point_displacement`]: `out[c]` bounds how far any
    /// point of capsule `c` moves along `qa → qb`, `Σ_j |Δq_j| · R_jc` with `R_jc` the
    /// reach of joint `j` to capsule `c` alone (0 for joints that do not move it), so
    /// `out[c] <= max_point_displacement(qa, qb)`. Allocates nothing.
    ///
    /// # Panics
    /// If `out` is shorter than [`Robot::n_capsules`].
    pub fn capsule_displacements(&self, qa: &[f64], qb: &[f64], out: &mut [f64]) {
        let nc = self.capsules.len();
        out[..nc].fill(0.0);
        for (j, (a, b)) in qa.iter().zip(qb).enumerate().take(self.dof()) {
            let d = (b - a).abs();
            for (o, r) in out[..nc]
                .iter_mut()
                .zip(&self.capsule_reach[j * nc..(j + 1) * nc])
            {
                *o += d * r;
            }
        }
    }

    /// Names of all joints along the chain, fixed ones included (for messages).
    pub fn chain_joint_names(&self) -> Vec<&str> {
        self.steps.iter().map(|s| s.name.as_str()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ur3_loads_six_joints_and_tip() {
        let r = Robot::ur3();
        assert_eq!(r.dof(), 6);
        assert_eq!(r.tip(), "tool0");
        assert_eq!(r.joint_names()[0], "shoulder_pan_joint");
        assert_eq!(r.limits()[2].upper, std::f64::consts::PI);
        assert_eq!(r.limits()[0].velocity, 2.16);
        assert_eq!(r.capsules(&[0.0; 6]).last().unwrap().link, "tool0");
    }

    #[test]
    fn dynamics_are_read_and_checked() {
        let r = Robot::ur3();
        let d = r
            .dynamics()
            .expect("the embedded robot.toml has [dynamics]");
        assert_eq!(d.max_acceleration, vec![5.0; 6]);
        assert_eq!(d.max_jerk, None);
        let base = UR3_COLLISION_TOML.split("[dynamics]").next().unwrap();
        let bad = |tail: &str| {
            CollisionConfig::from_toml_str(&format!("{base}[dynamics]\n{tail}"), "t")
                .and_then(|c| Robot::from_urdf_str(UR3_URDF, "tool0", c))
                .unwrap_err()
                .to_string()
        };
        let e = bad("max_acceleration = [5.0, 5.0]\n");
        assert!(
            e.contains("max_acceleration has 2 entries") && e.contains("6 joints"),
            "{e}"
        );
        let e = bad("max_acceleration = [5.0, 5.0, 5.0, 5.0, 5.0, -1.0]\n");
        assert!(e.contains("max_acceleration[5]"), "{e}");
        let e = bad("max_acceleration = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]\nmax_jerk = [1.0]\n");
        assert!(e.contains("max_jerk has 1 entries"), "{e}");
        let e = bad("max_accel = [5.0]\n");
        assert!(e.contains("max_accel"), "{e}");
        let none = CollisionConfig::from_toml_str(base, "t").unwrap();
        let r = Robot::from_urdf_str(UR3_URDF, "tool0", none).unwrap();
        assert!(r.dynamics().is_none());
    }

    #[test]
    fn limits_name_the_joint() {
        let r = Robot::ur3();
        let e = r.check_limits(&[0.0, 0.0, 4.0, 0.0, 0.0, 0.0]).unwrap_err();
        assert!(e.to_string().contains("elbow_joint"), "{e}");
        assert!(matches!(
            r.check_limits(&[0.0; 5]),
            Err(LimitError::WrongDof { got: 5, dof: 6 })
        ));
    }

    #[test]
    fn side_frames_and_missing_frame() {
        let r = Robot::ur3();
        let q = [0.1, -1.0, 1.0, 0.2, 0.3, 0.4];
        let ee = r.frame_pose(&q, "ee_link").unwrap();
        let t0 = r.tool_pose(&q);
        assert!((ee.translation.vector - t0.translation.vector).norm() < 1e-12);
        assert!(matches!(
            r.frame_pose(&q, "nope"),
            Err(RobotError::MissingFrame { .. })
        ));
    }

    #[test]
    fn urdf_errors_name_the_joint() {
        let bad_type = UR3_URDF.replace(
            "name=\"elbow_joint\" type=\"revolute\"",
            "name=\"elbow_joint\" type=\"prismatic\"",
        );
        let e = Robot::from_urdf_str(&bad_type, "tool0", CollisionConfig::ur3()).unwrap_err();
        assert!(
            matches!(&e, RobotError::UnsupportedJoint { joint, .. } if joint == "elbow_joint"),
            "{e}"
        );
        let missing = UR3_URDF.replace("<link name=\"forearm_link\"/>", "");
        let e = Robot::from_urdf_str(&missing, "tool0", CollisionConfig::ur3()).unwrap_err();
        assert!(matches!(&e, RobotError::MissingFrame { frame, .. } if frame == "forearm_link"));
        // A movable joint branching off the chain.
        let branch = UR3_URDF.replace(
            "name=\"ee_fixed_joint\" type=\"fixed\"",
            "name=\"ee_fixed_joint\" type=\"revolute\"",
        );
        let e = Robot::from_urdf_str(&branch, "tool0", CollisionConfig::ur3()).unwrap_err();
        assert!(matches!(&e, RobotError::NonSerial { joint, .. } if joint == "ee_fixed_joint"));
        let e = Robot::from_urdf_str(UR3_URDF, "flange", CollisionConfig::ur3()).unwrap_err();
        assert!(matches!(e, RobotError::MissingFrame { .. }));
    }

    #[test]
    fn capsule_segments_fill_matches_capsules() {
        let r = Robot::ur3();
        let q = [0.3, -1.2, 0.9, -0.4, 1.1, 0.2];
        let mut segs = vec![([0.0; 3], [0.0; 3], 0.0); r.n_capsules()];
        r.capsule_segments_fill(&q, &mut segs);
        for (c, s) in r.capsules(&q).iter().zip(&segs) {
            assert_eq!((c.a, c.b, c.radius), *s);
        }
    }

    #[test]
    fn displacement_bound_holds_on_random_segments() {
        use rand::{Rng, SeedableRng};
        let r = Robot::ur3();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..200 {
            let qa: Vec<f64> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
            let qb: Vec<f64> = qa.iter().map(|v| v + rng.random_range(-0.3..0.3)).collect();
            let bound = r.max_point_displacement(&qa, &qb);
            // Path length of the capsule end points, finely sampled, must stay below it.
            let n = 64;
            let mut prev = r.capsules(&qa);
            let mut len = vec![0.0f64; prev.len() * 2];
            for i in 1..=n {
                let s = i as f64 / n as f64;
                let q: Vec<f64> = qa.iter().zip(&qb).map(|(a, b)| a + s * (b - a)).collect();
                let cur = r.capsules(&q);
                for (k, (p, c)) in prev.iter().zip(&cur).enumerate() {
                    let d = |x: [f64; 3], y: [f64; 3]| {
                        ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2))
                            .sqrt()
                    };
                    len[2 * k] += d(p.a, c.a);
                    len[2 * k + 1] += d(p.b, c.b);
                }
                prev = cur;
            }
            let worst = len.iter().cloned().fold(0.0, f64::max);
            assert!(worst <= bound + 1e-9, "moved {worst} > bound {bound}");
            // The per-capsule bounds hold for each capsule and never exceed the global one.
            let mut per = vec![0.0; r.n_capsules()];
            r.capsule_displacements(&qa, &qb, &mut per);
            for (c, d) in per.iter().enumerate() {
                let moved = len[2 * c].max(len[2 * c + 1]);
                assert!(moved <= d + 1e-9, "capsule {c} moved {moved} > {d}");
                assert!(*d <= bound + 1e-12);
            }
            assert!(per[0] == 0.0, "the base capsule never moves");
        }
    }
}

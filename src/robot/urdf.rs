//! Loading the chain from a URDF.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::path::Path;

use super::{CollisionConfig, JointLimit, Robot, RobotError, UR3_URDF};

/// One step of the chain: a joint from link `k` to link `k + 1`.
#[derive(Debug, Clone)]
pub(super) struct ChainStep {
    pub(super) name: String,
    pub(super) origin: Isometry3<f64>,
    /// `Some(axis)` for a movable joint, `None` for a fixed one.
    pub(super) axis: Option<Unit<Vector3<f64>>>,
}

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
}
